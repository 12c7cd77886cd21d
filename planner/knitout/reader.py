"""Knitout text → ``Program`` (syntax only; machine rules are checked by the virtual bed).

Every error is a ``KnitoutError`` naming the line and the offending token. Accepted leniently
(as the spec allows, with the line kept and a note in ``Program.warnings``): CRLF line ends,
tabs, a version newer than 2, unknown or repeated headers, unknown ``x-`` extensions (kept as
instructions with their raw words in ``value``). Header parsing stops at the first line that is
not ``;;Name: value``; a later ``;;X: y`` line is an ordinary comment. Comments keep the text
after the first ``;`` (so ``;!source: ...`` lines survive a round trip).
"""

from __future__ import annotations

import io
import itertools
import math
from collections.abc import Iterable
from pathlib import Path
from typing import TextIO

from planner.errors import KnitoutError
from planner.knitout.program import (
    OPCODES,
    Instruction,
    Needle,
    Program,
    bulk_records,
    new_instruction,
)


def read_knitout(path: str | Path) -> Program:
    """Read a ``.k`` file (streamed line by line); errors name ``path:line``."""
    p = Path(path)
    try:
        with p.open(encoding="utf-8", newline="\n") as stream:
            return _parse_stream(stream, str(p))
    except UnicodeDecodeError:
        try:
            p.read_bytes().decode("utf-8")
        except UnicodeDecodeError as exc:
            raise KnitoutError(f"not UTF-8 text (byte {exc.start}); knitout files are UTF-8",
                               path=str(p)) from None
        raise  # pragma: no cover - the whole file decodes, so the stream did too
    except OSError as exc:
        raise KnitoutError(f"cannot read knitout file: {exc.strerror}", path=str(p)) from None


KNOWN_HEADERS = frozenset({"Carriers", "Machine", "Gauge", "Position", "Width"})
LATEST_VERSION = 2
#: Opcodes the fast path reads directly (direction, needle, carriers); others go through
#: ``_parse_operation``, which also produces every error message.
_DIRECTED = frozenset({"knit", "tuck", "miss"})
_OP_NAMES = {op: op for op in OPCODES}
_SEEN_LIMIT = 1 << 16  # distinct operation texts remembered by the reader


def parse_knitout(text: str, source: str | None = None) -> Program:
    """Parse knitout text. ``source`` is used in error messages (a path or ``<string>``).

    Leniencies are recorded in ``Program.warnings`` (CRLF, version newer than 2, unknown or
    repeated headers); header lines in ``Program.header_lines``.
    """
    return _parse_stream(io.StringIO(text, newline="\n"), source)


def _parse_stream(stream: TextIO, source: str | None) -> Program:
    """Parse from a text stream whose lines end in LF (nothing translated)."""
    magic = stream.readline().rstrip("\n").rstrip("\r")
    if not magic.startswith(";!knitout-"):
        raise KnitoutError(
            "missing magic line: a knitout file starts with ';!knitout-2'", line=1, path=source
        )
    magic = magic.strip()
    try:
        version = int(magic[len(";!knitout-"):])
    except ValueError:
        raise KnitoutError(f"bad magic line {magic!r}: expected ';!knitout-N' with an integer N",
                           line=1, path=source) from None
    program = Program(version=version)
    if version > LATEST_VERSION:
        program.warnings.append(f"line 1: knitout version {version} is newer than "
                                f"{LATEST_VERSION}; read as version {LATEST_VERSION}")
    lineno = 1
    first_body: list[str] = []
    for raw in stream:
        lineno += 1
        line = raw.rstrip("\n").rstrip("\r")
        if not (line.startswith(";;") and ": " in line):
            first_body.append(raw)
            break
        name, value = line[2:].split(": ", 1)
        name = name.strip()
        if name in program.headers:
            program.warnings.append(f"line {lineno}: header {name} repeated (line "
                                    f"{program.header_lines[name]}); the later value is used")
        elif name not in KNOWN_HEADERS and not name.startswith(("Yarn-", "X-")):
            program.warnings.append(f"line {lineno}: unknown header {name!r} kept")
        program.headers[name] = value.strip()
        program.header_lines[name] = lineno
    with bulk_records():
        _parse_body(program, itertools.chain(first_body, stream), lineno, source)
    return program


