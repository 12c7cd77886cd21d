"""Operator actions on one job that the queue screen and the job detail view share: edit its
parameters (it is planned again) and retry it from a course."""

from __future__ import annotations

from planner.errors import KnitStationError
from station.jobs import Job
from station.tui.screens.dialogs import AddJobDialog, RetryDialog


def edit_job(app, job: Job) -> None:
    """The job dialog on ``job``'s mesh and parameters; saving re-plans it (queued again)."""
    folder = app.queue.folder(job)

    def saved(kwargs: dict | None) -> None:
        if kwargs:
            try:
                app.queue.edit_params(job.id, kwargs["params"])
                app.notify(f"job {job.id} {job.name}: parameters saved, it is planned again",
                           title="Queue")
            except KnitStationError as exc:
                app.notify(str(exc), title="Queue", severity="error", timeout=8)
            app.refresh_snapshot()

    app.push_screen(AddJobDialog(folder / job.mesh, job=job), saved)


def retry_job(app, job: Job) -> None:
    """Ask for the restart course, then put the job back in line."""

    def answered(course: int | None) -> None:
        if course is not None:
            try:
                app.queue.retry(job.id, from_course=course or None)
            except KnitStationError as exc:
                app.notify(str(exc), title="Queue", severity="error", timeout=8)
            app.refresh_snapshot()

    app.push_screen(RetryDialog(job), answered)
