"""The cooperative station (issue 36): two simulated platforms, each with its sensors and contract, one component.

Checked against statics computed from the platform files alone (the rod-tip
forces that hold each platform's own weight and what the component loads it
with) and against the push and the weight the platforms must carry between
them.
"""

import numpy as np
import pytest
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.analysis import Simulator

from spft_drake.core.cooperative import (
    estimate_cooperative,
    leader_workspace,
    platform_setpoints,
    pose_matrix,
    resultant,
)
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.errors import SpftInputError
from spft_drake.multibody.component import attachment_points_in_world, wrenches_in_world
from spft_drake.multibody.leg_statics import gravity_wrench, static_tip_forces
from spft_drake.multibody.plant import platform_transform
from spft_drake.stations.contract import STATION_INPUT_PORTS, STATION_OUTPUT_PORTS
from spft_drake.stations.cooperative_scenario import (
    COOPERATIVE_SCENARIO,
    cooperative_layout,
    load_cooperative_scenario,
)
from spft_drake.stations.cooperative_station import MakeCooperativeStation, component_model

RUN = load_cooperative_scenario()


@pytest.fixture(scope="module")
def station():
    return MakeCooperativeStation(RUN)


def _simulator(station, push=None):
    context = station.CreateDefaultContext()
    for placed, machine in zip(RUN.scenario.platforms, RUN.machines, strict=True):
        station.GetInputPort(f"{placed.name}.limb_length_command").FixValue(
            context, inverse_kinematics(machine.nominal, machine.initial_pose)
        )
    if push is not None:
        station.GetInputPort("external_wrench").FixValue(context, push)
    simulator = Simulator(station, context)
    simulator.Initialize()
    return simulator, context


def _world(station, context):
    """(wrenches in W at the attachment points, the points): the component's truth, from the platforms' poses."""
    model = component_model(station)
    X_WPs = [
        RUN.X_WB[k] @ platform_transform(station.GetOutputPort(f"{name}.platform_pose_true").Eval(context))
        for k, name in enumerate(RUN.names)
    ]
    wrenches = station.GetOutputPort("attachment_wrenches_true").Eval(context).reshape(-1, 6)
    return wrenches_in_world(model, X_WPs, wrenches), attachment_points_in_world(model, X_WPs)


def test_each_platform_has_the_station_contract_under_its_name(station):
    inputs = {station.get_input_port(i).get_name(): station.get_input_port(i).size() for i in range(2)}
    assert inputs == {f"{n}.{port}": size for n in RUN.names for port, size in STATION_INPUT_PORTS.items()}
    for name in RUN.names:
        for port, size in STATION_OUTPUT_PORTS.items():
            assert station.GetOutputPort(f"{name}.{port}").size() == size


def test_the_station_starts_settled_and_each_platforms_legs_hold_its_load_as_statics_says(station):
    simulator, context = _simulator(station)
    start = station.GetOutputPort("attachment_wrenches_true").Eval(context).copy()
    simulator.AdvanceTo(0.2)
    # Settled before t = 0: nothing moves from there.
    np.testing.assert_allclose(station.GetOutputPort("attachment_wrenches_true").Eval(context), start, atol=0.05)
    attachments = start.reshape(-1, 6)
    for k, (name, machine) in enumerate(zip(RUN.names, RUN.machines, strict=True)):
        q = station.GetOutputPort(f"{name}.platform_pose_true").Eval(context)
        assert np.abs(q - machine.initial_pose).max() < 2e-4  # the legs' sag only
        load = gravity_wrench(machine.mass, machine.barycenter, q, machine.as_built.gravity) + attachments[k]
        expected = static_tip_forces(machine.as_built, q, load)
        np.testing.assert_allclose(station.GetOutputPort(f"{name}.limb_forces_true").Eval(context), expected, atol=0.05)
        # The load cells read it, with their noise (about 5 N here).
        measured = station.GetOutputPort(f"{name}.limb_forces_measured").Eval(context)
        assert np.abs(measured - expected).max() < 30.0
    # Between them the platforms carry the component: half each within its fixtures' asymmetry.
    weight = RUN.component.mass * RUN.machines[0].as_built.gravity
    assert np.abs(attachments[:, 2] + weight / 2).max() < 0.05 * weight


