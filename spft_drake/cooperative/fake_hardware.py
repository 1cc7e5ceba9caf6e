"""The fake hardware of a cooperative cell: the simulated cell playing its machines over LCM (simulation only).

``MakeCooperativeFakeHardware`` is ``alignment.fake_hardware.MakeFakeHardware``
for several platforms on one component: the simulated cell
(``MakeCooperativeStation``) with, per platform, what its machine's
controller does with the messages (``FakeMachine``: the newest fresh command
applied, held when stale or refused, a status every sensor period) on that
platform's channels (``scenario.drivers``). The simulated hand pushes the
component on this side, as a person would on the machines. A cooperative
run with ``hardware: true`` drives it exactly as it would drive the cell's
machines; tests put both in one Diagram on one ``DrakeLcm("memq://")``.
"""

from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.lcm import LcmInterfaceSystem

from spft_drake.alignment.fake_hardware import add_fake_machine
from spft_drake.cooperative.builder import make_simulated_operator
from spft_drake.cooperative.scenario import ResolvedCooperativeRun
from spft_drake.stations.cooperative_station import MakeCooperativeStation

#: The simulated cell's outputs it exports (simulation only: what tests compare the run with).
TRUTH_PORTS = ("component_pose_true", "external_wrench_true", "internal_wrench_true")


def MakeCooperativeFakeHardware(run: ResolvedCooperativeRun, lcm: DrakeLcmInterface) -> Diagram:
    """The simulated cell as machines on the bus ``lcm`` (see the module docstring), named ``fake_hardware``.

    It exports ``TRUTH_PORTS`` and each platform's applied ``<name>.limb_length_command``.
    """
    builder = DiagramBuilder()
    cell = builder.AddSystem(MakeCooperativeStation(run.cell))
    interface = builder.AddNamedSystem("lcm_interface", LcmInterfaceSystem(lcm))
    platforms = zip(run.names, run.cell.scenario.platforms, run.cell.machines, run.scenario.drivers, strict=True)
    for name, placed, machine, driver in platforms:
        fake = add_fake_machine(builder, interface, cell, placed.station, machine, driver, prefix=f"{name}.")
        builder.ExportOutput(fake.GetOutputPort("limb_length_command"), f"{name}.limb_length_command")
    operator = builder.AddSystem(make_simulated_operator(run))
    builder.Connect(cell.GetOutputPort("component_pose_true"), operator.GetInputPort("platform_pose_true"))
    builder.Connect(operator.GetOutputPort("external_wrench"), cell.GetInputPort("external_wrench"))
    for port in TRUTH_PORTS:
        builder.ExportOutput(cell.GetOutputPort(port), port)
    diagram = builder.Build()
    diagram.set_name("fake_hardware")
    return diagram
