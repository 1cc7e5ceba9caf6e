"""One rigid component carried by several Stewart platforms: its data file, its bodies in the plant, its truth.

The component closes a kinematic loop through the platforms, which a
multibody tree cannot hold. It is modelled as one body per platform, each
with the whole component's barycentre and 1/N of its mass and rotational
inertia, and all framed at the component's frame C: piece k hangs from
platform k by a weld joint at its attachment, and weld constraints (SAP,
as the legs' ball constraints) hold every piece to piece 0. Together the
pieces are exactly the component's spatial inertia; each weld joint's
reaction force is then what platform k carries of it (the truth of the
wrench the component loads that platform with), and the constraints carry
what goes from one attachment to another through the component.

Frames: W the plant's world; B_k, P_k platform k's base and platform frames
(``StewartModel.X_WB``); C the component's (``ComponentData``). The
attachment frame F_k on platform k is where C's attachment point c_k sits
on P_k when every platform is at its home pose and the component at its
nominal pose X_WC; a fixture's mounting error turns and shifts it
(``misalignments``), a base placed off its nominal pose moves B_k.
"""

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Box
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce, MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, SpatialInertia, UnitInertia, WeldJoint
from pydrake.systems.framework import LeafSystem

from spft_drake import MODELS_DIR
from spft_drake.core import cooperative
from spft_drake.core.cooperative import internal_wrench
from spft_drake.core.kinematics import cross
from spft_drake.errors import SpftInputError
from spft_drake.multibody.plant import StewartModel, pose_from_transform
from spft_drake.schema import load_typed_file, number, raise_first_problem, vector

#: The long component shipped with the project (two attachments, 2.5 m apart).
LONG_COMPONENT = MODELS_DIR / "long_component.yaml"


@dataclass
class ComponentData:
    """A rigid component (``models/long_component.yaml``): kg and m, points in its frame C.

    Attributes:
        mass: Its mass.
        size: The solid box its inertia (and its picture) is taken from.
        barycenter: Its barycentre in C.
        attachments: Where each platform holds it, in C, in the platforms' order (two or more).
        reference_point: The point whose alignment is judged, in C.
    """

    mass: float = number(400.0, gt=0.0, le=1e5, unit="kg")
    size: list[float] = vector([3.0, 0.6, 0.4], length=3, gt=0.0, le=100.0, unit="m")
    barycenter: list[float] = vector([0.0, 0.0, 0.2], length=3, ge=-50.0, le=50.0, unit="m")
    attachments: list[list[float]] = dataclasses.field(default_factory=lambda: [[-1.25, 0.0, 0.0], [1.25, 0.0, 0.0]])
    reference_point: list[float] = vector([1.5, 0.0, 0.2], length=3, ge=-50.0, le=50.0, unit="m")
    source: str = ""

    def validate(self, path=None) -> None:
        """The attachment points: two or more distinct finite 3-vectors (SpftInputError naming the field)."""
        points = self.attachments
        if len(points) < 2:
            raise SpftInputError(
                f"a shared component needs two or more attachments, got {len(points)}", path=path, field="attachments"
            )
        for i, p in enumerate(points):
            if len(p) != 3 or not all(np.isfinite(p)) or max(abs(v) for v in p) > 50.0:
                raise SpftInputError(
                    f"an attachment is a point [x, y, z] within 50 m of C, got {p!r}",
                    path=path,
                    field=f"attachments[{i}]",
                )
        spread = np.asarray(points, dtype=float)
        if min(np.linalg.norm(a - b) for i, a in enumerate(spread) for b in spread[i + 1 :]) < 1e-3:
            raise SpftInputError("two attachments less than 1 mm apart", path=path, field="attachments")


def load_component(path: Path | str = LONG_COMPONENT) -> ComponentData:
    """Load and check a component file; SpftInputError names the file and the field."""
    data = load_typed_file(ComponentData, path, ComponentData(), "component file")
    raise_first_problem(data, path=path)
    data.validate(path)
    data.source = str(path)
    return data


@dataclass(frozen=True)
class ComponentModel:
    """Handles into a plant holding the component (``add_component``).

    Attributes:
        data: The component.
        pieces: Its bodies, one per platform (piece k on platform k), each framed at C.
        joints: The weld joint of each piece to its platform (parent frame F_k, child frame c_k of the piece).
        attachment_frames: X_Pk_Fk, where each joint sits on its platform (P_k).
        platforms: The platforms it is attached to, in order.
    """

    data: ComponentData
    pieces: tuple
    joints: tuple
    attachment_frames: tuple
    platforms: tuple