def test_the_platforms_carry_the_push_and_the_weight_between_them(station):
    push = np.array([120.0, -40.0, 0.0, 0.0, 0.0, 15.0, *RUN.component.reference_point])
    simulator, context = _simulator(station, push)
    simulator.AdvanceTo(0.25)
    wrenches, points = _world(station, context)
    X_WC = platform_transform(station.GetOutputPort("component_pose_true").Eval(context))
    o = X_WC.multiply(np.asarray(RUN.component.reference_point))
    total = resultant(wrenches, points, o)
    weight = RUN.component.mass * RUN.machines[0].as_built.gravity
    barycenter = X_WC.multiply(np.asarray(RUN.component.barycenter))
    expected = np.concatenate([push[:3] + [0, 0, -weight], push[3:6] + np.cross(barycenter - o, [0, 0, -weight])])
    np.testing.assert_allclose(total, expected, atol=0.05)
    np.testing.assert_allclose(station.GetOutputPort("external_wrench_true").Eval(context), push[:6], atol=1e-9)


@pytest.mark.parametrize(
    ("override", "field"),
    [
        ("platforms:\n  - {name: left}\n", "platforms"),
        ("platforms:\n  - {name: left}\n  - {name: left}\n", "platforms[1].name"),
        ("platforms:\n  - {name: Left}\n  - {name: right}\n", "platforms[0].name"),
        (
            "platforms:\n  - {name: left, base_pose: [0, 0, 0, 0, 0.01, 0]}\n  - {name: right}\n",
            "platforms[0].base_pose",
        ),
        (
            "platforms:\n  - {name: left, station: {platform: nowhere.yaml}}\n  - {name: right}\n",
            "platforms[0].station.platform",
        ),
        ("settle_time: -1.0\n", "settle_time"),
    ],
)
def test_a_bad_cooperative_scenario_names_the_field(override, field):
    with pytest.raises(SpftInputError) as raised:
        load_cooperative_scenario(COOPERATIVE_SCENARIO, overrides=override)
    assert raised.value.field == field


def _truth_estimate(station, context, run, *, actual: bool):
    """``estimate_cooperative`` fed the plant's true poses and attachment wrenches (a perfect estimator chain)."""
    layout = cooperative_layout(run, actual=actual)
    X_BPs = [pose_matrix(station.GetOutputPort(f"{n}.platform_pose_true").Eval(context)) for n in run.names]
    wrenches = station.GetOutputPort("attachment_wrenches_true").Eval(context).reshape(-1, 6)
    return estimate_cooperative(layout, X_BPs, wrenches, run.component.reference_point)


def _pushed_and_checked(station, context, run, force, couple, point):
    """Push the component for 0.25 s; the estimate from the truth (the actual cell) must give the push and the
    plant's internal wrench. Returns the internal wrench's truth, (N x 2, 3) rows in W."""
    station.GetInputPort("external_wrench").FixValue(context, np.concatenate([force, couple, point]))
    Simulator(station, context).AdvanceTo(0.25)
    exact = _truth_estimate(station, context, run, actual=True)
    R_WC = exact.X_WC[:3, :3]
    # The push at the reference point, in C: the applied force and couple moved there from ``point``.
    F_C, M_C = R_WC.T @ force, R_WC.T @ couple
    expected = np.concatenate([F_C, M_C + np.cross(point - run.component.reference_point, F_C)])
    np.testing.assert_allclose(exact.push, expected, atol=0.05)
    truth = station.GetOutputPort("internal_wrench_true").Eval(context).reshape(-1, 3)
    np.testing.assert_allclose(exact.internal.reshape(-1, 3), truth @ R_WC, atol=0.05)
    return truth, expected


