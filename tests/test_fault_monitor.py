"""The fault monitor's checks (core), on synthetic 1 kHz streams built the way a healthy servo reads.

A healthy stream: each leg's command ramps at its own speed, the leg follows
it ``lag`` samples late and sags by ``f / kp``, the encoder quantises that to
0.05 mm and the load cell adds noise. Every check must stay quiet on it, in
batches of any size, and each fault must be found at the sample it first
shows, with its cause and limb.
"""

import math

import numpy as np
import pytest
from fault_streams import DT, KD, KP, RES, check_both, healthy_stream, limits_for, run

from spft_drake.core.fault_monitor import (
    FAULT_CAUSES,
    FAULT_CODES,
    FaultChecker,
    FaultMonitorConfig,
    describe_fault,
    max_limb_speed,
    monitor_limits,
)
from spft_drake.core.geometry import load_platform
from spft_drake.core.kinematics import inverse_kinematics, rotation_matrix
from spft_drake.core.wrench import screw_matrix, wrench_of_force_at_point


@pytest.fixture(scope="module")
def geometry():
    return load_platform()


def test_the_derived_lag_is_the_servos(geometry):
    # 1 sample for pairing each reading with its tick's command, kd / kp = 2 ms for the PD.
    assert limits_for(geometry).command_lag == 3
    assert limits_for(geometry, command_lag=5).command_lag == 5
    hardware = limits_for(geometry, check_period=DT, hardware=True)
    assert hardware.command_lag == 3 + FaultMonitorConfig().link_lag
    assert limits_for(geometry).limb_force_limit == geometry.ratings.limb_force
    assert limits_for(geometry).force_limit == 240.0 and limits_for(geometry).torque_limit == 100.0


@pytest.mark.parametrize("batch", [1, 5, 7])
@pytest.mark.parametrize("seed", range(4))
def test_a_healthy_machine_raises_nothing_in_batches_of_any_size(geometry, seed, batch):
    checker = FaultChecker(limits_for(geometry), geometry)
    stream = healthy_stream(seed=seed)
    found = run(checker, stream, batch=batch)
    # The first lag + 1 samples have no command history yet; nothing may be found after them either.
    assert found == [], found[:3]


def _unit(v):
    return v / np.linalg.norm(v)


def inject(stream, column, start, values):
    out = stream.copy()
    out[start:, column] = values
    return out


@pytest.mark.parametrize("batch", [1, 5])
def test_a_stuck_encoder_is_found_within_a_quantum_of_travel(geometry, batch):
    checker = FaultChecker(limits_for(geometry), geometry)
    stream = healthy_stream()
    start = 200
    limb = 0  # 70 mm/s: 1.4 quanta per sample
    faulty = inject(stream, limb, start, stream[start - 1, limb])
    (index, finding), *_ = run(checker, faulty, batch=batch)
    assert finding.cause == FAULT_CODES["encoder_stuck"] and finding.limb == limb + 1
    # The first sample whose healthy reading differs from the stuck one, or the next.
    first_wrong = start + np.flatnonzero(stream[start:, limb] != stream[start - 1, limb])[0]
    # Past half a quantum, the margin and two samples' travel: within 3 samples (70 um each).
    assert first_wrong <= index <= first_wrong + 3


def test_slow_stuck_encoder_is_found_soon_after_its_reading_goes_wrong(geometry):
    checker = FaultChecker(limits_for(geometry), geometry)
    stream = healthy_stream(n=1500)
    start, limb = 100, 4  # -3 mm/s: a quantum every 17 samples
    faulty = inject(stream, limb, start, stream[start - 1, limb])
    (index, finding), *_ = run(checker, faulty)
    first_wrong = start + np.flatnonzero(stream[start:, limb] != stream[start - 1, limb])[0]
    assert finding.cause == FAULT_CODES["encoder_stuck"] and finding.limb == limb + 1
    # Beyond half a quantum plus the margin (20 um) at 3 um per sample: within 10 samples (2 checks).
    assert first_wrong <= index <= first_wrong + 10


