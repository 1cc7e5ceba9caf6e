"""The operator point and the pivot on the simulated station: pushes at a point of the component go
through the plant, the sensors, the estimator, the intention and the admittance; the motion is read
from the plant's true pose.
"""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from spft_drake.alignment.builder import build_alignment_diagram
from spft_drake.alignment.resolved_run import load_alignment_scenario, resolve_run
from spft_drake.core.kinematics import rotation_matrix
from spft_drake.core.operator_model import pose_error

pytestmark = pytest.mark.sim


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _angle_deg(a, b):
    return math.degrees(math.acos(np.clip(np.dot(_unit(a), _unit(b)), -1.0, 1.0)))


def _pivot_in_B(q, c):
    return q[:3] + rotation_matrix(q[3:]) @ c


def _angle_between(q0, q1):
    return float(np.linalg.norm(pose_error(q0, q1)[1]))


# The simulated path: a fixed push at a point of the component, through the plant, sensors and estimator.
SETTLE, PUSH, REST = 0.3, 1.6, 0.5


def _station_loop(calibration, extra=""):
    scenario = load_alignment_scenario(overrides=f"calibration: {{run: false, file: {calibration}}}\n{extra}")
    diagram = build_alignment_diagram(scenario, with_operator=False, with_loggers=False)
    simulator = Simulator(diagram)
    station = diagram.GetSubsystemByName("stewart_station")

    def run(force_B, couple_B, at_P):
        simulator.reset_context(diagram.CreateDefaultContext())
        context = simulator.get_mutable_context()
        pose = station.GetOutputPort("platform_pose_true")
        push = diagram.GetInputPort("external_wrench")
        push.FixValue(context, np.zeros(9))
        simulator.Initialize()
        simulator.AdvanceTo(SETTLE)
        q0 = pose.Eval(station.GetMyContextFromRoot(context)).copy()
        push.FixValue(context, np.r_[force_B, couple_B, at_P])
        simulator.AdvanceTo(SETTLE + PUSH)
        push.FixValue(context, np.zeros(9))
        simulator.AdvanceTo(SETTLE + PUSH + REST)
        return q0, pose.Eval(station.GetMyContextFromRoot(context)).copy()

    return scenario, run


@pytest.mark.parametrize(
    "extra",
    [
        "",  # the handle, the scenario's default
        "operator_point: [-0.25, 0.3, 0.55]\npivot: [0.1, -0.2, 0.6]",  # set apart from each other and the handle
    ],
)
def test_on_the_station_a_push_through_the_operator_point_translates_and_a_couple_turns_about_the_pivot(
    paper_calibration, extra
):
    scenario, run = _station_loop(paper_calibration, extra)
    p, c = resolve_run(scenario).operator_point, resolve_run(scenario).pivot
    rng = np.random.default_rng(7 if extra else 8)
    for _ in range(3):
        F = _unit(rng.normal(size=3) * [1, 1, 0.6]) * 110.0
        q0, q1 = run(F, np.zeros(3), p)
        moved = _pivot_in_B(q1, p) - _pivot_in_B(q0, p)
        assert np.linalg.norm(moved) > 3e-3
        assert _angle_deg(moved, F) < 6.0, (F, moved)
        assert math.degrees(_angle_between(q0, q1)) < 0.02
    for _ in range(2):
        couple = _unit(rng.normal(size=3)) * 40.0
        q0, q1 = run(np.zeros(3), couple, p)
        turned = math.degrees(_angle_between(q0, q1))
        assert turned > 1.0
        drift = np.linalg.norm(_pivot_in_B(q1, c) - _pivot_in_B(q0, c))
        assert drift / turned < 0.1e-3, f"the pivot moved {drift * 1e3:.3f} mm over {turned:.2f} deg"
        assert _angle_deg(pose_error(q0, q1)[1], couple) < 10.0


def test_at_o1_the_closed_loop_is_the_papers_bit_for_bit(paper_calibration, monkeypatch):
    # The loop with the operator point and the pivot at o1 against the loop built from the systems as they
    # were before the two points existed (the intention, controller and operator given no point at all).
    import spft_drake.alignment.builder as builder_module
    from spft_drake.alignment.simulate import simulate

    overrides = (
        f"calibration: {{run: false, file: {paper_calibration}}}\n"
        "target_pose_offset: [0.003, -0.002, 0.0, 0.0, 0.0, 0.003]\n"
        "operator: {start_delay: 0.2, behaviour: {operator: {correction_fraction: 1.0}}}\n"
        "max_alignment_time: 4.0\nhold_after_aligned: 0.0\n"
        "operator_point: [0, 0, 0]\npivot: [0, 0, 0]\n"
    )
    scenario = load_alignment_scenario(overrides=overrides)
    at_o1 = simulate(scenario, output_dir=None, record=False, progress=None).logs

    def without(cls, *names):
        def make(*args, **kwargs):
            for name in names:
                kwargs.pop(name, None)
            return cls(*args, **kwargs)

        return make

    monkeypatch.setattr(
        builder_module,
        "IntentionRecognitionSystem",
        without(builder_module.IntentionRecognitionSystem, "operator_point"),
    )
    monkeypatch.setattr(builder_module, "AlignmentController", without(builder_module.AlignmentController, "pivot"))
    monkeypatch.setattr(
        builder_module,
        "SimulatedOperator",
        without(builder_module.SimulatedOperator, "operator_point_P", "pivot_P"),
    )
    before = simulate(scenario, output_dir=None, record=False, progress=None).logs
    for name in ("pose_true", "pose_setpoint", "intention", "wrench_estimated", "limb_forces_measured"):
        np.testing.assert_array_equal(at_o1[name][1], before[name][1], err_msg=name)
    moved = np.ptp(at_o1["pose_setpoint"][1], axis=0)
    assert moved[0] > 1e-3  # it pushed
