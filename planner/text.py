"""Small helpers for the words of messages an operator reads."""

from __future__ import annotations


def plural(n: int, word: str, many: str | None = None) -> str:
    """``plural(1, "loop")`` → ``"1 loop"``, ``plural(3, "loop")`` → ``"3 loops"``;
    ``many`` for irregular words (``plural(2, "helix", "helices")``)."""
    return f"{n} {word if n == 1 else (many or word + 's')}"
