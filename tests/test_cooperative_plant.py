"""Two Stewart platforms carrying one component (issue 36): the plant's closed chain and its truth.

Checked against what does not come from the plant: the component's weight
(closed form), the symmetry of a mirrored placement, and the squeeze a base
placed off its nominal pose gives, against the legs' stiffness kp G G^T.
"""

import dataclasses

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from spft_drake.core.cooperative import grasp_matrix, internal_wrench, resultant
from spft_drake.core.geometry import load_platform
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.core.wrench import screw_matrix
from spft_drake.errors import SpftInputError
from spft_drake.multibody import sdf_model
from spft_drake.multibody.component import (
    add_component,
    attachment_wrenches,
    load_component,
    piece_gaps,
)
from spft_drake.multibody.model_data import load_multibody_data
from spft_drake.multibody.plant import (
    add_stewart_platform,
    closure_gaps,
    platform_pose,
    platform_transform,
    set_default_configuration,
)

GEOMETRY = load_platform()
DATA = load_multibody_data()
COMPONENT = load_component()
SPACING = 2.5


def _settled(base_errors=(None, None), misalignments=None, component=COMPONENT, seconds=0.4):
    """The two platforms holding their home lengths, the component on them, after ``seconds``: (plant, context,
    platforms, component model). Nominal bases at x = -/+ SPACING / 2; ``base_errors`` move the actual ones."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3, discrete_contact_approximation="sap"), builder)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -GEOMETRY.gravity])
    actual, nominal = [], []
    for k, x in enumerate((-SPACING / 2, SPACING / 2)):
        X_WB = RigidTransform([x, 0.0, 0.0])
        error = base_errors[k]
        X_actual = X_WB if error is None else X_WB @ platform_transform(error)
        model = add_stewart_platform(
            plant, GEOMETRY, platform_sdf=sdf_model.platform_sdf(GEOMETRY, DATA), name=f"p{k + 1}", X_WB=X_actual
        )
        actual.append(model)
        nominal.append(dataclasses.replace(model, X_WB=X_WB))
    # The component's bottom face 0.3 m above each platform's frame at home, level.
    X_WC = RigidTransform([0.0, 0.0, GEOMETRY.home_pose[2] + 0.3])
    component_model = add_component(plant, nominal, component, X_WC, misalignments=misalignments)
    plant.Finalize()
    for model in actual:
        set_default_configuration(plant, model, GEOMETRY.home_pose)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    lengths = inverse_kinematics(GEOMETRY, GEOMETRY.home_pose)
    for model in actual:
        plant.get_desired_state_input_port(model.instance).FixValue(
            plant_context, np.concatenate([lengths, np.zeros(6)])
        )
    Simulator(diagram, context).AdvanceTo(seconds)
    return plant, plant_context, actual, component_model


def _in_world(plant, plant_context, platforms, component_model):
    """(wrenches (2, 6) [f; m] in W at the attachment points, the points (2, 3)) from ``attachment_wrenches``."""
    wrenches = attachment_wrenches(plant, plant_context, component_model)
    out, points = [], []
    for k, model in enumerate(platforms):
        X_WP = model.platform.EvalPoseInWorld(plant_context)
        R = X_WP.rotation().matrix()
        p = X_WP.multiply(component_model.attachment_frames[k].translation())
        f, m_o1 = R @ wrenches[k, :3], R @ wrenches[k, 3:]
        out.append(np.concatenate([f, m_o1 - np.cross(p - X_WP.translation(), f)]))
        points.append(p)
    return np.array(out), np.array(points)


def _barycenter(plant_context, component_model):
    X_WC = component_model.pieces[0].EvalPoseInWorld(plant_context)
    return X_WC.multiply(np.asarray(component_model.data.barycenter, dtype=float))


def test_a_mirrored_placement_shares_the_weight_equally_and_strains_nothing():
    plant, context, platforms, component_model = _settled()
    weight = COMPONENT.mass * GEOMETRY.gravity
    wrenches = attachment_wrenches(plant, context, component_model)
    # Each platform carries half the component, straight down, at its attachment above o1.
    np.testing.assert_allclose(wrenches[:, 2], [-weight / 2, -weight / 2], rtol=1e-5)
    in_world, points = _in_world(plant, context, platforms, component_model)
    assert np.abs(internal_wrench(in_world, points)).max() < 1e-4 * weight
    # The platforms stand at home (less the legs' sag under the load), the loops closed.
    for model in platforms:
        assert np.abs(platform_pose(plant, context, model) - GEOMETRY.home_pose).max() < 1e-4
        assert closure_gaps(plant, context, model).max() < 1e-6
    assert piece_gaps(context, component_model).max() < 1e-9


@pytest.mark.parametrize("seed", [0, 1])
def test_the_platforms_carry_the_component_whatever_the_placement_errors(seed):
    rng = np.random.default_rng(seed)
    # Bases placed up to 1 mm and 0.05 deg off, fixtures mounted up to 0.5 mm and 0.02 deg off.
    scale = np.array([1e-3] * 3 + [np.radians(0.05)] * 3)
    errors = [rng.uniform(-1, 1, 6) * scale for _ in range(2)]
    misalignments = [rng.uniform(-1, 1, 6) * scale * [0.5, 0.5, 0.5, 0.4, 0.4, 0.4] for _ in range(2)]
    plant, context, platforms, component_model = _settled(errors, misalignments)
    in_world, points = _in_world(plant, context, platforms, component_model)
    weight = COMPONENT.mass * GEOMETRY.gravity
    total = resultant(in_world, points, _barycenter(context, component_model))
    # What the platforms carry between them is the component's weight at its barycentre, whatever they squeeze.
    np.testing.assert_allclose(total[:3], [0.0, 0.0, -weight], atol=1e-6 * weight)
    assert np.abs(total[3:]).max() < 1e-6 * weight * SPACING
    assert np.abs(internal_wrench(in_world, points)).max() > 10.0  # the errors do strain it


def test_a_base_placed_off_squeezes_the_component_as_the_legs_stiffness_says():
    delta = 0.8e-3  # the second base 0.8 mm further out along the component
    plant, context, platforms, component_model = _settled((None, [delta, 0, 0, 0, 0, 0]))
    in_world, points = _in_world(plant, context, platforms, component_model)
    internal = internal_wrench(in_world, points)
    # Each platform is pulled delta / 2 towards the other: the legs' stiffness at o1 is kp G G^T.
    G = screw_matrix(GEOMETRY, GEOMETRY.home_pose)
    expected = DATA.leg.kp * G @ G.T @ np.array([delta / 2, 0, 0, 0, 0, 0])
    wrenches = attachment_wrenches(plant, context, component_model)
    np.testing.assert_allclose(wrenches[0, 0], expected[0], rtol=0.01)
    np.testing.assert_allclose(wrenches[1, 0], -expected[0], rtol=0.01)
    np.testing.assert_allclose(wrenches[0, 4], expected[4], rtol=0.01)
    np.testing.assert_allclose(internal[0, 0], expected[0], rtol=0.01)
    np.testing.assert_allclose(internal[:, :3].sum(axis=0), 0.0, atol=1e-6 * abs(expected[0]))


def test_the_internal_wrench_is_what_the_resultant_leaves_out():
    rng = np.random.default_rng(3)
    points = rng.uniform(-2, 2, (3, 3))
    G = grasp_matrix(points)
    carried = (np.linalg.pinv(G) @ rng.normal(size=6) * 100).reshape(3, 6)
    assert np.abs(internal_wrench(carried, points)).max() < 1e-9
    squeeze = ((np.eye(18) - np.linalg.pinv(G) @ G) @ rng.normal(size=18) * 100).reshape(3, 6)
    np.testing.assert_allclose(internal_wrench(carried + squeeze, points), squeeze, atol=1e-9)
    # Moving the point the resultant is taken at: M_o' = M_o + (o - o') x F.
    o, o2 = rng.normal(size=3), rng.normal(size=3)
    w, w2 = resultant(carried, points, o), resultant(carried, points, o2)
    np.testing.assert_allclose(w2[3:], w[3:] + np.cross(o - o2, w[:3]), atol=1e-9)
    np.testing.assert_allclose(w2[:3], w[:3], atol=1e-12)


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("mass: -3.0\n", "mass"),
        ("attachments:\n  - [0.0, 0.0, 0.0]\n", "attachments"),
        ("attachments:\n  - [0.0, 0.0, 0.0]\n  - [1.0, 0.0]\n", "attachments[1]"),
        ("attachments:\n  - [0.0, 0.0, 0.0]\n  - [0.0, 0.0, 0.0001]\n", "attachments"),
        ("size: [1.0, 0.0, 1.0]\n", "size"),
    ],
)
def test_a_bad_component_file_names_the_field(tmp_path, text, field):
    path = tmp_path / "component.yaml"
    path.write_text(text)
    with pytest.raises(SpftInputError) as raised:
        load_component(path)
    assert raised.value.field == field and raised.value.path == str(path)
