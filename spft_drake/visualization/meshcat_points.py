"""The operator point and the pivot in Meshcat, and a camera framed on the component.

Drawing only: nothing here feeds the estimator or the controller.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Meshcat, Rgba, Sphere
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder, LeafSystem, OutputPort

from spft_drake.core.kinematics import rotation_matrix

#: Where the markers are drawn in Meshcat.
MARKERS_PATH = "/operator_frame"
OPERATOR_POINT_RGBA = (0.95, 0.6, 0.1, 1.0)  # orange: where the push is judged
PIVOT_RGBA = (0.6, 0.2, 0.9, 1.0)  # violet: where the component turns


class OperatorFrameVisualizer(LeafSystem):
    """Draws the operator point and the pivot on the platform as two spheres in Meshcat.

    .. pydrake_system::

        name: operator_frame_markers
        input_ports:
        - platform_pose
        - pivot

    ``platform_pose`` (6) is a pose of P in B (the estimate, so that the
    hardware path draws it too); ``pivot`` (3, m, in P) is the controller's
    pivot in force. The operator point is fixed (a constructor argument).
    Every call passes the simulation time, so a Meshcat recording captures it.
    """

    def __init__(
        self,
        meshcat: Meshcat,
        operator_point,
        *,
        publish_period: float = 1.0 / 32.0,
        radius: float = 0.025,
    ):
        super().__init__()
        self.set_name("operator_frame_markers")
        self._meshcat = meshcat
        self._operator_point = np.asarray(operator_point, dtype=float)
        self._radius = radius
        self._pose_port = self.DeclareVectorInputPort("platform_pose", 6)
        self._pivot_port = self.DeclareVectorInputPort("pivot", 3)
        self.DeclareInitializationPublishEvent(self._Setup)
        self.DeclarePeriodicPublishEvent(publish_period, 0.0, self._Draw)
        self.DeclareForcedPublishEvent(self._Draw)

    def _Setup(self, context):
        meshcat, r = self._meshcat, self._radius
        meshcat.SetObject(f"{MARKERS_PATH}/operator_point", Sphere(r), Rgba(*OPERATOR_POINT_RGBA))
        # The pivot a little larger and see-through: where the two coincide, both show.
        meshcat.SetObject(f"{MARKERS_PATH}/pivot", Sphere(1.6 * r), Rgba(*PIVOT_RGBA[:3], 0.45))
        self._Draw(context)

    def _Draw(self, context):
        t = context.get_time()
        q = self._pose_port.Eval(context)
        R, p = rotation_matrix(q[3:]), q[:3]
        for name, point in (("operator_point", self._operator_point), ("pivot", self._pivot_port.Eval(context))):
            self._meshcat.SetTransform(f"{MARKERS_PATH}/{name}", RigidTransform(p + R @ point), t)


def add_operator_frame_markers(
    builder: DiagramBuilder,
    meshcat: Meshcat,
    pose_port: OutputPort,
    pivot_port: OutputPort,
    operator_point,
    **kwargs,
) -> OperatorFrameVisualizer:
    """Add an ``OperatorFrameVisualizer`` and connect it (kwargs go to its constructor)."""
    markers = builder.AddSystem(OperatorFrameVisualizer(meshcat, operator_point, **kwargs))
    builder.Connect(pose_port, markers.GetInputPort("platform_pose"))
    builder.Connect(pivot_port, markers.GetInputPort("pivot"))
    return markers


def frame_camera_on(meshcat: Meshcat, target_W, *, distance: float = 3.2) -> None:
    """Point the camera at ``target_W`` (in B), from ``distance`` away, in front, to the side and above."""
    target = np.asarray(target_W, dtype=float)
    direction = np.array([0.55, -0.7, 0.45])
    meshcat.SetCameraPose(target + distance * direction / np.linalg.norm(direction), target)