def attachment_frames(
    platforms: list[StewartModel], component: ComponentData, X_WC: RigidTransform, misalignments=None
) -> list[RigidTransform]:
    """X_Pk_Fk: C's attachment point c_k as it sits on P_k with every platform at home and C at X_WC.

    ``core.cooperative.attachment_frames`` on the platforms' handles (``misalignments`` as there).
    """
    frames = cooperative.attachment_frames(
        [model.X_WB.GetAsMatrix4() for model in platforms],
        [model.geometry.home_pose for model in platforms],
        X_WC.GetAsMatrix4(),
        component.attachments,
        misalignments,
    )
    return [RigidTransform(X) for X in frames]


def add_component(
    plant: MultibodyPlant,
    platforms: list[StewartModel],
    component: ComponentData,
    X_WC: RigidTransform,
    *,
    misalignments=None,
    name: str = "component",
) -> ComponentModel:
    """Add the component to an unfinalized discrete SAP plant, held by ``platforms`` (see the module docstring).

    Args:
        platforms: One per attachment of ``component``, in order.
        X_WC: The component's nominal pose in W: where it sits with every platform at home.
        misalignments: See ``attachment_frames``.
    """
    if len(platforms) != len(component.attachments):
        raise ValueError(f"{len(platforms)} platforms for {len(component.attachments)} attachments")
    n = len(platforms)
    size = np.asarray(component.size, dtype=float)
    unit = UnitInertia.SolidBox(*size)
    instance = plant.AddModelInstance(name)
    pieces, joints = [], []
    frames = attachment_frames(platforms, component, X_WC, misalignments)
    barycenter = np.asarray(component.barycenter, dtype=float)
    inertia = SpatialInertia(component.mass / n, barycenter, unit.ShiftFromCenterOfMass(-barycenter))
    for k, (model, X_PF) in enumerate(zip(platforms, frames, strict=True)):
        piece = plant.AddRigidBody(f"piece_{k + 1}", instance, inertia)
        on_platform = plant.AddFrame(FixedOffsetFrame(f"fixture_{k + 1}", model.platform.body_frame(), X_PF))
        on_piece = plant.AddFrame(
            FixedOffsetFrame(f"attachment_point_{k + 1}", piece.body_frame(), RigidTransform(component.attachments[k]))
        )
        joints.append(plant.AddJoint(WeldJoint(f"attachment_{k + 1}", on_platform, on_piece, RigidTransform())))
        pieces.append(piece)
    for piece in pieces[1:]:
        plant.AddWeldConstraint(pieces[0], RigidTransform(), piece, RigidTransform())
    if plant.geometry_source_is_registered():
        # Its picture: the box of its inertia, about its barycentre (as the payloads are drawn).
        plant.RegisterVisualGeometry(
            pieces[0], RigidTransform(barycenter), Box(*size), f"{name}_visual", np.array([0.55, 0.6, 0.75, 0.9])
        )
    return ComponentModel(component, tuple(pieces), tuple(joints), tuple(frames), tuple(platforms))


def attachment_wrenches(plant: MultibodyPlant, plant_context, model: ComponentModel) -> np.ndarray:
    """(N, 6): [F; M] the component applies to each platform, at its o1, expressed in its P (truth).

    What platform k's legs carry of the component, as its sensor would see
    it with its own gravity model removed: the reaction of its weld joint,
    turned around (the joint's force is on the piece), moved from F_k to o1.
    """
    return _attachment_wrenches(plant.get_reaction_forces_output_port().Eval(plant_context), model)


def _attachment_wrenches(reactions, model: ComponentModel) -> np.ndarray:
    out = np.empty((len(model.joints), 6))
    for k, (joint, X_PF) in enumerate(zip(model.joints, model.attachment_frames, strict=True)):
        # On the piece, at the child frame Jc, expressed in Jc; for a weld joint Jc coincides with F_k.
        F = reactions[int(joint.index())]
        R_PF = X_PF.rotation().matrix()
        f_P = -(R_PF @ F.translational())
        m_P = -(R_PF @ F.rotational()) + cross(X_PF.translation(), f_P)
        out[k] = np.concatenate([f_P, m_P])
    return out


def piece_gaps(plant_context, model: ComponentModel) -> np.ndarray:
    """How far each piece's frame is from piece 0's (m): what the weld constraints leave open."""
    X0 = model.pieces[0].EvalPoseInWorld(plant_context)
    return np.array(
        [np.linalg.norm(p.EvalPoseInWorld(plant_context).translation() - X0.translation()) for p in model.pieces[1:]]
    )


#: Layout of the component's ``external_wrench`` input: force (N) and couple (N·m), both expressed in W, and the
#: point of application, in C (m): the operator's hand on the component.
COMPONENT_WRENCH_SIZE = 9


def attachment_points_in_world(model: ComponentModel, X_WPs) -> np.ndarray:
    """(N, 3): where each platform holds the component, in W, from the platforms' poses X_WP_k."""
    frames = model.attachment_frames
    return np.array([X_WP.multiply(X_PF.translation()) for X_WP, X_PF in zip(X_WPs, frames, strict=True)])


