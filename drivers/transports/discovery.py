"""Serial port discovery through pyserial's list_ports, with an injectable source.

ptys and URL ports are never listed by the OS, so tests (and the simulator entry of a port
picker) pass their own ``source``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class PortInfo:
    device: str
    description: str = ""
    hwid: str = ""
    vid: int | None = None
    pid: int | None = None
    serial_number: str | None = None


def _system_ports() -> Iterable[Any]:
    from serial.tools import list_ports

    return list_ports.comports()


def list_ports(source: Callable[[], Iterable[Any]] = _system_ports) -> list[PortInfo]:
    """Ports from ``source`` (pyserial ``ListPortInfo``-like objects), sorted by device."""
    out = [PortInfo(str(p.device), str(getattr(p, "description", "") or ""),
                    str(getattr(p, "hwid", "") or ""), getattr(p, "vid", None),
                    getattr(p, "pid", None), getattr(p, "serial_number", None))
           for p in source()]
    return sorted(out, key=lambda p: p.device)


def find_ports(vid: int | None = None, pid: int | None = None,
               source: Callable[[], Iterable[Any]] = _system_ports) -> list[PortInfo]:
    """Ports whose USB vendor / product ids match (None matches any)."""
    return [p for p in list_ports(source)
            if (vid is None or p.vid == vid) and (pid is None or p.pid == pid)]
