"""The alignment controller's admittance law (core, no Drake)."""

import dataclasses

import numpy as np
import pytest

from spft_drake.core.admittance import AdmittanceConfig, admittance_step
from spft_drake.core.geometry import StrokeLimits
from spft_drake.core.intention import IDLE, Intention, Motion
from spft_drake.core.kinematics import inverse_kinematics, rotation_matrix

DT = 1e-3
CONFIG = AdmittanceConfig()


def push_x(excess):
    return Intention(Motion.TRANSLATE, np.array([1.0, 0, 0]), 60.0 + excess, excess)


def run(geometry, q, intentions, config=CONFIG):
    v = np.zeros(6)
    poses, vels, flags = [], [], []
    for intention in intentions:
        q, v, f = admittance_step(geometry, q, v, intention, DT, config)
        poses.append(q)
        vels.append(v)
        flags.append(f)
    return np.array(poses), np.array(vels), flags


def test_idle_never_moves(geometry):
    poses, vels, _ = run(geometry, geometry.home_pose, [IDLE] * 200)
    assert np.all(poses == geometry.home_pose) and np.all(vels == 0)


def test_speed_follows_the_excess_within_the_acceleration_limit(geometry):
    excess = 20.0  # N beyond the threshold
    poses, vels, _ = run(geometry, geometry.home_pose, [push_x(excess)] * 1000)
    speed = vels[:, 0]
    assert speed[-1] == pytest.approx(CONFIG.translation_gain * excess)
    accel = np.diff(np.r_[0.0, speed]) / DT
    assert accel.max() <= CONFIG.max_acceleration * (1 + 1e-9)
    # Only x moves, and the pose integrates the velocity.
    assert np.all(poses[:, 1:] == geometry.home_pose[1:])
    assert poses[-1, 0] - geometry.home_pose[0] == pytest.approx(np.sum(speed) * DT)


def test_speed_is_bounded(geometry):
    _, vels, flags = run(geometry, geometry.home_pose, [push_x(1e4)] * 2000)
    assert np.linalg.norm(vels[:, :3], axis=1).max() <= CONFIG.max_speed * (1 + 1e-12)
    assert flags[-1].speed


def test_letting_go_stops_smoothly_and_holds(geometry):
    intentions = [push_x(40.0)] * 500 + [IDLE] * 1000
    poses, vels, _ = run(geometry, geometry.home_pose, intentions)
    v_release = vels[499, 0]
    decel = -np.diff(vels[499:, 0]) / DT
    assert decel.max() <= CONFIG.max_acceleration * (1 + 1e-9)
    stop = 499 + int(np.argmax(vels[499:, 0] == 0))
    assert vels[stop, 0] == 0 and stop - 499 <= np.ceil(v_release / (CONFIG.max_acceleration * DT)) + 1
    assert np.all(poses[stop:] == poses[stop])


def test_direction_is_taken_in_the_platform_frame(geometry):
    q = geometry.home_pose.copy()
    q[3] = np.radians(4.0)  # yawed: P's x axis is rotated in B
    poses, vels, _ = run(geometry, q, [push_x(40.0)] * 300)
    expected_dir = rotation_matrix(q[3:]) @ [1.0, 0, 0]
    np.testing.assert_allclose(vels[-1, :3] / np.linalg.norm(vels[-1, :3]), expected_dir, atol=1e-12)


def test_rotation_about_the_torque(geometry):
    intention = Intention(Motion.ROTATE, np.array([0, 0, 1.0]), 35.0, 10.0)
    poses, vels, _ = run(geometry, geometry.home_pose, [intention] * 1000)
    assert vels[-1, 5] == pytest.approx(CONFIG.rotation_gain * 10.0)
    assert poses[-1, 3] > 0 and np.all(poses[:, :3] == geometry.home_pose[:3])


def test_workspace_is_never_left(geometry):
    poses, _, flags = run(geometry, geometry.home_pose, [push_x(1e4)] * 6000)
    lo, hi = geometry.pose_bounds()
    assert np.all(poses >= lo) and np.all(poses <= hi)
    assert poses[-1, 0] == hi[0] and flags[-1].workspace


