"""The mating fixture (issue 15, first part): its shapes against the closed form, and its contact in the station.

The contact check is independent of the code that places the shapes: the
plant's own contact results (Drake's point contact) against what the load
cells read, through ``G f``, when a seated pin is pressed against its bore.
"""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.core.wrench import leg_wrench
from spft_drake.errors import SpftInputError
from spft_drake.multibody.mating import (
    MATING_FIXTURE,
    MatingFixture,
    bushing_shapes,
    load_mating_fixture,
    pin_shapes,
)
from spft_drake.stations import MakeStewartStation, is_simulation_only, load_scenario
from spft_drake.stations.machine import resolve_machine


def _distance_to_axis(points, origin, axis):
    d = np.asarray(points, dtype=float) - origin
    return np.linalg.norm(d - np.outer(d @ axis, axis), axis=1)


@pytest.mark.parametrize("axis", [[1.0, 0.0, 0.0], [0.0, 0.6, 0.8]])
def test_bore_and_chamfer_faces_lie_where_the_closed_form_puts_them(axis):
    fixture = dataclasses.replace(MatingFixture(), insertion_axis=axis)
    a = fixture.axis
    r, c, depth = fixture.bore_radius, fixture.chamfer, fixture.bushing_depth
    shapes = bushing_shapes(fixture)
    per_bushing = 2 * fixture.segments
    assert len(shapes) == per_bushing * len(fixture.pins)
    for b, entry in enumerate(fixture.entry_points()):
        for R, p, size in shapes[b * per_bushing : (b + 1) * per_bushing]:
            np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
            inner = p - 0.5 * size[1] * R[:, 1]  # the inner face's centre
            ends = inner + np.outer([-0.5, 0.5], size[0] * R[:, 0])
            along = (ends - entry) @ a
            radius = _distance_to_axis(ends, entry, a)
            if abs(R[:, 0] @ a - 1.0) < 1e-12:  # a bore face: parallel to the axis, at the bore radius
                np.testing.assert_allclose(radius, r, atol=1e-12)
                np.testing.assert_allclose(along, [c, depth], atol=1e-12)
            else:  # a chamfer face: 45 degrees, from r + c at the entry to r one chamfer in
                assert R[:, 0] @ a == pytest.approx(math.sqrt(0.5))
                np.testing.assert_allclose(radius, [r + c, r], atol=1e-12)
                np.testing.assert_allclose(along, [0.0, c], atol=1e-12)
            # The outward normal points away from the axis.
            assert (inner - entry - ((inner - entry) @ a) * a) @ R[:, 1] > 0


def test_pins_reach_from_their_roots_to_the_seat():
    fixture = load_mating_fixture()
    for (R, p, radius, length), root in zip(pin_shapes(fixture), fixture.pins, strict=True):
        np.testing.assert_allclose(R[:, 2], fixture.axis, atol=1e-12)  # the capsule's axis
        tip = p + (0.5 * length + radius) * R[:, 2]
        np.testing.assert_allclose(tip, np.asarray(root) + fixture.pin_length * fixture.axis, atol=1e-12)
    home = np.array([0.0, 0.0, 0.7, 0.0, 0.0, 0.0])
    seat = fixture.seated_pose(home)
    assert fixture.insertion_depth(seat, home) == pytest.approx(fixture.seat_depth)
    back = seat - np.concatenate([0.01 * fixture.axis, np.zeros(3)])
    assert fixture.insertion_depth(back, home) == pytest.approx(fixture.seat_depth - 0.01)


@pytest.mark.parametrize(
    "edit, field",
    [
        ({"seat_depth": 0.039}, "seat_depth"),
        ({"chamfer": 0.03}, "chamfer"),
        ({"segments": 3}, "segments"),
        ({"radial_clearance": -1e-5}, "radial_clearance"),
    ],
)
def test_a_bad_fixture_file_names_its_field(tmp_path, edit, field):
    text = MATING_FIXTURE.read_text()
    for key, value in edit.items():
        lines = [f"{key}: {value}" if line.startswith(f"{key}:") else line for line in text.splitlines()]
        text = "\n".join(lines) + "\n"
    path = tmp_path / "fixture.yaml"
    path.write_text(text)
    with pytest.raises(SpftInputError) as e:
        load_mating_fixture(path)
    assert e.value.field == field and str(path) in str(e.value)


def test_a_station_scenario_naming_no_fixture_file_is_refused():
    scenario = dataclasses.replace(load_scenario(), mating="no_such_fixture.yaml")
    with pytest.raises(SpftInputError) as e:
        resolve_machine(scenario)
    assert e.value.field.endswith("mating")


