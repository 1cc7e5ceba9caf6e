"""The 1 kHz limb-length command between two updates of the alignment controller, in C++.

The motion law needs to run only as often as its input changes (the
intention is sampled every 5 ms), but a machine that took a new length every
5 ms would be jerked by each step: at 20 mm/s a 0.1 mm step against the legs'
stiffness is a force spike the load cells read. So the controller publishes,
with each new command, the step ``limb_length_step`` that reaches it in even
increments, and this discrete integrator adds it every command period:
``x[n+1] = x[n] + step[n]``. It is a Drake ``LinearSystem`` (no Python call
per step).

Timing: the controller updates at t_k and the ramp at every command period
including t_k, each reading the other's state from before the instant, so
the ramp applies each step over the command periods (t_k, t_k+1] and is at
the controller's command one command period after the controller's next
update. In exact arithmetic it lands on each command; in floating point the
sums drift from it by a few ulps per update (about 1e-16 m each, 1e-13 m over
an hour at 200 Hz), far below an encoder count.
"""

import numpy as np
from pydrake.systems.primitives import LinearSystem


def command_ramp(initial_command, command_period: float) -> LinearSystem:
    """The ramp: input ``u0`` = the controller's ``limb_length_step``, output ``y0`` = the command.

    Args:
        initial_command: Limb lengths it starts from (6,), m: the
            controller's initial ``limb_length_command``.
        command_period: The station's command period, s.

    Returns:
        The system, named ``command_ramp``, its default state the initial command.
    """
    initial_command = np.asarray(initial_command, dtype=float)
    if initial_command.shape != (6,) or not np.all(np.isfinite(initial_command)):
        raise ValueError(f"initial_command must be six finite lengths, got {initial_command!r}")
    eye, zero = np.eye(6), np.zeros((6, 6))
    ramp = LinearSystem(eye, eye, eye, zero, command_period)
    ramp.configure_default_state(initial_command)
    ramp.set_name("command_ramp")
    return ramp