def test_an_encoder_jump_is_a_rate_fault_at_its_sample(geometry):
    checker = FaultChecker(limits_for(geometry), geometry)
    stream = healthy_stream()
    faulty = stream.copy()
    faulty[300:, 2] += 0.002
    (index, finding), *_ = run(checker, faulty)
    assert (index, finding.cause, finding.limb) == (300, FAULT_CODES["encoder_rate"], 3)
    assert finding.value == pytest.approx(0.002, abs=RES)


def test_a_slow_encoder_drift_is_a_tracking_fault(geometry):
    checker = FaultChecker(limits_for(geometry), geometry)
    stream = healthy_stream()
    faulty = stream.copy()
    faulty[100:, 3] += RES * np.round(np.arange(500) * 1e-6 / RES)  # 1 um per sample, in quanta
    (index, finding), *_ = run(checker, faulty)
    assert finding.cause == FAULT_CODES["encoder_tracking"] and finding.limb == 4
    # The offset reaches one quantum at sample 125 and two at 175: found at one of them (which one
    # depends on where the true length sits in its quantum; more than half a quantum plus 20 um off).
    assert index in (100 + 25, 100 + 26, 100 + 75, 100 + 76)


def test_nan_spike_saturation_and_overforce(geometry):
    lim = limits_for(geometry)
    stream = healthy_stream()
    cases = {
        "encoder_nonfinite": (250, 1, math.nan),
        "load_cell_nonfinite": (250, 6 + 4, math.nan),
    }
    for name, (k, column, value) in cases.items():
        faulty = stream.copy()
        faulty[k, column] = value
        (index, finding), *_ = run(FaultChecker(lim, geometry), faulty)
        assert (index, finding.cause, finding.limb) == (k, FAULT_CODES[name], column % 6 + 1), name
    spike = stream.copy()
    spike[333, 6 + 2] += 3000.0  # one sample: found there, and again when it ends
    found = run(FaultChecker(lim, geometry), spike, batch=1)
    assert [(k, f.cause, f.limb) for k, f in found] == [(333, 8, 3), (334, 8, 3)]
    assert found[0][1].value == pytest.approx(3000.0, abs=200.0)
    # A ramp to the rated range, slow enough not to be a spike: over-force first, then saturation.
    ramp = stream.copy()
    ramp[:, 6] = np.linspace(0.0, 25000.0, len(ramp))
    found = run(FaultChecker(lim, geometry), ramp, batch=1)
    causes = {f.cause: k for k, f in reversed(found)}
    assert ramp[causes[FAULT_CODES["limb_overforce"]], 6] > lim.limb_force_limit
    assert ramp[causes[FAULT_CODES["limb_overforce"]] - 1, 6] <= lim.limb_force_limit
    assert ramp[causes[FAULT_CODES["load_cell_saturated"]], 6] >= 0.98 * geometry.ratings.load_cell_range
    assert ramp[causes[FAULT_CODES["load_cell_saturated"]] - 1, 6] < 0.98 * geometry.ratings.load_cell_range


def test_overforce_and_saturation_in_compression(geometry):
    # The same ramp, pressing: a leg pushed beyond its limit is as faulty as one pulled.
    lim = limits_for(geometry)
    ramp = healthy_stream()
    ramp[:, 6 + 3] = np.linspace(0.0, -25000.0, len(ramp))
    found = run(FaultChecker(lim, geometry), ramp, batch=1)
    first = {}
    for k, f in found:
        first.setdefault(f.cause, (k, f))
    k, f = first[FAULT_CODES["limb_overforce"]]
    assert f.limb == 4 and ramp[k, 9] < -lim.limb_force_limit <= ramp[k - 1, 9]
    k, f = first[FAULT_CODES["load_cell_saturated"]]
    assert f.limb == 4 and ramp[k, 9] <= -0.98 * geometry.ratings.load_cell_range < ramp[k - 1, 9]
    assert min(first) == FAULT_CODES["load_cell_saturated"] or first[FAULT_CODES["limb_overforce"]][0] < k


