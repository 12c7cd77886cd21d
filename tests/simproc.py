"""``knit-sim`` as a child process for end-to-end tests: start it, read its address, stop it."""

from __future__ import annotations

import signal
import subprocess
import sys


def launch(*args: str) -> tuple[subprocess.Popen, str]:
    """Start ``knit-sim ARGS``; returns the process and the port line's address."""
    proc = subprocess.Popen([sys.executable, "-m", "simulators.cli", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline().strip()
    if not line.startswith("port: "):
        proc.kill()
        raise AssertionError(f"no address line: {line!r} {proc.stderr.read()}")
    return proc, line.removeprefix("port: ")


def stop(proc: subprocess.Popen) -> int:
    """SIGTERM and wait: the simulator's exit code (0 when it stopped cleanly)."""
    proc.send_signal(signal.SIGTERM)
    try:
        return proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
