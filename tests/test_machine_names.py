"""File names on the machine are checked on the host before any byte is sent (issue 13,
item 7): ``send --name`` and ``machine start NAME`` with a name the store would refuse exit 3
with one line, and the machine never sees a connection. The rule itself is shared with the
simulator's store, which checks it again."""

from __future__ import annotations

import socket
import subprocess
import sys
import threading

import pytest

from drivers.link.error_codes import ErrorCode
from drivers.session import MachineSession, open_port
from drivers.session.names import MAX_NAME, FileNameError, check_file_name, name_problem
from planner.errors import InputError
from simulators.filestore import StoreError, check_name
from simulators.samples import tube_program
from simulators.server import start_simulator

BAD = ["", "../evil.dat", "a/b.dat", "c:\\x.dat", ".hidden", "nul\0.dat", "é" * 33,
       "x" * (MAX_NAME + 1), "\udcff.dat"]
GOOD = ["sock.dat", "x" * MAX_NAME, "pull over 2.k", "é" * 32]


@pytest.mark.parametrize("name", BAD)
def test_host_and_store_refuse_the_same_names(name):
    with pytest.raises(FileNameError) as host:
        check_file_name(name)
    assert host.value.exit_code == 3 and "\n" not in str(host.value)
    assert name_problem(name) in str(host.value)
    with pytest.raises(StoreError) as device:
        check_name(name)
    assert device.value.code == ErrorCode.BAD_NAME


@pytest.mark.parametrize("name", GOOD)
def test_host_and_store_accept_the_same_names(name):
    assert check_file_name(name) == name == check_name(name)


class Listener:
    """A TCP port that records whether anyone connected or sent a byte."""

    def __init__(self) -> None:
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.connections = 0
        self.received = b""
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        return f"socket://127.0.0.1:{self.sock.getsockname()[1]}"

    def _serve(self) -> None:
        while not self._stop.is_set():
            try:
                conn, _ = self.sock.accept()
            except TimeoutError:
                continue
            self.connections += 1
            conn.settimeout(0.5)
            try:
                self.received += conn.recv(4096)
            except OSError:
                pass
            conn.close()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2)
        self.sock.close()


@pytest.fixture
def listener():
    lst = Listener()
    yield lst
    lst.close()


@pytest.mark.integration
@pytest.mark.parametrize("argv", [
    ["send", "{program}", "--name", "../../etc/cron.d/x"],
    ["send", "{program}", "--name", ".profile"],
    ["machine", "start", "sub/dir.dat"],
])
def test_cli_refuses_a_bad_name_before_connecting(argv, listener, tmp_path):
    program = tmp_path / "tube.k"
    program.write_text(tube_program(3, 3))
    args = [a.format(program=program) for a in argv] + ["--port", listener.url]
    done = subprocess.run([sys.executable, "-m", "station.cli", *args], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 3, done.stderr
    [line] = done.stderr.strip().splitlines()
    assert line.startswith("knit-station: error: file name ") and "not allowed" in line
    assert listener.connections == 0 and listener.received == b""


def test_session_refuses_a_bad_name_or_course_without_sending(tmp_path):
    handle = start_simulator(kind="knitsim", store=tmp_path / "store")
    try:
        session = MachineSession(open_port(handle.url), port=handle.url)
        with session:
            session.connect()
            with pytest.raises(FileNameError):
                session.upload("../x.k", b"data")
            with pytest.raises(FileNameError):
                session.start("a/b.k")
            with pytest.raises(InputError, match="past the largest course"):
                session.start("t.k", from_course=2**32)
            session.status()  # a round trip: anything sent before it has been handled
            machine = handle.machine
            assert machine.files.partials == {} and machine.files.commit_log == []
            assert machine.job is None  # no START reached it
    finally:
        handle.stop()
