"""``knit-station ui --worker`` in a real pseudo-terminal at 80x24, read back through a
terminal emulator (pyte): the process an operator starts, its embedded worker planning a
queued job in a child process and knitting it on the bundled simulator, the banner, the
queue screen after key 2, and a clean exit on ctrl+q."""

from __future__ import annotations

import fcntl
import os
import pty
import select
import socket
import struct
import subprocess
import sys
import termios
import time
from pathlib import Path

import pyte
import pytest
from tui_helpers import two_loop_mesh

COLS, ROWS = 80, 24
BIN = Path(sys.executable).parent


class Terminal:
    """A child process on a pty and the screen it draws, as pyte emulates it."""

    def __init__(self, argv: list[str], env: dict, cwd: Path):
        master, slave = pty.openpty()
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", ROWS, COLS, 0, 0))
        self.proc = subprocess.Popen(argv, stdin=slave, stdout=slave, stderr=slave, env=env,
                                     cwd=cwd, start_new_session=True, close_fds=True)
        os.close(slave)
        self.master = master
        self.screen = pyte.Screen(COLS, ROWS)
        self.stream = pyte.ByteStream(self.screen)

    def pump(self, seconds: float = 0.1) -> None:
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            ready, _, _ = select.select([self.master], [], [], left)
            if not ready:
                continue
            try:
                data = os.read(self.master, 65536)
            except OSError:  # the child closed the terminal
                return
            self.stream.feed(data)

    def text(self) -> str:
        return "\n".join(self.screen.display)

    def wait_for(self, needle: str, timeout: float) -> str:
        deadline = time.monotonic() + timeout
        while needle not in self.text():
            assert self.proc.poll() is None, f"ui exited ({self.proc.returncode}):\n" \
                                             f"{self.text()}"
            assert time.monotonic() < deadline, f"{needle!r} not on screen:\n{self.text()}"
            self.pump(0.2)
        return self.text()

    def send(self, keys: bytes) -> None:
        os.write(self.master, keys)

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(10)
        os.close(self.master)


@pytest.mark.integration
def test_knit_station_ui_in_a_pty_plans_knits_and_shows_it(tmp_path):
    mesh = two_loop_mesh(tmp_path, "sleeve.obj")
    config = tmp_path / "config.toml"
    config.write_text(f'data_root = "{tmp_path / "data"}"\n[machine]\nsim_speed = 0\n'
                      "[worker]\npoll_seconds = 0.05\n")
    env = dict(os.environ, KNIT_STATION_CONFIG=str(config), TERM="xterm-256color",
               COLUMNS=str(COLS), LINES=str(ROWS))
    subprocess.run([BIN / "knit-station", "queue", "add", str(mesh), "--start", "0",
                    "--end", "1"], env=env, check=True, capture_output=True)
    term = Terminal([str(BIN / "knit-station"), "ui", "--worker"], env, tmp_path)
    try:
        term.wait_for("SIMULATION", 60)
        screen = term.wait_for("DONE: job 1 sleeve", 120)
        assert "knitted" in screen and "courses" in screen
        footer = screen.splitlines()[-1]
        for key in ("1 Machine", "2 Queue", "3 Planner", "4 Log"):
            assert key in footer, footer
        term.send(b"2")
        screen = term.wait_for("Queue running - 1 job", 20)
        row = next(line.split() for line in screen.splitlines()
                   if line.split()[:2] == ["1", "sleeve"])  # the table row, not the banner
        # the station that knitted it (this host by default), then the copies
        assert row[2:5] == ["done", socket.gethostname().split(".")[0], "1/1"], row
        term.send(b"\x11")  # ctrl+q
        deadline = time.monotonic() + 30
        while term.proc.poll() is None and time.monotonic() < deadline:
            term.pump(0.2)
        assert term.proc.returncode == 0
    finally:
        term.close()
    log = (tmp_path / "data" / "jobs").glob("*/planner-output.log")
    assert list(log), "the planning child's output went to the job folder"
