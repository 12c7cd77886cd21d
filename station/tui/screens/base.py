"""``StationScreen``: what every main screen shares.

* Work only while shown: a snapshot that arrives while the screen is hidden only marks it
  stale; it is drawn once, when the screen is shown again (a shift of knitting sends a
  snapshot several times a second, and four screens drawing each one made the UI fall behind).
* Bindings refresh only when the set of enabled actions changed (each refresh rebuilds the
  Footer, and Textual keeps watchers of the removed keys).
* Safe keys: while a text field has focus, the screen's single-letter keys do nothing (the
  letters are the field's); Escape leaves the field, so the keys work again.
"""

from __future__ import annotations

from textual import events
from textual.actions import parse
from textual.binding import Binding
from textual.screen import Screen
from textual.widgets import Input

from station.tui.snapshot import Snapshot
from station.tui.widgets.banner import NotifyBanner
from station.tui.widgets.footer import StationFooter

TEXT_FIELDS = (Input,)


def station_footer() -> StationFooter:
    """The footer every screen shows (``widgets/footer.py``)."""
    return StationFooter()


def typing(screen: Screen) -> bool:
    """True while a text field has the focus."""
    return isinstance(screen.focused, TEXT_FIELDS)


class StationScreen(Screen):
    """A main screen drawn from the app's snapshot by ``show`` (override it)."""

    # the screen keys come first, so a narrow footer cuts the screen's own keys, not these
    BINDINGS = [
        Binding("1", "app.switch_mode('machine')", "Machine"),
        Binding("2", "app.switch_mode('queue')", "Queue"),
        Binding("3", "app.switch_mode('planner')", "Planner"),
        Binding("4", "app.switch_mode('log')", "Log"),
        Binding("escape", "leave_field", "Leave field"),
    ]

    def __init__(self) -> None:
        super().__init__()
        self._stale = True
        self._enabled: tuple | None = None
        self.draws = 0  # how often ``show`` ran (the soak test reads it)

    def on_mount(self) -> None:
        self.watch(self.app, "snapshot", self._snapshot_changed, init=False)

    def on_screen_resume(self, event: events.ScreenResume) -> None:
        if self._stale:
            self._draw(self.app.snapshot)

    def _snapshot_changed(self, snap: Snapshot) -> None:
        if self.is_current:
            self._draw(snap)
        else:
            self._stale = True

    def _draw(self, snap: Snapshot) -> None:
        self._stale = False
        self.draws += 1
        self.show(snap)
        for banner in self.query(NotifyBanner):
            banner.show(self.app.banner)
        self.update_bindings()

    def redraw(self) -> None:
        """Draw now if shown, else when next shown (after an action changed what it shows)."""
        self._snapshot_changed(self.app.snapshot)

    def show(self, snap: Snapshot) -> None:  # pragma: no cover - every screen overrides it
        raise NotImplementedError

    def update_bindings(self) -> None:
        """Refresh the footer only if some binding's enabled state changed."""
        enabled = tuple((b.action, self.check_action(*_action(b.action))) for b in
                        self._bindings_to_check())
        if enabled != self._enabled:
            self._enabled = enabled
            self.refresh_bindings()

    def _bindings_to_check(self) -> list[Binding]:
        own = [b if isinstance(b, Binding) else Binding(*b) for b in self.BINDINGS]
        return own + [Binding("escape", "leave_field", "")]

    def letter_actions(self) -> set[str]:
        return {_action(b.action)[0] for b in self._bindings_to_check()
                if len(b.key) == 1 and b.key.isalnum()}

    def check_action(self, action: str, parameters: tuple) -> bool | None:
        if action == "leave_field":
            return typing(self)
        if action in self.letter_actions() and typing(self):
            return False
        return self.enabled(action, parameters)

    def enabled(self, action: str, parameters: tuple) -> bool | None:
        """Whether ``action`` is offered now (True, None = shown disabled, False = hidden)."""
        return True

    def on_descendant_focus(self, event: events.DescendantFocus) -> None:
        self.update_bindings()

    def on_descendant_blur(self, event: events.DescendantBlur) -> None:
        self.update_bindings()

    def action_leave_field(self) -> None:
        if typing(self):
            self.set_focus(None)


def _action(action: str) -> tuple[str, tuple]:
    """``"move(-1)"`` -> ``("move", (-1,))``, as Textual passes them to ``check_action``."""
    _namespace, name, params = parse(action)
    return name, params
