"""The four estimator systems wired by port name, fed the station contract's two outputs."""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from spft_drake.core.gravity import GravityModel
from spft_drake.core.intention import Motion
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.core.wrench import limb_forces_for_wrench
from spft_drake.systems.forward_kinematics import FK_STATUS_VALID, ForwardKinematicsSystem
from spft_drake.systems.gravity_compensation import GravityCompensationSystem
from spft_drake.systems.intention_recognition import INTENTION_DIRECTION, INTENTION_MOTION, IntentionRecognitionSystem
from spft_drake.systems.wrench_estimation import WrenchEstimationSystem


def test_chain_recovers_the_push_and_recognises_it(geometry):
    q = geometry.home_pose + np.array([0.01, -0.02, 0.005, 0.03, -0.02, 0.04])
    gravity = GravityModel(weight=1912.09, barycenter=np.array([0.01, -0.02, 0.15]))
    push = np.array([0.0, 80.0, 0.0, 2.0, -1.0, 0.5])
    forces = limb_forces_for_wrench(geometry, q, push + gravity.wrench(q))

    builder = DiagramBuilder()
    lengths_source = builder.AddSystem(ConstantVectorSource(inverse_kinematics(geometry, q)))
    forces_source = builder.AddSystem(ConstantVectorSource(forces))
    fk = builder.AddSystem(ForwardKinematicsSystem(geometry))
    we = builder.AddSystem(WrenchEstimationSystem(geometry))
    gc = builder.AddSystem(GravityCompensationSystem(gravity))
    ir = builder.AddSystem(IntentionRecognitionSystem())
    builder.Connect(lengths_source.get_output_port(), fk.GetInputPort("limb_lengths_measured"))
    builder.Connect(fk.GetOutputPort("X_BP"), we.GetInputPort("X_BP"))
    builder.Connect(forces_source.get_output_port(), we.GetInputPort("limb_forces_measured"))
    builder.Connect(we.GetOutputPort("raw_wrench"), gc.GetInputPort("raw_wrench"))
    builder.Connect(fk.GetOutputPort("X_BP"), gc.GetInputPort("X_BP"))
    builder.Connect(gc.GetOutputPort("external_wrench"), ir.GetInputPort("external_wrench"))
    diagram = builder.Build()

    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.0185)  # 19 samples: still debouncing
    root = simulator.get_context()
    ctx = {s: s.GetMyContextFromRoot(root) for s in (fk, gc, ir)}
    assert fk.GetOutputPort("fk_status").Eval(ctx[fk])[FK_STATUS_VALID] == 1.0
    np.testing.assert_allclose(fk.GetOutputPort("X_BP").Eval(ctx[fk]), q, atol=1e-8)
    np.testing.assert_allclose(gc.GetOutputPort("external_wrench").Eval(ctx[gc]), push, atol=1e-6)
    assert ir.GetOutputPort("intention").Eval(ctx[ir])[INTENTION_MOTION] == int(Motion.IDLE)
    simulator.AdvanceTo(0.0195)
    intention = ir.GetOutputPort("intention").Eval(ctx[ir])
    assert intention[INTENTION_MOTION] == int(Motion.TRANSLATE)
    np.testing.assert_allclose(intention[INTENTION_DIRECTION], [0.0, 1.0, 0.0], atol=1e-8)
