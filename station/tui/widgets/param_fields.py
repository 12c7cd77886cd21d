"""Labelled parameter fields for the planner screen and the add-job dialog.

Each field is a label (with its unit) beside an input, and a message line under them that says
what is wrong with the value as it is typed. ``positive_number`` and ``loop_ids`` are the checks;
they raise ``InputError`` with a message naming the field, the same text the field shows.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

from textual import on
from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical
from textual.widgets import Input, Label

from planner.errors import InputError


def positive_number(text: str, what: str) -> float:
    """``text`` as a finite number > 0, or an InputError naming ``what``."""
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"{what}: {text.strip() or '(empty)'!r} is not a number") from None
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"{what}: {text.strip()} must be a positive number")
    return value


def loop_ids(text: str, what: str, known: Iterable[int] | None = None,
             allow_empty: bool = False) -> tuple[int, ...]:
    """Comma-separated loop ids; each must be in ``known`` when it is given."""
    try:
        ids = tuple(int(t) for t in text.replace(" ", "").split(",") if t)
    except ValueError:
        raise InputError(f"{what}: {text!r} is not a list of loop ids like 0 or 0,2") from None
    if not ids and not allow_empty:
        raise InputError(f"{what}: choose at least one boundary loop")
    if known is not None:
        known = sorted(known)
        missing = [i for i in ids if i not in known]
        if missing:
            raise InputError(f"{what}: no loop {', '.join(map(str, missing))} on this mesh "
                             f"(loops: {', '.join(map(str, known)) or 'none'})")
    return ids


class ParamField(Vertical):
    """``Label  [input]`` on one line (a compact input, so a form of many fields stays short)
    and the field's error under it (hidden while the value is good)."""

    DEFAULT_CSS = """
    ParamField { height: auto; }
    ParamField > Horizontal { height: auto; }
    ParamField > Horizontal > Label { width: 20; padding: 0 1 0 0; }
    ParamField > Horizontal > Input { width: 1fr; margin: 0; }
    ParamField > .field-error { color: $error; padding: 0 0 0 20; width: 1fr; display: none; }
    ParamField > .field-error.-shown { display: block; }
    """

    def __init__(self, label: str, value: str, *, field_id: str,
                 check: Callable[[str], object], placeholder: str = ""):
        super().__init__(id=f"{field_id}-field")
        self.label, self.value, self.field_id = label, value, field_id
        self.check, self.placeholder = check, placeholder

    def compose(self) -> ComposeResult:
        with Horizontal():
            yield Label(self.label, classes="field-label")
            yield Input(self.value, placeholder=self.placeholder, id=self.field_id, compact=True)
        yield Label("", id=f"{self.field_id}-error", classes="field-error")

    @on(Input.Changed)
    def _changed(self, event: Input.Changed) -> None:
        self.validate_value()

    def validate_value(self) -> str:
        """Run the check on the current text; show and return its message ('' when good)."""
        try:
            self.check(self.query_one(Input).value.strip())
            message = ""
        except InputError as exc:
            message = str(exc)
        self.show_error(message)
        return message

    def show_error(self, message: str) -> None:
        error = self.query_one(".field-error", Label)
        error.update(message)
        error.set_class(bool(message), "-shown")
