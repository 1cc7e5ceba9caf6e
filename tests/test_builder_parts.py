"""The builder's parts (``alignment.builder.add_*``) on their own: a station and the estimator, no controller."""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from spft_drake.alignment.builder import AlignmentParts, add_estimator, add_station, build_alignment_diagram
from spft_drake.alignment.resolved_run import load_run
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.core.operator_model import pose_error


def test_the_station_and_the_estimator_alone_see_the_platform_where_it_rests():
    run = load_run()
    builder = DiagramBuilder()
    parts = AlignmentParts()
    station = add_station(builder, run, parts)
    fk, _, gravity, intention = add_estimator(builder, run, parts)
    assert parts.fk is fk and parts.station is station and parts.intention is intention
    # add_compensation feeds the intention; here gravity compensation's wrench does.
    builder.Connect(gravity.GetOutputPort("external_wrench"), intention.GetInputPort("external_wrench"))
    builder.ExportInput(station.GetInputPort("limb_length_command"), "command")
    builder.ExportOutput(fk.GetOutputPort("X_BP"), "pose_estimated")
    builder.ExportOutput(station.GetOutputPort("platform_pose_true"), "pose_true")
    builder.ExportOutput(gravity.GetOutputPort("external_wrench"), "external_wrench")
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    geometry = run.machine.as_built
    command = geometry.readings_from_lengths(inverse_kinematics(geometry, run.station_machine.initial_pose))
    diagram.GetInputPort("command").FixValue(context, command)
    simulator.AdvanceTo(0.1)
    q_est = diagram.GetOutputPort("pose_estimated").Eval(context)
    q_true = diagram.GetOutputPort("pose_true").Eval(context)
    dp, dr = pose_error(q_est, q_true)
    # The encoders' quantum and noise, and the as-built machine the estimator is not told about.
    assert np.linalg.norm(dp) < 1e-4 and np.linalg.norm(dr) < 2e-4
    # At rest, unpushed: what the design data's model leaves (the legs' weight, the cells' offsets)
    # is small against the weight.
    wrench = diagram.GetOutputPort("external_wrench").Eval(context)
    assert np.linalg.norm(wrench[:3]) < 0.05 * run.machine.weight


def test_the_top_level_build_names_the_parts_subsystems():
    diagram = build_alignment_diagram(load_run())
    for name in (
        "stewart_station",
        "forward_kinematics",
        "wrench_estimation",
        "gravity_compensation",
        "intention_recognition",
        "alignment_controller",
        "command_ramp",
        "calibration_run",
        "command_handover",
        "fault_monitor",
        "simulated_operator",
        "log_wrench_estimated",
        "limb_log_calibration",
    ):
        assert diagram.HasSubsystemNamed(name), name
