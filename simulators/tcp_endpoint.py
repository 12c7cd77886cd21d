"""Device end over TCP on loopback: the host opens ``socket://127.0.0.1:PORT``.

One connection at a time; after the host disconnects the device loop calls ``accept`` again and
reattaches its link to the new transport.
"""

from __future__ import annotations

import select
import socket

from drivers.link.errors import LinkDisconnected


class SocketTransport:
    """A connected socket as a ``Transport``."""

    def __init__(self, sock: socket.socket):
        self.sock = sock
        self._closed = False

    def write(self, data: bytes) -> None:
        if self._closed:
            raise LinkDisconnected("socket closed")
        try:
            self.sock.sendall(data)
        except OSError as exc:
            raise LinkDisconnected(f"socket write failed: {exc}") from exc

    def read(self, max_bytes: int, timeout: float) -> bytes:
        if self._closed:
            raise LinkDisconnected("socket closed")
        try:
            ready, _, _ = select.select([self.sock], [], [], max(timeout, 0))
            if not ready:
                return b""
            data = self.sock.recv(max_bytes)
        except (OSError, ValueError) as exc:
            raise LinkDisconnected(f"socket read failed: {exc}") from exc
        if not data:
            raise LinkDisconnected("the host closed the connection")
        return data

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            try:
                self.sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            self.sock.close()


class TcpEndpoint:
    """Listening socket on ``host`` (loopback by default); ``url`` is for the host side."""

    def __init__(self, host: str = "127.0.0.1", port: int = 0):
        self._server = socket.create_server((host, port), reuse_port=False)
        self._server.listen(1)
        self.host, self.port = self._server.getsockname()[:2]
        self.url = f"socket://{self.host}:{self.port}"
        self._current: SocketTransport | None = None

    def accept(self, timeout: float | None = None) -> SocketTransport | None:
        """The next host connection (the previous one is closed), or None after ``timeout``."""
        try:
            ready, _, _ = select.select([self._server], [], [], timeout)
            if not ready:
                return None
            sock, _ = self._server.accept()
        except (OSError, ValueError) as exc:  # the endpoint was closed meanwhile
            raise LinkDisconnected(f"TCP endpoint closed: {exc}") from exc
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        if self._current is not None:
            self._current.close()
        self._current = SocketTransport(sock)
        return self._current

    def close(self) -> None:
        if self._current is not None:
            self._current.close()
        self._server.close()

    def __enter__(self) -> TcpEndpoint:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
