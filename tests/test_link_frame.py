"""Frame codec: CRC variant, SLIP stuffing, the pure decoder's answers, fuzzing."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from drivers.link import fec
from drivers.link.crc import CHECK_VALUE, crc32
from drivers.link.frame import (
    Frame,
    FrameDecoder,
    FrameErrorKind,
    Status,
    encode_frame,
    parse_frame,
)
from drivers.link.slip import END, ESC, slip_decode, slip_encode


def test_crc_is_crc32_iso_hdlc_by_its_check_value():
    assert crc32(b"123456789") == CHECK_VALUE == 0xCBF43926
    assert crc32(b"") == 0


def test_slip_round_trip_with_every_special_byte():
    body = bytes([END, ESC, 0xDC, 0xDD, 0, END, END, ESC])
    wire = slip_encode(body)
    assert wire[0] == END and wire[-1] == END and END not in wire[1:-1]
    assert slip_decode(wire[1:-1]) == body


def test_frame_round_trip_plain_and_fec():
    for use_fec in (False, True):
        f = Frame(0x22, seq=65535, ack=7, payload=bytes(range(256)) * 3, epoch=9, fec=use_fec)
        parsed = parse_frame(encode_frame(f))
        assert parsed.status is Status.FRAME
        got = parsed.frame
        assert (got.kind, got.seq, got.ack, got.payload, got.epoch, got.fec) == (
            0x22, 65535, 7, f.payload, 9, use_fec)


def test_wrong_crc_is_reported_as_bad_crc():
    wire = bytearray(encode_frame(Frame(0x30, 1, 0, b"hello")))
    wire[-2] ^= 0x01  # last CRC byte (no special bytes in this frame)
    parsed = parse_frame(bytes(wire))
    assert parsed.status is Status.RESYNC and parsed.error is FrameErrorKind.BAD_CRC
    assert parsed.consumed == len(wire)


def test_truncated_frame_is_reported_as_truncated():
    wire = encode_frame(Frame(0x30, 1, 0, b"hello world"))
    cut = wire[:-4] + bytes([END])  # lose three bytes, keep the closing END
    assert parse_frame(cut).error is FrameErrorKind.TRUNCATED
    assert parse_frame(bytes([END, 0x4B, 1, 2, END])).error is FrameErrorKind.TRUNCATED


def test_incomplete_frame_needs_more_and_then_decodes():
    wire = encode_frame(Frame(0x40, 3, 4, b"abc"))
    dec = FrameDecoder()
    assert dec.feed(wire[:5]) == []
    out = dec.feed(wire[5:])
    assert len(out) == 1 and out[0].payload == b"abc"


def test_decoder_resyncs_after_garbage_and_counts_it():
    good = encode_frame(Frame(0x41, 1, 0, b"after"))
    dec = FrameDecoder()
    out = dec.feed(bytes([END, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, END]) + good)
    assert [type(x) for x in out] == [FrameErrorKind, Frame]
    assert out[1].payload == b"after"
    assert dec.counts.total_errors == 1 and dec.counts.frames == 1


def test_bad_escape_and_oversize():
    assert parse_frame(bytes([END, ESC, 0x01, END])).error is FrameErrorKind.BAD_ESCAPE
    dec = FrameDecoder(max_payload=32)
    out = dec.feed(bytes([END]) + b"\x01" * 2000)
    assert out == [FrameErrorKind.OVERSIZE]


def test_fec_repairs_damage_plain_frame_cannot():
    rng = random.Random(5)
    payload = bytes(rng.randrange(256) for _ in range(600))
    body_len = len(encode_frame(Frame(0x22, 0, 0, payload, fec=True)))
    wire = bytearray(encode_frame(Frame(0x22, 0, 0, payload, fec=True)))
    hits = 0
    for pos in range(20, body_len - 20, 97):  # about one byte in a hundred
        if wire[pos] not in (END, ESC) and wire[pos] ^ 0x5A not in (END, ESC):
            wire[pos] ^= 0x5A
            hits += 1
    parsed = parse_frame(bytes(wire))
    assert parsed.status is Status.FRAME and parsed.frame.payload == payload
    assert parsed.frame.corrected == hits > 0


def test_reed_solomon_corrects_up_to_eight_per_block_and_refuses_more():
    rng = random.Random(11)
    data = bytes(rng.randrange(256) for _ in range(239))
    coded = bytearray(fec.encode(data))
    for pos in rng.sample(range(255), 8):
        coded[pos] ^= rng.randrange(1, 256)
    assert fec.decode(bytes(coded)) == (data, 8)
    refused = 0
    for trial in range(20):
        bad = bytearray(fec.encode(data))
        for pos in random.Random(trial).sample(range(255), 12):
            bad[pos] ^= 0xFF
        out = fec.decode(bytes(bad))
        assert out is None or out[0] != data  # never claims the original from 12 errors
        refused += out is None
    assert refused >= 18


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=600))
def test_fuzz_decoder_never_raises_on_garbage(data):
    dec = FrameDecoder(max_payload=256)
    out = dec.feed(data)
    assert all(isinstance(x, (Frame, FrameErrorKind)) for x in out)
    assert dec.counts.frames + dec.counts.total_errors == len(out)


@settings(max_examples=200, deadline=None)
@given(st.binary(min_size=0, max_size=300), st.lists(st.integers(0, 10_000), max_size=8),
       st.booleans())
def test_fuzz_damaged_frames_give_errors_or_the_true_frame(payload, hits, use_fec):
    original = Frame(0x22, 5, 6, payload, fec=use_fec)
    wire = bytearray(encode_frame(original))
    for h in hits:
        wire[h % len(wire)] ^= (h % 255) + 1
    dec = FrameDecoder(max_payload=512)
    for event in dec.feed(bytes(wire)) + dec.feed(bytes([END])):
        if isinstance(event, Frame):  # whatever decodes passed the CRC: the true frame
            assert (event.kind, event.seq, event.payload) == (0x22, 5, payload)


def _fec_wire_with_escapes():
    payload = bytes([END, 1, 2, ESC, 3] * 100)  # many escape pairs on the wire
    return payload, bytearray(encode_frame(Frame(0x22, 3, 4, payload, fec=True)))


def test_fec_repairs_a_damaged_escape_pair_that_shifts_the_body():
    payload, wire = _fec_wire_with_escapes()
    for damaged_first in (True, False):
        w = bytearray(wire)
        p = w.index(bytes([ESC, 0xDC]), 300)
        w[p if damaged_first else p + 1] = 0x41  # ESC lost, or its partner changed: +1 byte
        parsed = parse_frame(bytes(w))
        assert parsed.status is Status.FRAME and parsed.frame.payload == payload
    w = bytearray(wire)
    p = next(i for i in range(400, len(w)) if w[i] == 0x01 and w[i + 1] == 0x02)
    w[p:p + 2] = bytes([ESC, 0xDC])  # two bytes become an escape pair: one byte short
    parsed = parse_frame(bytes(w))
    assert parsed.status is Status.FRAME and parsed.frame.payload == payload


def test_shift_repair_gives_up_on_a_plain_frame_and_on_a_lost_byte_run():
    payload, wire = _fec_wire_with_escapes()
    del wire[200:230]  # 30 bytes gone: beyond any repair
    assert parse_frame(bytes(wire)).error is FrameErrorKind.FEC_FAILED
    plain = bytearray(encode_frame(Frame(0x22, 3, 4, payload)))
    p = plain.index(bytes([ESC, 0xDC]), 100)
    plain[p] = 0x41
    assert parse_frame(bytes(plain)).status is Status.RESYNC
