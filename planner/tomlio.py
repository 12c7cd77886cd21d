"""Read a TOML file into a dict, with the one error wording every reader shares.

``read_toml(path, ProfileError, "machine profile")`` names the file first, then either
``cannot read machine profile: <reason>`` (missing, a directory, no permission, not UTF-8) or
``not valid TOML: <parser message with line and column>`` (also for an integer of over 4300
digits and for nesting deeper than the parser's recursion), raised as the caller's error class
so each area keeps its own exit code.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from planner.errors import KnitStationError

_LONG_NUMBER = re.compile(r"[0-9_]{4301,}")


def read_toml(path: str | Path, error_cls: type[KnitStationError], what: str) -> dict:
    """The parsed table of ``path``; raises ``error_cls`` with the file and reason named."""
    p = Path(path)
    if "\0" in str(p):  # os calls raise ValueError for it
        shown = str(p).replace("\0", "\\0")
        raise error_cls(f"{shown}: cannot read {what}: the path holds a NUL character")
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise error_cls(f"{p}: cannot read {what}: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise error_cls(f"{p}: cannot read {what}: not UTF-8 text (byte {exc.start})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error_cls(f"{p}: not valid TOML: {exc}") from None
    except ValueError:  # tomllib lets int() refuse an integer of over 4300 digits
        m = _LONG_NUMBER.search(text)
        where = f" (line {text.count(chr(10), 0, m.start()) + 1})" if m else ""
        raise error_cls(f"{p}: not valid TOML: a number of more than 4300 digits{where}; no "
                        "setting needs one that long") from None
    except RecursionError:  # tomllib parses nested arrays and inline tables recursively
        raise error_cls(f"{p}: not valid TOML: arrays or inline tables nested too deeply; "
                        "flatten the structure") from None
