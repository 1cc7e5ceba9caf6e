"""Wrench estimation as a LeafSystem: pose + limb forces -> G f (the paper's eq. 9)."""

from pydrake.systems.framework import LeafSystem

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.wrench import leg_wrench


class WrenchEstimationSystem(LeafSystem):
    """The raw wrench ``W = G(q) f`` that the legs react, at o1 in P.

    .. pydrake_system::

        name: WrenchEstimationSystem
        input_ports:
        - X_BP
        - limb_forces_measured
        output_ports:
        - raw_wrench

    ``X_BP`` (6) is the pose [x, y, z, alpha, beta, gamma] (m, rad), from the
    forward kinematics system. ``limb_forces_measured`` (6, N, tension
    positive) is the station's load-cell port. ``raw_wrench`` (6) is
    [Fx, Fy, Fz, Mx, My, Mz] (N, N·m) in P, gravity included.

    Stateless and direct-feedthrough: the output is computed from the two
    inputs only (its cache depends on nothing else, not even time), so it is
    recomputed once per new sample of the inputs, by whoever pulls it first.
    """

    def __init__(self, geometry: PlatformGeometry):
        """Builds the system.

        Args:
            geometry: The platform (the estimator's nominal model).
        """
        super().__init__()
        self._geometry = geometry
        self._pose_port = self.DeclareVectorInputPort("X_BP", 6)
        self._forces_port = self.DeclareVectorInputPort("limb_forces_measured", 6)
        self._wrench_port = self.DeclareVectorOutputPort(
            "raw_wrench",
            6,
            self._CalcRawWrench,
            prerequisites_of_calc={self._pose_port.ticket(), self._forces_port.ticket()},
        )
        self.set_name("wrench_estimation")

    def _CalcRawWrench(self, context, output):
        q = self._pose_port.Eval(context)
        f = self._forces_port.Eval(context)
        output.set_value(leg_wrench(self._geometry, q, f))
