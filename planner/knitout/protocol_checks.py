"""Faster ``isinstance`` against runtime-checkable protocols while the peer oracle runs.

Why: the peer packages (``planner.knitout.peer``) test needles and carriers with
``isinstance(x, Needle_Specification)`` and similar ``typing.Protocol`` classes some 200 000
times on a garment's program. On CPython 3.11 each such test re-collects the protocol's
member names by walking its MRO (``typing._get_protocol_attrs``, twice per call) and then
checks every member by ``hasattr`` even when the object's class derives from the protocol:
two thirds of the peer's time on the bunny's program (7.6 s of 7.6 s → 2.6 s with this).
CPython 3.12 caches the member names and tries the nominal check first, which is what
``protocol_checks_cached`` does for the duration of a ``with`` block on older versions.

The answers are the same as without it:
* the member names of a protocol class depend only on its class dictionaries and
  annotations, which nobody changes while the peer runs (the cache lives for one block);
* an object whose class has the protocol in its MRO is an instance by
  ``ABCMeta.__instancecheck__``, the fallback 3.11 reaches anyway after the member check.
Non-runtime protocols keep 3.11's own path (and its ``TypeError``). On 3.12 and newer the
block changes nothing. Blocks may nest and run in several threads at once: the stdlib
functions are swapped on the first entry and put back on the last exit.
"""

from __future__ import annotations

import sys
import threading
import typing
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

NEEDED = sys.version_info < (3, 12)  # 3.12 caches protocol members itself


@dataclass
class _Patch:
    """The swapped stdlib functions and how many blocks use them."""

    lock: threading.Lock = field(default_factory=threading.Lock)
    depth: int = 0
    saved: tuple[Callable[..., Any], Callable[..., Any]] | None = None


_PATCH = _Patch()  # one per process: it guards a change to the process's typing module


def _cached_attrs(original: Callable[[type], set[str]]) -> Callable[[type], set[str]]:
    cache: dict[type, set[str]] = {}

    def attrs(cls: type) -> set[str]:
        got = cache.get(cls)
        if got is None:
            got = cache[cls] = original(cls)
        return got

    return attrs


def _nominal_first(original: Callable[[type, object], bool]) -> Callable[[type, object], bool]:
    def instancecheck(cls: type, instance: object) -> bool:
        runtime = (not getattr(cls, "_is_protocol", False)
                   or getattr(cls, "_is_runtime_protocol", False))
        if runtime and cls in type(instance).__mro__:
            return True
        return original(cls, instance)

    return instancecheck


@contextmanager
def protocol_checks_cached() -> Iterator[None]:
    """Within the block, protocol ``isinstance`` checks are cached as on CPython 3.12."""
    if not NEEDED:
        yield
        return
    meta = typing._ProtocolMeta  # noqa: SLF001 - the stdlib class whose check is slow
    with _PATCH.lock:
        if _PATCH.depth == 0:
            attrs, check = typing._get_protocol_attrs, meta.__instancecheck__  # noqa: SLF001
            _PATCH.saved = (attrs, check)
            typing._get_protocol_attrs = _cached_attrs(attrs)  # noqa: SLF001
            meta.__instancecheck__ = _nominal_first(check)
        _PATCH.depth += 1
    try:
        yield
    finally:
        with _PATCH.lock:
            _PATCH.depth -= 1
            if _PATCH.depth == 0 and _PATCH.saved is not None:
                typing._get_protocol_attrs, meta.__instancecheck__ = _PATCH.saved  # noqa: SLF001
                _PATCH.saved = None