@pytest.mark.parametrize("limb", [0, 1, 3])  # moving at +70 mm/s, -50 mm/s, at rest
def test_a_lasting_encoder_fault_keeps_its_cause(geometry, limb):
    # Found at every check while it lasts, under the cause it was first found with.
    stream = healthy_stream(n=800)
    if limb != 3:
        stuck = inject(stream, limb, 200, stream[199, limb])
        found = run(FaultChecker(limits_for(geometry), geometry), stuck)
        assert len(found) >= (800 - 210) // 5
        assert {(f.cause, f.limb) for _, f in found} == {(FAULT_CODES["encoder_stuck"], limb + 1)}
    # A lasting offset along the motion (0.3 mm): a jump at its first sample, then off its command.
    along = -1.0 if limb == 1 else 1.0
    offset = inject(stream, limb, 200, stream[200:, limb] + along * 3e-4)
    (k, first), *rest = run(FaultChecker(limits_for(geometry), geometry), offset, batch=1)
    assert (k, first.cause, first.limb) == (200, FAULT_CODES["encoder_rate"], limb + 1)
    assert len(rest) == 800 - 201
    assert {(f.cause, f.limb) for _, f in rest} == {(FAULT_CODES["encoder_tracking"], limb + 1)}


def test_a_cell_clipped_below_its_range_is_found_when_its_reading_goes_flat(geometry):
    lim = limits_for(geometry)
    stream = healthy_stream()
    faulty = stream.copy()
    faulty[:, 6 + 1] = np.maximum(faulty[:, 6 + 1], -360.0)  # compression clipped at 360 N (reads ~400 N)
    clipped = np.flatnonzero(faulty[:, 7] == -360.0)
    runs = np.split(clipped, np.flatnonzero(np.diff(clipped) > 1) + 1)
    long_run = next(r for r in runs if len(r) > lim.flat_samples)
    found = run(FaultChecker(lim, geometry), faulty, batch=1)
    (index, finding), *_ = found
    assert finding.cause == FAULT_CODES["load_cell_flat"] and finding.limb == 2
    # At the flat_samples-th repeat of the first run of clipped samples long enough.
    assert index == long_run[0] + lim.flat_samples
    # Off for noiseless cells (which may repeat a reading).
    quiet = limits_for(geometry, load_cell_noise=0.0)
    assert lim.flat_samples == FaultMonitorConfig().flat_samples > 0 and quiet.flat_samples == 0


def test_the_compensated_wrench_limits_and_fk(geometry):
    checker = FaultChecker(limits_for(geometry), geometry)
    stream = healthy_stream(n=10)
    memory = checker.initial_memory()
    finding, memory = check_both(
        checker, stream[:5].ravel().tolist(), memory, wrench=[200.0, 100.0, 0.0, 0.0, 0.0, 0.0]
    )
    assert finding is None  # 224 N < 240 N
    block = stream[5:].ravel().tolist()  # the next batch, checked from the same memory in each case below
    finding, _ = check_both(checker, block, memory, wrench=[200.0, 150.0, 0.0, 0.0, 0.0, 0.0])
    assert finding.cause == FAULT_CODES["wrench_overforce"] and finding.value == pytest.approx(250.0)
    finding, _ = check_both(checker, block, memory, wrench=[0.0, 0.0, 0.0, 0.0, 0.0, -101.0])
    assert finding.cause == FAULT_CODES["torque_overforce"]
    finding, _ = check_both(checker, block, memory, fk_valid=False)
    assert finding.cause == FAULT_CODES["fk_failure"]
    finding, _ = check_both(checker, block, memory, fk_residual=2 * RES)
    assert finding.cause == FAULT_CODES["fk_failure"]
    finding, _ = check_both(checker, block, memory, station_cause=FAULT_CODES["station_stale"])
    assert finding.cause == FAULT_CODES["station_stale"] and "stale" in describe_fault(finding.cause)