def test_strokes_are_never_left(geometry):
    # A stroke tighter than the workspace needs: the stroke must stop the push.
    home_lengths = inverse_kinematics(geometry, geometry.home_pose)
    tight = dataclasses.replace(geometry, stroke=StrokeLimits(home_lengths.min() - 0.02, home_lengths.max() + 0.02))
    poses, _, flags = run(tight, tight.home_pose, [push_x(1e4)] * 6000)
    lengths = inverse_kinematics(tight, poses)
    assert lengths.max() <= tight.stroke.max_length - CONFIG.stroke_margin
    assert lengths.min() >= tight.stroke.min_length + CONFIG.stroke_margin
    assert flags[-1].stroke
    # Pushing back the other way moves it again.
    back = Intention(Motion.TRANSLATE, np.array([-1.0, 0, 0]), 100.0, 40.0)
    poses2, _, _ = run(tight, poses[-1], [back] * 200)
    assert poses2[-1, 0] < poses[-1, 0]


def test_bad_config_rejected():
    with pytest.raises(ValueError, match="max_speed"):
        AdmittanceConfig(max_speed=-1.0)


# --------------------------------------------------------------------------- the law's parts, step by step


def _stepper(geometry, config=CONFIG, **kw):
    from spft_drake.core.admittance import AdmittanceStepper

    return AdmittanceStepper(geometry, DT, config, **kw)


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


@pytest.mark.parametrize("field", [f.name for f in dataclasses.fields(AdmittanceConfig)])
@pytest.mark.parametrize("value", [0.0, -1e-3, float("nan"), float("inf")])
def test_every_config_figure_must_be_positive_and_finite(field, value):
    with pytest.raises(ValueError, match=f"AdmittanceConfig.{field} must be a positive finite number"):
        AdmittanceConfig(**{field: value})


def test_limit_flags_as_a_vector():
    from spft_drake.core.admittance import LimitFlags

    np.testing.assert_array_equal(LimitFlags(True, False, True).as_vector(), [1.0, 0.0, 1.0])
    np.testing.assert_array_equal(LimitFlags(workspace=True).as_vector(), [0.0, 1.0, 0.0])


def test_the_braking_rate_stops_exactly_at_the_wall():
    from spft_drake.core.admittance import _braking_rate

    for distance, decel in ((0.01, 2.0), (1e-5, 2.0), (0.03, 4.0), (0.2, 0.5)):
        r = _braking_rate(distance, decel, DT)
        assert r > 0
        assert r * DT + r * r / (2 * decel) == pytest.approx(distance, rel=1e-12)
    assert _braking_rate(0.0, 2.0, DT) == 0.0


def test_a_velocity_change_is_limited_along_the_difference():
    from spft_drake.core.admittance import _limit_change3

    assert _limit_change3(0.1, 0.2, 0.3, 0.1, 0.2, 0.3 + 1e-3, 1e-3) == (0.1, 0.2, 0.3 + 1e-3)
    moved = np.array(_limit_change3(0.1, 0.2, 0.3, 0.5, -0.2, 0.3 + 0.1, 1e-3))
    change = moved - [0.1, 0.2, 0.3]
    assert np.linalg.norm(change) == pytest.approx(1e-3, rel=1e-12)
    np.testing.assert_allclose(_unit(change), _unit([0.4, -0.4, 0.1]), atol=1e-12)


@pytest.mark.parametrize("motion", [Motion.TRANSLATE, Motion.ROTATE])
def test_the_speed_flag_is_raised_only_past_the_limit(geometry, motion):
    # Gains and limits with exact binary fractions: an ask of exactly the limit is not limited.
    config = AdmittanceConfig(translation_gain=0.5, rotation_gain=0.5, max_speed=0.25, max_angular_speed=0.25)
    stepper = _stepper(geometry, config)
    direction = [0.0, 0.0, 1.0]
    for excess, limited in ((0.25, False), (0.5, False), (0.5 + 2**-40, True), (3.0, True)):
        _, _, flags, _ = stepper.step(geometry.home_pose, [0.0] * 6, int(motion), direction, excess)
        assert flags[0] is limited, excess


