"""The link protocol: frames (SLIP + CRC-32, optional Reed-Solomon), a reliable windowed link,
the application messages and the error-code table. The one description of the wire format is
``drivers/PROTOCOL.md``."""

from drivers.link.errors import (
    LinkDisconnected,
    LinkError,
    LinkTimeout,
    MessageFormatError,
    ProtocolVersionError,
)
from drivers.link.reliable import LinkStats, Message, ReliableLink
from drivers.link.transport import FaultyTransport, PipeTransport, Transport, transport_pair

__all__ = [
    "FaultyTransport",
    "LinkDisconnected",
    "LinkError",
    "LinkStats",
    "LinkTimeout",
    "Message",
    "MessageFormatError",
    "PipeTransport",
    "ProtocolVersionError",
    "ReliableLink",
    "Transport",
    "transport_pair",
]
