"""Fuzz figures (issue 13): cases per reader and how each ended, tracebacks first.

Every reader of outside input (``tests/fuzz_targets.py``: meshes in four formats, knit graph,
knitout, ``.dat``, constraints / profile / config TOML, queue integers, link frames and
messages) gets ``--cases`` hypothesis-generated damaged inputs (``tests/fuzz_mutations.py``).
Each case ends as *accepted* (the reader gave a result), *refused* (the project's error, one
line, the right exit code) or *traceback* (any other exception, a refusal of several lines or
the wrong exit code, or a library logging a traceback on the way: a bug). Target: 0.

    .venv/bin/python -m benchmarks.fuzz [--cases 1000] [--only NAME] [--seed N]

The first traceback of each reader is printed with its case (shortened), so it can be turned
into a regression test.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass
class Tally:
    accepted: int = 0
    refused: int = 0
    tracebacks: int = 0
    seconds: float = 0.0
    first: list[str] = field(default_factory=list)  # the first traceback and its case

    @property
    def cases(self) -> int:
        return self.accepted + self.refused + self.tracebacks


def campaign(target, cases: int, seed: int) -> Tally:
    """Run ``cases`` cases of ``target``; nothing escapes (every end is counted)."""
    from fuzz_targets import outcome
    from hypothesis import HealthCheck, Phase, given, settings
    from hypothesis import seed as hyp_seed

    tally = Tally()

    @hyp_seed(seed)
    @settings(max_examples=cases, deadline=None, database=None, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck))
    @given(case=target.cases())
    def one(case):
        how, detail = outcome(target, case)
        if how == "accepted":
            tally.accepted += 1
        elif how == "refused":
            tally.refused += 1
        else:
            _bad(tally, case, detail)

    t0 = time.perf_counter()
    one()
    tally.seconds = time.perf_counter() - t0
    return tally


def _bad(tally: Tally, case, text: str) -> None:
    tally.tracebacks += 1
    if not tally.first:
        shown = repr(case)
        tally.first = [text.rstrip(), "case: " + (shown[:300] + "…" if len(shown) > 300
                                                  else shown)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cases", type=int, default=1000, help="cases per reader")
    parser.add_argument("--only", help="run the readers whose name contains this")
    parser.add_argument("--seed", type=int, default=13, help="hypothesis seed")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(ROOT / "tests"))
    from fuzz_targets import targets

    chosen = [t for t in targets() if not args.only or args.only in t.name]
    print(f"{'reader':<18} {'cases':>6} {'accepted':>9} {'refused':>8} {'tracebacks':>10} "
          f"{'seconds':>8}")
    total = Tally()
    for target in chosen:
        t = campaign(target, args.cases, args.seed)
        print(f"{target.name:<18} {t.cases:>6} {t.accepted:>9} {t.refused:>8} "
              f"{t.tracebacks:>10} {t.seconds:>8.1f}", flush=True)
        for line in t.first:
            print("    " + line.replace("\n", "\n    "))
        total.accepted += t.accepted
        total.refused += t.refused
        total.tracebacks += t.tracebacks
        total.seconds += t.seconds
    print(f"{'all':<18} {total.cases:>6} {total.accepted:>9} {total.refused:>8} "
          f"{total.tracebacks:>10} {total.seconds:>8.1f}")
    return 1 if total.tracebacks else 0


if __name__ == "__main__":
    sys.exit(main())
