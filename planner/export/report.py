"""``DIR/report.json``: what the plan run did and how well (for operators, scripts and tests).

Layout::

    {"mesh": {"path", "vertices", "faces", "edges", "loops", "scale"},
     "params": {... the PlanParams ...},
     "courses": {"course_period", "wale_period", "machine_courses_per_row",
                 "machine_course_height", "meaning"},  # P_c is the knit-graph row spacing
     "stages": [{"name", "seconds"[, "failed"]}, ...],  # in run order; "failed" = the error
     "seconds_total": float,
     "forms": {"course": {...}, "wale": {...}},      # per form, see FormReport
     "artefacts": {"forms": "forms.npz", ...},       # file names inside DIR
     "skipped": {"stage": "why"}}                    # later stages that did not run

``extra.peer_check`` (when the peer packages are installed, ``planner.knitout.peer``): ``ok``,
``summary``, ``errors`` and the first ``warnings`` (``kind``, ``line``, ``message``),
``warning_counts`` per kind, ``hook_or_float_warnings``, ``passes``, ``adapted_lines``,
``versions``.

Per form: ``period``, ``objective`` (Σ_e w_e(σ_e − ω_e)²), ``integers`` (count of integer
unknowns), ``integer_values`` (label → value), ``singular_faces`` (ids with k ≠ 0),
``max_residual`` (largest |A σ + C k − b| over every constraint row), ``max_residual_row``
(its label), ``integrality`` (max |d1σ/P − round(d1σ/P)|), ``optimal`` (proven by the solver),
``closure`` (max over edges of the integrated texture's mismatch, in periods: 0 when every loop
integral is a multiple of P).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np


@dataclass
class FormReport:
    period: float
    objective: float
    integers: int
    integer_values: dict[str, int]
    singular_faces: list[int]
    max_residual: float
    max_residual_row: str
    integrality: float
    optimal: bool
    closure: float = 0.0  # max edge mismatch of the integrated texture, in periods
    solver: dict[str, Any] = field(default_factory=dict)


@dataclass
class PlanReport:
    mesh: dict[str, Any] = field(default_factory=dict)
    params: dict[str, Any] = field(default_factory=dict)
    courses: dict[str, Any] = field(default_factory=dict)  # what the periods mean on the machine
    stages: list[dict[str, Any]] = field(default_factory=list)
    forms: dict[str, FormReport] = field(default_factory=dict)
    artefacts: dict[str, str] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def seconds_total(self) -> float:
        return float(sum(s["seconds"] for s in self.stages))

    def stage_seconds(self, name: str) -> float:
        return float(sum(s["seconds"] for s in self.stages if s["name"] == name))

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["seconds_total"] = self.seconds_total
        return _plain(d)


def _plain(x: Any) -> Any:
    """Numpy scalars/arrays and paths → JSON types."""
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    if isinstance(x, Path):
        return str(x)
    return x


def write_report(path: str | Path, report: PlanReport) -> None:
    Path(path).write_text(json.dumps(report.to_dict(), indent=2) + "\n")
