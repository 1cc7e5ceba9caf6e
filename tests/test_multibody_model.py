"""The SDFormat model and the closed-loop plant (issue 3: the plant)."""

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from spft_drake import MODELS_DIR
from spft_drake.core.geometry import load_platform
from spft_drake.core.kinematics import forward_kinematics, inverse_kinematics
from spft_drake.multibody import sdf_model
from spft_drake.multibody.leg_statics import actuator_force_from_tip, gravity_wrench, static_tip_forces
from spft_drake.multibody.model_data import load_multibody_data
from spft_drake.multibody.plant import (
    add_stewart_platform,
    closure_gaps,
    platform_pose,
    set_configuration,
    set_default_configuration,
)

SAP_1MS = MultibodyPlantConfig(time_step=1e-3, discrete_contact_approximation="sap")


def test_committed_models_match_the_generator():
    # Nobody edits models/*.sdf or the YAML data without regenerating.
    files = sdf_model.generated_files(load_platform(), load_multibody_data())
    for name, text in files.items():
        committed = (MODELS_DIR / name).read_text()
        assert committed == text, f"models/{name} is stale: run python -m spft_drake.multibody.sdf_model"


def _build(fixtures=False):
    geometry = load_platform()
    data = load_multibody_data()
    attachments = (sdf_model.fixtures_sdf(geometry, data),) if fixtures else ()
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(SAP_1MS, builder)
    model = add_stewart_platform(
        plant, geometry, platform_sdf=sdf_model.platform_sdf(geometry, data), attachments=attachments
    )
    plant.Finalize()
    set_default_configuration(plant, model, geometry.home_pose)
    diagram = builder.Build()
    return geometry, diagram, plant, model


@pytest.fixture(scope="module")
def bare():
    return _build()


@pytest.fixture(scope="module")
def with_fixtures():
    return _build(fixtures=True)


def test_model_structure(bare):
    geometry, _, plant, model = bare
    assert plant.time_step() == 1e-3 and plant.num_constraints() == 6
    # 6 platform + 6 x (2 universal + 1 prismatic) coordinates, 18 ball constraints: 6 dof.
    assert plant.num_velocities() == 24 and plant.num_actuators() == 6
    for j in model.prismatic_joints:
        assert j.position_lower_limits()[0] == geometry.stroke.min_length
        assert j.position_upper_limits()[0] == geometry.stroke.max_length
    assert [plant.get_joint_actuator(a).joint().name() for a in plant.GetJointActuatorIndices(model.instance)] == [
        j.name() for j in model.prismatic_joints
    ]
    data = load_multibody_data()
    for a in plant.GetJointActuatorIndices(model.instance):
        actuator = plant.get_joint_actuator(a)
        assert actuator.effort_limit() == data.leg.effort_limit
        assert actuator.get_controller_gains().p == data.leg.kp
        assert actuator.get_controller_gains().d == data.leg.kd
    for c, r in zip(model.cylinders, model.rods, strict=True):
        assert c.default_mass() == geometry.legs.cylinder_mass and r.default_mass() == geometry.legs.rod_mass


def test_moving_rigid_system_weighs_what_the_paper_says(bare, with_fixtures):
    # Paper 4.2: 773.16 N without the assembly fixtures, 1912.09 N with them.
    for (geometry, _, plant, model), expected in ((bare, 773.16), (with_fixtures, 1912.09)):
        context = plant.CreateDefaultContext()
        bodies = [model.platform] + [plant.get_body(b) for i in model.attachments for b in plant.GetBodyIndices(i)]
        mass = sum(b.default_mass() for b in bodies)
        assert mass * geometry.gravity == pytest.approx(expected, abs=0.005)
        # Drake's barycenter of the rigid system (in P at home) against the YAML's.
        X_WP = model.platform.EvalPoseInWorld(context)
        p_WC = sum(
            b.default_mass() * (b.EvalPoseInWorld(context) @ b.CalcCenterOfMassInBodyFrame(context)) for b in bodies
        )
        parts = [geometry.platform] + ([geometry.fixtures] if model.attachments else [])
        C = sum(part.mass * part.barycenter for part in parts) / sum(part.mass for part in parts)
        np.testing.assert_allclose(X_WP.inverse() @ (p_WC / mass), C, atol=1e-12)


