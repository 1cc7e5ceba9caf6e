"""Load the Stewart platform model into a MultibodyPlant and put it in a pose.

The plant must be discrete with SAP (``MultibodyPlantConfig(time_step=1e-3,
discrete_contact_approximation="sap")``): the ball constraints closing the legs
are ignored by a continuous plant and refused by TAMSI (docs/drake.md, section The plant).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from spft_drake import MODELS_DIR
from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.kinematics import leg_vectors, rotation_matrix
from spft_drake.multibody import sdf_model


@dataclass(frozen=True)
class StewartModel:
    """Handles into a plant holding the Stewart platform.

    Attributes:
        geometry: The geometry the model was generated from (as built).
        instance: The platform's model instance.
        platform: The moving platform body (frame P).
        cylinders, rods: Leg bodies, leg order.
        universal_joints, prismatic_joints: Leg joints, leg order.
        R_BC: Orientation of each cylinder frame at zero universal-joint angles, (6, 3, 3).
        attachments: Model instances welded to the platform (fixtures, payloads).
        X_WB: The base frame B in the plant's world (identity: the world is B, a one-platform plant).
    """

    geometry: PlatformGeometry
    instance: ModelInstanceIndex
    platform: object
    cylinders: tuple
    rods: tuple
    universal_joints: tuple
    prismatic_joints: tuple
    R_BC: np.ndarray
    attachments: tuple = ()
    X_WB: RigidTransform = dataclasses.field(default_factory=RigidTransform)


def make_parser(plant: MultibodyPlant, name: str = "") -> Parser:
    """A Parser that resolves ``package://spft_drake_models/`` (its models scoped by ``name``, if given)."""
    parser = Parser(plant, name)
    parser.package_map().Add(sdf_model.PACKAGE_NAME, str(MODELS_DIR))
    return parser


def add_stewart_platform(
    plant: MultibodyPlant,
    geometry: PlatformGeometry,
    *,
    platform_sdf: str,
    attachments: tuple[str, ...] = (),
    name: str = "",
    X_WB: RigidTransform | None = None,
) -> StewartModel:
    """Parse the platform (and welded attachments) into an unfinalized plant.

    Args:
        plant: A discrete SAP plant, not finalized.
        geometry: The geometry the SDFormat was generated from (the machine's as built).
        platform_sdf: SDFormat text of the platform (``sdf_model.platform_sdf``,
            or ``Machine.sdf_texts``).
        attachments: SDFormat texts of rigid bodies to weld to P (fixtures,
            payloads: ``sdf_model.fixtures_sdf``, ``sdf_model.payload_sdf``).
        name: A scope for the platform's model names (``name::stewart_platform``),
            for a plant that holds several; empty: none.
        X_WB: Where the base frame B stands in the world; None: the world is B.
    """
    parser = make_parser(plant, name)
    if X_WB is not None:
        platform_sdf = sdf_model.placed(platform_sdf, X_WB.translation(), X_WB.rotation().matrix())
    (instance,) = parser.AddModels(file_contents=platform_sdf, file_type="sdf")
    platform = plant.GetBodyByName(sdf_model.PLATFORM_BODY, instance)
    welded = []
    for text in attachments:
        (extra,) = parser.AddModels(file_contents=text, file_type="sdf")
        (body_index,) = plant.GetBodyIndices(extra)
        plant.WeldFrames(platform.body_frame(), plant.get_body(body_index).body_frame(), RigidTransform())
        welded.append(extra)
    model = find_stewart_model(plant, geometry, name=name, X_WB=X_WB)
    return dataclasses.replace(model, attachments=tuple(welded))


def leg_joint_positions(model: StewartModel, q) -> tuple[np.ndarray, np.ndarray]:
    """Universal-joint angles (6, 2) and limb lengths (6,) that put P at pose q.

    The universal joint gives X_FM = Rx(t0) Ry(t1), so the leg axis in the
    joint's parent frame is [sin t1, -sin t0 cos t1, cos t0 cos t1].
    """
    L, _, _ = leg_vectors(model.geometry, np.asarray(q, dtype=float))
    lengths = np.linalg.norm(L, axis=1)
    u = np.einsum("ikj,ik->ij", model.R_BC, L / lengths[:, None])  # R_BC^T u_B
    angles = np.column_stack([np.arctan2(-u[:, 1], u[:, 2]), np.arcsin(np.clip(u[:, 0], -1.0, 1.0))])
    return angles, lengths


