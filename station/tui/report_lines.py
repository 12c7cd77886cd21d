"""What an operator reads of a plan's ``report.json`` in the job detail view: one line per fact.

The report holds far more (histograms, per-stage seconds, the solver's integers); the view
shows what decides whether the fabric will be right: how even the stitches are, which time
function the rows follow (and, under ``auto``, what each gave), the knit check, and the peer's
verdict or why it did not run. A key missing from an older report is left out, not guessed.
"""

from __future__ import annotations

from typing import Any


def _pct(share: Any) -> str:
    return f"{100 * share:.1f} %" if isinstance(share, int | float) else "-"


def report_lines(report: dict[str, Any]) -> list[str]:
    """The operator's lines for one ``report.json`` (already parsed)."""
    extra = report.get("extra") or {}
    out = []
    stats = extra.get("edge_stats") or {}
    if stats:
        out.append(f"{'even stitches':<14} {_pct(stats.get('within_10pct'))} of edges within "
                   f"10 % (course {_pct((stats.get('course') or {}).get('within_10pct'))}, "
                   f"wale {_pct((stats.get('wale') or {}).get('within_10pct'))})")
    auto = extra.get("time_auto") or {}
    kind = auto.get("chosen") or (report.get("params") or {}).get("time")
    if kind:
        tried = ", ".join(f"{t.get('time')} {_pct(t.get('course_within_10pct'))} / "
                          f"{_pct(t.get('wale_within_10pct'))}" for t in auto.get("tried", []))
        out.append(f"{'time function':<14} {kind}" + (f" (auto: {tried})" if tried else ""))
    check = extra.get("check") or {}
    if check:
        verdict = "knittable" if check.get("ok") else "NOT knittable"
        out.append(f"{'knit check':<14} {verdict}, {len(check.get('helices', []))} helices, "
                   f"{len(check.get('dead_ends', []))} dead ends")
    peer = extra.get("peer_check") or {}
    skipped = (report.get("skipped") or {}).get("peer_check")
    if peer:
        out.append(f"{'peer check':<14} {peer.get('summary', '-')}")
    elif skipped:
        out.append(f"{'peer check':<14} skipped: {skipped}")
    return out
