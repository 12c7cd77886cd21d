"""No long float inside a short row (issue 11, item 1): where a short row's stitches lie far
apart on its tube, the scheduler brings the far loops next to the others by transfers before
the row is knit (``planner.schedule.gaps``), the way a decrease brings loops together.

The constructed case is the bunny's (``tests/data/schedule-bunny-tips.txt``, row 13) in
small: a short row over four neighbouring loops of a tube whose last stitch is knit on a loop
``far`` loops further round, on the same bed. Before the change the yarn floated ``2 * far``
needles from the fourth stitch to the fifth (24 for ``far = 12``), which the virtual bed and
the peer refuse. Checked here by the bed, the fidelity proof and the peer oracle
(``planner.knitout.peer``: knitout-interpreter and virtual-knitting-machine)."""

from __future__ import annotations

import random

import pytest
from test_schedule_planned import proved  # scheduled, run on the bed, proved to knit g

from planner.knitgraph.graph import KnitGraph
from planner.knitout import knitout_text
from planner.knitout.peer import peer_check
from planner.knitout.program import Needle
from planner.profile import MachineProfile
from planner.schedule import ScheduleResult
from planner.schedule.gaps import gap_lengths, groups, long_gaps, merge_groups
from planner.schedule.generators import GraphMaker
from planner.schedule.scheduler import MAX_FLOAT


def far_stitch(around: int = 40, start: int = 2, near: int = 4, far: int = 12, *,
               decrease: bool = False) -> KnitGraph:
    """A tube (two rows of ``around``), a short row of ``near + 1`` stitches over the loops at
    ``start`` … ``start + near - 1`` and the loop ``far`` further on, then a course in the
    round over all of it. With ``decrease`` the short row's last two stitches feed one node of
    that course, at the far stitch's place (as the bunny's row 13 feeds row 44)."""
    gm = GraphMaker()
    top = gm.tube(around, 2)
    last = start + near - 1 + far
    positions = list(range(start, start + near)) + [last]
    short = gm.row(len(positions), 2.0, closed=False, width=around)
    for p, v in zip(positions, short, strict=True):
        gm.wale(top[p], v)
    above = list(top)  # the node below each position round the tube, after the short row
    for p, v in zip(positions, short, strict=True):
        above[p] = v
    if not decrease:
        gm.connect(above, gm.row(around, 3.0, closed=True))
        return gm.graph()
    row = gm.row(around - 1, 3.0, closed=True)
    lower = [[above[p]] for p in range(around) if p != positions[-2]]
    lower[last - 1] = [above[positions[-2]], above[last]]
    for parents, v in zip(lower, row, strict=True):
        for u in parents:
            gm.wale(u, v)
    return gm.graph()


def short_row(g: KnitGraph) -> list[int]:
    return next(r for r in g.rows() if g.row_in[r[0]] < 0)


def stitch_needles(result: ScheduleResult, row: list[int]) -> list[Needle]:
    """Needles of the row's course-1 stitches, in the order they are knit."""
    ins = result.program.instructions
    return [ins[op].needle for op in sorted(result.node_ops[v][0] for v in row)]


def steps(needles: list[Needle]) -> list[int]:
    """Needles the yarn goes from each stitch to the next."""
    return [abs(b.index - a.index) for a, b in zip(needles, needles[1:], strict=False)]


PROFILES = [MachineProfile(), MachineProfile(rack_limit=2, sliders=False),
            MachineProfile(rack_limit=1, sliders=False)]


@pytest.mark.parametrize("decrease", [False, True], ids=["straight", "decrease"])
@pytest.mark.parametrize("finish", ["bind-off", "waste"])
@pytest.mark.parametrize("profile", PROFILES, ids=lambda p: f"rack{p.rack_limit}")
def test_far_stitch_is_brought_next_to_its_row(decrease, finish, profile):
    g = far_stitch(decrease=decrease)
    result = proved(g, profile, finish)[0]
    assert result.max_float <= MAX_FLOAT
    # neighbours on one bed are 2 apart at half gauge; round a tube's edge at most 3
    assert max(steps(stitch_needles(result, short_row(g)))) <= 3
    text = "\n".join(c for cs in result.program.comments.values() for c in cs)
    assert "brought together" in text


