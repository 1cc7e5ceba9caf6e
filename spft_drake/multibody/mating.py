"""The mating fixture of a docking: locating pins on the component, chamfered bushings beside it.

Data in ``models/mating_fixture.yaml``, read into ``MatingFixture``. The
shapes are primitives (Drake has no hole): each pin a ``Capsule``, each bore
``segments`` boxes whose inner faces are tangent to a circle of radius
``pin_radius + radial_clearance`` around the bushing's axis, each chamfer as
many boxes tilted 45 degrees, from ``chamfer`` wider at the entry down to the
bore. ``pin_shapes`` and ``bushing_shapes`` give them as plain poses and sizes
(a test checks the faces against the closed form); ``add_mating_fixture``
registers them in a plant, with point contact between pins and bushings only.
"""

import dataclasses
import math
from pathlib import Path

import numpy as np
from pydrake.geometry import AddContactMaterial, Box, Capsule, ProximityProperties
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import CoulombFriction
from pydrake.systems.framework import LeafSystem

from spft_drake import MODELS_DIR
from spft_drake.core.kinematics import rotation_matrix
from spft_drake.errors import SpftInputError
from spft_drake.schema import integer, load_typed_file, number, raise_first_problem, vector

#: The default mating fixture.
MATING_FIXTURE = MODELS_DIR / "mating_fixture.yaml"


@dataclasses.dataclass
class ContactParameters:
    """Point contact of the pins on the bushings (Drake's proximity properties)."""

    point_stiffness: float = number(1.0e7, gt=0.0, le=1e12, unit="N/m")
    hunt_crossley_dissipation: float = number(5.0, ge=0.0, le=1e4, unit="s/m")
    relaxation_time: float = number(0.002, gt=0.0, le=1.0, unit="s")
    friction: float = number(0.3, ge=0.0, le=2.0)


@dataclasses.dataclass
class MatingFixture:
    """Everything in ``models/mating_fixture.yaml`` (see the file for the meaning of each field)."""

    pin_radius: float = number(0.008, gt=0.0, le=0.1, unit="m")
    pin_length: float = number(0.04, gt=0.0, le=0.5, unit="m")
    pins: list[list[float]] = dataclasses.field(default_factory=lambda: [[0.52, -0.04, 0.45], [0.52, 0.20, 0.45]])
    insertion_axis: list[float] = vector([1.0, 0.0, 0.0], length=3, ge=-1.0, le=1.0)
    radial_clearance: float = number(7.5e-5, gt=0.0, le=0.01, unit="m")
    bushing_depth: float = number(0.03, gt=0.0, le=0.5, unit="m")
    chamfer: float = number(0.004, ge=0.0, le=0.05, unit="m")
    segments: int = integer(12, ge=6, le=64)
    wall_thickness: float = number(0.01, gt=0.0, le=0.1, unit="m")
    seated_pose_offset: list[float] = vector([0.02, 0.0, 0.0, 0.0, 0.0, 0.0], length=6, ge=-1.0, le=1.0)
    seat_depth: float = number(0.025, gt=0.0, le=0.5, unit="m")
    contact: ContactParameters = dataclasses.field(default_factory=ContactParameters)

    @property
    def axis(self) -> np.ndarray:
        """The insertion axis in P, unit length."""
        a = np.asarray(self.insertion_axis, dtype=float)
        return a / np.linalg.norm(a)

    @property
    def bore_radius(self) -> float:
        return self.pin_radius + self.radial_clearance

    def entry_points(self) -> np.ndarray:
        """Each bushing's entry centre (2, 3), in P at the seated pose."""
        return np.asarray(self.pins, dtype=float) + (self.pin_length - self.seat_depth) * self.axis

    def seated_pose(self, home) -> np.ndarray:
        return np.asarray(home, dtype=float) + np.asarray(self.seated_pose_offset, dtype=float)

    def insertion_depth(self, pose, home) -> float:
        """How far the pins are past the bushing entries at ``pose`` (m, along the axis; negative before)."""
        q, seat = np.asarray(pose, dtype=float), self.seated_pose(home)
        R_seat = rotation_matrix(seat[3:])
        tip = q[:3] + rotation_matrix(q[3:]) @ (np.asarray(self.pins[0], dtype=float) + self.pin_length * self.axis)
        entry = seat[:3] + R_seat @ self.entry_points()[0]
        return float((tip - entry) @ (R_seat @ self.axis))


