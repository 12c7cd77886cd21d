"""Device end of the in-process ``knitsim://NAME`` serial URL.

``register(name, on_connect)`` puts a device in the registry pyserial's ``knitsim`` handler
reads (``drivers/transports/knitsim.py``); ``on_connect(transport)`` is called with the device
end of every new host connection and must return quickly (hand the transport to the device
loop: create its ``ReliableLink(transport, initiator=False)`` the first time, ``reattach`` it
later). Returns the URL to give the host, e.g. ``knit-station send f.dat --port knitsim://m0``
in the same process.
"""

from __future__ import annotations

from collections.abc import Callable

from drivers.link.transport import Transport
from drivers.transports.knitsim import REGISTRY, Registry


def register(name: str, on_connect: Callable[[Transport], None],
             registry: Registry = REGISTRY) -> str:
    return registry.register(name, on_connect)


def unregister(name: str, registry: Registry = REGISTRY) -> None:
    registry.unregister(name)
