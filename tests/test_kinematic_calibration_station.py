"""Kinematic calibration on the simulated station, and its command line (issue 17).

The station's encoders read the as-built joint-centre distances plus their
zero offsets (checked against the core's model of the as-built machine at the
plant's true pose), its servo holds each leg at the command minus the offset,
and the whole loop (tracker run, fit, calibrated platform file, the estimator
and the experiments on that file) runs through ``spft``.
"""

import json
import math

import numpy as np
import pytest
import yaml
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from spft_drake.cli import main
from spft_drake.core import kinematic_calibration as kc
from spft_drake.core.calibration_poses import calibration_poses
from spft_drake.core.geometry import load_platform
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.experiments.measure import measure_poses
from spft_drake.experiments.scenario import MotionConfig
from spft_drake.stations import MakeStewartStation, load_scenario
from spft_drake.stations.machine import resolve_machine
from spft_drake.systems.calibration_run import CalibrationRunConfig

pytestmark = pytest.mark.sim

AS_BUILT = "as_built: {joint_centre_std: 3.0e-4, encoder_offset_std: 3.0e-4, seed: 17}"
EXACT = "sensors: {encoder_resolution: 0.0, load_cell_noise_std: 0.0, load_cell_common_noise_std: 0.0}"
FAST = MotionConfig(max_speed=0.15, max_angular_speed=0.5, settle_time=0.2)


def test_the_station_reads_the_as_built_model_at_the_true_pose():
    # Exact encoders: what the station reads is the core's reading model of the as-built machine
    # (joint centres and offsets) at the plant's true pose, to 0.1 um (the SAP joints' compliance).
    scenario = load_scenario(overrides="{" + AS_BUILT + ", " + EXACT + "}")
    machine = resolve_machine(scenario)
    assert np.max(np.abs(machine.as_built.encoder_offsets)) > 1e-4
    poses = kc.design_poses(machine.nominal, 7, seed=3).poses
    samples = measure_poses(scenario, poses, 5, motion=FAST)
    readings = np.array([x.mean(axis=0) for x in samples.lengths])
    expected = kc.predicted_readings(machine.as_built, samples.true_poses)
    np.testing.assert_allclose(readings, expected, atol=1e-7)
    # ... and not the drawing's, nor the joint-centre distances without the offsets.
    assert np.max(np.abs(readings - kc.predicted_readings(machine.nominal, samples.true_poses))) > 2e-4
    lengths = inverse_kinematics(machine.as_built, samples.true_poses)
    np.testing.assert_allclose(readings - lengths, np.tile(machine.as_built.encoder_offsets, (7, 1)), atol=1e-7)


def test_the_servo_holds_the_leg_at_the_command_minus_the_offset():
    scenario = load_scenario(overrides="{as_built: {encoder_offset_std: 3.0e-4, seed: 4}, " + EXACT + "}")
    machine = resolve_machine(scenario)
    offsets = machine.as_built.encoder_offsets
    command = inverse_kinematics(machine.as_built, machine.initial_pose) + offsets
    builder = DiagramBuilder()
    station = builder.AddSystem(MakeStewartStation(scenario, machine=machine))
    source = builder.AddSystem(ConstantVectorSource(command))
    builder.Connect(source.get_output_port(), station.GetInputPort("limb_length_command"))
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(0.3)
    context = station.GetMyContextFromRoot(simulator.get_context())
    true = station.GetOutputPort("limb_lengths_true").Eval(context)
    measured = station.GetOutputPort("limb_lengths_measured").Eval(context)
    # The leg sags a few tens of micrometres under the load; the offsets are hundreds.
    assert np.max(np.abs(true - (command - offsets))) < 6e-5
    assert np.max(np.abs(measured - command)) < 6e-5
    assert np.max(np.abs(true - command)) > 2e-4


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("kinematics") / "kinematics"
    assert main(["experiment", "kinematics", "--quick", "-o", str(out)]) == 0
    return out


def test_the_quick_experiment_calibrates_the_machine(quick_run):
    s = json.loads((quick_run / "summary.json").read_text())
    for name in ("tracker_log.csv", "platform_calibrated.yaml", "parameters.csv", "kinematics.png", "summary.md"):
        assert (quick_run / name).is_file(), name
    before, after = s["fk_model_error"]["nominal"], s["fk_model_error"]["calibrated"]
    # 24 poses (the full run has 300): an order of magnitude better, not yet the target.
    assert after["translation_max"] < before["translation_max"] / 5
    assert after["rotation_max"] < before["rotation_max"] / 5
    assert 0.5 < s["fit"]["reduced_chi_square"] < 1.5
    assert s["truth"]["within_2_se"] >= 0.85
    # On the station (quantised encoders) the calibrated file's FK is closer to the true pose.
    st = s["station_check"]
    assert st["calibrated"]["fk_translation_max"] < st["nominal"]["fk_translation_max"]
    calibrated = load_platform(quick_run / "platform_calibrated.yaml")
    assert calibrated.name == "reference_platform_calibrated"
    assert np.max(np.abs(calibrated.encoder_offsets)) > 1e-4
    record = yaml.safe_load((quick_run / "platform_calibrated.yaml").read_text())["kinematic_calibration"]
    assert set(record["parameters"]) == set(kc.PARAMETER_NAMES) and record["poses"] == 24