def load_mating_fixture(path: Path | str = MATING_FIXTURE) -> MatingFixture:
    """Read and check a mating fixture file.

    Raises:
        SpftInputError: naming the file and field (a value out of range, pins that are not 3-vectors,
            a seat deeper than the pins reach, a chamfer as deep as the bore).
    """
    fixture = load_typed_file(MatingFixture, path, MatingFixture(), "mating fixture")
    raise_first_problem(fixture, path=path)
    if not fixture.pins or any(len(p) != 3 or not all(map(math.isfinite, p)) for p in fixture.pins):
        raise SpftInputError("each pin is a root [x, y, z] in P, m (at least one)", path=path, field="pins")
    if not np.linalg.norm(fixture.insertion_axis) > 0.5:
        raise SpftInputError("the insertion axis must be a unit vector in P", path=path, field="insertion_axis")
    if not fixture.seat_depth < fixture.pin_length - fixture.pin_radius:
        raise SpftInputError(
            f"{fixture.seat_depth!r} m: the pins reach at most pin_length - pin_radius"
            f" ({fixture.pin_length - fixture.pin_radius!r} m) past the entry",
            path=path,
            field="seat_depth",
        )
    if not fixture.chamfer < fixture.bushing_depth:
        raise SpftInputError(
            f"{fixture.chamfer!r} m: the chamfer must be shallower than the bore ({fixture.bushing_depth!r} m)",
            path=path,
            field="chamfer",
        )
    return fixture


