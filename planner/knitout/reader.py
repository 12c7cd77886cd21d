"""Knitout text → ``Program`` (syntax only; machine rules are checked by the virtual bed).

Every error is a ``KnitoutError`` naming the line and the offending token. Accepted leniently
(as the spec allows, with the line kept): CRLF line ends, tabs, unknown ``x-`` extensions
(kept as instructions with their raw words in ``values``/``value``).
"""

from __future__ import annotations

import math
from pathlib import Path

from planner.errors import KnitoutError
from planner.knitout.program import OPCODES, Instruction, Needle, Program


def read_knitout(path: str | Path) -> Program:
    """Read a ``.k`` file; errors name ``path:line``."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise KnitoutError(f"not UTF-8 text (byte {exc.start}); knitout files are UTF-8",
                           path=str(p)) from None
    except OSError as exc:
        raise KnitoutError(f"cannot read knitout file: {exc.strerror}", path=str(p)) from None
    return parse_knitout(text, source=str(p))


def parse_knitout(text: str, source: str | None = None) -> Program:
    """Parse knitout text. ``source`` is used in error messages (a path or ``<string>``)."""
    lines = text.split("\n")
    if not lines or not lines[0].rstrip("\r").startswith(";!knitout-"):
        raise KnitoutError(
            "missing magic line: a knitout file starts with ';!knitout-2'", line=1, path=source
        )
    magic = lines[0].rstrip("\r").strip()
    try:
        version = int(magic[len(";!knitout-"):])
    except ValueError:
        raise KnitoutError(f"bad magic line {magic!r}: expected ';!knitout-N' with an integer N",
                           line=1, path=source) from None
    program = Program(version=version)
    in_header = True
    for lineno, raw in enumerate(lines[1:], start=2):
        line = raw.rstrip("\r")
        if in_header and line.startswith(";;") and ": " in line:
            name, value = line[2:].split(": ", 1)
            program.headers[name.strip()] = value.strip()
            continue
        in_header = False
        code, sep, comment = line.partition(";")
        words = code.split()
        if not words:
            if sep:
                program.comment(comment)
            continue
        program.append(_parse_operation(words, comment if sep else "", lineno, source))
    return program


def _parse_operation(words: list[str], comment: str, lineno: int, source: str | None
                     ) -> Instruction:
    op, params = words[0], words[1:]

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