def drift_run(checker, wrench_of_step, steps=200, at_rest_idle=True, pose=None):
    stream = healthy_stream(n=5, speeds=np.zeros(6))
    memory = checker.initial_memory()
    for k in range(steps):
        finding, memory = check_both(
            checker, stream.ravel().tolist(), memory, wrench=wrench_of_step(k), pose=pose, at_rest_idle=at_rest_idle
        )
        if finding is not None:
            return k, finding
    return None, None


@pytest.mark.parametrize("limb", range(6))
def test_a_drifting_cell_at_rest_is_found_before_it_could_move_the_platform(geometry, limb):
    lim = limits_for(geometry)
    checker = FaultChecker(lim, geometry)
    q = geometry.home_pose + np.array([0.01, -0.005, 0.0, 0.02, 0.0, -0.01])
    column = screw_matrix(geometry, q)[:, limb]
    rate = 10.0 * 5e-3  # 10 N/s at 200 Hz
    k, finding = drift_run(checker, lambda k: column * rate * k, steps=2000, pose=q)
    assert finding is not None and finding.cause == FAULT_CODES["load_cell_drift"] and finding.limb == limb + 1
    error = rate * k
    # Past the drift limit (with the low-pass's lag of 0.1 s = 1 N), and well before the wrench it makes
    # reaches the intention's thresholds (60 N, 25 N·m).
    assert lim.drift_limit < error < lim.drift_limit + 3.0
    assert np.linalg.norm(column[:3] * error) < 60.0 and np.linalg.norm(column[3:] * error) < 25.0


def test_a_push_at_the_handle_or_a_moving_platform_is_not_a_drift(geometry):
    checker = FaultChecker(limits_for(geometry), geometry)
    q = geometry.home_pose
    handle = np.array([0.4, 0.0, 0.35])
    for direction in np.eye(3):
        push = wrench_of_force_at_point(50.0 * direction, handle)
        k, finding = drift_run(checker, lambda k, push=push: push, pose=q)
        assert finding is None, (direction, finding)
    # Nor in any other direction below the threshold (a hand resting on the handle), nor a couple.
    rng = np.random.default_rng(31)
    for _ in range(60):
        push = wrench_of_force_at_point(rng.uniform(30.0, 58.0) * _unit(rng.normal(size=3)), handle)
        k, finding = drift_run(checker, lambda k, push=push: push, steps=60, pose=q)
        assert finding is None, (push, finding)
        couple = np.r_[0.0, 0.0, 0.0, rng.uniform(12.0, 20.0) * _unit(rng.normal(size=3))]
        k, finding = drift_run(checker, lambda k, couple=couple: couple, steps=60, pose=q)
        assert finding is None, (couple, finding)
    column = screw_matrix(geometry, q)[:, 2] * 40.0
    # While the loop moves or a push is intended, the check does not run.
    k, finding = drift_run(checker, lambda k: column, pose=q, at_rest_idle=False)
    assert finding is None
    # The same at rest and idle is a drift.
    k, finding = drift_run(checker, lambda k: column, pose=q)
    assert finding.cause == FAULT_CODES["load_cell_drift"] and finding.limb == 3


def test_describe_fault_names_the_cause_the_limb_and_the_value():
    step = FAULT_CODES["load_cell_step"]
    assert describe_fault(step, 3, 4012.5) == f"load_cell_step on limb 3 (4012.5): {FAULT_CAUSES[step][1]}"
    assert describe_fault(FAULT_CODES["fk_failure"]) == "fk_failure: forward kinematics failed on the measured lengths"
    assert describe_fault(FAULT_CODES["fk_failure"], 0, 1e-4) == (
        "fk_failure (0.0001): forward kinematics failed on the measured lengths"
    )
    assert describe_fault(99, 2) == "cause 99 on limb 2: unknown"


def test_the_limits_as_a_dict_carry_the_derived_rate_limit(geometry):
    lim = limits_for(geometry)
    out = lim.to_dict()
    assert out["rate_limit"] == lim.rate_limit and out["command_lag"] == lim.command_lag
    assert set(out) == {*vars(lim), "rate_limit"}


