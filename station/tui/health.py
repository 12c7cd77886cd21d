"""How much the UI holds, for the soak test and ``benchmarks/tui_soak.py``: widgets in the DOM
of every mode's screens, reactive watchers on them, and the process's resident memory. A UI
that holds a shift keeps the first two flat and the third nearly so."""

from __future__ import annotations

import os
from dataclasses import dataclass


@dataclass(frozen=True)
class UiCounts:
    widgets: int
    watchers: int
    rss_mb: float


def _nodes(app) -> list:
    screens = []
    for stack in app._screen_stacks.values():  # every mode's screens, shown or not
        screens.extend(stack)
    nodes = [app]
    for screen in dict.fromkeys(screens):
        nodes.extend(screen.walk_children(with_self=True))
    return nodes


def rss_mb() -> float:
    """Resident set size of this process in MiB (Linux ``/proc``)."""
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def ui_counts(app) -> UiCounts:
    nodes = _nodes(app)
    watchers = sum(len(w) for n in nodes for w in getattr(n, "__watchers", {}).values())
    return UiCounts(widgets=len(nodes) - 1, watchers=watchers, rss_mb=rss_mb())
