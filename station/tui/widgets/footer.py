"""The footer every screen shows: compact, without the command palette's key (so the screen
keys fit on 80 columns), and without Textual's watcher leak.

Textual's ``Footer`` rebuilds its keys whenever the bindings are refreshed, and every key
binds the footer's ``compact`` reactive (``data_bind``): the watcher stays on the footer after
the key is removed, because dead watchers are dropped only when ``compact`` itself changes,
which it never does. Over a shift that was thousands of watchers (1,575 after 100 updates).
``StationFooter`` drops the removed keys' watchers after each rebuild.
"""

from __future__ import annotations

from textual.widgets import Footer


def drop_dead_watchers(node) -> int:
    """Remove watchers on ``node`` whose owner is no longer in the DOM; returns how many.
    (Textual keeps them in the ``__watchers`` attribute: name -> [(owner, callback)].)"""
    dropped = 0
    for watchers in getattr(node, "__watchers", {}).values():
        alive = [(owner, cb) for owner, cb in watchers
                 if owner is node or (getattr(owner, "is_attached", True) and
                                      not getattr(owner, "_closing", False))]
        dropped += len(watchers) - len(alive)
        watchers[:] = alive
    return dropped


class StationFooter(Footer):
    def __init__(self) -> None:
        super().__init__(compact=True, show_command_palette=False)

    async def recompose(self) -> None:
        await super().recompose()
        drop_dead_watchers(self)
