"""Check a program on the virtual bed and prove the fabric it makes is the knit graph's.

The proof reads only the program and the graph. Stitches that knit a node are tagged
``n<v>/<course>`` in their trailing comment (``planner.schedule.builder``); the virtual bed
(``planner.knitout.bed``) runs the program and records which loop was pulled through which.
With ``v/1``, ``v/2`` the loops of node ``v``'s two courses, the fabric equals the graph when:

1. every node has exactly one loop per course, and no other stitch carries a node tag;
2. **wales**: ``v/2`` is pulled through ``v/1`` and nothing else of the fabric but turn tucks;
   the nodes whose loops ``v/1`` is pulled through are exactly ``v``'s wale parents. So the
   set of wale links rebuilt from the fabric equals the graph's;
3. **courses**: following each yarn (a carrier between an inhook and its outhook), every course
   link ``v - w`` of the graph joins two node loops that come one after the other on the yarn
   (turn tucks and misses in between are allowed), and every other such neighbour pair joins
   nodes of different rows (the yarn going up from one row to the next) or two cast-on tucks
   (a tuck cast-on lays alternate needles first);
4. **holding**: no node loop is dropped and every node loop is held by a later loop (a child),
   so the cast-on, the last courses (bound off or held by waste yarn) and the increases hold.

``prove_fidelity`` raises ``FidelityError`` naming the node and the knitout line; it returns a
``FidelityReport`` with the counts it checked.
"""

from __future__ import annotations

from dataclasses import dataclass

from planner.knitgraph.graph import KnitGraph
from planner.knitout.bed import VirtualBed, instruction_lines
from planner.knitout.fabric import Fabric
from planner.knitout.program import Program
from planner.profile import MachineProfile
from planner.progress import Progress, no_progress
from planner.schedule.builder import NODE_TAG
from planner.schedule.errors import FidelityError


@dataclass
class FidelityReport:
    nodes: int
    loops: int  # loops the program forms
    wale_links: int  # graph wale links found in the fabric
    course_links: int  # graph course links found along the yarns
    row_changes: int  # yarn neighbours that join different rows (the yarn going up)
    non_node_loops: int  # cast-on tucks are node loops; these are turn tucks, finish, tails


def check_program(program: Program, profile: MachineProfile, *, source: str | None = None,
                  progress: Progress = no_progress) -> Fabric:
    """Run ``program`` on the virtual bed; raises ``BedError`` naming the first bad line."""
    return VirtualBed(profile, source=source).run(program, progress)


def _yarn_pieces(program: Program) -> list[int]:
    """Yarn piece of every instruction's carrier: counts inhook/in per carrier."""
    count: dict[str, int] = {}
    out = []
    for ins in program.instructions:
        if ins.op in ("in", "inhook"):
            for c in ins.carriers:
                count[c] = count.get(c, 0) + 1
        out.append(count.get(ins.carriers[0], 0) if ins.carriers else 0)
    return out


