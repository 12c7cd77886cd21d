"""S2's fallbacks when the helix loop's course moves are not enough (``planner.s2.strategy``):

* ``lower_wales``: an endless helix (no course singular ends) that outlives the wale split,
  with no course index within ``radius`` of its wale path: the wale indices on and round the
  path move one face ring down (or up) in time (``refine.lower_units``).
* ``knoppel_restart``: a cycle the greedy moves left unbalanced: the integers of a Knöppel
  phase for ω projected onto ``∮_γ ω = 0`` on every cycle (zero holonomy round each cycle,
  so the phase prefers not to wind there).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from planner.mesh.record import Mesh
from planner.s2.cycles import HelixCycle
from planner.s2.form import S2Form
from planner.s2.knoppel import phase_course, stripe_form
from planner.s2.mover import Mover
from planner.s2.refine import face_neighbours, lower_units
from planner.solve import ConstrainedLeastSquares
from planner.trace import TraceResult


def lower_wales(mesh: Mesh, wale: S2Form, course: S2Form, kc: np.ndarray, kw: np.ndarray,
                sigma_w: np.ndarray, obj_w: float, tr: TraceResult, helices: list,
                hf: np.ndarray, centroid: np.ndarray, radius: float
                ) -> tuple[np.ndarray, int] | None:
    """(new wale integers, units moved) for the endless helices with no course index within
    ``radius`` of their wale path, or None when none qualifies or nothing moved. ``hf`` is
    the face time to move down in (−h: up)."""
    kcf = course.faces(kc)
    sing_c = np.nonzero(kcf != 0)[0]
    nbr = face_neighbours(mesh)
    sources: set[int] = set()
    for h in helices:
        if h.birth_faces and h.death_faces:
            continue
        faces = np.unique(tr.node_faces[np.array(h.wale_path, dtype=np.int64).ravel()])
        if len(sing_c) and np.linalg.norm(centroid[sing_c][:, None] - centroid[faces][None, :],
                                          axis=2).min() <= radius:
            continue
        ring = np.unique(nbr[faces].indices)
        sources.update(int(f) for f in ring)
    if not sources:
        return None
    wmover = Mover(wale, kw, sigma_w, obj_w)
    moved = lower_units(wmover, np.array(sorted(sources)), kcf == 0, nbr, hf)
    return (wale.optimise_rest(mesh, wmover.k), moved) if moved else None


def knoppel_restart(mesh: Mesh, course: S2Form, cycles: list[HelixCycle], root_loop: int
                    ) -> np.ndarray:
    """Course integers of a Knöppel phase for ω projected onto ``∮_γ ω = 0`` (module
    docstring)."""
    n = mesh.n_edges
    A = sp.vstack([sp.csr_matrix((c.signs, (np.zeros(len(c.edges), dtype=np.int64), c.edges)),
                                 shape=(1, n)) for c in cycles]).tocsr()
    omega, _ = ConstrainedLeastSquares(A, course.w).solve(course.omega, np.zeros(len(cycles)))
    sigma, _ = stripe_form(mesh, omega, phase_course(mesh, omega, course.P, root_loop), course.P)
    return course.integers_from(sigma)