def wrenches_in_world(model: ComponentModel, X_WPs, wrenches) -> np.ndarray:
    """(N, 6): ``attachment_wrenches`` ([F; M] at o1_k in P_k) as [f; m] in W at each attachment point."""
    out = np.empty((len(X_WPs), 6))
    for k, (X_WP, X_PF) in enumerate(zip(X_WPs, model.attachment_frames, strict=True)):
        R = X_WP.rotation().matrix()
        f, m_o1 = R @ wrenches[k][:3], R @ wrenches[k][3:]
        out[k] = np.concatenate([f, m_o1 - cross(R @ X_PF.translation(), f)])
    return out


class ComponentIO(LeafSystem):
    """The operator's push on the component, and the component's truth, for a plant that holds it.

    .. pydrake_system::

        name: component_io
        input_ports:
        - external_wrench
        - body_poses
        - reaction_forces
        output_ports:
        - applied_spatial_forces
        - component_pose_true
        - attachment_wrenches_true
        - internal_wrench_true
        - external_wrench_true

    ``external_wrench`` (9): ``[F_W, M_W, p_C]``, a force and couple in W at
    the point p of C (unconnected: none); ``external_wrench_true`` (6) is it
    as [F; M] in W at the component's reference point. ``component_pose_true``
    (6): C in W as [x, y, z, alpha, beta, gamma]. ``attachment_wrenches_true``
    (6 N): per platform, what the component applies to it at its o1,
    expressed in its P (``attachment_wrenches``); ``internal_wrench_true``
    (6 N): per platform, its share of the internal wrench, [f; m] in W at its
    attachment point (``core.cooperative.internal_wrench``). Simulation only.
    """

    def __init__(self, plant: MultibodyPlant, model: ComponentModel):
        super().__init__()
        self.set_name("component_io")
        self._plant, self._model = plant, model
        self._n = len(model.joints)
        self._wrench_in = self.DeclareVectorInputPort("external_wrench", COMPONENT_WRENCH_SIZE)
        self._poses_in = self.DeclareAbstractInputPort("body_poses", plant.get_body_poses_output_port().Allocate())
        self._reactions_in = self.DeclareAbstractInputPort(
            "reaction_forces", plant.get_reaction_forces_output_port().Allocate()
        )
        self._body_index = model.pieces[0].index()
        self.DeclareAbstractOutputPort(
            "applied_spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._CalcAppliedForces,
            prerequisites_of_calc={self._wrench_in.ticket()},
        )
        self.DeclareVectorOutputPort("component_pose_true", 6, self._CalcPose)
        self.DeclareVectorOutputPort("attachment_wrenches_true", 6 * self._n, self._CalcAttachmentWrenches)
        self.DeclareVectorOutputPort("internal_wrench_true", 6 * self._n, self._CalcInternalWrench)
        self.DeclareVectorOutputPort("external_wrench_true", 6, self._CalcTrueWrench)

    def _wrench(self, context) -> np.ndarray:
        return self._wrench_in.Eval(context) if self._wrench_in.HasValue(context) else np.zeros(COMPONENT_WRENCH_SIZE)

    def _CalcAppliedForces(self, context, output):
        w = self._wrench(context)
        force = ExternallyAppliedSpatialForce()
        force.body_index = self._body_index
        force.p_BoBq_B = w[6:9]
        force.F_Bq_W = SpatialForce(w[3:6], w[0:3])
        output.set_value([force])

    def _X_WC(self, context) -> RigidTransform:
        return self._poses_in.Eval(context)[int(self._body_index)]

    def _CalcPose(self, context, output):
        output.SetFromVector(pose_from_transform(self._X_WC(context)))

    def _truth(self, context):
        poses = self._poses_in.Eval(context)
        X_WPs = [poses[int(p.platform.index())] for p in self._model.platforms]
        reactions = self._reactions_in.Eval(context)
        return X_WPs, _attachment_wrenches(reactions, self._model)

    def _CalcAttachmentWrenches(self, context, output):
        output.SetFromVector(_attachment_wrenches(self._reactions_in.Eval(context), self._model).ravel())

    def _CalcInternalWrench(self, context, output):
        X_WPs, wrenches = self._truth(context)
        points = attachment_points_in_world(self._model, X_WPs)
        output.SetFromVector(internal_wrench(wrenches_in_world(self._model, X_WPs, wrenches), points).ravel())

    def _CalcTrueWrench(self, context, output):
        w = self._wrench(context)
        R = self._X_WC(context).rotation().matrix()
        lever = R @ (w[6:9] - np.asarray(self._model.data.reference_point, dtype=float))
        output.SetFromVector(np.concatenate([w[0:3], w[3:6] + cross(lever, w[0:3])]))
