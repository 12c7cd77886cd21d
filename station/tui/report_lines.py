"""What an operator reads of a plan's ``report.json`` in the job detail view: one line per fact.

The report holds far more (histograms, per-stage seconds, the solver's integers); the view
shows what decides whether the fabric will be right: how even the stitches are, which time
function the rows follow (and, under ``auto``, what each gave), the knit check, and the peer's
verdict or why it did not run. A key missing from an older report is left out, not guessed;
a value of the wrong kind (a hand-edited or foreign file) counts as missing, never as a crash
of the view.
"""

from __future__ import annotations

from typing import Any


def _pct(share: Any) -> str:
    ok = isinstance(share, int | float) and not isinstance(share, bool)
    return f"{100 * share:.1f} %" if ok else "-"


def _dict(value: Any) -> dict[str, Any]:
    return value if isinstance(value, dict) else {}


def _list(value: Any) -> list[Any]:
    return value if isinstance(value, list) else []


def report_lines(report: dict[str, Any]) -> list[str]:
    """The operator's lines for one ``report.json`` (already parsed)."""
    extra = _dict(report.get("extra"))
    out = []
    stats = _dict(extra.get("edge_stats"))
    if stats:
        out.append(f"{'even stitches':<14} {_pct(stats.get('within_10pct'))} of edges within "
                   f"10 % (course {_pct(_dict(stats.get('course')).get('within_10pct'))}, "
                   f"wale {_pct(_dict(stats.get('wale')).get('within_10pct'))})")
    auto = _dict(extra.get("time_auto"))
    kind = auto.get("chosen") or _dict(report.get("params")).get("time")
    if isinstance(kind, str) and kind:
        tried = ", ".join(f"{t.get('time')} {_pct(t.get('course_within_10pct'))} / "
                          f"{_pct(t.get('wale_within_10pct'))}"
                          for t in map(_dict, _list(auto.get("tried"))))
        out.append(f"{'time function':<14} {kind}" + (f" (auto: {tried})" if tried else ""))
    check = _dict(extra.get("check"))
    if check:
        verdict = "knittable" if check.get("ok") is True else "NOT knittable"
        out.append(f"{'knit check':<14} {verdict}, {len(_list(check.get('helices')))} helices, "
                   f"{len(_list(check.get('dead_ends')))} dead ends")
    peer = _dict(extra.get("peer_check"))
    skipped = _dict(report.get("skipped")).get("peer_check")
    if peer:
        out.append(f"{'peer check':<14} {peer.get('summary', '-')}")
    elif skipped:
        out.append(f"{'peer check':<14} skipped: {skipped}")
    return out
