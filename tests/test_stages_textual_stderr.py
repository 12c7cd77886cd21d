"""The planning child starts from a process whose ``sys.stderr`` has no file descriptor (what
Textual puts in place while the UI runs: ``fileno()`` is -1), and its output goes to a file in
the job folder instead of the UI's terminal. Run in a fresh interpreter: the multiprocessing
resource tracker that trips over the -1 starts once per process, so the pytest process (which
may have started it already) would prove nothing."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

TESTS = Path(__file__).resolve().parent

PARENT = """
import sys
sys.path.insert(0, {tests!r})
from pathlib import Path
from planner.pipeline import PlanParams
from station.stages import PlanRequest, ProcessPlanRunner
from _noisy_stage import noisy_stage

class Capture:  # like textual.app._PrintCapture
    def write(self, text): return len(text)
    def flush(self): pass
    def fileno(self): return -1

if __name__ == "__main__":
    sys.stderr = Capture()
    folder = Path({folder!r})
    req = PlanRequest(folder, folder / "mesh.obj", PlanParams(start=(0,)), None)
    out = ProcessPlanRunner(output={output!r}).run(noisy_stage, req, lambda *a: None,
                                                   lambda: False)
    print("courses", out.total_courses, "stderr fileno", sys.stderr.fileno())
"""


def run_parent(tmp_path: Path, output: str | None) -> subprocess.CompletedProcess:
    script = tmp_path / "parent.py"
    script.write_text(PARENT.format(tests=str(TESTS), folder=str(tmp_path), output=output))
    return subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=120)


def test_a_child_starts_under_a_stderr_without_descriptor_and_writes_to_the_job_log(tmp_path):
    done = run_parent(tmp_path, "planner-output.log")
    assert done.returncode == 0, done.stderr
    # planned, and the capture is back in place after the start
    assert "courses 3 stderr fileno -1" in done.stdout
    log = (tmp_path / "planner-output.log").read_text()
    assert "stdout line from the planning child" in log
    assert "stderr line from the planning child" in log
    assert "planning child" not in done.stdout + done.stderr  # not on the parent's terminal


def test_without_an_output_file_the_child_prints_on_the_parents_streams(tmp_path):
    done = run_parent(tmp_path, None)
    assert done.returncode == 0, done.stderr
    assert "stderr line from the planning child" in done.stderr
    assert not (tmp_path / "planner-output.log").exists()
