"""Goodput of the reliable link over a pty throttled to a baud rate, clean and with byte
corruption (applied at the device end to both directions), as a share of the raw line rate
(baud / 10 bytes per second, 8N1). Payload: 4 KiB messages host -> device, timed from the first
send until the last byte is delivered.

Targets (issue 6): >= 90 % with no loss, >= 60 % at 1 % byte corruption.
Also the Reed-Solomon codec's speed (MB/s of data, medians) on 1 KiB pieces as the link cuts
them: encode, decode of clean code words, decode at 1 % byte corruption (most blocks damaged).
Usage: .venv/bin/python benchmarks/link.py [--baud 115200] [--kib 128] [--runs 1]
       [--fec-mib 1] [--only fec|goodput]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from drivers.link import FaultyTransport, ReliableLink, fec  # noqa: E402
from drivers.transports.serial_port import open_serial  # noqa: E402
from simulators.pty_endpoint import PtyEndpoint  # noqa: E402


def run(baud: int, size: int, corrupt: float, seed: int) -> tuple[float, object]:
    with PtyEndpoint(baudrate=baud) as ep:
        dev_t = FaultyTransport(ep.transport, corrupt_rate=corrupt, seed=seed) if corrupt \
            else ep.transport
        dev = ReliableLink(dev_t, initiator=False)
        host = ReliableLink(open_serial(ep.path, baud))
        got = [0]
        done = threading.Event()

        def drain():
            while got[0] < size:
                m = dev.receive(30)
                if m is None:
                    break
                got[0] += len(m.payload)
            done.set()

        threading.Thread(target=drain, daemon=True).start()
        host.wait_ready(10)
        chunk = 4096
        payload = os.urandom(chunk)
        t0 = time.monotonic()
        for _ in range(size // chunk):
            host.send(0x22, payload, timeout=60)
        done.wait(300)
        elapsed = time.monotonic() - t0
        stats = host.stats
        host.close()
        dev.close()
        if got[0] != size:
            raise SystemExit(f"only {got[0]} of {size} bytes arrived")
        return size / elapsed / (baud / 10), stats


def fec_speed(mib: int, seed: int) -> tuple[float, float, float]:
    """MB/s (10^6 bytes of data per second) for encode, clean decode, decode at 1 % damage."""
    data = np.random.default_rng(seed).bytes(mib << 20)
    pieces = [data[i:i + 1024] for i in range(0, len(data), 1024)]
    t0 = time.perf_counter()
    coded = [fec.encode(p) for p in pieces]
    t1 = time.perf_counter()
    clean = [fec.decode(c) for c in coded]
    t2 = time.perf_counter()
    rng = np.random.default_rng(seed + 1)
    damaged = []
    for c in coded:
        buf = np.frombuffer(c, dtype=np.uint8).copy()
        hit = rng.random(len(buf)) < 0.01
        buf[hit] ^= rng.integers(1, 256, int(hit.sum()), dtype=np.uint8)
        damaged.append(buf.tobytes())
    t3 = time.perf_counter()
    repaired = [fec.decode(c) for c in damaged]
    t4 = time.perf_counter()
    if any(out is None or out[0] != p for out, p in zip(clean, pieces, strict=True)):
        raise SystemExit("FEC round trip failed")
    ok = sum(out is not None and out[0] == p for out, p in zip(repaired, pieces, strict=True))
    if ok < 0.95 * len(pieces):
        raise SystemExit(f"only {ok} of {len(pieces)} pieces repaired at 1 % corruption")
    mb = len(data) / 1e6
    return mb / (t1 - t0), mb / (t2 - t1), mb / (t4 - t3)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--baud", type=int, default=115200)
    ap.add_argument("--kib", type=int, default=128)
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--fec-mib", type=int, default=1)
    ap.add_argument("--only", choices=("fec", "goodput"))
    args = ap.parse_args()
    if args.only != "goodput":
        rows = [fec_speed(args.fec_mib, seed=r) for r in range(max(args.runs, 3))]
        enc, dec, bad = (statistics.median(col) for col in zip(*rows, strict=True))
        print(f"Reed-Solomon codec, {args.fec_mib} MiB in 1 KiB pieces, median of {len(rows)}: "
              f"encode {enc:.1f} MB/s, decode clean {dec:.1f} MB/s, decode at 1 % corruption "
              f"{bad:.1f} MB/s")
    if args.only == "fec":
        return
    size = args.kib * 1024
    print(f"link goodput over a pty throttled to {args.baud} baud "
          f"(raw {args.baud // 10} B/s), {args.kib} KiB in 4 KiB messages")
    for corrupt, target in ((0.0, 0.90), (0.01, 0.60)):
        shares = []
        for r in range(args.runs):
            share, stats = run(args.baud, size, corrupt, seed=r)
            shares.append(share)
        med = statistics.median(shares)
        print(f"  corruption {corrupt:4.0%}: goodput {med:6.1%} of raw (target >= {target:.0%}, "
              f"{'met' if med >= target else 'NOT met'}); runs {[f'{s:.1%}' for s in shares]}; "
              f"retransmits {stats.retransmits}, frame size {stats.frame_payload}, "
              f"FEC {'on' if stats.fec_active else 'off'}, srtt "
              f"{(stats.srtt or 0) * 1000:.0f} ms")


if __name__ == "__main__":
    main()
