"""ReliableLink: responses to damaged / unknown / out-of-window frames, lossy streams,
reattach, version mismatch."""

from __future__ import annotations

import os
import threading
import time

import pytest

from drivers.link import (
    FaultyTransport,
    LinkDisconnected,
    LinkTimeout,
    ProtocolVersionError,
    ReliableLink,
    transport_pair,
)
from drivers.link.control import Control, Decision, SyncInfo, unpack_reject
from drivers.link.error_codes import ErrorCode
from drivers.link.frame import FLAG_FIRST, FLAG_MORE, Frame, FrameDecoder, encode_frame
from drivers.link.slip import END


class RawPeer:
    """Plays the host by hand: writes crafted frames, reads the link's answers."""

    def __init__(self, transport):
        self.t = transport
        self.dec = FrameDecoder()
        self.epoch = 1

    def send(self, frame: Frame) -> None:
        self.t.write(encode_frame(frame))

    def frames(self, wait: float = 0.3) -> list[Frame]:
        out, deadline = [], time.monotonic() + wait
        while time.monotonic() < deadline:
            out += [f for f in self.dec.feed(self.t.read(4096, 0.02)) if isinstance(f, Frame)]
        return out

    def sync(self, major: int = 1) -> SyncInfo:
        info = SyncInfo(major, 0, 1234, 0, 0, 0, 0, self.epoch, 16, 1024)
        self.send(Frame(Control.SYNC, 0, 0, info.pack()))
        acks = [f for f in self.frames() if f.kind == Control.SYNC_ACK]
        assert len(acks) == 1
        return SyncInfo.unpack(acks[0].payload)

    def data(self, seq: int, payload: bytes = b"x", kind: int = 0x40) -> bytes:
        return encode_frame(Frame(kind, seq, 0, payload, self.epoch))


@pytest.fixture
def device():
    host_end, dev_end = transport_pair()
    link = ReliableLink(dev_end, initiator=False, window=8, accept_kinds={0x40})
    peer = RawPeer(host_end)
    reply = peer.sync()
    assert reply.decision == Decision.RESET
    yield link, peer
    link.close()


def test_good_frame_is_delivered_and_acked(device):
    link, peer = device
    peer.t.write(peer.data(0, b"hello"))
    msg = link.receive(1.0)
    assert (msg.kind, msg.payload) == (0x40, b"hello")
    acks = [f for f in peer.frames() if f.kind == Control.ACK]
    assert acks and acks[-1].ack == 1


def test_wrong_crc_gets_a_nak_and_is_not_delivered(device):
    link, peer = device
    wire = bytearray(peer.data(0, b"hello"))
    wire[-2] ^= 0x01
    peer.t.write(bytes(wire))
    naks = [f for f in peer.frames() if f.kind == Control.NAK]
    assert len(naks) == 1 and naks[0].ack == 0
    assert link.receive(0.05) is None
    assert link.stats.crc_errors == 1


def test_truncated_frame_gets_a_nak(device):
    link, peer = device
    wire = peer.data(0, b"hello world")
    peer.t.write(wire[:-5] + bytes([END]))
    assert [f.kind for f in peer.frames()] == [Control.NAK]
    assert link.stats.frame_errors == 1 and link.stats.crc_errors == 0


def test_unknown_type_gets_a_reject_error_and_is_acked(device):
    link, peer = device
    peer.t.write(peer.data(0, b"?", kind=0x99))
    frames = peer.frames()
    rejects = [f for f in frames if f.kind == Control.REJECT]
    assert len(rejects) == 1
    code, kind, seq, text = unpack_reject(rejects[0].payload)
    assert (code, kind, seq) == (ErrorCode.UNKNOWN_TYPE, 0x99, 0) and "0x99" in text
    assert max(f.ack for f in frames if f.kind == Control.ACK) == 1  # consumed: no resend loop
    assert link.receive(0.05) is None


def test_out_of_window_sequence_is_ignored_but_reacked(device):
    link, peer = device
    peer.t.write(peer.data(20, b"far ahead"))  # window is 8
    acks = [f for f in peer.frames() if f.kind == Control.ACK]
    assert acks and acks[-1].ack == 0 and acks[-1].payload == bytes(4)
    assert link.receive(0.05) is None
    assert link.stats.out_of_window == 1


def test_gap_is_held_then_delivered_in_order_and_duplicates_dropped(device):
    link, peer = device
    peer.t.write(peer.data(1, b"second"))
    ack = [f for f in peer.frames() if f.kind == Control.ACK][-1]
    assert ack.ack == 0 and int.from_bytes(ack.payload, "big") == 1  # holds seq 1
    peer.t.write(peer.data(0, b"first") + peer.data(0, b"first"))
    assert [link.receive(1.0).payload for _ in range(2)] == [b"first", b"second"]
    assert link.receive(0.05) is None
    assert link.stats.duplicates == 1


def test_a_message_torn_by_a_lost_link_is_dropped_not_joined_to_the_next(device):
    """A sender that lost the link inside a message never sends its other fragments; its next
    message starts with FLAG_FIRST, so the receiver drops the torn one instead of joining the
    two (which once delivered a HELLO with 2 kB of upload data in front of it)."""
    link, peer = device
    first = Frame(0x40, 0, 0, b"chunk part 1 ", peer.epoch, flags=FLAG_FIRST | FLAG_MORE)
    whole = Frame(0x40, 1, 0, b"hello", peer.epoch, flags=FLAG_FIRST)
    peer.t.write(encode_frame(first) + encode_frame(whole))
    msg = link.receive(1.0)
    assert (msg.kind, msg.payload) == (0x40, b"hello")
    assert link.stats.torn == 1 and link.receive(0.05) is None
    more = Frame(0x40, 2, 0, b"a ", peer.epoch, flags=FLAG_FIRST | FLAG_MORE)
    rest = Frame(0x40, 3, 0, b"b", peer.epoch)  # fragments of one message still join
    peer.t.write(encode_frame(more) + encode_frame(rest))
    assert link.receive(1.0).payload == b"a b" and link.stats.torn == 1


