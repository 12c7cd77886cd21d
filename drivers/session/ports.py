"""``open_port(url)``: a connect factory for ``MachineSession``, chosen by the URL (placeholder
until drivers/transports lands)."""

from __future__ import annotations

from collections.abc import Callable

from drivers.link.transport import Transport


def open_port(url: str) -> Callable[[], Transport]:
    raise NotImplementedError(url)