@pytest.fixture(scope="module")
def seated_station():
    fixture = load_mating_fixture()
    scenario = load_scenario()
    scenario = dataclasses.replace(
        scenario,
        payloads=["off_axis_component"],
        mating="mating_fixture.yaml",
        initial_pose_offset=list(fixture.seated_pose_offset),
        sensors=dataclasses.replace(scenario.sensors, load_cell_noise_std=0.0, load_cell_common_noise_std=0.0),
    )
    machine = resolve_machine(scenario)
    builder = DiagramBuilder()
    station = builder.AddSystem(MakeStewartStation(scenario, machine=machine))
    seat = fixture.seated_pose(machine.nominal.home_pose)
    command = builder.AddSystem(ConstantVectorSource(inverse_kinematics(machine.nominal, seat)))
    builder.Connect(command.get_output_port(), station.GetInputPort("limb_length_command"))
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    station_context = station.GetMyContextFromRoot(context)
    station.GetInputPort("external_wrench").FixValue(station_context, np.zeros(9))
    simulator.Initialize()

    def hold(offset, seconds=0.4):
        q = seat + np.asarray(offset, dtype=float)
        command.get_mutable_source_value(command.GetMyContextFromRoot(context)).set_value(
            inverse_kinematics(machine.nominal, q)
        )
        simulator.AdvanceTo(context.get_time() + seconds)
        pose = station.GetOutputPort("platform_pose_true").Eval(station_context).copy()
        forces = station.GetOutputPort("limb_forces_measured").Eval(station_context).copy()
        contact = station.GetOutputPort("contact_wrench_true").Eval(station_context).copy()
        return pose, leg_wrench(machine.nominal, pose[None], forces[None])[0], contact

    return fixture, machine, hold


def test_seated_pins_centred_in_their_bores_touch_nothing(seated_station):
    fixture, machine, hold = seated_station
    pose, _, contact = hold(np.zeros(6))
    np.testing.assert_array_equal(contact, np.zeros(6))
    # Seated to the stated depth, within the legs' sag; the sag is well inside the clearance.
    assert fixture.insertion_depth(pose, machine.nominal.home_pose) == pytest.approx(fixture.seat_depth, abs=1e-5)
    assert is_simulation_only("contact_wrench_true")


def test_a_pin_pressed_into_its_bore_pushes_back_and_the_load_cells_see_it(seated_station):
    fixture, _, hold = seated_station
    _, free, none = hold(np.zeros(6))
    np.testing.assert_array_equal(none, np.zeros(6))
    press = fixture.radial_clearance + np.array([2.5e-5, 7.5e-5])
    pushed = []
    for dy in press:
        _, measured, contact = hold([0.0, dy, 0.0, 0.0, 0.0, 0.0])
        # The bore pushes the component back (-y), harder the further it is pressed.
        assert contact[1] < -50.0
        pushed.append(-contact[1])
        # What the load cells read (noise off) changed by the contact wrench: the plant's contact results,
        # through G f (to the friction's slow creep between the two reads).
        np.testing.assert_allclose(measured[:3] - free[:3], contact[:3], atol=1.0)
        np.testing.assert_allclose(measured[3:] - free[3:], contact[3:], atol=0.5)
    assert pushed[1] > 1.5 * pushed[0]


def test_a_station_without_a_fixture_has_no_contact_port():
    station = MakeStewartStation(load_scenario())
    assert not station.HasOutputPort("contact_wrench_true")


def test_a_run_with_the_fixture_reports_and_draws_its_contact_and_the_monitor_stops_it(tmp_path):
    from pydrake.geometry import Meshcat

    from spft_drake.alignment.calibration_first import design_calibrated
    from spft_drake.alignment.resolved_run import load_alignment_scenario
    from spft_drake.alignment.simulate import simulate

    fixture = load_mating_fixture()
    seat = np.asarray(fixture.seated_pose_offset)
    # Started seated with a pin pressed 0.1 mm into its bore wall: no docking logic yet, so the
    # contact force (hundreds of newtons) is past the monitor's force limit at once.
    start = seat + np.array([0.0, fixture.radial_clearance + 1e-4, 0.0, 0.0, 0.0, 0.0])
    overrides = (
        f"{{station: {{mating: mating_fixture.yaml}}, start_pose_offset: {start.tolist()},"
        f" target_pose_offset: {seat.tolist()}, max_alignment_time: 0.5, hold_after_aligned: 0.3}}"
    )
    scenario = design_calibrated(load_alignment_scenario(overrides=overrides), tmp_path)
    meshcat = Meshcat()
    result = simulate(scenario, meshcat=meshcat, progress=None)
    contact = result.summary["contact"]
    t, wrench = result.logs["contact_wrench_true"]
    true = np.linalg.norm(wrench[:, :3], axis=1)
    assert contact["peak_force_true_N"] == pytest.approx(true.max()) and true.max() > 300.0
    assert contact["first_contact_s"] <= 0.01
    # The estimator saw it: what of the estimate the contact explains, against the plant's.
    assert contact["rms_force_seen_N"] == pytest.approx(contact["rms_force_true_N"], rel=0.05)
    # Safe without docking logic: the monitor's force limit stopped the platform within a few ms.
    assert result.summary["faults"][0]["cause"] == "wrench_overforce"
    assert result.summary["faults"][0]["time_s"] < 0.05
    # Drawn with Drake's contact visualizer.
    assert meshcat.HasPath("/drake/contact_forces")
