"""Bundled data: the demo's default mesh (``sleeve.obj``, made by ``make_sleeve.py``)."""

from pathlib import Path

DATA = Path(__file__).resolve().parent
DEMO_MESH = DATA / "sleeve.obj"