def _parse_body(program: Program, lines: Iterable[str], first: int, source: str | None
                ) -> None:
    """Operations and comments, the first of ``lines`` being line ``first``: the reader's hot
    loop (knit/tuck/miss are read inline; everything else by ``_parse_operation``)."""
    instructions = program.instructions
    append = instructions.append
    needles: dict[str, Needle] = {}
    carrier_sets: dict[str, tuple[str, ...]] = {}  # carriers as written -> shared tuple
    # knit/tuck/miss text -> (op, direction, needle, carriers): programs repeat their lines
    seen: dict[str, tuple[str, str, Needle, tuple[str, ...]]] = {}
    make = new_instruction
    crlf = 0
    for lineno, line in enumerate(lines, start=first):
        if line[-1:] == "\n":
            line = line[:-1]
        if line[-1:] == "\r":
            line = line[:-1]
            crlf = crlf or lineno
        has_comment = ";" in line
        if has_comment:
            code, _, comment = line.partition(";")
        else:
            code, comment = line, ""
        hit = seen.get(code)
        if hit is not None:  # the same operation text as an earlier line: reuse its parse
            append(make(hit[0], hit[1], hit[2], None, hit[3], None, (), lineno, comment))
            continue
        words = code.split(None, 3)  # op, direction, needle, the carriers as one string
        if not words:
            if has_comment:  # a whole-line comment
                program.comments.setdefault(len(instructions), []).append(comment)
            continue
        op = _OP_NAMES.get(words[0], words[0])  # one shared string per opcode
        if op in _DIRECTED and len(words) >= (4 if op == "miss" else 3) and (
                words[1] == "+" or words[1] == "-"):
            needle = needles.get(words[2])
            if needle is None:
                try:
                    needle = needles[words[2]] = Needle.parse(words[2])
                except ValueError:
                    append(_parse_operation(code.split(), comment, lineno, source))  # raises
                    continue
            rest = words[3] if len(words) == 4 else ""
            cs = carrier_sets.get(rest)
            if cs is None:
                cs = carrier_sets[rest] = tuple(rest.split())
            append(make(op, words[1], needle, None, cs, None, (), lineno, comment))
            if len(seen) < _SEEN_LIMIT:
                seen[code] = (op, words[1], needle, cs)
        else:
            append(_parse_operation(code.split(), comment, lineno, source))
    if crlf:
        program.warnings.append(f"line {crlf}: CRLF line ends (knitout uses LF); accepted")


def _parse_operation(words: list[str], comment: str, lineno: int, source: str | None
                     ) -> Instruction:
    op, params = _OP_NAMES.get(words[0], words[0]), words[1:]

    def fail(message: str) -> KnitoutError:
        return KnitoutError(f"{op}: {message}", line=lineno, path=source)

    shape = OPCODES.get(op)
    if shape is None:
        if op.startswith("x-"):
            return Instruction(op, value=" ".join(params), line=lineno, comment=comment)
        known = ", ".join(sorted(OPCODES))
        raise KnitoutError(f"unknown opcode {op!r} (known: {known})", line=lineno, path=source)

    def needle(token: str) -> Needle:
        try:
            return Needle.parse(token)
        except ValueError as exc:
            raise fail(str(exc)) from None

    def number(token: str) -> float:
        try:
            x = float(token)
        except ValueError:
            raise fail(f"expected a number, got {token!r}") from None
        if not math.isfinite(x):
            raise fail(f"expected a finite number, got {token!r}")
        return x

    def direction(token: str) -> str:
        if token not in ("+", "-"):
            raise fail(f"direction must be '+' or '-', got {token!r}")
        return token

    if shape == "CS":
        if not params:
            raise fail("needs at least one carrier")
        return Instruction(op, carriers=tuple(params), line=lineno, comment=comment)
    if shape == "":
        if params:
            raise fail(f"takes no parameters, got {' '.join(params)!r}")
        return Instruction(op, line=lineno, comment=comment)
    if shape == "R":
        if len(params) != 1:
            raise fail("takes one racking value, e.g. 'rack 1' or 'rack 0.25'")
        return Instruction(op, value=number(params[0]), line=lineno, comment=comment)
    if shape == "LT":
        if len(params) != 2:
            raise fail("takes two numbers: 'stitch L T'")
        return Instruction(op, values=(number(params[0]), number(params[1])), line=lineno,
                           comment=comment)
    if shape == "V":
        if len(params) != 1:
            raise fail("takes one value")
        value: int | str = params[0]
        if op != "x-presser-mode":
            try:
                value = int(params[0])
            except ValueError:
                raise fail(f"expected an integer, got {params[0]!r}") from None
        elif value not in ("on", "off", "auto"):
            raise fail(f"expected on, off or auto, got {value!r}")
        return Instruction(op, value=value, line=lineno, comment=comment)
    if shape == "N":
        if len(params) != 1:
            raise fail("takes one needle, e.g. 'drop f10'")
        return Instruction(op, needle=needle(params[0]), line=lineno, comment=comment)
    if shape == "N N2":
        if len(params) != 2:
            raise fail("takes two needles, e.g. 'xfer f10 b10'")
        return Instruction(op, needle=needle(params[0]), needle2=needle(params[1]), line=lineno,
                           comment=comment)
    if shape == "D N CS":
        if len(params) < 2:
            raise fail("takes a direction, a needle and carriers, e.g. 'knit + f10 3'")
        if op == "miss" and len(params) < 3:
            raise fail("miss needs at least one carrier")
        return Instruction(op, direction=direction(params[0]), needle=needle(params[1]),
                           carriers=tuple(params[2:]), line=lineno, comment=comment)
    if shape == "D N N2 CS":
        if len(params) < 3:
            raise fail("takes a direction, two needles and carriers, e.g. 'split + f10 b10 3'")
        return Instruction(op, direction=direction(params[0]), needle=needle(params[1]),
                           needle2=needle(params[2]), carriers=tuple(params[3:]), line=lineno,
                           comment=comment)
    raise AssertionError(f"unhandled parameter shape {shape!r}")  # OPCODES and this agree