def test_assembly_at_any_pose_closes_the_loops(bare, rng):
    geometry, _, plant, model = bare
    context = plant.CreateDefaultContext()
    for q in geometry.sample_workspace(20, rng):
        set_configuration(plant, context, model, q)
        assert np.max(closure_gaps(plant, context, model)) < 1e-9
        np.testing.assert_allclose(platform_pose(plant, context, model), q, atol=1e-12)
        lengths = [j.get_translation(context) for j in model.prismatic_joints]
        np.testing.assert_allclose(lengths, inverse_kinematics(geometry, q), atol=1e-12)


HOLD_POSES = [
    [0, 0, 0, 0, 0, 0],
    [0.05, 0.05, 0.05, np.radians(5), np.radians(5), np.radians(5)],
    [-0.05, 0.05, -0.05, np.radians(-5), np.radians(5), np.radians(-5)],
    [-0.04, -0.03, 0.02, np.radians(-5), np.radians(-2), np.radians(3)],
    [0.05, -0.05, -0.05, np.radians(5), np.radians(-5), np.radians(5)],
]


def _hold(setup, offset, seconds=0.25):
    geometry, diagram, plant, model = setup
    q = geometry.home_pose + np.asarray(offset)
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    set_configuration(plant, plant_context, model, q)
    l_cmd = inverse_kinematics(geometry, q)
    plant.get_desired_state_input_port(model.instance).FixValue(plant_context, np.concatenate([l_cmd, np.zeros(6)]))
    Simulator(diagram, context).AdvanceTo(seconds)
    return geometry, q, l_cmd, plant, plant_context, model


def _expected_sag_pose(geometry, q, l_cmd, mass, barycenter, kp):
    """Independent of Drake: statics (core G + leg weight) -> actuator force -> PD offset -> core FK."""
    f_tip = static_tip_forces(geometry, q, gravity_wrench(mass, barycenter, q, geometry.gravity))
    f_act = actuator_force_from_tip(geometry, q, f_tip)
    # PD at rest: u = kp (l_cmd - l) pushes the rod out; u = -f_act (tension positive).
    fk = forward_kinematics(geometry, l_cmd + f_act / kp, q)
    assert fk.residual < 1e-12
    return fk.pose


@pytest.mark.parametrize("offset", HOLD_POSES)
@pytest.mark.parametrize("setup_name", ["bare", "with_fixtures"])
def test_plant_holds_commanded_pose_within_pd_sag(setup_name, offset, request):
    setup = request.getfixturevalue(setup_name)
    geometry, q, l_cmd, plant, plant_context, model = _hold(setup, offset)
    gap = closure_gaps(plant, plant_context, model)
    assert np.max(gap) < 1e-6  # issue 3: closure gap under 1 um
    q_sim = platform_pose(plant, plant_context, model)
    mass = model.platform.default_mass() + sum(plant.CalcTotalMass(plant_context, [i]) for i in model.attachments)
    p, f = geometry.platform, geometry.fixtures
    C = p.barycenter if not model.attachments else (p.mass * p.barycenter + f.mass * f.barycenter) / (p.mass + f.mass)
    kp = load_multibody_data().leg.kp
    q_expected = _expected_sag_pose(geometry, q, l_cmd, mass, C, kp)
    sag = q_expected - q
    # The sag is real (tens of um) and the plant reproduces it to well under a micrometre.
    assert 1e-6 < np.max(np.abs(sag[:3])) < 1e-4
    np.testing.assert_allclose(q_sim[:3], q_expected[:3], atol=1.5e-7)
    np.testing.assert_allclose(q_sim[3:], q_expected[3:], atol=1e-7)
    assert np.linalg.norm(plant.GetVelocities(plant_context)) < 1e-5