def test_a_rotation_turns_at_the_gain_up_to_its_limit_and_its_acceleration(geometry):
    stepper = _stepper(geometry)
    q, v = geometry.home_pose, [0.0] * 6
    direction = _unit([0.3, -0.4, 1.0])
    omegas = []
    for _ in range(800):
        q_before = q
        q, v, flags, _ = stepper.step(q, list(v), int(Motion.ROTATE), direction.tolist(), 1e4)
        omegas.append(v[3:])
    omegas = np.array(omegas)
    # About the direction in P, seen in B at the pose the step started from.
    expected = CONFIG.max_angular_speed * rotation_matrix(q_before[3:]) @ direction
    np.testing.assert_allclose(omegas[-1], expected, rtol=1e-3)
    assert np.linalg.norm(omegas[-1]) == pytest.approx(CONFIG.max_angular_speed, rel=1e-12)
    change = np.linalg.norm(np.diff(np.vstack([np.zeros(3), omegas]), axis=0), axis=1)
    assert change.max() == pytest.approx(CONFIG.max_angular_acceleration * DT, rel=1e-9)
    assert flags[0] and not flags[1]
    slow = Intention(Motion.ROTATE, direction, 0.0, 0.2)
    q2, v2 = geometry.home_pose, np.zeros(6)
    for _ in range(800):
        q2, v2, _ = admittance_step(geometry, q2, v2, slow, DT, CONFIG)
    np.testing.assert_allclose(v2[3:], CONFIG.rotation_gain * 0.2 * direction, rtol=1e-6)
    np.testing.assert_array_equal(v2[:3], 0.0)


def test_the_pose_integrates_the_velocity_in_angle_rates(geometry, rng):
    # Away from every wall: q' = [v; E(angles)^-1 omega], one explicit Euler step.
    from spft_drake.core.kinematics import angle_rates_from_angular_velocity

    stepper = _stepper(geometry)
    for _ in range(20):
        q = geometry.home_pose + rng.uniform(-0.3, 0.3, 6) * geometry.workspace.half_widths
        v = np.concatenate([rng.uniform(-0.01, 0.01, 3), rng.uniform(-0.02, 0.02, 3)])
        q_new, v_new, flags, lengths = stepper.step(q, v.tolist(), int(Motion.IDLE), None, 0.0)
        assert flags == (False, False, False)
        rates = (q_new - q) / DT
        np.testing.assert_allclose(rates[:3], v_new[:3], atol=1e-12)
        np.testing.assert_allclose(rates[3:], angle_rates_from_angular_velocity(q[3:], v_new[3:]), atol=1e-10)
        # Idle: the velocity falls by the acceleration limits towards rest.
        assert np.linalg.norm(v[:3] - v_new[:3]) == pytest.approx(min(np.linalg.norm(v[:3]), 0.05 * DT), rel=1e-9)
        np.testing.assert_array_equal(lengths, inverse_kinematics(geometry, q_new))


def test_a_protective_stop_decelerates_at_the_stop_figures(geometry):
    stepper = _stepper(geometry, stopping=True)
    v = [0.015, -0.01, 0.0, 0.01, 0.0, -0.02]
    _, v_new, _, _ = stepper.step(geometry.home_pose, v, int(Motion.IDLE), None, 0.0)
    assert np.linalg.norm(np.subtract(v[:3], v_new[:3])) == pytest.approx(CONFIG.stop_deceleration * DT, rel=1e-9)
    change = np.linalg.norm(np.subtract(v[3:], v_new[3:]))
    assert change == pytest.approx(CONFIG.stop_angular_deceleration * DT, rel=1e-9)


