"""Hypothesis strategies that damage a valid file the way files get damaged in a shop.

``damaged(seeds, text=...)`` starts from one of the valid ``seeds`` and applies one to four
mutations: bit flips, a byte overwritten, truncation, a slice deleted or repeated, random bytes
inserted; for text formats also a number replaced by a huge, tiny, non-finite or over-long
integer token, the whole file re-encoded (UTF-16, Latin-1, a BOM) or an invalid UTF-8 sequence
inserted, a word replaced by a tricky or another word of the file, whole lines deleted,
repeated or swapped; for binary formats also a 2-, 4- or 8-byte field overwritten with an
extreme integer.
Starting from valid files keeps most cases deep inside the reader (past the magic and the
header), where the untested branches are; pure random bytes are drawn as well.
"""

from __future__ import annotations

import re
import struct
from collections.abc import Callable, Sequence

from hypothesis import strategies as st

#: Number tokens that break naive readers: overflow of float and int64, denormals, NaN/inf,
#: hex, an integer too long for ``int()`` (Python limits decimal conversion to 4300 digits).
EXTREME_NUMBERS = (
    "1e308", "-1e308", "1.7976931348623157e308", "1e309", "-1e309", "inf", "-inf", "nan",
    "NaN", "1e-320", "-0", "0x7fffffffffffffff", str(2**63), str(-2**63 - 1), str(2**64),
    str(2**31), "9" * 40, "9" * 5000, "1_000", "+5", "",
)
#: Byte sequences that are not UTF-8: a lone continuation byte, a truncated sequence, an
#: encoded surrogate, an over-long encoding, 0xFF, NUL.
BAD_UTF8 = (b"\x80", b"\xc3", b"\xc3\x28", b"\xed\xa0\x80", b"\xc0\xaf", b"\xff", b"\x00",
            b"\xe2\x82")
ENCODINGS = ("utf-16", "utf-16-le", "utf-32", "latin-1", "cp1252", "utf-8-sig")
#: Values for binary integer fields: all bits set, the sign bit, zero, one.
EXTREME_FIELDS = {2: (0xFFFF, 0x8000, 0, 1), 4: (0xFFFFFFFF, 0x80000000, 0, 1),
                  8: (2**64 - 1, 2**63, 0, 1)}
_NUMBER = re.compile(rb"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")

Draw = Callable  # hypothesis' draw function inside a composite strategy
Mutation = Callable[[Draw, bytearray], bytearray]


def _position(draw: Draw, data: bytearray, end: bool = False) -> int:
    return draw(st.integers(0, len(data) if end else max(len(data) - 1, 0)))


def flip_bits(draw: Draw, data: bytearray) -> bytearray:
    if data:
        for _ in range(draw(st.integers(1, 8))):
            i = _position(draw, data)
            data[i] ^= 1 << draw(st.integers(0, 7))
    return data


def overwrite_byte(draw: Draw, data: bytearray) -> bytearray:
    if data:
        data[_position(draw, data)] = draw(st.integers(0, 255))
    return data


def truncate(draw: Draw, data: bytearray) -> bytearray:
    return data[:_position(draw, data, end=True)]


def delete_slice(draw: Draw, data: bytearray) -> bytearray:
    i = _position(draw, data, end=True)
    del data[i:i + draw(st.integers(1, 64))]
    return data


def repeat_slice(draw: Draw, data: bytearray) -> bytearray:
    i = _position(draw, data, end=True)
    piece = data[i:i + draw(st.integers(1, 256))]
    data[i:i] = piece * draw(st.integers(1, 4))
    return data


def insert_bytes(draw: Draw, data: bytearray) -> bytearray:
    i = _position(draw, data, end=True)
    data[i:i] = draw(st.binary(min_size=1, max_size=16))
    return data


def extreme_number(draw: Draw, data: bytearray) -> bytearray:
    """Replace one to three decimal numbers of the text by extreme tokens (or insert one)."""
    found = list(_NUMBER.finditer(bytes(data)))
    if not found:
        i = _position(draw, data, end=True)
        data[i:i] = b" " + draw(st.sampled_from(EXTREME_NUMBERS)).encode() + b" "
        return data
    picks = {draw(st.integers(0, len(found) - 1)) for _ in range(draw(st.integers(1, 3)))}
    for k in sorted(picks, reverse=True):  # from the end, so earlier offsets stay valid
        m = found[k]
        data[m.start():m.end()] = draw(st.sampled_from(EXTREME_NUMBERS)).encode()
    return data