@pytest.mark.parametrize("seed", [5, 6])
def test_the_estimate_splits_push_and_internal_wrench_as_the_plant_does(seed):
    rng = np.random.default_rng(seed)
    error = rng.uniform(-1, 1, 6) * [8e-4, 8e-4, 3e-4, 3e-4, 3e-4, 3e-4]
    run = load_cooperative_scenario(
        overrides=f"platforms:\n  - {{name: left}}\n  - {{name: right, base_pose: [1.25, 0, 0, 0, 0, 0],"
        f" base_pose_error: [{', '.join(map(str, error))}]}}\n"
    )
    station = MakeCooperativeStation(run)
    force, couple = rng.uniform(-150, 150, 3), rng.uniform(-40, 40, 3)
    point = np.asarray(run.component.reference_point) + rng.uniform(-0.3, 0.3, 3)
    context = station.CreateDefaultContext()
    for placed, machine in zip(run.scenario.platforms, run.machines, strict=True):
        station.GetInputPort(f"{placed.name}.limb_length_command").FixValue(
            context, inverse_kinematics(machine.nominal, machine.initial_pose)
        )
    truth, expected = _pushed_and_checked(station, context, run, force, couple, point)
    assert np.abs(truth).max() > 100.0  # the misplaced base does squeeze it
    # Told the nominal cell only (as on the machine), the push still comes out within a newton.
    nominal = _truth_estimate(station, context, run, actual=False)
    np.testing.assert_allclose(nominal.push[:3], expected[:3], atol=1.0)


def test_three_platforms_turned_on_their_bases_carry_a_plate(tmp_path, plate_cell):
    (tmp_path / "cell.yaml").write_text(plate_cell)
    run = load_cooperative_scenario(tmp_path / "cell.yaml")
    station = MakeCooperativeStation(run)
    rng = np.random.default_rng(9)
    force, couple, point = rng.uniform(-150, 150, 3), rng.uniform(-40, 40, 3), rng.uniform(-1, 1, 3)
    context = station.CreateDefaultContext()
    for placed, machine in zip(run.scenario.platforms, run.machines, strict=True):
        station.GetInputPort(f"{placed.name}.limb_length_command").FixValue(
            context, inverse_kinematics(machine.nominal, machine.initial_pose)
        )
        assert (
            np.abs(
                station.GetOutputPort(f"{placed.name}.platform_pose_true").Eval(context) - machine.initial_pose
            ).max()
            < 2e-4
        )  # each in its own base frame, turned
    _pushed_and_checked(station, context, run, force, couple, point)
    # The first platform's box keeps the other two inside theirs.
    layout = cooperative_layout(run)
    geometries = [m.nominal for m in run.machines]
    half = leader_workspace(layout, [g.home_pose for g in geometries], [g.workspace.half_widths for g in geometries])
    for u in rng.uniform(-1, 1, (100, 6)):
        setpoints = platform_setpoints(layout, layout.component_pose(pose_matrix(geometries[0].home_pose + u * half)))
        assert all(g.in_workspace(q) for g, q in zip(geometries, setpoints, strict=True))


def test_what_moves_with_the_component_weighs_and_turns_as_the_plants_bodies_do():
    from spft_drake.cooperative.scenario import load_cooperative_run
    from spft_drake.multibody.plant import find_stewart_model

    run = load_cooperative_run()
    station = MakeCooperativeStation(run.cell)
    plant = station.GetSubsystemByName("plant")
    context = plant.GetMyContextFromRoot(station.CreateDefaultContext())
    model = component_model(station)
    leader = find_stewart_model(plant, run.cell.machines[0].as_built, name=run.names[0])
    bodies = [p.index() for p in model.pieces]
    for name, machine in zip(run.names, run.cell.machines, strict=True):
        platform = find_stewart_model(plant, machine.as_built, name=name)
        bodies.append(platform.platform.index())
        # Its fixtures: the other models parsed under its name.
        for i in range(plant.num_model_instances()):
            instance = ModelInstanceIndex(i)
            if plant.GetModelInstanceName(instance).startswith(f"{name}::") and instance != platform.instance:
                bodies += plant.GetBodyIndices(instance)
    M = plant.CalcSpatialInertia(context, leader.platform.body_frame(), bodies)
    mass, barycenter, inertia = run.assembly_in_leader()
    assert M.get_mass() == pytest.approx(mass, rel=1e-12)
    # The plant has the platforms sagged under the load (tens of micrometres): the layout is nominal.
    np.testing.assert_allclose(M.get_com(), barycenter, atol=1e-4)
    I_about_com = M.Shift(M.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
    np.testing.assert_allclose(I_about_com, inertia, rtol=1e-3, atol=0.05)