def test_a_twist_asked_for_directly_is_capped_and_reached_at_the_limits(geometry):
    stepper = _stepper(geometry)
    fast = [0.3, 0.0, -0.4, 0.0, 0.2, 0.0]
    q, v = geometry.home_pose, [0.0] * 6
    for _ in range(1000):
        q, v, flags, _ = stepper.step_twist(q, list(v), fast)
    np.testing.assert_allclose(v[:3], CONFIG.max_speed * _unit(fast[:3]), rtol=1e-12)
    np.testing.assert_allclose(v[3:], CONFIG.max_angular_speed * _unit(fast[3:]), rtol=1e-12)
    assert flags[0]
    for twist in ([0.3, 0.0, -0.4, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.2, 0.0]):
        assert stepper.step_twist(geometry.home_pose, [0.0] * 6, twist)[2][0]
    slow = [0.001, 0.002, 0.0, 0.0, 0.0, 0.004]
    assert not stepper.step_twist(geometry.home_pose, [0.0] * 6, slow)[2][0]
    q, v = geometry.home_pose, [0.0] * 6
    for _ in range(200):
        q, v, flags, _ = stepper.step_twist(q, list(v), slow)
    np.testing.assert_allclose(v, slow, rtol=1e-12)


def _approach(stepper, q, v, steps, push):
    poses, vels, flags = [np.asarray(q)], [np.asarray(v, dtype=float)], []
    for _ in range(steps):
        q, v, f, _ = push(stepper, q, list(v))
        poses.append(q)
        vels.append(v)
        flags.append(f)
    return np.array(poses), np.array(vels), flags


@pytest.mark.parametrize("axis", range(6))
def test_a_wall_is_approached_no_faster_than_the_stop_deceleration_stops(geometry, axis):
    # From full speed, a start off any step grid, straight at the wall: the rate stays under the braking
    # cap of the distance left, the platform never passes the wall, and comes to rest on it.
    from spft_drake.core.admittance import _braking_rate

    stepper = _stepper(geometry)
    lo, hi = geometry.pose_bounds()
    q = geometry.home_pose.copy()
    q[axis] = hi[axis] - 0.37 * (hi[axis] - q[axis])
    rotation = axis >= 3
    full = CONFIG.max_angular_speed if rotation else CONFIG.max_speed
    brake = CONFIG.stop_angular_deceleration if rotation else CONFIG.stop_deceleration
    # The velocity component and the direction in P that drive this coordinate at home: x, y, z for the
    # translations; about z, y, x for alpha, beta, gamma.
    component = 8 - axis if rotation else axis
    v0 = np.zeros(6)
    v0[component] = full
    direction = np.zeros(3)
    direction[component % 3] = 1.0
    motion = Motion.ROTATE if rotation else Motion.TRANSLATE

    def push(s, q, v):
        return s.step(q, v, int(motion), direction.tolist(), 1e4)

    poses, vels, flags = _approach(stepper, q, v0, 4000, push)
    assert np.all(poses[:, axis] <= hi[axis])
    assert poses[-1, axis] == pytest.approx(hi[axis], abs=1e-12) and vels[-1, component] == 0.0
    rates = np.diff(poses[:, axis]) / DT
    caps = np.array([_braking_rate(max(hi[axis] - p, 0.0), brake, DT) for p in poses[:-1, axis]])
    assert np.all(rates <= caps * (1 + 1e-9) + 1e-9)  # the last steps: rounding of the positions
    assert np.all(np.abs(np.diff(rates)) <= brake * DT * (1 + 1e-6) + 1e-12)
    assert any(f[1] for f in flags) and flags[-1][1]
    # The braking starts before the wall, not at it: the last steps are slower than full speed.
    braked = np.flatnonzero(rates < full * (1 - 1e-9))
    assert braked.size > 3 and hi[axis] - poses[braked[0], axis] > full * DT
    # Away from the wall it moves again, at the ordinary acceleration.
    q_back, v_back, f_back, _ = stepper.step(poses[-1], [0.0] * 6, int(motion), (-direction).tolist(), 1e4)
    assert not f_back[1] and q_back[axis] < poses[-1, axis]
    assert -v_back[component] == pytest.approx(
        (CONFIG.max_angular_acceleration if rotation else CONFIG.max_acceleration) * DT, rel=1e-9
    )


