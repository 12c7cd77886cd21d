"""Cancelled ±1 course pairs turned level: the two ends side by side, so the pair is a short row.

Why: a ±1 course pair is a row that ends at both faces. With the ends *side by side* (the same
arc height, a few periods apart along the row) the extra row lies between them: a short row,
which is what a tube needs where one side is longer than the other (a sleeve's bend, a bunny's
back) to keep its rows ``P_c`` apart. With the ends *one above the other* the branch cut
between them runs up the rows, and a row that crosses it comes back one row higher: a helix.
S2's helix loop therefore cancels pairs, and ``restore`` re-inserts them as they were (or
with one end moved next to the other), which mostly brings the helices back: on the bundled
sweater 40 pairs were cancelled and 5 came back, and the rows over the sleeve bends spread to
1.2–1.5 ``P_c`` (the wale edges there are too long).

Here every cancelled pair (``removed``, ``{face: index}``, two faces of opposite sign) is
offered level: one end stays, the other moves to one of the ``near`` free faces closest to
where it was among those within ``LEVEL`` periods of arc height of the end that stays and
``ALONG`` periods from it. The variant of lowest exact energy on the caller's mover
(``planner.s2.mover.Mover``) that keeps every held helix cycle balanced is the pair's candidate;
``restore.restore_pairs`` (with no variants of its own) then re-inserts the candidates that
lower the energy, verified by a trace. So, as there, the result is never helical and never
higher in energy than the helix-free state it starts from.

Conventions: ``height`` is the arc height per face (``bands.arc_height`` averaged on the
faces, ``cycles.face_time``), lengths in mesh units, ``period`` the course period ``P_c``.
"""

from __future__ import annotations

import numpy as np

from planner.s2.mover import Move, Mover

LEVEL = 0.25  # periods of arc height the two ends of a level pair may differ
ALONG = (1.0, 4.0)  # periods between the two ends of a level pair (a short row 1–4 stitches)
NEAR = 8  # faces tried for the moved end


def level_candidates(mover: Mover, removed: list[dict[int, int]], height: np.ndarray,
                     centroid: np.ndarray, free: np.ndarray, period: float,
                     cycles: list | None = None, near: int = NEAR) -> list[dict[int, int]]:
    """One level variant per cancelled pair whose faces are free and still 0 (module
    docstring): the lowest-energy variant that keeps ``cycles`` balanced, pairs sharing no
    face. ``free`` (F,) bool marks the faces that may hold a course index."""
    kf = mover.form.faces(mover.k)
    ok = free & mover.form.free & (kf == 0)
    used: set[int] = set()
    out = []
    for pair in removed:
        if len(pair) != 2:
            continue
        (a, sa), (b, sb) = ((int(f), int(s)) for f, s in pair.items())
        if sa * sb >= 0 or not (ok[a] and ok[b]):
            continue
        moves = []
        for keep, ks, other, os in ((a, sa, b, sb), (b, sb, a, sa)):
            d = np.linalg.norm(centroid - centroid[keep], axis=1)
            pool = np.nonzero(ok & (np.abs(height - height[keep]) <= LEVEL * period)
                              & (d >= ALONG[0] * period) & (d <= ALONG[1] * period))[0]
            pool = pool[~np.isin(pool, list(used))]
            dist = np.linalg.norm(centroid[pool] - centroid[other], axis=1)
            moves += [Move("level", {keep: ks, int(f): os}) for f in pool[np.argsort(dist)[:near]]
                      if int(f) != keep and keep not in used]
        pick = mover.best(moves, cycles or [])
        if pick is None or pick.unbalanced != 0:
            continue
        out.append(pick.change)
        used.update(pick.change)
    return out