def test_calibrate_kinematics_turns_the_log_into_the_same_platform_file(quick_run, tmp_path, capsys):
    out = tmp_path / "mine.yaml"
    assert main(["calibrate-kinematics", str(quick_run / "tracker_log.csv"), "-o", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    mine, theirs = load_platform(out), load_platform(quick_run / "platform_calibrated.yaml")
    np.testing.assert_allclose(mine.A, theirs.A, atol=1e-12)
    np.testing.assert_allclose(mine.B, theirs.B, atol=1e-12)
    np.testing.assert_allclose(mine.encoder_offsets, theirs.encoder_offsets, atol=1e-12)
    assert mine.multibody == theirs.multibody  # the same multibody data, wherever the file is written


@pytest.mark.slow
def test_the_gravity_calibration_and_the_experiments_run_on_the_calibrated_file(
    quick_run, tmp_path, calibrate_on_station
):
    # The estimator reads the calibrated file while the plant is the same as-built machine, built to the drawing.
    calibrated = quick_run / "platform_calibrated.yaml"
    errors = "joint_centre_std: 3.0e-4, encoder_offset_std: 3.0e-4, seed: 7"
    station = f"{{platform: {calibrated}, as_built: {{platform: reference_platform.yaml, {errors}}}}}"
    scenario = load_scenario(
        overrides=f"platform: {calibrated}\nas_built: {{platform: reference_platform.yaml, {errors}}}\n"
        f"fixtures: true\n{EXACT}"
    )
    machine = resolve_machine(scenario)
    drawing = resolve_machine(load_scenario(overrides=f"as_built: {{{errors}}}"))
    np.testing.assert_array_equal(machine.as_built.A, drawing.as_built.A)
    np.testing.assert_array_equal(machine.as_built.encoder_offsets, drawing.as_built.encoder_offsets)
    np.testing.assert_array_equal(machine.nominal.A, load_platform(calibrated).A)
    # The diagram's gravity calibration, commanding and estimating with the calibrated file.
    config = CalibrationRunConfig(settle_time=0.1, average_time=0.05, max_speed=0.1, max_angular_speed=0.3)
    poses = calibration_poses(machine.nominal, 12)
    ident, _ = calibrate_on_station(scenario, config, poses, machine=machine)
    # The same machine estimated with the drawing: the calibrated file's model fits its own data better.
    on_drawing = load_scenario(overrides=f"as_built: {{{errors}}}\nfixtures: true\n{EXACT}")
    ident_drawing, _ = calibrate_on_station(on_drawing, config, poses)
    assert ident.residual_rms_force < 0.7 * ident_drawing.residual_rms_force
    assert ident.residual_rms_torque < 0.7 * ident_drawing.residual_rms_torque
    # An experiment on it.
    out = tmp_path / "pose-count"
    assert main(["experiment", "pose-count", "--quick", "--set", f"station: {station}", "-o", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["station"]["platform_file"] == str(calibrated)
    assert s["station"]["as_built"]["platform"] == "reference_platform.yaml"


@pytest.mark.parametrize(
    "edit, field",
    [
        (lambda rows: [rows[0].replace("l3", "L3")] + rows[1:], "l3"),
        (lambda rows: rows[:3] + [rows[3].replace(rows[3].split(",")[4], "nan", 1)] + rows[4:], "beta"),
        (
            lambda rows: (
                rows[:2] + [",".join([str(float(rows[2].split(",")[0]) * 1000)] + rows[2].split(",")[1:])] + rows[3:]
            ),
            "x",
        ),
        (
            lambda rows: rows[:5] + [",".join(rows[5].split(",")[:6] + ["650.0"] + rows[5].split(",")[7:])] + rows[6:],
            "l1",
        ),
    ],
)
def test_a_bad_tracker_log_names_the_file_row_and_column(quick_run, tmp_path, capsys, edit, field):
    rows = (quick_run / "tracker_log.csv").read_text().splitlines()
    log = tmp_path / "bad.csv"
    log.write_text("\n".join(edit(rows)) + "\n")
    out = tmp_path / "never.yaml"
    assert main(["calibrate-kinematics", str(log), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert str(log) in err and f"'{field}'" in err
    assert not out.exists()


def test_calibrate_kinematics_refuses_what_it_cannot_use(quick_run, tmp_path, capsys):
    rows = (quick_run / "tracker_log.csv").read_text().splitlines()
    short = tmp_path / "short.csv"
    short.write_text("\n".join(rows[:5]) + "\n")
    assert main(["calibrate-kinematics", str(short), "-o", str(tmp_path / "a.yaml")]) == 2
    assert "at least 7" in capsys.readouterr().err
    nominal = tmp_path / "nominal.yaml"
    nominal.write_text((quick_run / "platform_calibrated.yaml").read_text())
    before = nominal.read_text()
    log = str(quick_run / "tracker_log.csv")
    assert main(["calibrate-kinematics", log, "--platform", str(nominal), "-o", str(nominal)]) == 2
    assert "overwrite" in capsys.readouterr().err and nominal.read_text() == before
    assert main(["calibrate-kinematics", log, "-o", str(tmp_path / "b.yaml"), "--tracker-position-std", "-1"]) == 2
    assert "--tracker-position-std" in capsys.readouterr().err


def test_kinematic_poses_writes_a_well_conditioned_tour(tmp_path, capsys):
    out = tmp_path / "poses.csv"
    assert main(["kinematic-poses", "30", "-o", str(out)]) == 0
    line = capsys.readouterr().out
    assert "condition number" in line
    poses = np.loadtxt(out, delimiter=",", skiprows=1)
    geometry = load_platform()
    assert poses.shape == (30, 6) and np.all(geometry.in_workspace(poses))
    cond = kc.condition_number(geometry, poses)
    random_cond = kc.condition_number(geometry, geometry.sample_workspace(30, np.random.default_rng(0)))
    assert cond < random_cond / 2
    assert math.isfinite(cond)
    # With a target, as many poses as the prediction needs, and it says so.
    assert main(["kinematic-poses", "20", "--target", "0.04", "0.004", "-o", str(out)]) == 0
    line = capsys.readouterr().out
    assert "meets the target" in line
    poses = np.loadtxt(out, delimiter=",", skiprows=1)
    t, r = kc.predicted_fk_error(geometry, poses)
    assert poses.shape[0] > 20 and t <= 0.04e-3 and r <= math.radians(0.004)
    assert main(["kinematic-poses", "20", "--target", "0", "0.004", "-o", str(out)]) == 2
    assert "--target" in capsys.readouterr().err


def test_a_missing_drawing_is_named():
    from spft_drake.errors import SpftInputError

    with pytest.raises(SpftInputError, match="as_built.platform") as e:
        load_scenario(overrides="as_built: {platform: no_such_drawing.yaml}")
    assert "no_such_drawing.yaml" in str(e.value)


def test_the_estimator_and_controller_work_in_encoder_readings():
    # A platform file with encoder offsets: FK subtracts them from the readings, the controller
    # adds them to its commands (what the machine's servo and encoders work in).
    import dataclasses

    from spft_drake.core.intention import Intention, Motion
    from spft_drake.systems.alignment_controller import AlignmentController, AlignmentControllerConfig
    from spft_drake.systems.forward_kinematics import FK_STATUS_SIZE, FK_STATUS_VALID, ForwardKinematicsSystem
    from spft_drake.systems.intention_recognition import intention_to_vector

    plain = load_platform()
    offsets = np.array([3e-4, -2e-4, 1e-4, 0.0, -4e-4, 2.5e-4])
    geometry = dataclasses.replace(plain, encoder_offsets=offsets)
    q = plain.home_pose + np.array([0.01, -0.02, 0.015, 0.02, -0.03, 0.01])
    fk = ForwardKinematicsSystem(geometry)
    context = fk.CreateDefaultContext()
    fk.GetInputPort("limb_lengths_measured").FixValue(context, inverse_kinematics(plain, q) + offsets)
    context.SetDiscreteState(fk.EvalUniquePeriodicDiscreteUpdate(context))
    assert fk.GetOutputPort("fk_status").Eval(context)[FK_STATUS_VALID] == 1.0
    np.testing.assert_allclose(fk.GetOutputPort("X_BP").Eval(context), q, atol=1e-10)

    config = AlignmentControllerConfig()
    commands = []
    for g in (plain, geometry):
        controller = AlignmentController(g, config, q)
        c = controller.CreateDefaultContext()
        status = np.zeros(FK_STATUS_SIZE)
        status[FK_STATUS_VALID] = 1.0
        controller.GetInputPort("fk_status").FixValue(c, status)
        push = Intention(Motion.TRANSLATE, np.array([1.0, 0.0, 0.0]), 100.0, 40.0)
        controller.GetInputPort("intention").FixValue(c, intention_to_vector(push))
        for _ in range(20):
            c.SetDiscreteState(controller.EvalUniquePeriodicDiscreteUpdate(c))
        setpoint = controller.GetOutputPort("pose_setpoint").Eval(c)
        command = controller.GetOutputPort("limb_length_command").Eval(c)
        np.testing.assert_allclose(command, g.readings_from_lengths(inverse_kinematics(g, setpoint)), atol=1e-12)
        commands.append((setpoint, command))
    # The same motion; the commands differ by the offsets exactly.
    np.testing.assert_allclose(commands[0][0], commands[1][0], atol=1e-15)
    np.testing.assert_allclose(commands[1][1] - commands[0][1], offsets, atol=1e-12)
    assert commands[0][0][0] > q[0]  # it moved