def test_the_motion_along_a_wall_goes_on(geometry):
    stepper = _stepper(geometry)
    lo, hi = geometry.pose_bounds()
    q = geometry.home_pose.copy()
    q[0] = hi[0]
    direction = _unit([1.0, 1.0, 0.0])
    v = [0.0] * 6
    for _ in range(1500):
        q, v, flags, _ = stepper.step(q, list(v), int(Motion.TRANSLATE), direction.tolist(), 1e4)
    assert q[0] == hi[0] and v[0] == 0.0 and flags[1]
    # Along the wall the velocity tends to the push's component (slowly: each step spends part of the
    # acceleration budget on the component the wall takes away again).
    assert v[1] == pytest.approx(CONFIG.max_speed / np.sqrt(2), rel=0.02) and q[1] > 0.0
    np.testing.assert_array_equal(q[2:], geometry.home_pose[2:])


def test_a_braked_step_reports_the_velocity_it_took(geometry, rng):
    # Whatever walls a step meets, the velocity it returns is the one its pose change implies:
    # v = dp/dt and omega = E(angles) d(angles)/dt.
    from spft_drake.core.kinematics import angular_velocity_map

    stepper = _stepper(geometry)
    lo, hi = geometry.pose_bounds()
    hit = 0
    for _ in range(40):
        q = geometry.home_pose + rng.uniform(-1, 1, 6) * geometry.workspace.half_widths
        v = np.concatenate([rng.uniform(-0.02, 0.02, 3), rng.uniform(-0.03, 0.03, 3)])
        for _ in range(30):
            q_new, v_new, flags, _ = stepper.step(q, v.tolist(), int(Motion.IDLE), None, 0.0)
            rates = (q_new - q) / DT
            np.testing.assert_allclose(v_new[:3], rates[:3], atol=1e-9)
            np.testing.assert_allclose(v_new[3:], angular_velocity_map(q[3:]) @ rates[3:], atol=1e-9)
            hit += flags[1]
            q, v = q_new, v_new
    assert hit > 3  # the walls were met


def _tight(geometry, room=0.02):
    lengths = inverse_kinematics(geometry, geometry.home_pose)
    return dataclasses.replace(geometry, stroke=StrokeLimits(lengths.min() - room, lengths.max() + room))


@pytest.mark.parametrize("twist", [[0.0, 0.0, 1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0, 0.0, 1.0]])
def test_a_stroke_limit_is_approached_no_faster_than_a_limb_can_stop(geometry, twist):
    # Legs approach their (margin) limits at a rate the stop deceleration can end there, with no step
    # change of rate: the zone where braking starts is large enough for the fastest limb the caps allow.
    from spft_drake.core.admittance import _braking_rate

    tight = _tight(geometry)
    stepper = _stepper(tight)
    smin, smax = tight.stroke.min_length + CONFIG.stroke_margin, tight.stroke.max_length - CONFIG.stroke_margin
    twist = np.array(twist)
    start = np.concatenate([CONFIG.max_speed * _unit(twist[:3]), CONFIG.max_angular_speed * twist[3:]])
    lengths = [inverse_kinematics(tight, tight.home_pose)]
    q, v, stroke_flags = tight.home_pose, start, []
    for _ in range(3000):
        q, v, flags, l_new = stepper.step_twist(q, list(v), (10 * start).tolist())
        lengths.append(l_new)
        stroke_flags.append(flags[2])
    lengths = np.array(lengths)
    assert lengths.max() <= smax + 1e-12 and lengths.min() >= smin - 1e-12
    assert any(stroke_flags) and np.linalg.norm(v) < 1e-6
    rates = np.diff(lengths, axis=0) / DT
    for i in range(6):
        before = lengths[:-1, i]
        distance = np.where(rates[:, i] > 0, smax - before, before - smin)
        caps = np.array([_braking_rate(max(d, 0.0), CONFIG.stop_deceleration, DT) for d in distance])
        assert np.all(np.abs(rates[:, i]) <= caps * (1 + 1e-6) + 1e-12), i
    # The limbs slow down smoothly: no rate changes by much more than the stop deceleration allows.
    assert np.abs(np.diff(rates, axis=0)).max() <= 1.5 * CONFIG.stop_deceleration * DT