def platform_transform(q) -> RigidTransform:
    """X_BP for a pose q = [x, y, z, alpha, beta, gamma]."""
    q = np.asarray(q, dtype=float)
    return RigidTransform(RotationMatrix(rotation_matrix(q[3:])), q[:3])


def set_default_configuration(plant: MultibodyPlant, model: StewartModel, q) -> None:
    """Make the plant's default state the assembled platform at pose q, at rest."""
    angles, lengths = leg_joint_positions(model, q)
    plant.SetDefaultFloatingBaseBodyPose(model.platform, model.X_WB @ platform_transform(q))
    for i in range(6):
        model.universal_joints[i].set_default_angles(angles[i])
        model.prismatic_joints[i].set_default_translation(lengths[i])


def set_configuration(plant: MultibodyPlant, plant_context, model: StewartModel, q) -> None:
    """Put the assembled platform at pose q (velocities untouched)."""
    angles, lengths = leg_joint_positions(model, q)
    plant.SetFloatingBaseBodyPoseInWorldFrame(plant_context, model.platform, model.X_WB @ platform_transform(q))
    for i in range(6):
        model.universal_joints[i].set_angles(plant_context, angles[i])
        model.prismatic_joints[i].set_translation(plant_context, lengths[i])


def closure_gaps(plant: MultibodyPlant, plant_context, model: StewartModel) -> np.ndarray:
    """Distance (m) between each rod tip and its platform joint centre A_i."""
    X_WP = model.platform.EvalPoseInWorld(plant_context)
    gaps = np.empty(6)
    for i in range(6):
        p_tip = model.rods[i].EvalPoseInWorld(plant_context).translation()
        gaps[i] = np.linalg.norm(p_tip - X_WP.multiply(model.geometry.A[i]))
    return gaps


def platform_pose(plant: MultibodyPlant, plant_context, model: StewartModel) -> np.ndarray:
    """The pose q = [x, y, z, alpha, beta, gamma] of P in B."""
    return pose_from_transform(model.X_WB.InvertAndCompose(model.platform.EvalPoseInWorld(plant_context)))


def pose_from_transform(X_BP: RigidTransform) -> np.ndarray:
    """q from X_BP, with R = Rz(alpha) Ry(beta) Rx(gamma)."""
    return pose_from_rotation(X_BP.rotation().matrix(), X_BP.translation())


def pose_from_rotation(R: np.ndarray, p) -> np.ndarray:
    alpha = np.arctan2(R[1, 0], R[0, 0])
    beta = -np.arcsin(np.clip(R[2, 0], -1.0, 1.0))
    gamma = np.arctan2(R[2, 1], R[2, 2])
    return np.array([p[0], p[1], p[2], alpha, beta, gamma])


def find_stewart_model(
    plant: MultibodyPlant, geometry: PlatformGeometry, *, name: str = "", X_WB: RigidTransform | None = None
) -> StewartModel:
    """The handles of a platform already in a plant, looked up by name (``add_stewart_platform``'s name, X_WB)."""
    instance = plant.GetModelInstanceByName(f"{name}::{sdf_model.MODEL_NAME}" if name else sdf_model.MODEL_NAME)
    return StewartModel(
        geometry=geometry,
        instance=instance,
        platform=plant.GetBodyByName(sdf_model.PLATFORM_BODY, instance),
        cylinders=tuple(plant.GetBodyByName(sdf_model.cylinder_body(i), instance) for i in range(6)),
        rods=tuple(plant.GetBodyByName(sdf_model.rod_body(i), instance) for i in range(6)),
        universal_joints=tuple(plant.GetJointByName(sdf_model.universal_joint(i), instance) for i in range(6)),
        prismatic_joints=tuple(plant.GetJointByName(sdf_model.prismatic_joint(i), instance) for i in range(6)),
        R_BC=sdf_model.leg_rotations(geometry),
        X_WB=RigidTransform() if X_WB is None else X_WB,
    )
