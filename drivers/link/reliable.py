"""Reliable, ordered message delivery over any ``Transport`` (both ends use this class).

Selective repeat with a window of at most 32 frames: every application frame carries a 16-bit
sequence number; the receiver delivers in order, holds frames that arrive after a gap and answers
with ACK frames (cumulative ``ack`` = next sequence expected, plus a 32-bit bitmap of held frames
beyond it). Losses are repaired three ways: a frame is resent when a frame sent after it is
reported held (gap), when the receiver NAKs a damaged frame, and when its timer (RTO, see
``rtt.py``) runs out. Duplicates are acknowledged again and dropped. Forward error correction is
switched on by itself while the line is noisy (``fec="auto"``).

The *initiator* (the host) starts a SYNC exchange on every new transport; the *responder* (the
device) answers any SYNC. The exchange checks the protocol version (``ProtocolVersionError`` on a
different major, immediately), agrees an epoch (frames of older epochs are ignored), and decides
whether the frames in flight survive (both sides still know each other) or sequences restart
(one side restarted). Two threads per link: a reader (decodes, acknowledges, runs the timers) and
a writer (the only one that writes to the transport, so acknowledgements never wait behind a
blocked write).
"""

from __future__ import annotations

import dataclasses
import random
import threading
import time
from collections import deque
from collections.abc import Callable, Container
from dataclasses import dataclass

from drivers.link.control import (
    FIRST_APP_KIND,
    PROTOCOL_VERSION,
    Control,
    Decision,
    SyncInfo,
    pack_reject,
)
from drivers.link.error_codes import ErrorCode
from drivers.link.errors import (
    LinkDisconnected,
    LinkError,
    LinkTimeout,
    MessageFormatError,
    ProtocolVersionError,
)
from drivers.link.frame import (
    FLAG_FIRST,
    FLAG_MORE,
    SEQ_MOD,
    Frame,
    FrameDecoder,
    FrameErrorKind,
    encode_frame,
)
from drivers.link.rtt import RttEstimator
from drivers.link.transport import Transport

MAX_WINDOW = 32
_HALF = SEQ_MOD // 2


@dataclass(frozen=True)
class Message:
    """One application message as delivered: its kind and payload (``messages.py`` decodes)."""

    kind: int
    payload: bytes


@dataclass
class LinkStats:
    bytes_in: int = 0
    bytes_out: int = 0
    frames_in: int = 0
    frames_out: int = 0
    messages_in: int = 0
    messages_out: int = 0
    retransmits: int = 0
    timeouts: int = 0
    crc_errors: int = 0
    frame_errors: int = 0  # every damaged frame, CRC errors included
    fec_corrected: int = 0  # bytes repaired by forward error correction
    duplicates: int = 0
    torn: int = 0  # messages cut short by a sender that lost the link mid-message (dropped)
    out_of_window: int = 0
    stale: int = 0  # frames of another epoch, or before synchronisation
    naks_sent: int = 0
    naks_received: int = 0
    rejected_sent: int = 0
    rejected_received: int = 0
    syncs: int = 0
    resets: int = 0
    fec_active: bool = False
    frame_payload: int = 0  # current fragment size
    srtt: float | None = None
    rttvar: float = 0.0
    rto: float = 0.0


@dataclass
class _Outstanding:
    kind: int
    payload: bytes
    flags: int = 0
    first_sent: float = 0.0
    last_sent: float = 0.0
    count: int = 0
    order: int = 0
    sacked: bool = False
    queued: bool = False


def _dist(a: int, b: int) -> int:
    """Steps from ``b`` forward to ``a`` modulo the sequence space."""
    return (a - b) % SEQ_MOD