def test_a_limb_already_past_its_stroke_is_taken_no_further(geometry):
    tight = _tight(geometry, room=0.008)
    stepper = _stepper(tight)
    smax = tight.stroke.max_length - CONFIG.stroke_margin
    # A pose with a limb just past the margin (the set-point was moved there from outside the law).
    q = tight.home_pose.copy()
    for _ in range(400):
        if inverse_kinematics(tight, q).max() > smax + 1e-4:
            break
        q[2] += 1e-4
    old = inverse_kinematics(tight, q)
    assert old.max() > smax
    out = stepper.step(q, [0.0, 0.0, 0.01, 0.0, 0.0, 0.0], int(Motion.TRANSLATE), [0.0, 0.0, 1.0], 1e4)
    q_new, v_new, flags, lengths = out
    np.testing.assert_array_equal(q_new, q)
    assert q_new is not q
    np.testing.assert_array_equal(v_new, 0.0)
    assert flags[2] and not flags[1]
    np.testing.assert_array_equal(lengths, old)
    # Back towards the strokes is taken.
    q_back, _, flags_back, lengths_back = stepper.step(
        q, [0.0, 0.0, -0.01, 0.0, 0.0, 0.0], int(Motion.TRANSLATE), [0.0, 0.0, -1.0], 1e4
    )
    assert q_back[2] < q[2] and lengths_back.max() < old.max()


def test_the_lengths_returned_are_inverse_kinematics_bit_for_bit(geometry, rng):
    from spft_drake.core.admittance import admittance_step_with_lengths

    for _ in range(10):
        q = geometry.home_pose + rng.uniform(-0.5, 0.5, 6) * geometry.workspace.half_widths
        intention = Intention(Motion.TRANSLATE, _unit(rng.normal(size=3)), 70.0, 10.0)
        q_new, v_new, flags, lengths = admittance_step_with_lengths(geometry, q, np.zeros(6), intention, DT, CONFIG)
        np.testing.assert_array_equal(lengths, inverse_kinematics(geometry, q_new))
        q2, v2, flags2 = admittance_step(geometry, q, np.zeros(6), intention, DT, CONFIG)
        np.testing.assert_array_equal(q2, q_new)
        np.testing.assert_array_equal(v2, v_new)
        assert flags2 == flags


@pytest.mark.parametrize("reach", [0.0, 0.3, 1.2])
def test_the_stroke_braking_zone_fits_the_fastest_limb(geometry, reach):
    # A limb at the zone's edge moving at the fastest speed the caps allow (the set-point speed plus the
    # angular speed times the joint's lever about the turning point) can still stop at the limit, and the
    # zone is not wider than that needs (one step at the stop deceleration).
    from spft_drake.core.admittance import _braking_rate

    stepper = _stepper(geometry)
    lever = np.linalg.norm(geometry.A, axis=1).max() + reach
    fastest = CONFIG.max_speed + CONFIG.max_angular_speed * lever
    cap = _braking_rate(stepper._zone(reach), CONFIG.stop_deceleration, DT)
    assert fastest <= cap <= fastest + CONFIG.stop_deceleration * DT


def test_a_set_point_outside_the_box_is_not_brought_back_through_a_stroke_limit(geometry):
    # The set-point starts above the box (placed there from outside the law) with every limb in its
    # strokes; the box's top lies past the shortest stroke. The step that would clip it into the box is
    # refused: the set-point holds, at rest, both limits flagged.
    lo, hi = geometry.pose_bounds()
    above = geometry.home_pose.copy()
    above[2] = hi[2] + 0.02
    between = above.copy()
    between[2] = hi[2] + 0.01
    limit = inverse_kinematics(geometry, between).min()
    tight = dataclasses.replace(geometry, stroke=StrokeLimits(limit - CONFIG.stroke_margin, 2.0))
    old = inverse_kinematics(tight, above)
    assert old.min() > limit and inverse_kinematics(tight, np.r_[above[:2], hi[2], above[3:]]).min() < limit
    stepper = _stepper(tight)
    q_new, v_new, flags, lengths = stepper.step(above, [0.0] * 6, int(Motion.IDLE), None, 0.0)
    np.testing.assert_array_equal(q_new, above)
    assert q_new is not above
    np.testing.assert_array_equal(v_new, 0.0)
    assert flags == (False, True, True)
    np.testing.assert_array_equal(lengths, old)


