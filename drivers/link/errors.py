"""Errors of the link layer (all are machine/link problems: CLI exit code 4)."""

from __future__ import annotations

from planner.errors import MachineError


class LinkError(MachineError):
    """Something went wrong on the link to the machine or simulator."""


class LinkDisconnected(LinkError):
    """The byte stream is closed or broken (cable pulled, peer closed, device gone)."""


class LinkTimeout(LinkError):
    """The peer stopped answering (handshake or retransmissions ran out of time)."""


class ProtocolVersionError(LinkError):
    """The peer speaks a protocol version this side cannot talk to."""


class MessageFormatError(LinkError):
    """A message payload does not match the layout of its kind (see drivers/PROTOCOL.md)."""

    def __init__(self, message: str, *, kind: int | None = None):
        self.kind = kind
        super().__init__(message)
