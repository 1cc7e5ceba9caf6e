"""Every platform's limb commands from one component set-point, with the internal-wrench loop, as a LeafSystem.

One alignment controller moves the first platform's set-point (it carries
the component's admittance, its limits and its stops); this system turns
that into the component's set-point and every platform's, through the
nominal layout (``core.cooperative.platform_setpoints``), and sends each its
limb commands, all on the same tick so that no platform lags another. The
internal-wrench loop moves each platform's fixture along the internal wrench
it measures until it is gone: an integrator per attachment, its rate the
gains times the wrench, capped.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from spft_drake.core.cooperative import CooperativeLayout, platform_setpoints, pose_matrix
from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.schema import number
from spft_drake.systems.alignment_controller import CONTROLLER_STATUS_PROTECTIVE_STOP, CONTROLLER_STATUS_SIZE


@dataclass
class InternalWrenchLoopConfig:
    """The internal-wrench loop's gains and caps.

    Attributes:
        enabled: Whether the loop runs (False: the fixtures stay where the layout puts them).
        force_gain: How fast a fixture moves per newton of internal force, m/(N s). Two platforms squeezing
            the component through the legs' stiffness k (kp G G^T: about 16 N/um along x and 88 N/um along z
            for the reference platform) relieve it at the rate 2 g k / 2 = g k: 3e-7 takes a squeeze along the
            component down by e in about 0.2 s and a vertical one in 0.04 s, and moves a fixture less than a
            sixth of the way in one loop period, so the loop is stable.
        moment_gain: The same per newton metre, rad/(N m s).
        max_offset: How far the loop may move a fixture from where the layout puts it, m.
        max_angle: The same in angle, rad.
    """

    enabled: bool = True
    force_gain: float = number(3e-7, ge=0.0, le=1e-4, unit="m/(N s)")
    moment_gain: float = number(1e-6, ge=0.0, le=1e-2, unit="rad/(N m s)")
    max_offset: float = number(2e-3, ge=0.0, le=0.05, unit="m")
    max_angle: float = number(3e-3, ge=0.0, le=0.1, unit="rad")


class CooperativeCommander(LeafSystem):
    """Limb commands of every platform from the first platform's set-point, and the internal-wrench loop.

    .. pydrake_system::

        name: cooperative_commander
        input_ports:
        - pose_setpoint
        - internal_wrench
        - controller_status
        output_ports:
        - <name>.limb_length_command
        - <name>.limb_length_step
        - corrections

    ``pose_setpoint`` (6) is the first platform's set-point (its alignment
    controller's), P in its B; ``internal_wrench`` (6 N), optional, the
    cooperative estimate's (in C, at each attachment; unconnected: no loop).
    ``controller_status`` (optional) is the alignment controller's: while it
    is in a protective stop the corrections hold, so that every platform
    holds too (a fault may make the internal estimate wrong).
    Every ``period`` each platform's command becomes the lengths (as its
    encoders read them) that put its fixture on the component where the
    first platform's set-point puts it, moved by that platform's correction;
    ``<name>.limb_length_step`` is the change divided by ``substeps``, for a
    ``command_ramp`` per platform. ``corrections`` (6 N): per platform
    [dx, dy, dz, rx, ry, rz] of its fixture, in C at its attachment.
    """

    def __init__(
        self,
        layout: CooperativeLayout,
        names: list[str],
        geometries: list[PlatformGeometry],
        initial_setpoint,
        period: float,
        substeps: int,
        config: InternalWrenchLoopConfig | None = None,
    ):
        super().__init__()
        self.set_name("cooperative_commander")
        self._layout, self._geometries = layout, list(geometries)
        self._config = InternalWrenchLoopConfig() if config is None else config
        self._period, self._substeps = float(period), float(substeps)
        self._n = n = len(names)
        self._setpoint_port = self.DeclareVectorInputPort("pose_setpoint", 6)
        self._internal_port = self.DeclareVectorInputPort("internal_wrench", 6 * n)
        self._status_port = self.DeclareVectorInputPort("controller_status", CONTROLLER_STATUS_SIZE)
        commands = self._commands(np.asarray(initial_setpoint, dtype=float), np.zeros((n, 6)))
        self._command_indices, self._step_indices = [], []
        for name, command in zip(names, commands, strict=True):
            command_index = self.DeclareDiscreteState(BasicVector(command))
            step_index = self.DeclareDiscreteState(6)
            self.DeclareStateOutputPort(f"{name}.limb_length_command", command_index)
            self.DeclareStateOutputPort(f"{name}.limb_length_step", step_index)
            self._command_indices.append(command_index)
            self._step_indices.append(step_index)
        self._corrections_index = self.DeclareDiscreteState(6 * n)
        self.DeclareStateOutputPort("corrections", self._corrections_index)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._Update)

    def _commands(self, setpoint: np.ndarray, corrections: np.ndarray) -> list[np.ndarray]:
        """Each platform's command (encoder readings) for the first platform's set-point and the corrections."""
        X_WC = self._layout.component_pose(pose_matrix(setpoint))
        out = []
        for geometry, q in zip(self._geometries, platform_setpoints(self._layout, X_WC, corrections), strict=True):
            out.append(geometry.readings_from_lengths(inverse_kinematics(geometry, q)))
        return out

    def _Update(self, context, discrete_state):
        corrections = context.get_discrete_state(self._corrections_index).get_value().reshape(self._n, 6)
        config = self._config
        stopped = (
            self._status_port.HasValue(context)
            and self._status_port.Eval(context)[CONTROLLER_STATUS_PROTECTIVE_STOP] > 0.5
        )
        if config.enabled and not stopped and self._internal_port.HasValue(context):
            internal = self._internal_port.Eval(context).reshape(self._n, 6)
            if np.all(np.isfinite(internal)):
                rates = np.hstack([config.force_gain * internal[:, :3], config.moment_gain * internal[:, 3:]])
                corrections = corrections + self._period * rates
                corrections[:, :3] = _capped(corrections[:, :3], config.max_offset)
                corrections[:, 3:] = _capped(corrections[:, 3:], config.max_angle)
                discrete_state.set_value(self._corrections_index, corrections.ravel())
        commands = self._commands(self._setpoint_port.Eval(context), corrections)
        for command, command_index, step_index in zip(commands, self._command_indices, self._step_indices, strict=True):
            previous = context.get_discrete_state(command_index).get_value()
            discrete_state.set_value(step_index, (command - previous) / self._substeps)
            discrete_state.set_value(command_index, command)


def _capped(vectors: np.ndarray, limit: float) -> np.ndarray:
    """Each row scaled down to at most ``limit`` long."""
    norms = np.linalg.norm(vectors, axis=1, keepdims=True)
    return vectors * np.minimum(1.0, limit / np.maximum(norms, 1e-300))