def test_the_limits_without_servo_figures_and_with_a_config_stiffness(geometry):
    base = dict(
        sample_period=DT,
        check_period=5 * DT,
        resolution=RES,
        encoder_noise=0.0,
        speeds=[(0.02, 0.03)],
        force_threshold=60.0,
        torque_threshold=25.0,
    )
    # No stiffness known: no sag term, the lag is the pairing sample alone, no flat check without noise.
    bare = monitor_limits(FaultMonitorConfig(), geometry, leg_stiffness=None, **base)
    assert bare.leg_compliance == 0.0 and bare.command_lag == 1 and bare.flat_samples == 0
    assert monitor_limits(FaultMonitorConfig(), geometry, leg_stiffness=0.0, **base).command_lag == 1
    # The defaults: no damping, not hardware (no link lag).
    assert monitor_limits(FaultMonitorConfig(), geometry, leg_stiffness=KP, **base).command_lag == 1
    # A stiffness in the config wins over the machine's.
    stiff = monitor_limits(FaultMonitorConfig(leg_stiffness=4.0e7), geometry, leg_stiffness=KP, leg_damping=KD, **base)
    assert stiff.leg_compliance == 1.0 / 4.0e7 and stiff.command_lag == 1 + round(KD / 4.0e7 / DT)


@pytest.mark.parametrize("reach", [0.0, 0.6])
def test_the_limb_speed_bound_holds_for_any_twist_about_the_pivot(geometry, reach):
    speed, angular = 0.02, 0.05
    bound = max_limb_speed(geometry, speed, angular, reach)
    rng = np.random.default_rng(5)
    q = geometry.home_pose
    h, worst = 1e-6, 0.0
    for _ in range(200):
        v = speed * _unit(rng.normal(size=3))
        w = angular * _unit(rng.normal(size=3))
        pivot = reach * _unit(rng.normal(size=3))  # in P, about which the platform turns
        R = rotation_matrix(q[3:])
        # o1 moves with the pivot's velocity plus the turn's about the pivot.
        v_o1 = v + np.cross(w, -(R @ pivot))
        dq = np.r_[v_o1, w] * h  # small enough for the angles' rates to be w at the home pose's angles
        rates = (inverse_kinematics(geometry, q + dq) - inverse_kinematics(geometry, q)) / h
        worst = max(worst, float(np.max(np.abs(rates))))
    assert worst <= bound * (1 + 1e-3)
    assert worst > 0.6 * bound  # and not loose by much