def prove_fidelity(graph: KnitGraph, program: Program, profile: MachineProfile, *,
                   fabric: Fabric | None = None, source: str | None = None,
                   progress: Progress = no_progress) -> FidelityReport:
    """Prove the program knits ``graph`` (see the module docstring); ``fabric`` skips the bed
    run when the caller already has it."""
    lines = instruction_lines(program)

    def at(op: int) -> str:
        return f"knitout line {program.instructions[op].line or lines[op]}"

    if fabric is None:
        fabric = check_program(program, profile, source=source, progress=progress)
    progress("fidelity", 0.0, "rebuilding the fabric")
    n = graph.n
    ops: list[list[int | None]] = [[None, None] for _ in range(n)]
    for i, ins in enumerate(program.instructions):
        found = NODE_TAG.search(ins.comment) if ins.comment else None
        if found is None:
            continue
        v, course = int(found.group(1)), int(found.group(2))
        if not 0 <= v < n:
            raise FidelityError(f"{at(i)}: tag n{v}/{course} names no node (graph has {n})")
        if ops[v][course - 1] is not None:
            raise FidelityError(f"{at(i)}: node {v} course {course} is knit twice (first at "
                                f"{at(ops[v][course - 1])})")
        ops[v][course - 1] = i
    by_op = fabric.by_op_index()
    node_of: dict[int, int] = {}
    loop_of: list[tuple[int, int]] = []
    for v in range(n):
        pair = []
        for course in (1, 2):
            op = ops[v][course - 1]
            if op is None:
                raise FidelityError(f"node {v} course {course} is never knit")
            if op not in by_op:
                raise FidelityError(f"{at(op)}: node {v} course {course} forms no loop")
            lid = by_op[op].id
            node_of[lid] = v
            pair.append(lid)
        loop_of.append((pair[0], pair[1]))
    loops = fabric.loops

    def tuck_only(lid: int) -> bool:
        return lid not in node_of and loops[lid].kind == "tuck"

    # 2. wales
    wale_links = 0
    parents = [sorted({int(u) for u in graph.col_in[v] if u >= 0}) for v in range(n)]
    for v in range(n):
        l1, l2 = loop_of[v]
        extra2 = [p for p in loops[l2].parents if p != l1 and not tuck_only(p)]
        if l1 not in loops[l2].parents or extra2:
            raise FidelityError(f"{at(ops[v][1])}: node {v} course 2 is not pulled through its "
                                f"course-1 loop alone (parents {list(loops[l2].parents)})")
        got: set[int] = set()
        for p in loops[l1].parents:
            if p in node_of:
                got.add(node_of[p])
            elif not tuck_only(p):
                raise FidelityError(f"{at(ops[v][0])}: node {v} course 1 is pulled through a "
                                    f"loop that is no node's (made at line {loops[p].line})")
        if got != set(parents[v]):
            missing = sorted(set(parents[v]) - got)
            extra = sorted(got - set(parents[v]))
            raise FidelityError(f"{at(ops[v][0])}: node {v}: wale links from {missing} missing, "
                                f"from {extra} not in the graph")
        wale_links += len(got)
    progress("fidelity", 0.5, f"{wale_links} wale links found")
    # 3. courses, along each yarn piece
    piece = _yarn_pieces(program)
    seq: dict[tuple[tuple[str, ...], int], list[int]] = {}
    for lp in loops:
        if lp.id in node_of:
            seq.setdefault((lp.carriers, piece[lp.op_index]), []).append(lp.id)
    neighbours: set[tuple[int, int]] = set()
    for ids in seq.values():
        for x, y in zip(ids, ids[1:], strict=False):
            a, b = node_of[x], node_of[y]
            if a == b or (loops[x].kind == "tuck" and loops[y].kind == "tuck"):
                continue  # a turn, or the zigzag of a tuck cast-on on alternate needles
            neighbours.add((min(a, b), max(a, b)))
    row_of = graph.row_of()
    course = {(min(int(a), int(b)), max(int(a), int(b))) for a, b in graph.course_edges()}
    missing_c = course - neighbours
    if missing_c:
        a, b = sorted(missing_c)[0]
        raise FidelityError(f"course link {a} - {b} (knit-graph row {row_of[a]}) is missing: "
                            f"no yarn runs from one of their loops straight to the other "
                            f"({len(missing_c)} missing in all)")
    row_changes = 0
    for a, b in sorted(neighbours - course):
        if row_of[a] == row_of[b]:
            raise FidelityError(f"the yarn runs from node {a} to node {b} of row {row_of[a]}, "
                                "which are not neighbours in the row")
        row_changes += 1
    # 4. holding
    children = fabric.children()
    dropped = fabric.dropped()
    for v in range(n):
        for course_i, lid in enumerate(loop_of[v], start=1):
            if lid in dropped:
                raise FidelityError(f"{at(ops[v][course_i - 1])}: node {v} course {course_i} "
                                    "is dropped: that stitch unravels")
            if not children.get(lid):
                raise FidelityError(f"{at(ops[v][course_i - 1])}: node {v} course {course_i} "
                                    "is held by no later loop: that stitch unravels")
    progress("fidelity", 1.0, "fabric equals the knit graph")
    return FidelityReport(n, len(loops), wale_links, len(course), row_changes,
                          len(loops) - len(node_of))
