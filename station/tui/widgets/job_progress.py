"""Current job: name and stage, a course progress bar, and the ETA the worker estimated."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.containers import Vertical
from textual.widgets import Label, ProgressBar

from station.tui.snapshot import Snapshot


def format_eta(seconds: float | None) -> str:
    if seconds is None:
        return "ETA -"
    s = int(round(seconds))
    return f"ETA {s // 3600:d}:{s // 60 % 60:02d}:{s % 60:02d}"


class JobProgress(Vertical):
    DEFAULT_CSS = """
    JobProgress { border: round $accent; padding: 0 1; height: auto; }
    JobProgress ProgressBar { width: 100%; }
    """

    def compose(self) -> ComposeResult:
        yield Label("no job running", id="job-title")
        yield ProgressBar(total=1, show_eta=False, id="course-bar")
        yield Label("", id="job-detail")

    def on_mount(self) -> None:
        self.border_title = "Current job"

    def show(self, snap: Snapshot) -> None:
        title = self.query_one("#job-title", Label)
        bar = self.query_one("#course-bar", ProgressBar)
        detail = self.query_one("#job-detail", Label)
        job = snap.current_job
        st = snap.status
        if job is None:
            title.update("no job running")
            bar.update(total=1, progress=0)  # not the indeterminate (animated) bar when idle
            detail.update("")
            return
        stage = st.get("stage")
        machine = (st.get("link") or {}).get("state", "")
        state = "PAUSED on the machine" if machine == "paused" and \
            job.state.value == "knitting" else job.state.value
        title.update(f"job {job.id} {job.name}: {state}  "
                     f"(copy {min(job.copies_done + 1, job.copies)} of {job.copies})")
        if stage == "fault":
            detail.update(f"FAULT - {job.reason}")  # the reason names the course
        elif stage == "knitting" or job.state.value == "knitting":
            courses = st.get("courses") or job.total_courses or None
            course = st.get("course", job.last_course)
            bar.update(total=courses, progress=course)
            if machine == "paused":  # the course and the ETA stand still until resumed
                detail.update(f"PAUSED at course {course} of {courses or '?'}   "
                              f"{format_eta(st.get('eta'))} when resumed")
            else:
                detail.update(f"course {course} of {courses or '?'}   "
                              f"{format_eta(st.get('eta'))}")
        elif stage == "transferring":
            bar.update(total=st.get("size") or None, progress=st.get("sent", 0))
            detail.update(f"transfer {st.get('sent', 0):,} of {st.get('size', 0):,} bytes")
        elif stage == "planning":
            frac = st.get("fraction")
            bar.update(total=100 if frac is not None else None, progress=100 * (frac or 0))
            detail.update(f"planning: {st.get('plan_stage', '')} {st.get('message', '')}")
        else:
            bar.update(total=1, progress=0)
            detail.update(stage or "")
