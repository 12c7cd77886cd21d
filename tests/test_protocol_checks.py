"""``planner.knitout.protocol_checks``: protocol ``isinstance`` answers are the same inside the
block as outside (plain CPython is the oracle), the stdlib is put back however blocks end,
nest or overlap in threads, and the peer's verdicts are the same with and without it."""

from __future__ import annotations

import contextlib
import threading
import typing
from typing import Protocol, runtime_checkable

import pytest
from test_peer import AGREE, HEAD

from planner.knitout import knitout_text
from planner.knitout import peer as peer_module
from planner.knitout.peer import peer_check
from planner.knitout.protocol_checks import NEEDED, protocol_checks_cached
from planner.profile import MachineProfile
from planner.schedule import generators as gen
from planner.schedule import schedule_knitgraph


@runtime_checkable
class Sized(Protocol):
    size: int

    def grow(self) -> None: ...


class Plain(Protocol):  # not runtime checkable: isinstance must raise TypeError
    size: int


class Nominal(Sized):
    def __init__(self) -> None:
        self.size = 1

    def grow(self) -> None:
        self.size += 1


class NominalBlocked(Sized):  # derives from it but blocks the method: still an instance
    grow = None  # type: ignore[assignment]


class Structural:  # matches without deriving
    def __init__(self) -> None:
        self.size = 2

    def grow(self) -> None:
        self.size += 1


class StructuralBlocked(Structural):  # a blocked method: not an instance
    grow = None  # type: ignore[assignment]


class Missing:  # has the method but no ``size``: not an instance
    def grow(self) -> None:
        self.size = 0


OBJECTS = [Nominal(), NominalBlocked(), Structural(), StructuralBlocked(), Missing(), 3, None]


def answers() -> list[bool]:
    return [isinstance(o, Sized) for o in OBJECTS]


def originals() -> tuple:
    return typing._get_protocol_attrs, typing._ProtocolMeta.__instancecheck__  # noqa: SLF001


def test_answers_inside_the_block_are_plain_cpythons():
    plain = answers()
    assert plain == [True, True, True, False, False, False, False]
    with protocol_checks_cached():
        assert answers() == plain
        assert answers() == plain  # the second time from the cache
        with pytest.raises(TypeError):
            isinstance(Nominal(), Plain)
    assert answers() == plain


@pytest.mark.skipif(not NEEDED, reason="on CPython >= 3.12 the block swaps nothing")
def test_the_stdlib_is_swapped_inside_and_put_back_after():
    before = originals()
    with protocol_checks_cached():
        inside = originals()
        assert inside[0] is not before[0] and inside[1] is not before[1]
        with protocol_checks_cached():  # nested: the same swap, not a swap of the swap
            assert originals() == inside
        assert originals() == inside
    assert originals() == before
    with contextlib.suppress(RuntimeError), protocol_checks_cached():
        raise RuntimeError("a failing peer run")
    assert originals() == before


def test_overlapping_blocks_in_threads_leave_the_stdlib_as_it_was():
    before = originals()
    plain = answers()
    wrong: list[str] = []
    start = threading.Barrier(4)

    def run(n: int) -> None:
        start.wait()
        for _ in range(50 + 13 * n):
            with protocol_checks_cached():
                if answers() != plain:
                    wrong.append(f"thread {n}")

    threads = [threading.Thread(target=run, args=(n,)) for n in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert wrong == []
    assert originals() == before


def programs() -> list[str]:
    out = [HEAD + body for body, _ in AGREE]  # errors and hook / float warnings among them
    for graph in (gen.cactus(12, 4, 3, 3), gen.split(16, 3, 3)):
        out.append(knitout_text(schedule_knitgraph(graph, MachineProfile()).program))
    return out


def test_the_peer_says_the_same_without_the_block(monkeypatch):
    fast = [peer_check(text) for text in programs()]
    monkeypatch.setattr(peer_module, "protocol_checks_cached", contextlib.nullcontext)
    slow = [peer_check(text) for text in programs()]
    assert fast == slow
    assert any(v.errors for v in slow) and any(v.warnings for v in slow)
    assert any(v.ok and v.passes for v in slow)