class ReliableLink:
    """Reliable in-order messages over ``transport``; see the module docstring.

    ``accept_kinds``: application kinds this side understands (others get a REJECT with
    UNKNOWN_TYPE); ``None`` accepts every kind >= 0x10. ``fec``: "auto", "on" or "off".
    ``dead_after``: seconds a frame may stay unacknowledged before the link is declared dead
    (``LinkTimeout``).
    """

    def __init__(self, transport: Transport, *, initiator: bool = True, window: int = 16,
                 max_payload: int = 1024, max_message: int = 1 << 20, fec: str = "auto",
                 initial_rto: float = 1.0, min_rto: float = 0.02, max_rto: float = 3.0,
                 dead_after: float = 15.0, max_in_flight: int = 6144,
                 accept_kinds: Container[int] | None = None, poll: float = 0.01,
                 version: tuple[int, int] = PROTOCOL_VERSION, seed: int | None = None):
        if not 1 <= window <= MAX_WINDOW:
            raise ValueError(f"window must be within 1..{MAX_WINDOW}, got {window}")
        if not 16 <= max_payload <= 0xFFFF:
            raise ValueError(f"max_payload must be within 16..65535, got {max_payload}")
        if fec not in ("auto", "on", "off"):
            raise ValueError(f"fec must be 'auto', 'on' or 'off', got {fec!r}")
        self.initiator = initiator
        self.window = window
        self.max_payload = max_payload
        self.max_message = max_message
        self.max_in_flight = max_in_flight
        self._send_lock = threading.Lock()
        self._frag = min(128, max_payload)  # start small, grow while frames arrive whole
        self._loss = 0.0
        self._clean_acks = 0
        self.fec_mode = fec
        self.dead_after = dead_after
        self.poll = poll
        self.version = version
        self._accept = accept_kinds
        self._rtt = RttEstimator(initial_rto, min_rto, max_rto)
        self._rng = random.Random(seed)
        self._link_id = self._rng.randrange(1, 1 << 32)
        self._lock = threading.RLock()
        self._cond = threading.Condition(self._lock)
        self._stats = LinkStats(fec_active=fec == "on")
        self._peer_id = 0
        self._epoch = 0
        self._peer_window = window
        self._peer_max_payload = max_payload
        self._reset_sequences()
        self._inbox: deque[Message] = deque()
        self._noise = 0.0
        self._gen = 0
        self._threads: list[threading.Thread] = []
        self._closed = False
        self._attach(transport)

    # ------------------------------------------------------------------ public API

    @property
    def stats(self) -> LinkStats:
        """A snapshot of the counters and the RTT estimate."""
        with self._lock:
            snap = dataclasses.replace(self._stats)
            snap.srtt, snap.rttvar, snap.rto = self._rtt.srtt, self._rtt.rttvar, self._rtt.rto
            snap.frame_payload = min(self._frag, self.payload_limit)
            return snap

    @property
    def peer_id(self) -> int:
        """The link id of the peer last synchronised with (0 before the first SYNC)."""
        return self._peer_id

    @property
    def connected(self) -> bool:
        """Synchronised with the peer and the transport not broken."""
        with self._lock:
            return self._synced and self._broken is None

    @property
    def payload_limit(self) -> int:
        """Largest frame payload (the smaller of both sides' limits)."""
        with self._lock:
            return min(self.max_payload, self._peer_max_payload)

    def wait_ready(self, timeout: float) -> None:
        """Block until the SYNC exchange is done; LinkTimeout / ProtocolVersionError otherwise."""
        self._wait(lambda: self._synced, timeout, "synchronise with the peer")

    def send(self, kind: int, payload: bytes, timeout: float | None = None) -> None:
        """Queue one message; blocks while the window is full (at most ``timeout`` seconds).

        A message longer than the current frame size is cut into fragments (MORE flag); the
        frame size shrinks on a line that loses frames and grows back when it is clean.
        """
        if not FIRST_APP_KIND <= kind <= 0xFF:
            raise ValueError(f"application kinds are 0x10..0xFF, got 0x{kind:02X}")
        if len(payload) > self.max_message:
            raise ValueError(f"message of {len(payload)} bytes exceeds the link limit "
                             f"{self.max_message}; split it")
        data = memoryview(bytes(payload))
        with self._send_lock:  # fragments of two messages must not interleave
            pos = 0
            while True:
                with self._lock:
                    self._wait(self._may_send, timeout, "send (window full)")
                    size = min(self._frag, self.payload_limit)
                    piece = bytes(data[pos:pos + size])
                    pos += len(piece)
                    last = pos >= len(data)
                    seq = self._tx_next
                    self._tx_next = (seq + 1) % SEQ_MOD
                    flags = (0 if last else FLAG_MORE) | (FLAG_FIRST if pos == len(piece) else 0)
                    self._out[seq] = _Outstanding(kind, piece, flags)
                    self._enqueue(seq)
                    if last:
                        self._stats.messages_out += 1
                        return

    def send_reject_payload(self, payload: bytes) -> None:
        """Send one link REJECT frame carrying ``payload`` as it is (unchecked): the simulator's
        fault injection uses it to send malformed frames a host must survive."""
        with self._lock:
            self._stats.rejected_sent += 1
            self._enqueue(Frame(Control.REJECT, 0, self._rx_next, bytes(payload),
                                epoch=self._epoch, fec=self._stats.fec_active))

    def receive(self, timeout: float) -> Message | None:
        """The next message in order, or None after ``timeout``; raises once the link broke and
        everything received before has been taken."""
        deadline = time.monotonic() + max(timeout, 0.0)
        with self._lock:
            while not self._inbox:
                self._raise_if_failed()
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self._cond.wait(left)
            return self._inbox.popleft()

    def flush(self, timeout: float) -> None:
        """Block until every message sent so far has been acknowledged."""
        self._wait(lambda: not self._out, timeout, "flush (messages still unacknowledged)")

    def reattach(self, transport: Transport, timeout: float = 5.0) -> bool | None:
        """Continue on a fresh transport after a disconnect.

        Initiator: runs the SYNC exchange and returns True when the frames in flight survived
        (they are resent), False when the peer had restarted (sequences start over, frames in
        flight are dropped: the application re-asks, e.g. for the upload offset). Responder:
        returns None at once; the initiator's SYNC will follow.
        """
        with self._lock:
            if self._closed:
                raise LinkDisconnected("reattach on a closed link")
        self._detach()  # a no-op after ``detach()``
        self._attach(transport)
        if not self.initiator:
            return None
        self.wait_ready(timeout)
        with self._lock:
            return self._last_decision == Decision.CONTINUE

    def detach(self) -> None:
        """Stop the reader and writer and close the transport; the link keeps its state.

        Call it after a disconnect and before opening the port again: once it returns no thread
        of this link waits on the old transport (an exclusively locked serial port stays locked
        while a thread still waits on it, and its descriptor number could go to the next open).
        Until ``reattach`` every call raises ``LinkDisconnected``; messages in flight survive.
        """
        with self._lock:
            if self._closed:
                return
        self._detach()

    def close(self) -> None:
        """Stop the threads (after writing what is queued) and close the transport."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            drain_until = time.monotonic() + 0.5
            while self._txq and self._broken is None and time.monotonic() < drain_until:
                self._cond.wait(0.02)
        self._detach()

    def __enter__(self) -> ReliableLink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ attach / detach

    def _attach(self, transport: Transport) -> None:
        with self._lock:
            self._gen += 1
            gen = self._gen
            self._transport = transport
            self._decoder = FrameDecoder(self.max_payload)
            self._broken: LinkError | None = None
            self._synced = False
            self._txq: deque[object] = deque()
            self._ack_pending = False
            self._nak_pending = False
            for out in self._out.values():
                out.queued = False
            self._sync_sent_at = 0.0
            self._sync_interval = 0.1
            self._proposed_epoch = (self._epoch + 1) % 256
            self._last_decision = Decision.RESET
            self._last_sync_key: tuple[int, int] | None = None
            self._last_sync_reply: SyncInfo | None = None
            self._version_error: ProtocolVersionError | None = None
        reader = threading.Thread(target=self._reader, args=(gen, transport), daemon=True,
                                  name=f"link-reader-{gen}")
        writer = threading.Thread(target=self._writer, args=(gen, transport), daemon=True,
                                  name=f"link-writer-{gen}")
        self._threads = [reader, writer]
        reader.start()
        writer.start()

    def _detach(self) -> None:
        with self._lock:
            if not self._threads:
                return  # already detached
            self._gen += 1
            if self._broken is None and not self._closed:
                self._broken = LinkDisconnected("the link is detached from its transport; "
                                                "reattach it to a new one to continue")
            self._cond.notify_all()
            transport = self._transport
            threads = [t for t in self._threads if t is not threading.current_thread()]
            self._threads = []
        # the threads stop first (the reader after its current read of at most ``poll``
        # seconds, the writer at once unless a write blocks), then the transport closes
        deadline = time.monotonic() + max(0.5, 20 * self.poll)
        for t in threads:
            t.join(max(0.0, deadline - time.monotonic()))
        try:
            transport.close()
        except Exception:  # noqa: BLE001 - a broken transport may fail to close; it is gone
            pass
        for t in threads:  # a thread blocked in the transport returns once it is closed
            t.join(timeout=2.0)

    def _reset_sequences(self) -> None:
        self._tx_base = 0
        self._tx_next = 0
        self._rx_next = 0
        self._out: dict[int, _Outstanding] = {}
        self._held: dict[int, Frame] = {}
        self._partial = bytearray()
        self._skip_rest = False
        self._order = 0
        self._progress_at = 0.0
        self._delivered_order = 0
        self._nak_cursor = 0

    # ------------------------------------------------------------------ helpers (lock held)

    def _may_send(self) -> bool:
        # frames and bytes in flight are both bounded: bytes queued in a slow line's buffers
        # would only lengthen the round trip (and the retransmission timer) without speeding up
        return (self._synced and self._in_flight() < self._send_window()
                and sum(len(o.payload) for o in self._out.values()) < self.max_in_flight)

    def _in_flight(self) -> int:
        return _dist(self._tx_next, self._tx_base)

    def _send_window(self) -> int:
        return min(self.window, self._peer_window)

    def _raise_if_failed(self) -> None:
        if self._version_error is not None:
            raise self._version_error
        if self._broken is not None:
            raise self._broken
        if self._closed:
            raise LinkDisconnected("the link is closed")

    def _wait(self, ready: Callable[[], bool], timeout: float | None, what: str) -> None:
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._lock:
            while True:
                self._raise_if_failed()
                if ready():
                    return
                left = None if deadline is None else deadline - time.monotonic()
                if left is not None and left <= 0:
                    raise LinkTimeout(f"timed out after {timeout:.1f}s waiting to {what}; "
                                      f"check the cable / port and that the machine is on")
                self._cond.wait(0.1 if left is None else min(left, 0.1))

    def _fail(self, gen: int, error: LinkError) -> None:
        with self._lock:
            if gen == self._gen and self._broken is None:
                self._broken = error
                self._cond.notify_all()

    def _enqueue(self, item: object) -> None:
        if isinstance(item, int):
            out = self._out.get(item)
            if out is None or out.queued:
                return
            out.queued = True
        self._txq.append(item)
        self._cond.notify_all()

    def _note_noise(self, bad: bool) -> None:
        self._noise += ((1.0 if bad else 0.0) - self._noise) / 32
        if self.fec_mode == "auto":
            if self._noise > 0.05:
                self._stats.fec_active = True
            elif self._noise < 0.005:
                self._stats.fec_active = False

    def _accepts(self, kind: int) -> bool:
        return self._accept is None or kind in self._accept

    def _sync_info(self, decision: int = Decision.CONTINUE, epoch: int | None = None) -> SyncInfo:
        return SyncInfo(self.version[0], self.version[1], self._link_id, self._peer_id,
                        self._tx_base, self._tx_next, self._rx_next,
                        self._epoch if epoch is None else epoch, self.window, self.max_payload,
                        decision)

    # ------------------------------------------------------------------ writer thread

    def _writer(self, gen: int, transport: Transport) -> None:
        while True:
            with self._lock:
                while (self._gen == gen and not self._txq and not self._ack_pending
                       and not self._nak_pending):
                    self._cond.wait(0.1)
                if self._gen != gen:
                    return
                frames = self._collect_frames()
            data = b"".join(encode_frame(f) for f in frames)
            try:
                transport.write(data)
            except LinkError as exc:
                self._fail(gen, exc if isinstance(exc, LinkDisconnected)
                           else LinkDisconnected(str(exc)))
                return
            except Exception as exc:  # noqa: BLE001 - any transport failure ends this stream
                self._fail(gen, LinkDisconnected(f"write failed: {exc!r}"))
                return
            with self._lock:
                self._stats.bytes_out += len(data)
                self._stats.frames_out += len(frames)
                self._cond.notify_all()

    def _collect_frames(self) -> list[Frame]:
        """Frames to write now (lock held): acknowledgements first, then data, bounded."""
        fec = self._stats.fec_active
        frames: list[Frame] = []
        if self._nak_pending or self._ack_pending:
            kind = Control.NAK if self._nak_pending else Control.ACK
            if self._nak_pending:
                self._stats.naks_sent += 1
            frames.append(Frame(kind, 0, self._rx_next, self._sack_bitmap(), epoch=self._epoch,
                                fec=fec))
            self._ack_pending = self._nak_pending = False
        budget = 4 * self.max_payload
        now = time.monotonic()
        while self._txq and budget > 0:
            item = self._txq.popleft()
            if isinstance(item, Frame):
                frames.append(item)
                continue
            out = self._out.get(item)  # type: ignore[call-overload]
            if out is None:
                continue
            out.queued = False
            if out.count == 0:
                out.first_sent = now
            else:
                self._stats.retransmits += 1
            out.count += 1
            out.last_sent = now
            self._order += 1
            out.order = self._order
            frames.append(Frame(out.kind, item, self._rx_next, out.payload,  # type: ignore[arg-type]
                                epoch=self._epoch, flags=out.flags, fec=fec))
            budget -= len(out.payload) + 16
        return frames

    def _sack_bitmap(self) -> bytes:
        bits = 0
        for seq in self._held:
            d = _dist(seq, self._rx_next) - 1
            if 0 <= d < 32:
                bits |= 1 << d
        return bits.to_bytes(4, "big")

    # ------------------------------------------------------------------ reader thread

    def _reader(self, gen: int, transport: Transport) -> None:
        while True:
            with self._lock:
                if self._gen != gen:
                    return
            try:
                data = transport.read(4096, self.poll)
            except LinkError as exc:
                self._fail(gen, exc if isinstance(exc, LinkDisconnected)
                           else LinkDisconnected(str(exc)))
                return
            except Exception as exc:  # noqa: BLE001 - any transport failure ends this stream
                self._fail(gen, LinkDisconnected(f"read failed: {exc!r}"))
                return
            with self._lock:
                if self._gen != gen:
                    return
                if data:
                    self._stats.bytes_in += len(data)
                    for event in self._decoder.feed(data):
                        if isinstance(event, Frame):
                            self._on_frame(event)
                        else:
                            self._on_damage(event)
                self._on_timers(gen)

    def _on_damage(self, error: FrameErrorKind) -> None:
        self._stats.frame_errors += 1
        if error is FrameErrorKind.BAD_CRC:
            self._stats.crc_errors += 1
        self._note_noise(True)
        if self._synced:
            self._nak_pending = True
            self._cond.notify_all()

    def _on_frame(self, frame: Frame) -> None:
        self._stats.frames_in += 1
        self._stats.fec_corrected += frame.corrected
        self._note_noise(frame.corrected > 0)
        if frame.kind == Control.SYNC:
            self._on_sync(frame)
            return
        if frame.kind == Control.SYNC_ACK:
            self._on_sync_ack(frame)
            return
        if not self._synced or frame.epoch != self._epoch:
            self._stats.stale += 1
            return
        base_before = self._tx_base
        self._on_ack(frame.ack)
        if frame.kind in (Control.ACK, Control.NAK):
            self._on_sack(frame, stuck=base_before == self._tx_base)
            if frame.kind == Control.NAK:
                self._stats.naks_received += 1
                self._on_nak()
        elif frame.kind == Control.REJECT:
            self._stats.rejected_received += 1
            self._inbox.append(Message(Control.REJECT, frame.payload))
            self._cond.notify_all()
        elif frame.kind >= FIRST_APP_KIND:
            self._on_data(frame)
        else:
            self._reject(frame, f"unknown link control kind 0x{frame.kind:02X}")

    def _reject(self, frame: Frame, text: str) -> None:
        self._stats.rejected_sent += 1
        payload = pack_reject(ErrorCode.UNKNOWN_TYPE, frame.kind, frame.seq, text)
        self._enqueue(Frame(Control.REJECT, 0, self._rx_next, payload, epoch=self._epoch,
                            fec=self._stats.fec_active))

    def _on_data(self, frame: Frame) -> None:
        d = _dist(frame.seq, self._rx_next)
        self._ack_pending = True
        self._cond.notify_all()
        if d >= _HALF:
            self._stats.duplicates += 1
            return
        if d >= self.window:
            self._stats.out_of_window += 1
            return
        if frame.seq in self._held:
            self._stats.duplicates += 1
            return
        self._held[frame.seq] = frame
        while self._rx_next in self._held:
            got = self._held.pop(self._rx_next)
            self._rx_next = (self._rx_next + 1) % SEQ_MOD
            if got.flags & FLAG_FIRST and (self._partial or self._skip_rest):
                self._stats.torn += 1  # the sender lost the link inside the last message
                self._partial, self._skip_rest = bytearray(), False
            self._partial += got.payload
            if got.flags & FLAG_MORE and len(self._partial) <= self.max_message:
                continue
            whole, self._partial = bytes(self._partial), bytearray()
            if got.flags & FLAG_MORE:
                self._skip_rest = True  # over-long message: drop the rest of it
                self._reject(got, f"message longer than {self.max_message} bytes")
            elif self._skip_rest:
                self._skip_rest = False
            elif self._accepts(got.kind):
                self._stats.messages_in += 1
                self._inbox.append(Message(got.kind, whole))
            else:
                self._reject(got, f"message kind 0x{got.kind:02X} is not known here")

    def _on_ack(self, ack: int) -> None:
        advance = _dist(ack, self._tx_base)
        if advance == 0 or advance > self._in_flight():
            return
        now = time.monotonic()
        for _ in range(advance):
            out = self._out.pop(self._tx_base, None)
            if out is not None:
                if out.count == 1:  # Karn: only unambiguous frames give samples and order
                    self._rtt.sample(now - out.first_sent)
                    self._delivered_order = max(self._delivered_order, out.order)
                self._adapt_frame_size(out.count > 1)
            self._tx_base = (self._tx_base + 1) % SEQ_MOD
        self._progress_at = now
        self._rtt.restore()
        self._cond.notify_all()

    def _on_sack(self, frame: Frame, stuck: bool) -> None:
        if len(frame.payload) != 4:
            return
        bits = int.from_bytes(frame.payload, "big")
        for i in range(32):
            if bits >> i & 1:
                out = self._out.get((frame.ack + 1 + i) % SEQ_MOD)
                if out is not None and not out.sacked and out.count:
                    out.sacked = True
                    self._progress_at = time.monotonic()
                    if out.count == 1:
                        self._delivered_order = max(self._delivered_order, out.order)
        # a frame sent before one the peer holds, but not held itself, was lost on the way
        for seq, out in self._out.items():
            if not out.sacked and out.count and out.order < self._delivered_order:
                self._retransmit(seq)
        # a repeated acknowledgement that does not move: the oldest frame is missing; resend it
        # after one round trip instead of waiting for the full timer (window-full stalls)
        head = self._out.get(self._tx_base)
        if (head is not None and stuck and head.count and not head.queued
                and time.monotonic() - head.last_sent > (self._rtt.srtt or self._rtt.rto)):
            self._retransmit(self._tx_base)

    def _on_nak(self) -> None:
        # the damaged frame is the next one sent after the last one known to have arrived
        floor = max(self._delivered_order, self._nak_cursor)
        best: tuple[int, int] | None = None
        for seq, out in self._out.items():
            if not out.sacked and out.count and not out.queued and out.order > floor:
                if best is None or out.order < best[1]:
                    best = (seq, out.order)
        if best is not None:
            self._nak_cursor = best[1]
            self._retransmit(best[0])

    def _adapt_frame_size(self, was_lost: bool) -> None:
        # long frames die on a line that loses bytes (FEC cannot repair a deletion): halve the
        # fragment size while most frames need resending, grow it back slowly when clean
        self._loss += ((1.0 if was_lost else 0.0) - self._loss) / 16
        if self._loss > 0.4 and self._frag > 32:
            self._frag = max(32, self._frag // 2)
            self._loss = 0.25
            self._clean_acks = 0
        elif self._loss < 0.1 and self._frag < self.max_payload:
            self._clean_acks += 1
            if self._clean_acks >= 16:
                self._frag = min(self.max_payload, self._frag * 3 // 2)
                self._clean_acks = 0

    def _retransmit(self, seq: int) -> None:
        out = self._out[seq]
        if not out.queued:
            self._note_noise(True)
            self._enqueue(seq)

    def _on_timers(self, gen: int) -> None:
        now = time.monotonic()
        if self.initiator and not self._synced:
            if now - self._sync_sent_at >= self._sync_interval:
                self._sync_sent_at = now
                self._sync_interval = min(self._sync_interval * 1.5, 1.0)
                self._stats.syncs += 1
                info = self._sync_info(epoch=self._proposed_epoch)
                self._enqueue(Frame(Control.SYNC, 0, 0, info.pack(), fec=self._stats.fec_active))
            return
        if not self._synced:
            return
        rto = self._rtt.rto
        expired = False
        for seq, out in self._out.items():
            if not out.count or out.sacked or out.queued:
                continue
            if now - out.first_sent > self.dead_after:
                self._broken = LinkTimeout(
                    f"message {seq} unacknowledged for {self.dead_after:.0f}s "
                    f"({out.count} sends); the machine stopped answering")
                self._cond.notify_all()
                return
            # like TCP's single timer (RFC 6298 5.3), every acknowledgement that moves restarts
            # the clock: on a slow line the later frames of a window are still queued
            if now - max(out.last_sent, self._progress_at) > rto:
                expired = True
                self._adapt_frame_size(True)
                self._enqueue(seq)
        if expired:
            self._stats.timeouts += 1
            self._note_noise(True)
            self._rtt.backoff()

    # ------------------------------------------------------------------ synchronisation

    def _on_sync(self, frame: Frame) -> None:
        try:
            peer = SyncInfo.unpack(frame.payload)
        except MessageFormatError:
            self._stats.stale += 1
            return
        if self.initiator:
            self._stats.stale += 1  # two initiators: ignore, the other side should be a device
            return
        key = (peer.link_id, peer.epoch)
        if key == self._last_sync_key and self._last_sync_reply is not None:
            reply = self._last_sync_reply  # a repeated SYNC: same answer, no state change
        elif peer.major != self.version[0] or peer.decision == Decision.REFUSED:
            reply = self._sync_info(Decision.REFUSED)
        else:
            keeps = (self._peer_id == peer.link_id and peer.peer_known == self._link_id
                     and _dist(peer.rx_next, self._tx_base) <= self._in_flight()
                     and _dist(self._rx_next, peer.tx_base) <= _dist(peer.tx_next, peer.tx_base))
            decision = Decision.CONTINUE if keeps else Decision.RESET
            self._apply_sync(peer, decision)
            reply = self._sync_info(decision)
            self._last_sync_key = key
            self._last_sync_reply = reply
        self._enqueue(Frame(Control.SYNC_ACK, 0, 0, reply.pack(), fec=self._stats.fec_active))

    def _on_sync_ack(self, frame: Frame) -> None:
        if not self.initiator or self._synced:
            self._stats.stale += 1
            return
        try:
            peer = SyncInfo.unpack(frame.payload)
        except MessageFormatError:
            self._stats.stale += 1
            return
        if peer.decision == Decision.REFUSED or peer.major != self.version[0]:
            self._version_error = ProtocolVersionError(
                f"the machine speaks link protocol {peer.major}.{peer.minor}, this host speaks "
                f"{self.version[0]}.{self.version[1]}; update the host software or the "
                f"machine's firmware so the major versions match")
            self._cond.notify_all()
            return
        if peer.epoch != self._proposed_epoch:
            self._stats.stale += 1
            return
        self._apply_sync(peer, Decision(peer.decision))

    def _apply_sync(self, peer: SyncInfo, decision: Decision) -> None:
        self._stats.syncs += 0 if self.initiator else 1
        if decision == Decision.RESET:
            if self._out or self._tx_next or self._rx_next:
                self._stats.resets += 1
            self._reset_sequences()
        else:
            self._on_ack(peer.rx_next)
            now = time.monotonic()
            for seq, out in self._out.items():  # the peer forgot nothing: resend what is open
                out.sacked = False
                if out.count:
                    out.first_sent = now  # the dead-link clock restarts on the new transport
                self._enqueue(seq)
        self._epoch = peer.epoch
        self._peer_id = peer.link_id
        self._peer_window = max(1, min(peer.window, MAX_WINDOW))
        self._peer_max_payload = max(16, peer.max_payload)
        self._last_decision = decision
        self._synced = True
        self._ack_pending = True
        self._cond.notify_all()
