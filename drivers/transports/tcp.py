"""TCP as a ``Transport``: both ends of ``socket://HOST:PORT`` (host: ``open_tcp``; the
simulator's listening end wraps its accepted sockets in the same ``SocketTransport``).

The host does not go through pyserial's ``socket://`` handler: its ``close`` sleeps 0.3 s
("give the server some time"), which a link that reconnects every few kilobytes pays on every
reconnect (it was most of the time of an upload over a line cut every 20 kB).
"""

from __future__ import annotations

import select
import socket

from drivers.link.errors import LinkDisconnected

CONNECT_TIMEOUT = 5.0


class SocketTransport:
    """A connected socket as a ``Transport``."""

    def __init__(self, sock: socket.socket, name: str = "socket"):
        self.sock = sock
        self.name = name
        self._closed = False

    def write(self, data: bytes) -> None:
        if self._closed:
            raise LinkDisconnected(f"{self.name}: socket closed")
        try:
            self.sock.sendall(data)
        except OSError as exc:
            raise LinkDisconnected(f"{self.name}: socket write failed: {exc}") from exc

    def read(self, max_bytes: int, timeout: float) -> bytes:
        if self._closed:
            raise LinkDisconnected(f"{self.name}: socket closed")
        try:
            ready, _, _ = select.select([self.sock], [], [], max(timeout, 0))
            if not ready:
                return b""
            data = self.sock.recv(max_bytes)
        except (OSError, ValueError) as exc:
            raise LinkDisconnected(f"{self.name}: socket read failed: {exc}") from exc
        if not data:
            raise LinkDisconnected(f"{self.name}: the other end closed the connection")
        return data

    @property
    def closed(self) -> bool:
        return self._closed

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            try:
                self.sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            self.sock.close()


def open_tcp(url: str, timeout: float = CONNECT_TIMEOUT) -> SocketTransport:
    """Connect to ``socket://HOST:PORT`` (or ``HOST:PORT``)."""
    where = url.split("://", 1)[-1].split("?", 1)[0].rstrip("/")
    host, sep, port = where.rpartition(":")
    if not sep or not port.isdigit() or not host:
        raise LinkDisconnected(f"cannot open {url}: expected socket://HOST:PORT, e.g. "
                               "socket://127.0.0.1:7000")
    try:
        sock = socket.create_connection((host.strip("[]"), int(port)), timeout=timeout)
    except OSError as exc:
        raise LinkDisconnected(f"cannot open {url}: {exc}; check that the machine (or knit-sim) "
                               "listens there") from exc
    sock.settimeout(None)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return SocketTransport(sock, url)
