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