def test_the_float_rotation_is_rotation_matrix(rng):
    from spft_drake.core.admittance import _rotation

    for a, b, c in rng.uniform(-1.2, 1.2, size=(20, 3)):
        np.testing.assert_allclose(_rotation(a, b, c), rotation_matrix([a, b, c]), atol=1e-15)


def test_a_twist_is_capped_as_a_whole_and_flagged_about_a_centre_too(geometry):
    stepper = _stepper(geometry)
    fast = np.array([0.3, -0.2, 0.4, 0.1, -0.3, 0.2])
    capped = np.concatenate([CONFIG.max_speed * _unit(fast[:3]), CONFIG.max_angular_speed * _unit(fast[3:])])
    for centre in (None, [0.3, -0.2, 0.1]):
        q, v = geometry.home_pose, [0.0] * 6
        for _ in range(1500):
            q_before = q
            q, v, flags, _ = stepper.step_twist(q, list(v), fast.tolist(), centre)
        assert flags[0] is True
        omega = np.asarray(v[3:])
        np.testing.assert_allclose(omega, capped[3:], rtol=1e-9)
        # The centre's velocity is the capped one: v + omega x (R c).
        r = rotation_matrix(q_before[3:]) @ (np.zeros(3) if centre is None else np.asarray(centre))
        np.testing.assert_allclose(np.asarray(v[:3]) + np.cross(omega, r), capped[:3], rtol=1e-9, atol=1e-12)
    slow = [0.001, 0.002, 0.0, 0.0, 0.0, 0.004]
    assert stepper.step_twist(geometry.home_pose, [0.0] * 6, slow)[2][0] is False
    assert stepper.step_twist(geometry.home_pose, [0.0] * 6, slow, [0.3, 0.0, 0.0])[2][0] is False


def test_a_turn_about_a_far_centre_brakes_its_limbs_in_time(geometry):
    # Turning about a point 2 m from o1 (a long component's far end) moves the legs' joints faster than a turn about o1: the braking
    # zone grows with that reach, and the limbs still slow down smoothly to their limits.
    from spft_drake.core.admittance import _braking_rate

    tight = _tight(geometry, room=0.03)
    stepper = _stepper(tight)
    smin, smax = tight.stroke.min_length + CONFIG.stroke_margin, tight.stroke.max_length - CONFIG.stroke_margin
    centre = [2.0, 0.0, 0.0]
    twist = [0.0, 0.0, 0.0, 0.0, 1.0, 0.0]
    lengths = [inverse_kinematics(tight, tight.home_pose)]
    q, v = tight.home_pose, [0.0] * 6
    for _ in range(4000):
        q, v, flags, l_new = stepper.step_twist(q, list(v), twist, centre)
        lengths.append(l_new)
    lengths = np.array(lengths)
    assert lengths.max() <= smax + 1e-12 and lengths.min() >= smin - 1e-12
    rates = np.diff(lengths, axis=0) / DT
    assert np.abs(rates).max() > CONFIG.max_speed  # the joints did move faster than o1 may
    for i in range(6):
        before = lengths[:-1, i]
        distance = np.where(rates[:, i] > 0, smax - before, before - smin)
        caps = np.array([_braking_rate(max(d, 0.0), CONFIG.stop_deceleration, DT) for d in distance])
        assert np.all(np.abs(rates[:, i]) <= caps * (1 + 1e-6) + 1e-12), i
    assert np.abs(np.diff(rates, axis=0)).max() <= 1.5 * CONFIG.stop_deceleration * DT


def test_the_lengths_are_inverse_kinematics_for_joints_off_the_platform_plane(geometry, rng):
    # The reference platform's joints lie in P's plane, where R's third column never counts: give them
    # heights, so that every entry of R does.
    from spft_drake.core.admittance import admittance_step_with_lengths

    A = geometry.A.copy()
    A[:, 2] = [0.03, -0.02, 0.05, -0.04, 0.01, -0.05]
    raised = dataclasses.replace(geometry, A=A)
    for _ in range(10):
        q = raised.home_pose + rng.uniform(-0.9, 0.9, 6) * raised.workspace.half_widths
        intention = Intention(Motion.ROTATE, _unit(rng.normal(size=3)), 70.0, 10.0)
        q_new, _, _, lengths = admittance_step_with_lengths(raised, q, np.zeros(6), intention, DT, CONFIG)
        np.testing.assert_array_equal(lengths, inverse_kinematics(raised, q_new))


