"""Read and write the 10-column knit-graph text layout (``../shared/knitgraphs/README.md``).

One node per line: ``id x y z row_in row_out col_in0 col_in1 col_out0 col_out1``; ``id`` is
the 0-based line index, −1 means none. The reader checks the layout, id ranges and mutual
links, and every error names the line (``KnitGraphFormatError``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from planner.errors import KnitGraphFormatError
from planner.knitgraph.graph import NONE, KnitGraph

#: Largest node id a file may hold (ids are line indices; numpy stores them as int64).
MAX_ID = 2**62
COLUMNS = ("id", "x", "y", "z", "row_in", "row_out", "col_in0", "col_in1", "col_out0", "col_out1")


def read_knitgraph(path: str | Path) -> KnitGraph:
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise KnitGraphFormatError(f"cannot read knit graph: {exc.strerror or exc}",
                                   path=str(p)) from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise KnitGraphFormatError(f"not UTF-8 text (byte {exc.start}); knit-graph files are "
                                   "ASCII or UTF-8", line=data.count(b"\n", 0, exc.start) + 1,
                                   path=str(p)) from None
    return parse_knitgraph(text, source=str(p))


def parse_knitgraph(text: str, source: str | None = None) -> KnitGraph:
    """Parse the text layout; blank lines and ``#`` comments are skipped."""
    pos: list[tuple[float, float, float]] = []
    links: list[list[int]] = []
    where: list[int] = []  # source line of each node
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        words = line.split()
        if len(words) != len(COLUMNS):
            raise KnitGraphFormatError(
                f"expected {len(COLUMNS)} columns ({' '.join(COLUMNS)}), got {len(words)}",
                line=lineno, path=source)
        node_id, *ints = (_node_id(w, col, lineno, source)
                          for w, col in zip(words[:1] + words[4:], COLUMNS[:1] + COLUMNS[4:],
                                            strict=True))
        try:
            xyz = tuple(float(w) for w in words[1:4])
        except ValueError as exc:
            raise KnitGraphFormatError(f"not a number: {exc}", line=lineno, path=source) from None
        if node_id != len(pos):
            raise KnitGraphFormatError(
                f"node id {node_id} out of order: ids must be 0..n-1 in line order "
                f"(expected {len(pos)})", line=lineno, path=source)
        if not all(np.isfinite(xyz)):
            raise KnitGraphFormatError("position is not finite", line=lineno, path=source)
        pos.append(xyz)  # type: ignore[arg-type]
        links.append(ints)
        where.append(lineno)
    if not pos:
        raise KnitGraphFormatError("no nodes: the file is empty", path=source)
    n = len(pos)
    arr = np.array(links, dtype=np.int64)
    for i, row in enumerate(arr):
        for col, v in zip(COLUMNS[4:], row, strict=True):
            if v < NONE or v >= n:
                raise KnitGraphFormatError(
                    f"node {i}: {col} = {v} is out of range (ids are 0..{n - 1}, -1 for none)",
                    line=where[i], path=source)
            if v == i:
                raise KnitGraphFormatError(f"node {i}: {col} links the node to itself",
                                           line=where[i], path=source)
    g = KnitGraph(np.array(pos), arr[:, 0], arr[:, 1], arr[:, 2:4], arr[:, 4:6])
    _check_mutual(g, where, source)
    return g


def _node_id(word: str, column: str, lineno: int, source: str | None) -> int:
    """A node id or -1; refuses words that are no integer or lie past any possible id (an
    int64 overflow in numpy, and ``int()``'s 4300-digit limit, used to be tracebacks)."""
    try:
        value = int(word) if len(word) <= 20 else None
    except ValueError:
        value = None
    if value is None:
        raise KnitGraphFormatError(f"{column} = {word[:24]!r}{'…' if len(word) > 24 else ''} is "
                                   "not an integer node id (-1 for none)", line=lineno,
                                   path=source)
    if not NONE <= value <= MAX_ID:
        raise KnitGraphFormatError(f"{column} = {value} is out of range (node ids are 0.."
                                   f"{MAX_ID}, -1 for none)", line=lineno, path=source)
    return value


def _check_mutual(g: KnitGraph, where: list[int], source: str | None) -> None:
    for i in range(g.n):
        j = g.row_out[i]
        if j != NONE and g.row_in[j] != i:
            raise KnitGraphFormatError(
                f"node {i}: row_out = {j} but node {j} has row_in = {g.row_in[j]} (links must be "
                "mutual)", line=where[i], path=source)
        j = g.row_in[i]
        if j != NONE and g.row_out[j] != i:
            raise KnitGraphFormatError(
                f"node {i}: row_in = {j} but node {j} has row_out = {g.row_out[j]} (links must be "
                "mutual)", line=where[i], path=source)
        for j in g.col_out[i]:
            if j != NONE and i not in g.col_in[j]:
                raise KnitGraphFormatError(
                    f"node {i}: col_out holds {j} but node {j} has col_in = "
                    f"{list(g.col_in[j])} (links must be mutual)", line=where[i], path=source)
        for j in g.col_in[i]:
            if j != NONE and i not in g.col_out[j]:
                raise KnitGraphFormatError(
                    f"node {i}: col_in holds {j} but node {j} has col_out = "
                    f"{list(g.col_out[j])} (links must be mutual)", line=where[i], path=source)


def format_knitgraph(g: KnitGraph) -> str:
    lines = []
    for i in range(g.n):
        x, y, z = g.positions[i]
        ints = [g.row_in[i], g.row_out[i], *g.col_in[i], *g.col_out[i]]
        lines.append(f"{i} {x:.9g} {y:.9g} {z:.9g} " + " ".join(str(int(v)) for v in ints))
    return "\n".join(lines) + "\n"


def write_knitgraph(g: KnitGraph, path: str | Path) -> None:
    p = Path(path)
    tmp = p.with_name(p.name + ".tmp")
    tmp.write_text(format_knitgraph(g), encoding="utf-8")
    tmp.replace(p)
