"""Shared fixtures. Test material lives in the repository (``tests/material.py``); the optional
extra corpus ``../shared`` is reached only through the ``shared`` fixture, and only by tests
marked ``corpus`` (run with ``-m corpus``): the default run never needs it, and a test that asks
for ``shared`` without the mark is an error, not a silent dependency."""

from __future__ import annotations

from pathlib import Path

import pytest
from material import SHARED


def pytest_collection_modifyitems(config, items):
    for item in items:
        if "shared" in getattr(item, "fixturenames", ()) and item.get_closest_marker(
                "corpus") is None:
            raise pytest.UsageError(
                f"{item.nodeid} uses the ../shared corpus without @pytest.mark.corpus; "
                "bundle what it needs in tests/data or mark it")


@pytest.fixture(scope="session")
def shared() -> Path:
    if not SHARED.is_dir():
        pytest.skip(f"optional corpus not present at {SHARED} (cases marked corpus need it)")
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


@pytest.fixture(scope="session")
def pg_server():
    """A throw-away PostgreSQL server for the session (``tests/pgserver.py``). Where none can
    be had the PostgreSQL cases skip with the reason; with ``KNIT_STATION_REQUIRE_PG=1``
    (``.ci/run`` sets it after installing the server) they fail instead."""
    import os

    import pgserver

    reason = pgserver.why_unavailable()
    if reason:
        if os.environ.get("KNIT_STATION_REQUIRE_PG") == "1":
            pytest.fail(f"PostgreSQL required (KNIT_STATION_REQUIRE_PG=1) but: {reason}")
        pytest.skip(f"PostgreSQL engine not tested here: {reason}")
    server = pgserver.start_server()
    yield server
    server.stop()


@pytest.fixture
def pg_url(pg_server, request) -> str:
    """The URL of a fresh, empty database on the session's server."""
    import uuid

    return pg_server.create_database(f"t_{uuid.uuid4().hex[:16]}")


@pytest.fixture(params=["sqlite", "postgresql"])
def queue_url(request) -> str | None:
    """Each queue test runs on both engines: None (the SQLite default under the data root)
    and a fresh PostgreSQL database."""
    return None if request.param == "sqlite" else request.getfixturevalue("pg_url")
