import numpy as np
import pytest

from spft_drake.core.geometry import load_platform


@pytest.fixture(scope="session")
def geometry():
    return load_platform()


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)


@pytest.fixture
def calibrate_on_station():
    """``run(station_scenario, config, poses, *, machine=None) -> (GravityIdentification, CalibrationData)``.

    A calibration run (extended model) driving the simulated station through its ports until
    it is done; asserts that it identified.
    """
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from spft_drake.stations import MakeStewartStation
    from spft_drake.stations.machine import resolve_machine
    from spft_drake.systems.calibration_run import STATUS_IDENTIFIED, CalibrationRun

    def run(scenario, config, poses, *, machine=None):
        machine = machine or resolve_machine(scenario)
        builder = DiagramBuilder()
        station = builder.AddSystem(MakeStewartStation(scenario, machine=machine))
        calibration = builder.AddSystem(
            CalibrationRun(machine.nominal, config, poses, initial_pose=machine.initial_pose, gravity_model="extended")
        )
        for name in ("limb_lengths_measured", "limb_forces_measured"):
            builder.Connect(station.GetOutputPort(name), calibration.GetInputPort(name))
        builder.Connect(calibration.GetOutputPort("limb_length_command"), station.GetInputPort("limb_length_command"))
        simulator = Simulator(builder.Build())
        context = calibration.GetMyContextFromRoot(simulator.get_context())
        t = 0.0
        while not calibration.is_done(context) and t < 30.0:
            t += 0.5
            simulator.AdvanceTo(t)
        assert calibration.status(context) == STATUS_IDENTIFIED
        return calibration.get_identification(context), calibration.get_calibration_data(context)

    return run


@pytest.fixture(scope="session")
def paper_calibration(tmp_path_factory):
    """The paper-model calibration a noiseless run would identify: rigid gravity plus the legs' weight."""
    from spft_drake.alignment.resolved_run import load_alignment_scenario, resolve_run
    from spft_drake.core.calibration_poses import calibration_poses
    from spft_drake.core.gravity import identify_gravity, save_calibration
    from spft_drake.multibody.leg_statics import leg_weight_wrench
    from spft_drake.stations.stewart_station import nominal_geometry

    scenario = load_alignment_scenario()
    geometry = nominal_geometry(scenario.station)
    poses = calibration_poses(geometry, 18)
    wrenches = resolve_run(scenario).nominal_gravity_model.wrench(poses) + leg_weight_wrench(geometry, poses)
    path = tmp_path_factory.mktemp("cal") / "calibration.yaml"
    save_calibration(path, identify_gravity(poses, wrenches))
    return path


def pytest_collection_modifyitems(config, items):
    """The files with simulation tests first, each file's tests in their order: ``make test`` hands whole
    files to its workers (pytest-xdist ``--dist loadfile``) in this order, so the long files start early and
    the unit-test files fill the workers' last minutes instead of one long file running on alone (on 2 cores:
    333 s against 371 s in collection order; the slow-marked files first as well gave 346 s)."""
    files: dict = {}
    for item in items:
        files.setdefault(item.path, []).append(item)
    heavy = {path for path, tests in files.items() if any(t.get_closest_marker("sim") for t in tests)}
    items[:] = [t for path in sorted(files, key=lambda p: p not in heavy) for t in files[path]]


@pytest.fixture
def plate_cell(tmp_path):
    """A cell no shipped file has: three platforms, each base turned about the vertical, under a 600 kg plate
    whose barycentre is off its centre. Writes ``plate.yaml`` into ``tmp_path`` and returns the ``cell:``
    section (YAML text) that uses it."""
    (tmp_path / "plate.yaml").write_text(
        "mass: 600.0\nsize: [3.0, 2.0, 0.2]\nbarycenter: [0.1, -0.05, 0.1]\n"
        "attachments:\n  - [-1.2, -0.7, 0.0]\n  - [1.2, -0.6, 0.0]\n  - [0.1, 0.8, 0.0]\n"
        "reference_point: [1.5, 0.0, 0.1]\n"
    )
    platforms = "".join(
        f"    - {{name: {n}, base_pose: [{x}, {y}, 0, {a}, 0, 0], station: {{fixtures: true}}}}\n"
        for n, x, y, a in (("a", -1.2, -0.7, 0.4), ("b", 1.2, -0.6, -1.9), ("c", 0.1, 0.8, 2.6))
    )
    return f"cell:\n  component: plate.yaml\n  component_pose: [0, 0, 1.155, 0, 0, 0]\n  platforms:\n{platforms}"
