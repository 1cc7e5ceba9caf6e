"""Which source drives the station: the calibration run while it is active, then the controller."""

import numpy as np
from pydrake.systems.framework import LeafSystem


class CommandSelector(LeafSystem):
    """Passes the calibration run's limb-length command while it runs, then the controller's.

    .. pydrake_system::

        name: command_selector
        input_ports:
        - calibration_active
        - calibration_command
        - controller_command
        output_ports:
        - limb_length_command

    ``calibration_active`` > 0.5 selects ``calibration_command``. The
    calibration run ends at the pose the controller starts from, so the switch
    does not jump.
    """

    def __init__(self):
        super().__init__()
        self._active_port = self.DeclareVectorInputPort("calibration_active", 1)
        self._calibration_port = self.DeclareVectorInputPort("calibration_command", 6)
        self._controller_port = self.DeclareVectorInputPort("controller_command", 6)
        self.DeclareVectorOutputPort("limb_length_command", 6, self._CalcCommand)
        self.set_name("command_selector")

    def _CalcCommand(self, context, output):
        active = self._active_port.Eval(context)[0] > 0.5
        port = self._calibration_port if active else self._controller_port
        output.SetFromVector(np.asarray(port.Eval(context)))
