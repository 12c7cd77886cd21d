"""Shared fixtures: paths to the project root and to ``../shared`` (read-only test material)."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"


@pytest.fixture(scope="session")
def shared() -> Path:
    if not SHARED.is_dir():
        pytest.fail(f"test material not found at {SHARED} (the ../shared folder beside the repo)")
    return SHARED


@pytest.fixture
def mesh(tmp_path) -> Path:
    """A one-triangle OBJ file: enough for queue and worker tests whose stages are injected."""
    p = tmp_path / "tube.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    return p


@pytest.fixture
def q(tmp_path):
    """An empty job queue in a fresh data root."""
    from station.queue import JobQueue

    with JobQueue(tmp_path / "data") as queue:
        yield queue
