"""The in-memory transport pair and the fault-injection wrapper."""

from __future__ import annotations

import pytest

from drivers.link import FaultyTransport, LinkDisconnected, transport_pair


def test_pair_carries_bytes_both_ways_and_times_out_empty():
    a, b = transport_pair()
    a.write(b"ping")
    assert b.read(10, 1.0) == b"ping"
    b.write(b"pong")
    assert a.read(2, 1.0) == b"po" and a.read(10, 1.0) == b"ng"
    assert a.read(10, 0.01) == b""


def test_closing_one_end_breaks_the_other():
    a, b = transport_pair()
    a.close()
    with pytest.raises(LinkDisconnected):
        b.read(1, 0.1)
    with pytest.raises(LinkDisconnected):
        b.write(b"x")
    with pytest.raises(LinkDisconnected):
        a.write(b"x")


def test_faulty_transport_is_reproducible_and_counts():
    runs = []
    for _ in range(2):
        a, b = transport_pair(capacity=None)
        f = FaultyTransport(a, corrupt_rate=0.05, drop_rate=0.05, seed=42)
        f.write(bytes(10_000))
        got = b.read(20_000, 1.0)
        runs.append(got)
        assert f.dropped > 300 and f.corrupted > 300
        assert len(got) == 10_000 - f.dropped
        assert sum(1 for x in got if x) == f.corrupted  # corruption always changes the byte
    assert runs[0] == runs[1]


def test_disconnect_every_cuts_after_that_many_bytes():
    a, b = transport_pair()
    f = FaultyTransport(a, disconnect_every=100)
    f.write(b"x" * 60)
    with pytest.raises(LinkDisconnected):
        f.write(b"y" * 60)
    assert b.read(200, 0.5) == b"x" * 60 + b"y" * 40
    with pytest.raises(LinkDisconnected):
        b.read(1, 0.1)


def test_faulty_transport_rejects_bad_settings():
    a, _ = transport_pair()
    with pytest.raises(ValueError, match="corrupt_rate"):
        FaultyTransport(a, corrupt_rate=1.5)
    with pytest.raises(ValueError, match="disconnect_every"):
        FaultyTransport(a, disconnect_every=0)
    with pytest.raises(ValueError, match="direction"):
        FaultyTransport(a, direction="sideways")
