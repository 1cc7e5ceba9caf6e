"""Wrench arrows in Meshcat, and saving a Meshcat recording as one HTML file.

Meshcat in Drake 1.51 has no arrow object: an arrow is a unit ``Cylinder``
shaft scaled to length plus a ``MeshcatCone`` head (docs/drake.md, section Meshcat).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydrake.geometry import Cylinder, Meshcat, MeshcatCone, Rgba
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder, LeafSystem, OutputPort

from spft_drake.core.kinematics import rotation_matrix


def arrow_placement(wrench, platform_pose, newtons_per_meter: float, *, min_force: float = 1e-3):
    """Where the arrow of a wrench [F; M] (at o1, in P) goes, in B.

    Returns:
        (tail_W, direction_W, length): the tip ``tail + length * direction`` is
        the point of the line of action nearest o1; None when |F| < min_force.
    """
    W = np.asarray(wrench, dtype=float)
    q = np.asarray(platform_pose, dtype=float)
    F, M = W[:3], W[3:]
    magnitude = float(np.linalg.norm(F))
    if magnitude < min_force:
        return None
    R = rotation_matrix(q[3:])
    tip_W = q[:3] + R @ (np.cross(F, M) / magnitude**2)
    direction_W = R @ F / magnitude
    length = magnitude / newtons_per_meter
    return tip_W - length * direction_W, direction_W, length


class WrenchArrowVisualizer(LeafSystem):
    """Draws a wrench on the platform as a force arrow in Meshcat.

    The input is a wrench [F; M] at o1 expressed in P (the convention of
    ``G f``, of the station's ``external_wrench_true`` and of any estimate).
    The arrow lies on the wrench's line of action, its tip at the point of
    that line nearest o1 (``r = F x M / |F|^2``, in P), its length
    ``|F| / newtons_per_meter``; it is hidden below ``min_force``. Drawing only
    (publish events); every call passes the simulation time, so a Meshcat
    recording (``meshcat.StartRecording()``) captures it.

    .. pydrake_system::

        name: wrench_arrow_<name>
        input_ports:
        - wrench
        - platform_pose
    """

    def __init__(
        self,
        meshcat: Meshcat,
        name: str,
        *,
        rgba=(0.9, 0.1, 0.1, 1.0),
        newtons_per_meter: float = 500.0,
        publish_period: float = 1.0 / 32.0,
        min_force: float = 1e-3,
        radius: float = 0.008,
    ):
        super().__init__()
        self.set_name(f"wrench_arrow_{name}")
        self._meshcat = meshcat
        self._path = f"/wrenches/{name}"
        self._rgba = Rgba(*rgba)
        self._scale = newtons_per_meter
        self._min_force = min_force
        self._radius = radius
        self._wrench_port = self.DeclareVectorInputPort("wrench", 6)
        self._pose_port = self.DeclareVectorInputPort("platform_pose", 6)
        self.DeclareInitializationPublishEvent(self._Setup)
        self.DeclarePeriodicPublishEvent(publish_period, 0.0, self._Draw)
        self.DeclareForcedPublishEvent(self._Draw)

    @property
    def path(self) -> str:
        return self._path

    def _Setup(self, context):
        r = self._radius
        self._meshcat.SetObject(f"{self._path}/shaft/geometry", Cylinder(r, 1.0), self._rgba)
        self._meshcat.SetTransform(f"{self._path}/shaft/geometry", RigidTransform([0.0, 0.0, 0.5]))
        # The cone's apex is its origin and it opens along +z: turn it over so the apex is the arrow's tip.
        self._meshcat.SetObject(f"{self._path}/head/geometry", MeshcatCone(6 * r, 2.5 * r, 2.5 * r), self._rgba)
        self._meshcat.SetTransform(f"{self._path}/head/geometry", RigidTransform(RotationMatrix.MakeXRotation(np.pi)))
        self._Draw(context)

    def _Draw(self, context):
        t = context.get_time()
        W = self._wrench_port.Eval(context)
        q = self._pose_port.Eval(context)
        placement = arrow_placement(W, q, self._scale, min_force=self._min_force)
        self._meshcat.SetProperty(self._path, "visible", placement is not None, t)
        if placement is None:
            return
        tail_W, direction_W, length = placement
        R_WA = RotationMatrix.MakeFromOneVector(direction_W, 2)
        self._meshcat.SetTransform(self._path, RigidTransform(R_WA, tail_W), t)
        self._meshcat.SetProperty(f"{self._path}/shaft", "scale", [1.0, 1.0, length], t)
        self._meshcat.SetTransform(f"{self._path}/head", RigidTransform([0.0, 0.0, length]), t)


def add_wrench_arrow(
    builder: DiagramBuilder,
    meshcat: Meshcat,
    wrench_port: OutputPort,
    pose_port: OutputPort,
    *,
    name: str,
    **kwargs,
) -> WrenchArrowVisualizer:
    """Add a ``WrenchArrowVisualizer`` and connect it (kwargs go to its constructor)."""
    arrow = builder.AddSystem(WrenchArrowVisualizer(meshcat, name, **kwargs))
    builder.Connect(wrench_port, arrow.GetInputPort("wrench"))
    builder.Connect(pose_port, arrow.GetInputPort("platform_pose"))
    return arrow


def write_recording_html(meshcat: Meshcat, path: Path | str) -> Path:
    """Stop and publish the current recording, then save Meshcat as one self-contained HTML file.

    The file embeds the scene, the geometry and the animation and opens offline.
    """
    meshcat.StopRecording()
    meshcat.PublishRecording()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(meshcat.StaticHtml())
    return path
