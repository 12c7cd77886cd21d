"""Device end over TCP on loopback: the host opens ``socket://127.0.0.1:PORT``.

Every accepted connection goes to the device loop, which serves the host that holds the machine
and gives others read-only status (``simulators.ownership``). Only loopback addresses are
served unless ``allow_remote`` (``knit-sim --allow-remote``, which also needs a shared token).
"""

from __future__ import annotations

import ipaddress
import select
import socket

from drivers.link.errors import LinkDisconnected
from drivers.transports.tcp import SocketTransport
from planner.errors import InputError


class RemoteRefused(InputError):
    """A listener asked to serve beyond this computer without ``allow_remote`` (a usage
    error: exit 2)."""

    exit_code = 2


def is_loopback(host: str) -> bool:
    """True when every address ``host`` resolves to is a loopback one (127/8, ::1)."""
    try:
        infos = socket.getaddrinfo(host, None)
    except socket.gaierror:
        return False
    return bool(infos) and all(ipaddress.ip_address(i[4][0]).is_loopback for i in infos)


def check_listen_address(host: str, allow_remote: bool) -> None:
    """Refuse a non-loopback listening address unless ``allow_remote`` (then a token is due)."""
    if allow_remote or is_loopback(host):
        return
    where = "every interface" if host in ("", "0.0.0.0", "::") else f"{host}"
    raise RemoteRefused(f"--tcp {host}: listening on {where} lets other computers reach the "
                        "machine; use 127.0.0.1, or pass --allow-remote with --token-file FILE "
                        "(hosts must then send that token)")


class TcpEndpoint:
    """Listening socket on ``host`` (loopback by default); ``url`` is for the host side.
    Any other address needs ``allow_remote`` (``check_listen_address``)."""

    def __init__(self, host: str = "127.0.0.1", port: int = 0, *, allow_remote: bool = False):
        check_listen_address(host, allow_remote)
        self._server = socket.create_server((host, port), reuse_port=False)
        self._server.listen(1)
        self.host, self.port = self._server.getsockname()[:2]
        self.url = f"socket://{self.host}:{self.port}"
        self._open: list[SocketTransport] = []  # closed with the endpoint

    def accept(self, timeout: float | None = None) -> SocketTransport | None:
        """The next host connection, or None after ``timeout`` (earlier ones stay open: the
        device decides which one it serves)."""
        try:
            ready, _, _ = select.select([self._server], [], [], timeout)
            if not ready:
                return None
            sock, _ = self._server.accept()
        except (OSError, ValueError) as exc:  # the endpoint was closed meanwhile
            raise LinkDisconnected(f"TCP endpoint closed: {exc}") from exc
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        conn = SocketTransport(sock, "host connection")
        self._open = [c for c in self._open if not c.closed] + [conn]
        return conn

    def close(self) -> None:
        for conn in self._open:
            conn.close()
        self._server.close()

    def __enter__(self) -> TcpEndpoint:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
