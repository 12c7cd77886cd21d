"""Goodput of the reliable link over a pty throttled to a baud rate, clean and with byte
corruption (applied at the device end to both directions), as a share of the raw line rate
(baud / 10 bytes per second, 8N1). Payload: 4 KiB messages host -> device, timed from the first
send until the last byte is delivered.

Targets (issue 6): >= 90 % with no loss, >= 60 % at 1 % byte corruption.
Usage: .venv/bin/python benchmarks/link.py [--baud 115200] [--kib 128] [--runs 1]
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

from drivers.link import FaultyTransport, ReliableLink  # noqa: E402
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


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--baud", type=int, default=115200)
    ap.add_argument("--kib", type=int, default=128)
    ap.add_argument("--runs", type=int, default=1)
    args = ap.parse_args()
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
