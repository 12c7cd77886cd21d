"""Where the suite's test material lives: everything in the repository (``tests/data``).

``tests/data/README.md`` gives each file's provenance and licence. The optional extra corpus at
``../shared`` is reached only through the ``shared`` fixture, by tests marked ``corpus``.
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
MESHES = DATA / "meshes"
KNITGRAPHS = DATA / "knitgraphs"
SHARED = ROOT.parent / "shared"
