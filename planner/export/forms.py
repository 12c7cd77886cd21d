"""``DIR/forms.npz``: the solved stripe forms, the contract other tools read.

Keys (exactly these; other tools check them):

* ``vertices`` (V, 3) float, ``faces`` (F, 3) int (CCW about the outward normal), ``edges``
  (E, 2) int with ``edges[e, 0] < edges[e, 1]``; edge e runs ``edges[e, 0] → edges[e, 1]``;
* ``sigma_course``, ``sigma_wale`` (E,) float: the spinning forms on the canonical edges;
* ``period_course``, ``period_wale``: 0-d float arrays, in mesh units (millimetres);
* ``time`` (V,) float: the harmonic time function;
* ``k_course``, ``k_wale`` (F,) int: stripe indices ``d1σ / P`` (rounded; the solver makes them
  integral to 1e-9).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner.errors import InputError

KEYS = ("vertices", "faces", "edges", "sigma_course", "sigma_wale", "period_course",
        "period_wale", "time", "k_course", "k_wale")


class FormsFileError(InputError):
    """A forms.npz file is missing keys or has arrays of the wrong shape."""


@dataclass
class PlanForms:
    vertices: np.ndarray
    faces: np.ndarray
    edges: np.ndarray
    sigma_course: np.ndarray
    sigma_wale: np.ndarray
    period_course: float
    period_wale: float
    time: np.ndarray
    k_course: np.ndarray
    k_wale: np.ndarray

    def check(self, source: str = "forms") -> None:
        """Raise ``FormsFileError`` unless every array has the shape of the contract above."""
        V, F, E = len(self.vertices), len(self.faces), len(self.edges)
        want = {"vertices": (V, 3), "faces": (F, 3), "edges": (E, 2), "sigma_course": (E,),
                "sigma_wale": (E,), "time": (V,), "k_course": (F,), "k_wale": (F,)}
        for key, shape in want.items():
            got = np.shape(getattr(self, key))
            if got != shape:
                raise FormsFileError(f"{source}: '{key}' has shape {got}, expected {shape}")
        for key in ("faces", "edges", "k_course", "k_wale"):
            if not np.issubdtype(np.asarray(getattr(self, key)).dtype, np.integer):
                raise FormsFileError(f"{source}: '{key}' must be integers")
        for key in ("period_course", "period_wale"):
            p = getattr(self, key)
            if not (np.isfinite(p) and p > 0):
                raise FormsFileError(f"{source}: '{key}' = {p} must be a positive length")


def write_forms(path: str | Path, forms: PlanForms) -> None:
    forms.check(str(path))
    arrays = {k: np.asarray(getattr(forms, k)) for k in KEYS}
    arrays["faces"] = arrays["faces"].astype(np.int64)
    arrays["edges"] = arrays["edges"].astype(np.int64)
    arrays["k_course"] = arrays["k_course"].astype(np.int64)
    arrays["k_wale"] = arrays["k_wale"].astype(np.int64)
    arrays["period_course"] = np.float64(forms.period_course)
    arrays["period_wale"] = np.float64(forms.period_wale)
    with open(path, "wb") as fh:  # np.savez would append .npz to a name without it
        np.savez(fh, **arrays)


def read_forms(path: str | Path) -> PlanForms:
    """Read and check a forms.npz (``FormsFileError`` names the missing or malformed key)."""
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = [k for k in KEYS if k not in data.files]
            if missing:
                raise FormsFileError(f"{path}: missing key(s) {', '.join(missing)} "
                                     f"(a forms.npz holds {', '.join(KEYS)})")
            values = {k: data[k] for k in KEYS}
    except (OSError, ValueError) as exc:
        raise FormsFileError(f"{path}: not a readable .npz file: {exc}") from exc
    for key in ("period_course", "period_wale"):
        if values[key].shape != ():
            raise FormsFileError(f"{path}: '{key}' must be a scalar, got shape "
                                 f"{values[key].shape}")
        values[key] = float(values[key])
    forms = PlanForms(**values)
    forms.check(str(path))
    return forms
