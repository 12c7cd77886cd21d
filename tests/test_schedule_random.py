"""Random tubes (width changes, short-row stacks anywhere round the tube): every program passes
the virtual-bed check and the fidelity proof, for both finishes and several profiles."""

from __future__ import annotations

import random

import pytest

from planner.knitgraph.check import check_knitgraph
from planner.knitgraph.graph import KnitGraph
from planner.knitout.bed import VirtualBed
from planner.profile import MachineProfile
from planner.schedule import schedule_knitgraph
from planner.schedule.fidelity import prove_fidelity
from planner.schedule.generators import GraphMaker


def random_tube(seed: int) -> KnitGraph:
    rng = random.Random(seed)
    gm = GraphMaker()
    width = rng.randint(6, 16)
    top = gm.row(width, 0.0, closed=True)
    y = 1.0
    for _ in range(rng.randint(3, 8)):
        if rng.random() < 0.35 and len(top) >= 6:
            # a stack of short rows on an arc that may cross the row's seam
            start = rng.randrange(len(top))
            length = rng.randint(2, len(top) - 2)
            for _ in range(rng.randint(1, 3)):
                row = gm.row(length, y, closed=False)
                for j, v in enumerate(row):
                    pos = (start + j) % len(top)
                    gm.wale(top[pos], v)
                    top[pos] = v
                y += 1
                if length <= 3:
                    break
                start, length = start + 1, length - 2
        else:
            new = max(4, min(24, len(top) + rng.randint(-3, 3)))
            while abs(new - len(top)) > min(new, len(top)) - 2:
                new += 1 if new < len(top) else -1
            row = gm.row(new, y, closed=True)
            gm.connect(top, row)
            top = row
            y += 1
    return gm.graph()


@pytest.mark.parametrize("seed", range(24))
def test_random_tube(seed):
    g = random_tube(seed)
    assert check_knitgraph(g).ok
    profiles = [MachineProfile(), MachineProfile(rack_limit=2, sliders=False)]
    for profile in profiles:
        for finish in ("bind-off", "waste"):
            result = schedule_knitgraph(g, profile, finish=finish)
            fabric = VirtualBed(profile).run(result.program)
            report = prove_fidelity(g, result.program, profile, fabric=fabric)
            assert report.wale_links == len(g.wale_edges())
            assert fabric.max_abs_rack <= profile.rack_limit


@pytest.mark.parametrize("seed", [0, 1, 3, 12, 14, 26, 28, 60])
def test_random_tube_rack_1_without_sliders(seed):
    # courses whose transfers blocked each other at rack 1 without sliders (loops waiting on
    # each other's destinations, a loop that stays in the way): now untangled
    g = random_tube(seed)
    profile = MachineProfile(rack_limit=1, sliders=False)
    result = schedule_knitgraph(g, profile)
    fabric = VirtualBed(profile).run(result.program)
    prove_fidelity(g, result.program, profile, fabric=fabric)
    assert fabric.max_abs_rack <= 1
