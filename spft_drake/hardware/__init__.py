"""The station over LCM: a hardware station with the station port contract, fake hardware, watchdog.

- ``messages``: the ``spft_lcm`` messages (generated from ``lcmtypes/*.lcm``)
  and a serializer that rejects bad messages instead of raising.
- ``config``: the scenario's ``driver:`` section (LCM URL, channels,
  watchdog, fake hardware).
- ``watchdog``: ``StatusWatchdog`` and ``CommandSender``, the hardware
  station's two Python systems.
- ``hardware_station``: ``MakeHardwareStation``, the station contract
  (``spft_drake.stations.contract``) over LCM.
- ``fake_hardware``: ``MakeFakeHardware`` and ``spft fake-hardware``.
- ``run``: ``run_on_hardware`` (``spft simulate --hardware``).

Import from the modules themselves; this package imports nothing.
"""