def test_a_lower_stroke_limit_is_approached_as_the_upper_one(geometry):
    # Straight down: every limb shortens towards its (margin) lower limit and stops there smoothly.
    from spft_drake.core.admittance import _braking_rate

    tight = _tight(geometry)
    stepper = _stepper(tight)
    smin = tight.stroke.min_length + CONFIG.stroke_margin
    lengths = [inverse_kinematics(tight, tight.home_pose)]
    q, v = tight.home_pose, [0.0, 0.0, -CONFIG.max_speed, 0.0, 0.0, 0.0]
    for _ in range(3000):
        q, v, flags, l_new = stepper.step_twist(q, list(v), [0.0, 0.0, -1.0, 0.0, 0.0, 0.0])
        lengths.append(l_new)
    lengths = np.array(lengths)
    assert lengths.min() >= smin - 1e-12 and lengths.min() < smin + 1e-4 and flags[2]
    rates = np.diff(lengths, axis=0) / DT
    caps = np.array(
        [[_braking_rate(max(l - smin, 0.0), CONFIG.stop_deceleration, DT) for l in row] for row in lengths[:-1]]
    )
    assert np.all(-rates <= caps * (1 + 1e-6) + 1e-12)
    assert np.abs(np.diff(rates, axis=0)).max() <= 1.5 * CONFIG.stop_deceleration * DT


@pytest.mark.parametrize("axis", [0, 3])
def test_a_braked_approach_runs_at_the_cap_itself(geometry, axis):
    # Braking holds the rate at the cap of the distance left (the fastest that still stops at the wall
    # at the stop deceleration), not below it: each coordinate brakes with its own deceleration.
    from spft_drake.core.admittance import _braking_rate

    stepper = _stepper(geometry)
    lo, hi = geometry.pose_bounds()
    q = geometry.home_pose.copy()
    rotation = axis >= 3
    component = 8 - axis if rotation else axis
    brake = CONFIG.stop_angular_deceleration if rotation else CONFIG.stop_deceleration
    full = CONFIG.max_angular_speed if rotation else CONFIG.max_speed
    v = np.zeros(6)
    v[component] = full
    direction = np.zeros(3)
    direction[component % 3] = 1.0
    poses = [q]
    for _ in range(3000):
        q, v, _, _ = stepper.step(
            q, list(v), int(Motion.ROTATE if rotation else Motion.TRANSLATE), direction.tolist(), 1e4
        )
        poses.append(q)
    poses = np.array(poses)[:, axis]
    rates = np.diff(poses) / DT
    caps = np.array([_braking_rate(max(hi[axis] - p, 0.0), brake, DT) for p in poses[:-1]])
    braking = (caps < full * (1 - 1e-9)) & (hi[axis] - poses[:-1] > 1e-6)
    assert np.count_nonzero(braking) > 3
    np.testing.assert_allclose(rates[braking], caps[braking], rtol=1e-6)


def test_a_set_point_below_the_box_is_not_brought_back_through_the_upper_stroke_limit(geometry):
    lo, hi = geometry.pose_bounds()
    below = geometry.home_pose.copy()
    below[2] = lo[2] - 0.02
    between = below.copy()
    between[2] = lo[2] - 0.01
    limit = inverse_kinematics(geometry, between).max()
    tight = dataclasses.replace(geometry, stroke=StrokeLimits(0.1, limit + CONFIG.stroke_margin))
    old = inverse_kinematics(tight, below)
    stepper = _stepper(tight)
    q_new, v_new, flags, lengths = stepper.step(below, [0.0] * 6, int(Motion.IDLE), None, 0.0)
    np.testing.assert_array_equal(q_new, below)
    np.testing.assert_array_equal(v_new, 0.0)
    assert flags == (False, True, True)
    np.testing.assert_array_equal(lengths, old)