def reencode(draw: Draw, data: bytearray) -> bytearray:
    text = bytes(data).decode("utf-8", "replace")
    if draw(st.booleans()):  # a non-ASCII character, so Latin-1 and UTF-8 really differ
        i = draw(st.integers(0, len(text)))
        text = text[:i] + draw(st.sampled_from(("é", "°", "µ", "€", "\u2028", "\ufeff"))) \
            + text[i:]
    return bytearray(text.encode(draw(st.sampled_from(ENCODINGS)), "replace"))


def bad_utf8(draw: Draw, data: bytearray) -> bytearray:
    i = _position(draw, data, end=True)
    data[i:i] = draw(st.sampled_from(BAD_UTF8))
    return data


def extreme_field(draw: Draw, data: bytearray) -> bytearray:
    """Overwrite a 2-, 4- or 8-byte field (either byte order) with an extreme integer."""
    size = draw(st.sampled_from(sorted(EXTREME_FIELDS)))
    if len(data) < size:
        return data
    i = draw(st.integers(0, len(data) - size))
    value = draw(st.sampled_from(EXTREME_FIELDS[size]))
    order = draw(st.sampled_from("<>"))
    data[i:i + size] = struct.pack(order + {2: "H", 4: "I", 8: "Q"}[size], value)
    return data


#: Words that are almost right: needles past the bed or negative, beds that do not exist,
#: carriers no machine has, a quarter racking, empty and over-long words, TOML strings with a
#: NUL, an unknown user's home or a lone surrogate escape.
TRICKY_WORDS = (b"f0", b"b-1", b"f999999999999999999999", b"x12", b"fs3", b"bs-2", b"0.25",
                b"-", b"+", b"11", b"0", b"-1", b"1e308", b"nan", b"\"", b"[", b"]", b"{", b"=",
                b"true", b"free", b"#", b";", b"x" * 300, b'"a\\u0000b"', b'"~nobody/x"',
                b'"\\ud800"')
_WORD = re.compile(rb"[^\s]+")


def replace_word(draw: Draw, data: bytearray) -> bytearray:
    """Replace one word by a tricky word or by another word of the same file (a splice)."""
    words = list(_WORD.finditer(bytes(data)))
    if not words:
        return data
    m = words[draw(st.integers(0, len(words) - 1))]
    other = words[draw(st.integers(0, len(words) - 1))].group()
    data[m.start():m.end()] = draw(st.sampled_from(TRICKY_WORDS + (other,)))
    return data


def shuffle_lines(draw: Draw, data: bytearray) -> bytearray:
    """Delete, repeat or swap whole lines (the syntax stays valid, the meaning does not)."""
    lines = bytes(data).split(b"\n")
    if len(lines) < 2:
        return data
    i, j = (draw(st.integers(0, len(lines) - 1)) for _ in range(2))
    how = draw(st.sampled_from(("delete", "repeat", "swap")))
    if how == "delete":
        del lines[i]
    elif how == "repeat":
        lines.insert(j, lines[i])
    else:
        lines[i], lines[j] = lines[j], lines[i]
    return bytearray(b"\n".join(lines))


COMMON: tuple[Mutation, ...] = (flip_bits, overwrite_byte, truncate, delete_slice, repeat_slice,
                                insert_bytes)
TEXT: tuple[Mutation, ...] = COMMON + (extreme_number, extreme_number, reencode, bad_utf8,
                                       replace_word, replace_word, shuffle_lines)
BINARY: tuple[Mutation, ...] = COMMON + (extreme_field, extreme_field)


@st.composite
def damaged(draw: Draw, seeds: Sequence[bytes], text: bool = True,
            max_random: int = 2048) -> bytes:
    """A damaged copy of one of ``seeds`` (or, one time in twenty, random bytes)."""
    if draw(st.integers(0, 19)) == 0:
        return draw(st.binary(max_size=max_random))
    data = bytearray(draw(st.sampled_from(list(seeds))))
    for _ in range(draw(st.integers(1, 4))):
        data = draw(st.sampled_from(TEXT if text else BINARY))(draw, data)
    return bytes(data)