@pytest.mark.parametrize("decrease", [False, True], ids=["straight", "decrease"])
def test_far_stitch_program_is_accepted_by_the_peer(decrease):
    """The oracle: the independent machine model runs the program with no error and no
    hook or long-float warning (before the change: two long-float warnings, and the bed's
    "float" refusal)."""
    profile = MachineProfile()
    result = proved(far_stitch(decrease=decrease), profile)[0]
    verdict = peer_check(knitout_text(result.program), profile)
    assert verdict.ok, verdict.summary()
    assert verdict.hook_or_float_warnings == (), verdict.summary()


@pytest.mark.parametrize("max_float", [12, 20])
def test_the_limit_follows_the_profile(max_float):
    """A stitch 7 loops on (a 14-needle float) is left where it is under the default limit
    and brought next to the row when the profile allows only 12 needles; the bed checks the
    profile's limit either way."""
    g = far_stitch(far=7)
    result = proved(g, MachineProfile(max_float=max_float))[0]
    longest = max(steps(stitch_needles(result, short_row(g))))
    assert longest <= max_float
    assert (longest == 14) == (max_float == 20), longest


def test_rows_within_the_limit_are_unchanged():
    """A gap within the limits is left as it is (no transfer to close it)."""
    g = far_stitch(far=8)  # 16 needles: within MAX_FLOAT + 2 and max_float 20
    result = proved(g, MachineProfile())[0]
    text = "\n".join(c for cs in result.program.comments.values() for c in cs)
    assert "brought together" not in text
    assert max(steps(stitch_needles(result, short_row(g)))) == 16


# -- the cycle operations of planner.schedule.gaps ------------------------------------------

def _post(pattern: str) -> list[tuple[str, int]]:
    """``"nntn"`` -> [("n", 0), ("n", 1), ("t", 2), ("n", 3)]."""
    return [(c, i) for i, c in enumerate(pattern)]


def test_groups_and_gaps():
    post = _post("nnttnttn")
    assert groups(post) == [[0, 1], [4], [7]]
    targets = [Needle("f", 2 * i + 10) for i in range(len(post))]
    assert gap_lengths(post, targets) == [6, 6]
    assert long_gaps(post, targets, 5) == [0, 1]
    assert long_gaps(post, targets, 6) == []


@pytest.mark.parametrize(("gap", "forward", "want"), [
    (0, True, "nnnttttn"), (0, False, "ttnnnttn"), (1, True, "nnttnntt"),
    (1, False, "nnttttnn")])
def test_merge_groups(gap, forward, want):
    post = _post("nnttnttn")
    out = merge_groups(post, gap, forward)
    assert "".join(k for k, _ in out) == want
    assert sorted(out) == sorted(post)


def test_merge_groups_keeps_every_slot_and_the_order_of_the_others():
    rng = random.Random(11)
    for _ in range(300):
        post = _post("".join(rng.choice("nt") for _ in range(rng.randint(2, 14))))
        gs = groups(post)
        if len(gs) < 2:
            continue
        gap = rng.randrange(len(gs) - 1)
        forward = rng.random() < 0.5
        out = merge_groups(post, gap, forward)
        assert sorted(out) == sorted(post)  # no slot dropped or doubled
        moved = {post[i] for i in gs[gap + 1 if forward else gap]}
        assert [s for s in out if s not in moved] == [s for s in post if s not in moved]
        assert len(groups(out)) == len(gs) - 1
        joined = [post[i] for i in gs[gap] + gs[gap + 1]]
        i = out.index(joined[0])
        assert out[i:i + len(joined)] == joined  # the two groups now run one after the other


def test_merge_groups_refuses_a_gap_that_is_not_there():
    with pytest.raises(ValueError, match="gap 1 does not exist: the row has 2 groups"):
        merge_groups(_post("ntn"), 1, True)