def _frame(axis) -> np.ndarray:
    """A rotation whose x axis is ``axis`` (columns: axis, and two directions across it)."""
    a = np.asarray(axis, dtype=float)
    helper = np.array([0.0, 0.0, 1.0]) if abs(a[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(helper, a)
    u /= np.linalg.norm(u)
    return np.column_stack([a, u, np.cross(a, u)])


def pin_shapes(fixture: MatingFixture) -> list[tuple[np.ndarray, np.ndarray, float, float]]:
    """Each pin as (R_PG, p_PG, radius, length): a capsule whose z axis is the insertion axis, in P."""
    F = _frame(fixture.axis)
    R = np.column_stack([F[:, 1], F[:, 2], F[:, 0]])  # the capsule's z along the axis
    shapes = []
    for root in np.asarray(fixture.pins, dtype=float):
        # A capsule of length L between its caps' centres: total reach L + 2 r, root to tip.
        centre = root + 0.5 * fixture.pin_length * fixture.axis
        shapes.append((R, centre, fixture.pin_radius, fixture.pin_length - 2.0 * fixture.pin_radius))
    return shapes


def bushing_shapes(fixture: MatingFixture) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Each bore and chamfer box as (R, p, size), in P at the seated pose.

    A box's x axis runs along its face (the bore axis, or the chamfer's
    slope), its y axis is the face's outward normal (away from the axis), z
    tangential. Its inner face is at ``bore_radius`` from the axis (bore) or
    goes from ``bore_radius + chamfer`` at the entry to ``bore_radius`` one
    ``chamfer`` in (45 degrees).
    """
    F = _frame(fixture.axis)
    n, t, r = fixture.segments, fixture.wall_thickness, fixture.bore_radius
    c, depth = fixture.chamfer, fixture.bushing_depth
    shapes = []
    for entry in fixture.entry_points():
        for k in range(n):
            theta = 2.0 * math.pi * k / n
            radial = math.cos(theta) * F[:, 1] + math.sin(theta) * F[:, 2]
            tangential = np.cross(F[:, 0], radial)
            # The polygon's faces close: each is as wide as its outer edge needs.
            width = 2.0 * (r + c + t) * math.tan(math.pi / n)
            R_bore = np.column_stack([F[:, 0], radial, tangential])
            bore_length = depth - c
            centre = entry + (c + 0.5 * bore_length) * F[:, 0] + (r + 0.5 * t) * radial
            shapes.append((R_bore, centre, np.array([bore_length, t, width])))
            if c > 0:
                slope = (F[:, 0] - radial) / math.sqrt(2.0)  # along the face, into the bore
                normal = (F[:, 0] + radial) / math.sqrt(2.0)  # outward, into the wall
                mid = entry + 0.5 * c * F[:, 0] + (r + 0.5 * c) * radial
                R_chamfer = np.column_stack([slope, normal, tangential])
                shapes.append((R_chamfer, mid + 0.5 * t * normal, np.array([c * math.sqrt(2.0), t, width])))
    return shapes


def add_mating_fixture(plant, platform_body, fixture: MatingFixture, X_WP_seated) -> None:
    """Register the pins on ``platform_body`` and the bushings on the world, with point contact (before Finalize)."""
    contact = fixture.contact
    # One set of properties for every pin and bushing (the plant copies it per geometry).
    proximity = ProximityProperties()
    AddContactMaterial(
        dissipation=contact.hunt_crossley_dissipation,
        point_stiffness=contact.point_stiffness,
        friction=CoulombFriction(contact.friction, contact.friction),
        properties=proximity,
    )
    proximity.AddProperty("material", "relaxation_time", contact.relaxation_time)
    for k, (R, p, radius, length) in enumerate(pin_shapes(fixture)):
        X = RigidTransform(RotationMatrix(R), p)
        plant.RegisterCollisionGeometry(platform_body, X, Capsule(radius, length), f"pin_{k}", proximity)
        plant.RegisterVisualGeometry(platform_body, X, Capsule(radius, length), f"pin_{k}", [0.75, 0.75, 0.78, 1.0])
    for k, (R, p, size) in enumerate(bushing_shapes(fixture)):
        X = X_WP_seated.multiply(RigidTransform(RotationMatrix(R), p))
        world = plant.world_body()
        plant.RegisterCollisionGeometry(world, X, Box(*size), f"bushing_{k}", proximity)
        plant.RegisterVisualGeometry(world, X, Box(*size), f"bushing_{k}", [0.35, 0.4, 0.5, 0.7])


def contact_wrench_on(body_index, contact_results, platform_pose) -> np.ndarray:
    """The contact wrench on one body, [F; M] at o1 (the pose's origin), expressed in P (the ``G f`` convention)."""
    q = np.asarray(platform_pose, dtype=float)
    R = rotation_matrix(q[3:])
    F, M = np.zeros(3), np.zeros(3)
    for k in range(contact_results.num_point_pair_contacts()):
        info = contact_results.point_pair_contact_info(k)
        # contact_force() is the force on body B, expressed in W, at the contact point.
        if info.bodyB_index() == body_index:
            f = np.asarray(info.contact_force())
        elif info.bodyA_index() == body_index:
            f = -np.asarray(info.contact_force())
        else:
            continue
        F += f
        M += np.cross(np.asarray(info.contact_point()) - q[:3], f)
    return np.concatenate([R.T @ F, R.T @ M])


class ContactWrenchReadout(LeafSystem):
    """SIMULATION ONLY: the pins' contact wrench on the platform, from the plant's contact results.

    .. pydrake_system::

        name: contact_wrench_readout
        input_ports:
        - contact_results
        - platform_pose
        output_ports:
        - contact_wrench_true

    ``contact_wrench_true`` (6) is ``contact_wrench_on`` the platform body:
    [F; M] at o1, in P. Computed when read; no events.
    """

    def __init__(self, plant, platform_body):
        super().__init__()
        self._body_index = platform_body.index()
        results = plant.get_contact_results_output_port().Allocate()
        self._results_port = self.DeclareAbstractInputPort("contact_results", results)
        self._pose_port = self.DeclareVectorInputPort("platform_pose", 6)
        self.DeclareVectorOutputPort("contact_wrench_true", 6, self._CalcContactWrench)
        self.set_name("contact_wrench_readout")

    def _CalcContactWrench(self, context, output):
        results = self._results_port.Eval(context)
        pose = self._pose_port.Eval(context)
        output.SetFromVector(contact_wrench_on(self._body_index, results, pose))


def add_contact_wrench_readout(builder, plant, platform_body, platform_pose_port):
    """Add a ``ContactWrenchReadout`` wired to the plant and the platform pose; its output port."""
    readout = builder.AddSystem(ContactWrenchReadout(plant, platform_body))
    builder.Connect(plant.get_contact_results_output_port(), readout.GetInputPort("contact_results"))
    builder.Connect(platform_pose_port, readout.GetInputPort("platform_pose"))
    return readout.GetOutputPort("contact_wrench_true")
