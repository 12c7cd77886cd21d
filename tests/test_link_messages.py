"""Application messages: every kind round-trips, bad payloads and versions give clear errors,
the error-code table is grouped and described."""

from __future__ import annotations

import hashlib

import pytest

from drivers.link import ProtocolVersionError, ReliableLink, transport_pair
from drivers.link.control import Control, pack_reject
from drivers.link.error_codes import DESCRIPTIONS, ErrorCode, ErrorGroup, describe, group_of
from drivers.link.errors import MessageFormatError
from drivers.link.messages import (
    KINDS,
    MESSAGE_TYPES,
    Abort,
    Bye,
    ByeAck,
    Clear,
    DeviceState,
    Error,
    FaultEvent,
    Hello,
    Ident,
    Ok,
    Pause,
    ProgressEvent,
    Rejected,
    Resume,
    Start,
    StateEvent,
    StatusReport,
    StatusRequest,
    UploadBegin,
    UploadChunk,
    UploadCommit,
    UploadReady,
    UploadVerify,
    VerifyReport,
    check_version,
    decode,
    encode,
    error_for,
    receive_message,
    send_message,
)

SHA = hashlib.sha256(b"sweater").digest()
SAMPLES = [
    Hello(), Ident(1, 0, "SWG091N2", 15, 540, "sim 1.0", 1 << 24), Ok(0x20),
    Error(ErrorCode.OFFSET_GAP, 0x22, "chunk at 900, have 512"),
    UploadBegin("sweater.dat", 123_456, SHA), UploadReady("sweater.dat", 4096),
    UploadChunk(4096, bytes(range(256))), UploadVerify("sweater.dat"),
    VerifyReport("sweater.dat", 123_456, SHA), UploadCommit("sweater.dat"),
    Start("sweater.dat", 17), Pause(), Resume(), Abort(), Clear(), StatusRequest(),
    StatusReport(DeviceState.KNITTING, "sweater.dat", 16, 400, 33, (3, 5), 0, 0),
    StatusReport(DeviceState.FAULT, "sweater.dat", 16, 400, 33, (3,), 0, 0x040A, SHA, 17,
                 "carriage jammed"),
    Hello(host="knit-station pid 7", host_id="station-a", session=99, flags=1, token="t"),
    StateEvent(DeviceState.PAUSED, DeviceState.KNITTING), ProgressEvent(17, 400, 35, (3,)),
    FaultEvent(ErrorCode.YARN_BREAK, 212, "carrier 3 yarn broke"), Bye(), ByeAck(),
]


def test_every_kind_round_trips_and_kinds_are_unique():
    assert {type(m) for m in SAMPLES} == set(MESSAGE_TYPES.values())
    for msg in SAMPLES:
        kind, payload = encode(msg)
        assert kind >= 0x10 and decode(kind, payload) == msg
    assert len(KINDS) == len({type(m) for m in SAMPLES})


def test_bad_payloads_name_the_field_and_kind():
    with pytest.raises(MessageFormatError, match="ends inside field 'offset'") as err:
        decode(UploadChunk.KIND, b"\x00\x01")
    assert err.value.kind == UploadChunk.KIND
    with pytest.raises(MessageFormatError, match="3 bytes after the last field"):
        decode(Ok.KIND, b"\x20abc")
    with pytest.raises(MessageFormatError, match="not UTF-8"):
        decode(UploadVerify.KIND, b"\x00\x02\xff\xfe")
    with pytest.raises(MessageFormatError, match="unknown message kind 0x99"):
        decode(0x99, b"")


def test_error_for_picks_unknown_type_or_bad_payload():
    try:
        decode(0x99, b"")
    except MessageFormatError as exc:
        assert error_for(exc, 0x99).code == ErrorCode.UNKNOWN_TYPE
    try:
        decode(Start.KIND, b"")
    except MessageFormatError as exc:
        reply = error_for(exc, Start.KIND)
        assert reply.code == ErrorCode.BAD_PAYLOAD and reply.request == Start.KIND


def test_ident_is_extensible_but_version_checked():
    kind, payload = encode(Ident(1, 3, "SWG", 15, 540, "fw", 1000))
    assert decode(kind, payload + b"future fields") == Ident(1, 3, "SWG", 15, 540, "fw", 1000)
    check_version(Ident(1, 7, "SWG", 15, 540, "fw", 1000))  # minor differences are fine
    with pytest.raises(ProtocolVersionError, match="speaks protocol 2.0, this host 1.1"):
        check_version(Ident(2, 0, "SWG", 15, 540, "fw 9", 1000))


def test_reject_frames_decode_to_rejected():
    got = decode(Control.REJECT, pack_reject(ErrorCode.UNKNOWN_TYPE, 0x99, 4, "what?"))
    assert got == Rejected(ErrorCode.UNKNOWN_TYPE, 0x99, 4, "what?")


def test_error_codes_are_grouped_and_all_described():
    for code in ErrorCode:
        assert group_of(code) is not None and code in DESCRIPTIONS
    assert group_of(ErrorCode.YARN_BREAK) is ErrorGroup.MACHINE
    assert describe(ErrorCode.OFFSET_GAP).startswith("0x0202 upload/offset-gap: chunk offset")
    assert describe(0x0999) == "0x0999 unknown-group: unknown code"
    assert Error(ErrorCode.NO_YARN, 0x30, "carrier 2").describe().endswith("(carrier 2)")


def test_send_and_receive_message_helpers_over_a_link():
    h, d = transport_pair()
    host, dev = ReliableLink(h), ReliableLink(d, initiator=False, accept_kinds=KINDS)
    try:
        host.wait_ready(2)
        send_message(host, UploadChunk(0, b"x" * 5000))
        assert receive_message(dev, 2) == UploadChunk(0, b"x" * 5000)
        assert receive_message(dev, 0.05) is None
    finally:
        host.close()
        dev.close()


def test_protocol_document_lists_every_error_code_in_its_group():
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[1] / "drivers" / "PROTOCOL.md").read_text()
    table = doc[doc.index("## 6. Error codes"):doc.index("## 7.")]
    rows = {int(line.split("|")[1].split()[0], 16): line for line in table.splitlines()
            if line.startswith("| 0x")}
    listed = {int(word, 16) for line in rows.values() for word in line.split()
              if word.startswith("0x0") and len(word) == 6}
    assert listed == {int(code) for code in ErrorCode}
    for code in ErrorCode:
        assert f"0x{int(code):04X}" in rows[group_of(code)]
    assert group_of(ErrorCode.MACHINE_RULE) is ErrorGroup.MACHINE


def test_a_protocol_1_0_hello_still_decodes_with_defaults():
    payload = bytes([1, 0]) + (12).to_bytes(2, "big") + b"knit-station"
    assert decode(Hello.KIND, payload) == Hello(1, 0, "knit-station")
