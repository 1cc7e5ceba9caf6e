"""Docking end to end (issue 15): the estimated wrench drives the docking law, the pins meet the
chamfers in the plant, and the run reports it. Checked against the plant's own contact results
and the true pose (simulation truth), which the law never reads."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from spft_drake import DIAGRAMS_DIR, MODELS_DIR
from spft_drake.alignment.builder import build_alignment_diagram
from spft_drake.alignment.calibration_first import design_calibrated
from spft_drake.alignment.docking_report import IN_BORE_GIVE, bore_play, pin_offsets
from spft_drake.alignment.resolved_run import load_alignment_scenario, resolve_run
from spft_drake.alignment.simulate import simulate
from spft_drake.core.kinematics import rotation_matrix
from spft_drake.errors import SpftInputError
from spft_drake.systems.docking_operator import DockingOperatorConfig, docking_start_pose

pytestmark = pytest.mark.sim

DOCKING = DIAGRAMS_DIR / "docking.yaml"


@pytest.fixture(scope="module")
def short_fixture(tmp_path_factory) -> Path:
    """The mating fixture with the pins seated 16 mm deep (4 mm into the bores past the tips'
    hemispheres) instead of 25: the same chamfers and bores, a shorter test."""
    data = yaml.safe_load((MODELS_DIR / "mating_fixture.yaml").read_text())
    data["seat_depth"] = 0.016
    path = tmp_path_factory.mktemp("fixture") / "mating_fixture_short.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def docking_scenario(folder: Path, fixture: Path, **operator):
    over = {"station": {"mating": str(fixture)}, "docking_operator": {"standoff": 0.001, **operator}}
    scenario = load_alignment_scenario(DOCKING, overrides=yaml.safe_dump(over, default_flow_style=True))
    return design_calibrated(scenario, folder)


@pytest.fixture(scope="module")
def seated(tmp_path_factory, short_fixture):
    folder = tmp_path_factory.mktemp("docking")
    scenario = docking_scenario(folder, short_fixture, lateral_misalignment=0.002, angular_misalignment=0.0035, seed=4)
    return scenario, simulate(scenario, output_dir=folder / "out", record=False, progress=None)


def test_the_docking_scenario_lays_itself_over_alignment_yaml():
    docking, alignment = load_alignment_scenario(DOCKING), load_alignment_scenario(DIAGRAMS_DIR / "alignment.yaml")
    assert docking.docking.enabled and not alignment.docking.enabled
    assert docking.station.mating and not alignment.station.mating
    # What docking.yaml does not name comes from its base.
    assert docking.estimator == alignment.estimator
    assert docking.calibration == alignment.calibration
    assert docking.fault_monitor.torque_limit_factor != alignment.fault_monitor.torque_limit_factor


def test_a_base_that_loops_or_is_missing_is_refused(tmp_path):
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.write_text("base: b.yaml\n")
    b.write_text("base: a.yaml\n")
    with pytest.raises(SpftInputError, match="already in the chain") as e:
        load_alignment_scenario(a)
    assert e.value.field == "base"
    a.write_text("base: nowhere.yaml\n")
    with pytest.raises(SpftInputError, match="no such base scenario"):
        load_alignment_scenario(a)


def test_docking_without_a_mating_fixture_is_refused():
    with pytest.raises(SpftInputError, match="mating fixture") as e:
        load_alignment_scenario(DOCKING, overrides="{station: {mating: ''}}")
    assert e.value.field == "docking.enabled"


def test_the_bore_play_is_that_of_the_polygon_bore():
    """Against a brute-force search: the farthest a disc of the pin's radius can stand off the axis of
    the 12 faces and still clear every one of them, over 36,000 directions."""
    fixture = resolve_run(load_alignment_scenario(DOCKING)).machine.mating
    R, r, n = fixture.bore_radius, fixture.pin_radius, fixture.segments
    normals = 2.0 * math.pi * np.arange(n) / n
    directions = np.linspace(0.0, 2.0 * math.pi, 36000, endpoint=False)
    # Along direction t, face k stops the disc's centre at (R - r) / cos(t - normal_k) where it faces it.
    cos = np.cos(directions[:, None] - normals[None, :])
    reach = np.where(cos > 1e-12, (R - r) / np.where(cos > 1e-12, cos, 1.0), np.inf).min(axis=1)
    assert bore_play(fixture) == pytest.approx(reach.max(), rel=1e-7)
    # The 75 um radial clearance, a little more towards the corners; not the 0.36 mm to the corners themselves.
    assert R - r < bore_play(fixture) < 1.05 * (R - r)


def test_the_start_is_the_entry_backed_off_and_misaligned_as_asked():
    scenario = load_alignment_scenario(DOCKING)
    machine = resolve_run(scenario).machine
    fixture, home = machine.mating, machine.home_pose
    config = DockingOperatorConfig(standoff=0.002, lateral_misalignment=0.003, angular_misalignment=0.005, seed=7)
    q, seat = docking_start_pose(fixture, home, config), fixture.seated_pose(home)
    tips = np.asarray(fixture.pins) + fixture.pin_length * fixture.axis
    centre = tips.mean(axis=0)
    R, R_seat = rotation_matrix(q[3:]), rotation_matrix(seat[3:])
    a = R_seat @ fixture.axis
    d = (q[:3] + R @ centre) - (seat[:3] + R_seat @ centre)
    assert d @ a == pytest.approx(-(fixture.seat_depth + 0.002), abs=1e-12)
    assert np.linalg.norm(d - (d @ a) * a) == pytest.approx(0.003, abs=1e-12)
    # The tilt: the angle between the pins' axis there and the bores', about an axis across them.
    tilt = math.acos(np.clip((R @ fixture.axis) @ a, -1.0, 1.0))
    assert tilt == pytest.approx(0.005, rel=1e-9)
    # The tips stand the standoff before the entries, give or take the tilt over half the pins' spacing.
    half_spacing = 0.5 * np.linalg.norm(np.subtract(*fixture.pins))
    assert fixture.insertion_depth(q, home) == pytest.approx(-0.002, abs=half_spacing * 0.005 + 1e-6)
    # The scenario's start and target are the docking's.
    np.testing.assert_allclose(
        resolve_run(scenario).start_pose, docking_start_pose(fixture, home, scenario.docking_operator)
    )
    np.testing.assert_allclose(resolve_run(scenario).target_pose, seat)


def test_the_diagram_wires_the_docking_law_to_the_controller():
    scenario = load_alignment_scenario(DOCKING)
    diagram = build_alignment_diagram(scenario, with_loggers=False)
    docking = diagram.GetSubsystemByName("docking")
    assert docking.GetInputPort("limb_samples") is not None
    assert "docking" in diagram.GetGraphvizString(max_depth=1)
    plain = build_alignment_diagram(load_alignment_scenario(DIAGRAMS_DIR / "alignment.yaml"), with_loggers=False)
    assert not plain.HasSubsystemNamed("docking")


@pytest.mark.parametrize("case", ["fault monitor off", "hardware"])
def test_the_law_reads_its_periods_samples_without_the_monitors_window(case):
    """The law reads the mean of its period's five samples. Without a fault monitor, or on hardware (where
    the monitor checks each sample as it comes, a window of one), it gets a window of its own."""
    from pydrake.lcm import DrakeLcm
    from pydrake.systems.analysis import Simulator

    from spft_drake.alignment.scenario import DEFAULT_DRIVER_FILE
    from spft_drake.core.fault_monitor import SAMPLE_SIZE

    if case == "hardware":
        scenario = load_alignment_scenario(DOCKING, driver_file=DEFAULT_DRIVER_FILE)
        diagram = build_alignment_diagram(scenario, with_loggers=False, lcm=DrakeLcm("memq://"))
    else:
        scenario = load_alignment_scenario(DOCKING, overrides="{fault_monitor: {enabled: false}}")
        diagram = build_alignment_diagram(scenario, with_loggers=False)
    names = {s.get_name() for s in diagram.GetSystems()}
    assert "docking_window" in names and "fault_monitor_window" not in names
    docking = diagram.GetSubsystemByName("docking")
    samples = docking.GetInputPort("limb_samples")
    assert samples.size() == SAMPLE_SIZE * round(scenario.controller.period * scenario.station.sensors.sample_rate)
    if case == "hardware":
        assert samples.HasValue(docking.GetMyContextFromRoot(diagram.CreateDefaultContext()))
        return
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(0.1)
    context = docking.GetMyContextFromRoot(simulator.get_context())
    window = samples.Eval(context).reshape(-1, SAMPLE_SIZE)  # newest first
    station = diagram.GetSubsystemByName("stewart_station")
    newest = station.GetOutputPort("limb_forces_measured").Eval(station.GetMyContextFromRoot(simulator.get_context()))
    np.testing.assert_array_equal(window[0, 6:12], newest)
    # Five different samples (the load cells' noise), not one repeated.
    assert len({tuple(row) for row in window[:, 6:12]}) == window.shape[0]


def test_a_short_docking_seats_with_the_contact_force_under_the_limit(seated):
    scenario, result = seated
    d = result.summary["docking"]
    assert d["outcome"] == "seated" and d["seated"] and result.summary["converged"]
    # The operator let go within seat_tolerance of the seat; the legs give back a little of the push.
    assert d["final_depth_mm"] >= 16.0 - 2.0 * scenario.docking_operator.seat_tolerance * 1e3
    assert max(d["pin_offsets_mm"]) <= d["bore_play_mm"] + IN_BORE_GIVE * 1e3
    assert d["time_to_seat_s"] is not None and d["time_to_seat_s"] > 0.0
    assert d["jams"] == 0 and not d["limit_hit_true"]
    limit = scenario.docking.contact_force_limit
    assert 10.0 < d["peak_contact_force_true_N"] < limit
    assert not result.summary["faults"]
    # The pins did touch the chamfers: the misalignment (2 mm) is far beyond the clearance.
    assert result.summary["contact"]["time_in_contact_s"] > 0.5


def test_the_law_saw_the_contact_the_plant_made(seated):
    _, result = seated
    t, status = result.logs["docking_status"]
    tc, contact = result.logs["contact_wrench_true"]
    true = np.linalg.norm(contact[:, :3], axis=1)
    n = min(t.size, tc.size)
    touching = true[:n] > 30.0
    # Where the plant's contact force is over 30 N the law's estimate is within 15 N of it, mostly.
    err = np.abs(status[:n, 1][touching] - true[:n][touching])
    assert touching.sum() > 50
    assert np.median(err) < 15.0


def test_a_pin_turned_about_its_full_radius_end_stays_on_its_axis():
    """The offset is taken where the pin ends at full radius: turning the component about that point
    of the first pin leaves its offset zero, while the tip itself swings off by the pin's radius times
    the tilt (what the bore's faces do not hold)."""
    scenario = load_alignment_scenario(DOCKING)
    machine = resolve_run(scenario).machine
    fixture, home = machine.mating, machine.home_pose
    seat = fixture.seated_pose(home)
    R_seat = rotation_matrix(seat[3:])
    pivot = seat[:3] + R_seat @ (np.asarray(fixture.pins[0]) + (fixture.pin_length - fixture.pin_radius) * fixture.axis)
    tilt = 0.008  # rad, about an axis across the insertion axis
    across = np.cross(R_seat @ fixture.axis, [0.0, 0.0, 1.0])
    turn = Rotation.from_rotvec(tilt * across / np.linalg.norm(across)).as_matrix()
    R = turn @ R_seat
    origin = pivot + turn @ (seat[:3] - pivot)
    pose = np.r_[origin, Rotation.from_matrix(R).as_euler("ZYX")]
    np.testing.assert_allclose(rotation_matrix(pose[3:]), R, atol=1e-12)
    offsets = pin_offsets(fixture, home, pose)
    assert offsets[0] < 1e-9
    tip = origin + R @ (np.asarray(fixture.pins[0]) + fixture.pin_length * fixture.axis)
    entry = seat[:3] + R_seat @ fixture.entry_points()[0]
    a = R_seat @ fixture.axis
    d = tip - entry
    assert np.linalg.norm(d - (d @ a) * a) == pytest.approx(fixture.pin_radius * math.sin(tilt), rel=1e-6)


def test_the_seated_pins_stand_in_their_bores(seated):
    scenario, result = seated
    machine = resolve_run(scenario).machine
    _, poses = result.logs["pose_true"]
    offsets = pin_offsets(machine.mating, machine.home_pose, poses[-1])
    assert np.all(offsets < bore_play(machine.mating) + IN_BORE_GIVE)
    start = pin_offsets(machine.mating, machine.home_pose, poses[0])
    assert np.all(start > 0.0015)


def test_the_run_writes_the_docking_plot_and_summary(seated):
    _, result = seated
    assert result.outputs["plot_docking"].is_file()
    assert "docking" in result.outputs["summary"].read_text()


@pytest.fixture(scope="module")
def jams(tmp_path_factory, short_fixture):
    """Outside the capture range (16 mm across: the tips land on the bushing's face), once with the
    operator's push and once pushing twice as hard."""
    runs = {}
    for push in (80.0, 160.0):
        folder = tmp_path_factory.mktemp(f"jam{int(push)}")
        scenario = docking_scenario(folder, short_fixture, lateral_misalignment=0.016, seed=12, push_force=push)
        # A shorter wait before calling it a jam, and after: the same law, a shorter test.
        scenario = dataclasses.replace(
            scenario, docking=dataclasses.replace(scenario.docking, jam_time=0.8), hold_after_aligned=0.2
        )
        runs[push] = (scenario, simulate(scenario, output_dir=None, record=False, progress=None))
    return runs


def test_outside_the_capture_range_it_stops_jammed_without_forcing(jams):
    for scenario, result in jams.values():
        d = result.summary["docking"]
        assert d["outcome"] == "jammed" and d["jammed_at_end"] and not d["seated"]
        assert d["final_depth_mm"] < 2.0
        assert d["peak_contact_force_true_N"] < scenario.docking.contact_force_limit
        assert not result.summary["faults"]
        # The run ends soon after the jam (hold_after_aligned), not at max_alignment_time.
        assert result.summary["simulated_time_s"] < 20.0


def test_pushing_harder_does_not_press_the_parts_harder(jams):
    light, hard = (jams[p][1].summary["docking"] for p in (80.0, 160.0))
    # The law regulates the contact, not the push: twice the push, about the same contact force.
    assert hard["peak_contact_force_true_N"] < light["peak_contact_force_true_N"] + 40.0
    assert hard["peak_contact_force_true_N"] < jams[160.0][0].docking.contact_force_limit


def test_docking_runs_unchanged_on_the_hardware_path_options():
    # The law reads only the contract's estimates: a hardware scenario builds it too.
    scenario = load_alignment_scenario(DOCKING, driver_file=DIAGRAMS_DIR / "alignment_hardware.yaml")
    diagram = build_alignment_diagram(dataclasses.replace(scenario), with_loggers=False)
    assert diagram.HasSubsystemNamed("docking")
    assert not diagram.HasSubsystemNamed("simulated_operator")


def test_the_law_is_stepped_once_per_period_for_the_output_and_the_update(monkeypatch, tmp_path, short_fixture):
    """The controller reads twist_request and the update steps the state at the same tick: one step
    of the law (a cache entry) serves both, and the status kept is that of the step the controller read."""
    from pydrake.systems.analysis import Simulator

    from spft_drake.systems import docking as docking_system

    calls = []
    step = docking_system.docking_step

    def counted(state, *args):
        result = step(state, *args)
        calls.append(np.array(result[2]))  # the status it reports
        return result

    monkeypatch.setattr(docking_system, "docking_step", counted)
    scenario = docking_scenario(tmp_path, short_fixture)
    diagram = build_alignment_diagram(scenario, with_loggers=False)
    docking = diagram.GetSubsystemByName("docking")
    simulator = Simulator(diagram)
    simulator.Initialize()
    seconds = 0.2
    simulator.AdvanceTo(seconds)
    ticks = round(seconds / scenario.controller.period) + 1  # t = 0 and every period up to the end
    assert 0.5 * ticks < len(calls) <= ticks
    status = docking.GetOutputPort("docking_status").Eval(docking.GetMyContextFromRoot(simulator.get_context()))
    np.testing.assert_array_equal(status, calls[-1])
