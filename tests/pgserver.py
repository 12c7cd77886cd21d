"""A throw-away PostgreSQL server for tests and benchmarks: initdb into a temp dir, ``pg_ctl``
on a free loopback port, stopped and deleted afterwards.

PostgreSQL refuses to run as root, so when the tests run as root the server runs as the
``postgres`` system user (the Debian packages create it), in a temp dir that user owns.
``find_binaries`` returns None where no server can be had; callers turn that into a skip that
says what to install, never a silent pass.
"""

from __future__ import annotations

import glob
import os
import pwd
import shutil
import socket
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

USER = "knit"  # the database role the tests connect as (created by initdb -U)


def find_binaries() -> Path | None:
    """The folder holding ``initdb`` and ``pg_ctl`` (PATH first, then the Debian layout)."""
    found = shutil.which("initdb")
    if found and shutil.which("pg_ctl"):
        return Path(found).resolve().parent
    for bindir in sorted(glob.glob("/usr/lib/postgresql/*/bin"), reverse=True):
        if (Path(bindir) / "initdb").is_file() and (Path(bindir) / "pg_ctl").is_file():
            return Path(bindir)
    return None


def why_unavailable() -> str:
    """"" if a throw-away server can be started here, else the reason (for a skip)."""
    try:
        import psycopg  # noqa: F401
    except ImportError:
        return "psycopg is not installed: pip install -e '.[shop]' (the test extra has it)"
    if find_binaries() is None:
        return ("no PostgreSQL server binaries (initdb, pg_ctl) on PATH or in "
                "/usr/lib/postgresql/*/bin: apt-get install postgresql (.ci/run does)")
    if os.geteuid() == 0:
        try:
            pwd.getpwnam("postgres")
        except KeyError:
            return "running as root and there is no 'postgres' user to run the server as"
    return ""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class PgServer:
    """A running throw-away server; ``url(db)`` names a database on it."""

    bindir: Path
    folder: Path
    port: int
    as_user: str | None  # the system user the server runs as (None: ourselves)

    def url(self, db: str = "postgres") -> str:
        return f"postgresql://{USER}@127.0.0.1:{self.port}/{db}"

    def _run(self, *cmd: str) -> subprocess.CompletedProcess:
        full = [str(self.bindir / cmd[0]), *cmd[1:]]
        if self.as_user:
            full = ["runuser", "-u", self.as_user, "--", *full]
        return subprocess.run(full, capture_output=True, text=True, timeout=120)

    def create_database(self, name: str) -> str:
        """A fresh empty database; returns its URL."""
        import psycopg

        with psycopg.connect(self.url(), autocommit=True) as conn:
            conn.execute(f'CREATE DATABASE "{name}"')
        return self.url(name)

    def stop(self) -> None:
        self._run("pg_ctl", "-D", str(self.folder / "data"), "-m", "immediate", "-w", "stop")
        shutil.rmtree(self.folder, ignore_errors=True)


def start_server(max_connections: int = 100) -> PgServer:
    """initdb + pg_ctl start on a free loopback port (trust auth, loopback only, no fsync:
    a throw-away server's durability is not under test)."""
    bindir = find_binaries()
    if bindir is None:
        raise RuntimeError(why_unavailable())
    folder = Path(tempfile.mkdtemp(prefix="knit-pg-"))
    as_user = "postgres" if os.geteuid() == 0 else None
    if as_user:
        entry = pwd.getpwnam(as_user)
        os.chown(folder, entry.pw_uid, entry.pw_gid)
    server = PgServer(bindir, folder, _free_port(), as_user)
    data = folder / "data"
    out = server._run("initdb", "-D", str(data), "-U", USER, "--auth=trust", "-E", "UTF8",
                      "--no-sync", "--no-instructions")
    if out.returncode:
        shutil.rmtree(folder, ignore_errors=True)
        raise RuntimeError(f"initdb failed: {out.stderr.strip()}")
    options = (f"-c listen_addresses=127.0.0.1 -c port={server.port} "
               f"-c unix_socket_directories={folder} -c fsync=off -c synchronous_commit=off "
               f"-c full_page_writes=off -c max_connections={max_connections}")
    out = server._run("pg_ctl", "-D", str(data), "-o", options, "-l", str(folder / "log"),
                      "-w", "-t", "60", "start")
    if out.returncode:
        log = (folder / "log").read_text() if (folder / "log").is_file() else ""
        shutil.rmtree(folder, ignore_errors=True)
        raise RuntimeError(f"pg_ctl start failed: {out.stderr.strip()} {log[-500:]}")
    return server
