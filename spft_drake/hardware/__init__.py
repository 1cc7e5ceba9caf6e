"""The station over LCM: a hardware station with the station port contract, its watchdog and messages.

- ``messages``: the ``spft_lcm`` messages (generated from ``lcmtypes/*.lcm``)
  and a serializer that rejects bad messages instead of raising.
- ``config``: the scenario's ``driver:`` section (LCM URL, channels,
  watchdog, fake hardware).
- ``watchdog``: ``StatusWatchdog`` and ``CommandSender``, the link's rules
  (plain Python state machines).
- ``link``: ``MachineLink``, the one system that runs them for one machine
  or a cell, every status period; ``bus``: the ``Receiver`` it (and the bus
  recorder) receives through, which keeps every message between two ticks.
- ``hardware_station``: ``MakeHardwareStation``, the station contract
  (``spft_drake.stations.contract``) over LCM;
  ``cooperative_station``: a cell's machines, their ports prefixed.

A run on the machine (``spft_drake.alignment.hardware_run``), the fake
machine behind the same link (``spft_drake.alignment.fake_hardware``) and
the bus recorder (``spft_drake.alignment.status_log``) build on this package
and on the alignment diagram, a layer above.

Import from the modules themselves; this package imports nothing.
"""