def test_batch_findings_name_no_sample_and_no_limb_but_the_drifting_cell(geometry):
    checker = FaultChecker(limits_for(geometry), geometry)
    block = healthy_stream(n=5).ravel().tolist()
    memory = checker.initial_memory()
    cases = [
        dict(station_cause=FAULT_CODES["station_stale"]),
        dict(fk_valid=False),
        dict(fk_residual=2 * RES),
        dict(wrench=[300.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        dict(wrench=[0.0, 0.0, 0.0, 0.0, 150.0, 0.0]),
    ]
    for kwargs in cases:
        finding, _ = check_both(checker, block, memory, **kwargs)
        assert finding is not None and finding.sample == -1 and finding.limb == 0, kwargs


def test_without_at_rest_idle_no_drift_is_checked_whatever_the_pose(geometry):
    checker = FaultChecker(limits_for(geometry), geometry)
    q = geometry.home_pose
    column = screw_matrix(geometry, q)[:, 1] * 40.0
    stream = healthy_stream(n=5, speeds=np.zeros(6))
    memory = checker.initial_memory()
    for _ in range(300):
        finding, memory = check_both(checker, stream.ravel().tolist(), memory, wrench=column, pose=q)
        assert finding is None
    finding, _ = check_both(checker, stream.ravel().tolist(), memory, wrench=column, pose=q, at_rest_idle=True)
    assert finding.cause == FAULT_CODES["load_cell_drift"] and finding.limb == 2 and finding.sample == -1


def test_the_torque_limit_is_the_moment_about_the_torque_point(geometry):
    point = (0.4, -0.1, 0.35)
    lim = limits_for(geometry, torque_point=point)
    checker = FaultChecker(lim, geometry)
    block = healthy_stream(n=5).ravel().tolist()
    rng = np.random.default_rng(8)
    for _ in range(20):
        F = 200.0 * _unit(rng.normal(size=3))  # under the 240 N force limit
        M = np.cross(point, F) + 1.3 * lim.torque_limit * _unit(rng.normal(size=3))
        finding, _ = check_both(checker, block, checker.initial_memory(), wrench=np.r_[F, M])
        assert finding.cause == FAULT_CODES["torque_overforce"]
        assert finding.value == pytest.approx(np.linalg.norm(M - np.cross(point, F)), rel=1e-12)
        # The same force through the point with a couple under the limit: nothing.
        small = np.cross(point, F) + 0.9 * lim.torque_limit * _unit(rng.normal(size=3))
        assert check_both(checker, block, checker.initial_memory(), wrench=np.r_[F, small])[0] is None


def test_no_encoder_quantum_known_checks_no_fk_residual(geometry):
    checker = FaultChecker(limits_for(geometry, resolution=0.0), geometry)
    lag = checker.limits.command_lag
    commands = np.full((5 + lag, 6), 0.8)
    forces = -400.0 + np.arange(5 + lag)[:, None] * 1e-3 * np.ones(6)
    block = np.hstack([commands[:5] + forces[lag:] / KP, forces[lag:], commands[lag:]]).ravel().tolist()
    assert check_both(checker, block, checker.initial_memory())[0] is None
    assert check_both(checker, block, checker.initial_memory(), fk_residual=1e-3)[0] is None


def test_a_cell_frozen_from_the_first_sample_is_found_after_flat_samples(geometry):
    lim = limits_for(geometry)
    checker = FaultChecker(lim, geometry)
    stream = healthy_stream(n=200)
    stream[:, 6 + 4] = stream[0, 6 + 4]
    found = run(checker, stream, batch=1)
    first, finding = found[0]
    assert finding.cause == FAULT_CODES["load_cell_flat"] and finding.limb == 5
    assert first == lim.flat_samples


@pytest.mark.parametrize("inside", [True, False])
def test_the_tracking_tolerance_counts_the_encoders_noise(geometry, inside):
    noise = 1e-5
    lim = limits_for(geometry, encoder_noise=noise)
    checker = FaultChecker(lim, geometry)
    lag = lim.command_lag
    n = 60
    commands = np.full((n + lag, 6), 0.8)
    forces = np.full((n + lag, 6), -400.0) + np.arange(n + lag)[:, None] * 1e-3  # not flat
    lengths = commands[:n] + forces[lag:] / KP
    tol = 0.5 * RES + lim.tracking_margin + 8.0 * noise
    lengths[30:, 2] += tol * (0.98 if inside else 1.02)
    stream = np.hstack([lengths, forces[lag:], commands[lag:]])
    found = run(checker, stream, batch=5)
    if inside:
        assert found == []
    else:
        assert found and found[0][1].cause in (FAULT_CODES["encoder_tracking"], FAULT_CODES["encoder_stuck"])


@pytest.mark.parametrize("limb", [0, 3])
def test_a_drifting_cell_is_found_on_a_platform_whose_joints_are_off_its_plane(geometry, limb):
    import dataclasses

    A = np.array(geometry.A, dtype=float)
    A[:, 2] = [0.03, -0.02, 0.01, 0.025, -0.015, 0.02]  # joints on brackets of different heights
    bent = dataclasses.replace(geometry, A=A)
    lim = limits_for(bent)
    checker = FaultChecker(lim, bent)
    q = bent.home_pose + np.array([0.004, 0.002, 0.0, 0.0, 0.01, 0.0])
    column = screw_matrix(bent, q)[:, limb]
    k, finding = drift_run(checker, lambda k: column * 0.05 * k, steps=2000, pose=q)
    assert finding is not None and finding.cause == FAULT_CODES["load_cell_drift"] and finding.limb == limb + 1
    assert lim.drift_limit < 0.05 * k < lim.drift_limit + 3.0
