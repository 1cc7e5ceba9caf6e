"""Receiving from the machines' bus without losing what comes between two ticks.

Drake's ``DrakeLcm`` keeps one message per subscription between two
``HandleSubscriptions`` calls on a real bus (``udpm://``), the first one, and
drops the rest; pydrake does not expose the subscription's queue capacity.
Measured here: of ten statuses sent 0.5 ms apart while nobody pumped, one
reached its handler (an ``LcmSubscriberSystem`` is no different). A diagram
that runs a few periods late after a busy tick then reads an old status and
loses the newer ones, and its watchdog sees a sequence gap.

``Receiver`` subscribes through the ``lcm`` package's own ``LCM`` on the same
URL instead, with a queue of ``QUEUE`` messages per channel, and pumps it
whole; on ``memq://`` (one process: tests, the in-process runs) the
``DrakeLcm`` itself already hands over everything queued, and is used as it
is. ``receiver(bus)`` gives the one ``Receiver`` of a bus, so that the
machine link and the bus recorder share it and the link's pump serves both.
"""

import lcm
from pydrake.lcm import DrakeLcmInterface

#: Messages kept per channel between two pumps: a second of statuses at 1 kHz.
QUEUE = 1000


class Receiver:
    """Subscriptions on a bus that keep every message until the next ``pump``."""

    def __init__(self, bus: DrakeLcmInterface):
        self.bus = bus
        url = bus.get_lcm_url()
        self._lcm = None if url.startswith("memq") else lcm.LCM(url)

    def subscribe(self, channel: str, handler) -> None:
        """Call ``handler(data)`` with each message on ``channel``, in order, at the pumps."""
        if self._lcm is None:
            self.bus.Subscribe(channel=channel, handler=handler)
        else:
            self._lcm.subscribe(channel, lambda _channel, data: handler(data)).set_queue_capacity(QUEUE)

    def pump(self) -> None:
        """Hand every message received since the last pump to its handlers (and pump the bus itself)."""
        if self._lcm is not None:
            while self._lcm.handle_timeout(0) > 0:
                pass
        self.bus.HandleSubscriptions(0)


_RECEIVERS: dict[int, Receiver] = {}


def receiver(bus: DrakeLcmInterface) -> Receiver:
    """The one ``Receiver`` of ``bus`` (made at the first call; it keeps the bus alive)."""
    found = _RECEIVERS.get(id(bus))
    if found is None or found.bus is not bus:
        found = _RECEIVERS[id(bus)] = Receiver(bus)
    return found
