"""The operator's push and the internal wrench of a component on several platforms, as a LeafSystem.

A thin wrapper over ``core.cooperative.estimate_cooperative``. It reads each
platform's compensated wrench (its gravity compensation's output: what the
component applies to it, at its o1, in its P) and its FK pose, and the
nominal layout of the cell; nothing of the plant.
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from spft_drake.core.cooperative import (
    CooperativeLayout,
    estimate_cooperative,
    pose_matrix,
    pose_vector,
    wrench_covariance,
)
from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.kinematics import cross
from spft_drake.core.wrench import screw_matrix_one


class CooperativeWrenchSystem(LeafSystem):
    """The push at the operator point and each attachment's internal wrench, with their standard errors.

    .. pydrake_system::

        name: cooperative_wrench
        input_ports:
        - <name>.external_wrench
        - <name>.X_BP
        output_ports:
        - push
        - push_std
        - internal_wrench
        - internal_wrench_std
        - leader_wrench
        - component_pose

    Per platform (in the layout's order) ``<name>.external_wrench`` (6) is its
    compensated wrench [F; M] at its o1 in its P, ``<name>.X_BP`` (6) its FK
    pose. ``push`` (6): [F; M] the operator applies, at ``operator_point``,
    in C; ``internal_wrench`` (6 N): each attachment's share of the internal
    wrench, [f; m] at its point, in C; the ``*_std`` outputs their standard
    errors from the load cells' noise figures. ``leader_wrench`` (6): the
    push as [F; M] at the first platform's o1, in its P (what an intention
    recogniser of that platform reads). ``component_pose`` (6): C in W from
    the first platform's pose, [x, y, z, alpha, beta, gamma].
    """

    def __init__(
        self,
        layout: CooperativeLayout,
        names: list[str],
        geometries: list[PlatformGeometry],
        operator_point,
        noise: list[tuple[float, float]],
    ):
        """Args:
        layout: The cell, nominal (``stations.cooperative_scenario.cooperative_layout``).
        names: The platforms' names, in the layout's order (its ports' prefixes).
        geometries: Each platform's nominal geometry (G at its pose, for the noise).
        operator_point: Where the push is reported, in C (m).
        noise: Per platform, its load cells' (independent, common-mode) standard deviations, N.
        """
        super().__init__()
        self.set_name("cooperative_wrench")
        self._layout, self._geometries, self._noise = layout, list(geometries), list(noise)
        self._point = np.asarray(operator_point, dtype=float)
        self._wrench_ports = [self.DeclareVectorInputPort(f"{n}.external_wrench", 6) for n in names]
        self._pose_ports = [self.DeclareVectorInputPort(f"{n}.X_BP", 6) for n in names]
        n = len(names)
        self._estimate = self.DeclareCacheEntry(
            "the estimate from the inputs",
            ValueProducer(allocate=lambda: AbstractValue.Make(()), calc=self._CalcEstimate),
            prerequisites_of_calc={self.all_input_ports_ticket()},
        )
        for name, size, pick in (
            ("push", 6, lambda e, _: e.push),
            ("push_std", 6, lambda e, _: e.push_std),
            ("internal_wrench", 6 * n, lambda e, _: e.internal.ravel()),
            ("internal_wrench_std", 6 * n, lambda e, _: e.internal_std.ravel()),
            ("leader_wrench", 6, self._leader_wrench),
            ("component_pose", 6, lambda e, _: pose_vector(e.X_WC)),
        ):
            self.DeclareVectorOutputPort(
                name,
                size,
                lambda context, output, pick=pick: output.SetFromVector(pick(*self._estimate.Eval(context))),
                prerequisites_of_calc={self._estimate.ticket()},
            )

    def _CalcEstimate(self, context, value):
        poses = [pose_matrix(port.Eval(context)) for port in self._pose_ports]
        wrenches = [port.Eval(context) for port in self._wrench_ports]
        covariances = [
            wrench_covariance(screw_matrix_one(g, port.Eval(context)), *noise)
            for g, port, noise in zip(self._geometries, self._pose_ports, self._noise, strict=True)
        ]
        estimate = estimate_cooperative(self._layout, poses, wrenches, self._point, covariances)
        value.set_value((estimate, poses[0]))

    def _leader_wrench(self, estimate, X_BP0) -> np.ndarray:
        """The push moved from the operator point to o1 of the first platform, in its P."""
        X_P0C = np.linalg.inv(self._layout.X_WB[0] @ X_BP0) @ estimate.X_WC
        R = X_P0C[:3, :3]
        F, M = R @ estimate.push[:3], R @ estimate.push[3:]
        p = R @ self._point + X_P0C[:3, 3]
        return np.concatenate([F, M + cross(p, F)])
