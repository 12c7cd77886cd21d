"""Gaps inside a short row: where its stitches lie apart on the tube, and closing them.

A short row's cycle (``post`` in ``planner.schedule.scheduler``) is its tube's cycle of slots
in yarn order, with the row's nodes (``("n", v)``) in place of their parents' loops and the
tube's other loops (``("t", token)``) kept. Its *groups* are the maximal runs of node slots;
between two groups the yarn floats across the loops of the tube the row does not take (at a
split's crotch, or where the planner ran a short row over two stretches of its tube). A *gap*
``g`` is the float from the last slot of group ``g`` to the first of group ``g + 1``, measured
in needles between the two stitches (``Needle.index``; stitches are made at racking 0, so that
is the slot distance the virtual bed and the peer measure a float by).

A gap longer than the float limit is closed by moving one group next to the other in the
cycle, the way a decrease brings loops together: ``merge_groups`` puts group ``g + 1`` right
after group ``g`` (``forward``) or group ``g`` right before group ``g + 1``; the tube's loops in
between keep their order and move over by the merged group's length when the cycle is laid
out again. A merge never drops or doubles a slot, and each one leaves one group fewer, so
merging until no gap is too long ends (at worst with one group, which has no gap).
"""

from __future__ import annotations

from planner.knitout.program import Needle

Slot = tuple[str, int]  # ("n", node) | ("t", token)


def groups(post: list[Slot]) -> list[list[int]]:
    """Indices of the node slots of ``post``, as maximal runs of consecutive slots."""
    out: list[list[int]] = []
    for i, (kind, _) in enumerate(post):
        if kind != "n":
            continue
        if out and out[-1][-1] == i - 1:
            out[-1].append(i)
        else:
            out.append([i])
    return out


def gap_lengths(post: list[Slot], targets: list[Needle]) -> list[int]:
    """Needles the yarn floats across each gap (group g's last stitch to group g+1's first)
    when the slots of ``post`` are knit on ``targets``."""
    gs = groups(post)
    return [abs(targets[b[0]].index - targets[a[-1]].index)
            for a, b in zip(gs, gs[1:], strict=False)]


def long_gaps(post: list[Slot], targets: list[Needle], limit: int) -> list[int]:
    """The gaps (indices as in ``gap_lengths``) longer than ``limit`` needles."""
    return [g for g, span in enumerate(gap_lengths(post, targets)) if span > limit]


def merge_groups(post: list[Slot], gap: int, forward: bool) -> list[Slot]:
    """``post`` with gap ``gap`` closed: group ``gap + 1`` moved to right after group ``gap``
    (``forward``), or group ``gap`` moved to right before group ``gap + 1``. The other slots
    keep their order."""
    gs = groups(post)
    if not 0 <= gap < len(gs) - 1:
        raise ValueError(f"gap {gap} does not exist: the row has {len(gs)} groups of stitches")
    a, b = gs[gap], gs[gap + 1]
    mover, anchor = (b, a[-1]) if forward else (a, b[0])
    moving = [post[i] for i in mover]
    skip = set(mover)
    rest = [(i, s) for i, s in enumerate(post) if i not in skip]
    out: list[Slot] = []
    for i, s in rest:
        if i == anchor and not forward:
            out.extend(moving)
        out.append(s)
        if i == anchor and forward:
            out.extend(moving)
    return out
