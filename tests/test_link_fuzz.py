"""A live link survives any frame the other end sends (issue 13, item 6, link frames): frames
with a good CRC but arbitrary kinds, flags, sequence numbers and payloads (SYNC, ACK, REJECT
and data) never stop the link's reader thread; afterwards it still answers a fresh SYNC. The
pure readers (frame decoder, message and SYNC payloads) are fuzzed in test_fuzz_readers.py;
this is the same bytes arriving at a running ``ReliableLink``."""

from __future__ import annotations

import time

from fuzz_mutations import damaged
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drivers.link import ReliableLink, transport_pair
from drivers.link.control import Control, Decision, SyncInfo, pack_reject
from drivers.link.frame import Frame, FrameDecoder, encode_frame

SYNC = SyncInfo(1, 0, 1234, 0, 0, 0, 0, 1, 16, 1024)
PAYLOADS = [SYNC.pack(), SyncInfo(1, 0, 99, 0, 0, 3, 1, 2, 16, 1024, 1).pack(),
            b"\x00\x00\x00\x05", pack_reject(3, 0x40, 2, "bad"), b"hello"]


@st.composite
def hostile_frame(draw) -> Frame:
    kind = draw(st.one_of(st.sampled_from([int(c) for c in Control] + [0x40, 0x99]),
                          st.integers(0, 255)))
    return Frame(kind, seq=draw(st.integers(0, 0xFFFF)), ack=draw(st.integers(0, 0xFFFF)),
                 payload=draw(damaged(PAYLOADS, text=False, max_random=64)),
                 epoch=draw(st.sampled_from([1, 1, draw(st.integers(0, 255))])),
                 flags=draw(st.integers(0, 255)), fec=draw(st.booleans()))


def answers(transport, decoder: FrameDecoder, kind: int, wait: float = 2.0,
            epoch: int | None = None) -> list[Frame]:
    """Frames of ``kind`` (a SYNC_ACK: for ``epoch``) that arrive within ``wait`` seconds."""
    found: list[Frame] = []
    deadline = time.monotonic() + wait
    while not found and time.monotonic() < deadline:
        found = [f for f in decoder.feed(transport.read(4096, 0.02))
                 if isinstance(f, Frame) and f.kind == kind
                 and (epoch is None or SyncInfo.unpack(f.payload).epoch == epoch)]
    return found


@settings(max_examples=15, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(frames=st.lists(hostile_frame(), min_size=1, max_size=12))
def test_device_link_survives_any_frames_with_a_good_crc(frames):
    host_end, dev_end = transport_pair()
    link = ReliableLink(dev_end, initiator=False, window=8, accept_kinds={0x40})
    decoder = FrameDecoder()
    try:
        host_end.write(encode_frame(Frame(Control.SYNC, 0, 0, SYNC.pack())))
        assert answers(host_end, decoder, Control.SYNC_ACK)
        for frame in frames:
            host_end.write(encode_frame(frame))
        while link.receive(0.05) is not None:  # whatever was delivered, take it
            pass
        fresh = SyncInfo(1, 0, 4321, 0, 0, 0, 0, 7, 16, 1024)
        host_end.write(encode_frame(Frame(Control.SYNC, 0, 0, fresh.pack())))
        # the reader thread is still there: it answers the fresh SYNC
        assert answers(host_end, decoder, Control.SYNC_ACK, epoch=7)
    finally:
        link.close()


def test_host_link_ignores_a_sync_ack_with_an_unknown_decision():
    """It used to raise ValueError in the reader thread (``Decision(7)``), so the link never
    became ready even when a good SYNC_ACK followed."""
    host_end, dev_end = transport_pair()
    link = ReliableLink(host_end, initiator=True)
    decoder = FrameDecoder()
    try:
        [sync] = answers(dev_end, decoder, Control.SYNC)[:1]
        mine = SyncInfo.unpack(sync.payload)
        bad = SyncInfo(1, 0, 555, mine.link_id, 0, 0, 0, mine.epoch, 16, 1024, 7)
        good = SyncInfo(1, 0, 555, mine.link_id, 0, 0, 0, mine.epoch, 16, 1024, Decision.RESET)
        dev_end.write(encode_frame(Frame(Control.SYNC_ACK, 0, 0, bad.pack())))
        dev_end.write(encode_frame(Frame(Control.SYNC_ACK, 0, 0, good.pack())))
        link.wait_ready(3.0)
        assert link.connected and link.stats.stale >= 1
    finally:
        link.close()
