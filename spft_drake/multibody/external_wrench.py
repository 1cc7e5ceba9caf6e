"""An external wrench (operator's hand, hanging load) applied at a point of the platform."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import BasicVector, LeafSystem

from spft_drake.core.kinematics import rotation_matrix

#: Layout of the ``external_wrench`` input: force (N) and couple (N·m), both
#: expressed in B, and the point Q of application, in P (m).
EXTERNAL_WRENCH_SIZE = 9


def applied_spatial_forces(body_index, wrench) -> list[ExternallyAppliedSpatialForce]:
    """``[F_B, M_B, p_PoQ_P]`` as the plant's applied spatial force on the platform body (frame P).

    A linear repacking (no pose needed): the plant takes the point in the
    body frame and the spatial force in the world frame (B).
    """
    w = np.asarray(wrench, dtype=float)
    force = ExternallyAppliedSpatialForce()
    force.body_index = body_index
    force.p_BoBq_B = w[6:9]
    force.F_Bq_W = SpatialForce(w[3:6], w[0:3])
    return [force]


def true_wrench(wrench, platform_pose) -> np.ndarray:
    """``[F_B, M_B, p_PoQ_P]`` as the wrench [F; M] at o1 expressed in P (the convention of ``G f``)."""
    w = np.asarray(wrench, dtype=float)
    R = rotation_matrix(np.asarray(platform_pose, dtype=float)[3:])
    F_P, M_P = R.T @ w[0:3], R.T @ w[3:6]
    return np.concatenate([F_P, M_P + np.cross(w[6:9], F_P)])


def wrench_in_platform(wrench: list[float], R: tuple[float, ...]) -> list[float]:
    """``true_wrench`` on plain floats, with R_BP given row by row (``LegReadout.rotation``)."""
    fx, fy, fz, mx, my, mz, qx, qy, qz = wrench
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
    # R^T F and R^T M, then M + p x F.
    Fx, Fy, Fz = r00 * fx + r10 * fy + r20 * fz, r01 * fx + r11 * fy + r21 * fz, r02 * fx + r12 * fy + r22 * fz
    Mx, My, Mz = r00 * mx + r10 * my + r20 * mz, r01 * mx + r11 * my + r21 * mz, r02 * mx + r12 * my + r22 * mz
    return [Fx, Fy, Fz, Mx + qy * Fz - qz * Fy, My + qz * Fx - qx * Fz, Mz + qx * Fy - qy * Fx]


class ExternalWrenchApplier(LeafSystem):
    """Turns ``[F_B, M_B, p_PoQ_P]`` into a spatial force on the platform body.

    The force F and couple M (expressed in B) act at the point Q of the rigid
    system carried by the platform, given in P. An unconnected (or unfixed)
    ``external_wrench`` input means no external load. The spatial force is
    recomputed only when the input changes.

    .. pydrake_system::

        name: external_wrench_applier
        input_ports:
        - external_wrench
        - platform_pose
        output_ports:
        - applied_spatial_forces
        - external_wrench_true

    ``external_wrench_true`` is the same load as the wrench [F; M] at o1,
    expressed in P (the convention of ``G f``, docs/method.md). The simulated
    station folds this into ``readout.StewartPlantIO`` (one Python system
    instead of three); this one serves any other plant.
    """

    def __init__(self, platform_body):
        super().__init__()
        self.set_name("external_wrench_applier")
        self._body_index = platform_body.index()
        self._wrench_port = self.DeclareVectorInputPort("external_wrench", EXTERNAL_WRENCH_SIZE)
        self._pose_port = self.DeclareVectorInputPort("platform_pose", 6)
        wrench = {self._wrench_port.ticket()}
        self._forces_port = self.DeclareAbstractOutputPort(
            "applied_spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._CalcSpatialForces,
            prerequisites_of_calc=wrench,
        )
        self._true_port = self.DeclareVectorOutputPort(
            "external_wrench_true",
            6,
            self._CalcTrueWrench,
            prerequisites_of_calc=wrench | {self._pose_port.ticket()},
        )

    def _wrench(self, context) -> np.ndarray:
        if not self._wrench_port.HasValue(context):
            return np.zeros(EXTERNAL_WRENCH_SIZE)
        return self._wrench_port.Eval(context)

    def _CalcSpatialForces(self, context, output: AbstractValue):
        output.set_value(applied_spatial_forces(self._body_index, self._wrench(context)))

    def _CalcTrueWrench(self, context, output: BasicVector):
        output.SetFromVector(true_wrench(self._wrench(context), self._pose_port.Eval(context)))