def test_stale_epoch_frames_are_ignored(device):
    link, peer = device
    peer.t.write(encode_frame(Frame(0x40, 0, 0, b"old", epoch=0)))
    assert link.receive(0.2) is None and link.stats.stale == 1


def _pump(links, count, size, seed=0):
    host, dev = links
    rnd = os.urandom  # content does not matter, order and integrity do
    data = [rnd(size) for _ in range(count)]
    got: list[bytes] = []

    def rx():
        while len(got) < count:
            m = dev.receive(10.0)
            if m is None:
                return
            got.append(m.payload)

    t = threading.Thread(target=rx)
    t.start()
    for p in data:
        host.send(0x40, p, timeout=20)
    host.flush(30)
    t.join(30)
    return data, got


def test_large_stream_with_corruption_and_drops_arrives_intact_in_order():
    h, d = transport_pair()
    # one wrapper damages both directions: 1 % of bytes corrupted, 0.1 % lost, each way
    host = ReliableLink(FaultyTransport(h, corrupt_rate=0.01, drop_rate=0.001, seed=1))
    dev = ReliableLink(d, initiator=False)
    try:
        data, got = _pump((host, dev), 200, 900)
        assert got == data
        s = host.stats
        assert s.retransmits > 0 and dev.stats.frame_errors > 0 and s.srtt is not None
        assert dev.stats.messages_in == 200
    finally:
        host.close()
        dev.close()


@pytest.mark.slow
def test_one_percent_byte_loss_both_ways_still_delivers_in_order():
    h, d = transport_pair()
    host = ReliableLink(FaultyTransport(h, drop_rate=0.01, seed=3))
    dev = ReliableLink(d, initiator=False)
    try:
        data, got = _pump((host, dev), 40, 700)
        assert got == data
        assert host.stats.frame_payload < 1024  # frames shrank on the lossy line
    finally:
        host.close()
        dev.close()


def test_reattach_after_disconnect_keeps_frames_in_flight():
    h, d = transport_pair()
    host = ReliableLink(FaultyTransport(h, disconnect_every=40_000), window=8)
    dev = ReliableLink(d, initiator=False)
    data = [os.urandom(1000) for _ in range(100)]
    got: list[bytes] = []
    try:
        for p in data:
            while True:
                try:
                    host.send(0x40, p, timeout=5)
                    break
                except LinkDisconnected:
                    h, d = transport_pair()
                    dev.reattach(d)
                    assert host.reattach(FaultyTransport(h, disconnect_every=40_000)) is True
            while (m := dev.receive(0)) is not None:
                got.append(m.payload)
        while True:
            try:
                host.flush(5)
                break
            except LinkDisconnected:
                h, d = transport_pair()
                dev.reattach(d)
                host.reattach(h)
        while (m := dev.receive(0.2)) is not None:
            got.append(m.payload)
        assert got == data
        assert host.stats.syncs >= 3 and host.stats.resets == 0
    finally:
        host.close()
        dev.close()


def test_reattach_to_a_restarted_peer_resets_sequences():
    h, d = transport_pair()
    host = ReliableLink(h)
    dev = ReliableLink(d, initiator=False)
    host.send(0x40, b"one")
    assert dev.receive(1.0).payload == b"one"
    dev.close()  # the device "reboots": a new link object knows nothing
    h, d = transport_pair()
    dev2 = ReliableLink(d, initiator=False)
    try:
        assert host.reattach(h) is False
        host.send(0x40, b"two")
        assert dev2.receive(1.0).payload == b"two"
        assert host.stats.resets == 1
    finally:
        host.close()
        dev2.close()


def test_version_mismatch_gives_one_error_and_no_hang():
    h, d = transport_pair()
    dev = ReliableLink(d, initiator=False, version=(2, 0))
    host = ReliableLink(h)
    try:
        t0 = time.monotonic()
        with pytest.raises(ProtocolVersionError, match="2.0.*1.1"):
            host.wait_ready(5.0)
        assert time.monotonic() - t0 < 1.0
        with pytest.raises(ProtocolVersionError):  # the same single error, not a retry loop
            host.send(0x40, b"x", timeout=0.5)
        assert host.stats.syncs == 1
    finally:
        host.close()
        dev.close()


def test_silent_peer_gives_a_timeout_not_a_hang():
    h, _d = transport_pair()
    host = ReliableLink(h)
    try:
        with pytest.raises(LinkTimeout, match="synchronise"):
            host.wait_ready(0.3)
    finally:
        host.close()


def test_send_rejects_bad_kind_and_oversized_payload():
    h, d = transport_pair()
    host, dev = ReliableLink(h, max_message=64), ReliableLink(d, initiator=False)
    try:
        host.wait_ready(2)
        with pytest.raises(ValueError, match="0x10..0xFF"):
            host.send(0x01, b"")
        with pytest.raises(ValueError, match="exceeds the link limit"):
            host.send(0x40, bytes(65))
    finally:
        host.close()
        dev.close()
