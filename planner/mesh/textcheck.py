"""Find the first damaged line of a mesh file (OBJ, OFF, ASCII STL, a PLY header), to say
*where* a file is bad.

trimesh reads the formats; when it fails, its message is a library's ("list index out of
range", "could not convert string to float") and names no line. ``first_bad_line`` walks the
file with the few rules those readers rely on and returns ``(line, problem)`` for the first line
that breaks one, or ``None`` if it finds none (then the library's message is all there is).

OBJ: ``v`` takes 3, 4, 6 or 7 numbers, ``vn`` 3, ``vt`` 1 to 3; ``f`` takes at least three
corners ``i``, ``i/j``, ``i//k`` or ``i/j/k`` whose vertex ``i`` is a non-zero integer within the
vertices of the file (negative: counted back from the last one so far). Other keywords are
skipped. OFF: the ``OFF`` keyword, a count line ``V F E``, V vertex lines of 3 numbers, F face
lines ``n i1 … in`` with vertex ids below V. PLY: the header (``ply``, ``format``, ``element
NAME COUNT``, ``property TYPE NAME`` / ``property list TYPE TYPE NAME``). ASCII STL: ``facet
normal`` and ``vertex`` lines of 3 numbers. A binary body is left to trimesh.
"""

from __future__ import annotations

OBJ_VERTEX_SIZES = {"v": (3, 4, 6, 7), "vn": (3,), "vt": (1, 2, 3)}


def first_bad_line(data: bytes, fmt: str) -> tuple[int, str] | None:
    """``(line, problem)`` of the first damaged line (an encoding error names its line and byte
    offset), or ``None`` when none is found."""
    if fmt == "ply":
        return _ply_header(data)
    if fmt == "stl":
        return _stl_ascii(data) if data[:5].lower() == b"solid" and b"\0" not in data[:512] \
            else None  # a binary STL has no lines (trimesh names its length problems)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        return line, f"not UTF-8 text (byte {exc.start}); save the file as UTF-8 or ASCII"
    lines = text.splitlines()
    return _obj(lines) if fmt == "obj" else _off(lines)


def _numbers(words: list[str]) -> bool:
    try:
        for w in words:
            float(w)
    except ValueError:
        return False
    return True


def _obj(lines: list[str]) -> tuple[int, str] | None:
    vertices = 0
    faces: list[tuple[int, int]] = []  # (line, vertex reference) checked at the end
    for lineno, raw in enumerate(lines, start=1):
        words = raw.split("#", 1)[0].split()
        if not words:
            continue
        key, args = words[0], words[1:]
        sizes = OBJ_VERTEX_SIZES.get(key)
        if sizes is not None:
            if len(args) not in sizes or not _numbers(args):
                want = " or ".join(filter(None, (", ".join(map(str, sizes[:-1])),
                                                 str(sizes[-1]))))
                return lineno, (f"'{key}' needs {want} numbers, got {' '.join(args)[:40]!r}")
            vertices += key == "v"
        elif key == "f":
            if len(args) < 3:
                return lineno, f"a face needs at least 3 corners, got {len(args)}"
            for corner in args:
                ref = corner.split("/", 1)[0]
                try:
                    i = int(ref)
                except ValueError:
                    return lineno, f"face corner {corner[:24]!r} is not a vertex number"
                if i == 0:
                    return lineno, "face corner 0: OBJ vertex numbers start at 1"
                faces.append((lineno, i if i > 0 else vertices + 1 + i))
    for lineno, i in faces:
        if not 1 <= i <= vertices:
            return lineno, f"face uses vertex {i}, but the file has vertices 1..{vertices}"
    return None


def _off(lines: list[str]) -> tuple[int, str] | None:
    body = [(n, s.split("#", 1)[0].split()) for n, s in enumerate(lines, start=1)]
    body = [(n, w) for n, w in body if w]
    if not body or not body[0][1][0].endswith("OFF"):
        return (body[0][0] if body else 1), "an OFF file starts with the keyword OFF"
    head = body[0][1][1:]
    rest = body[1:]
    if not head:
        if not rest:
            return body[0][0], "the count line 'V F E' is missing"
        (count_line, head), rest = rest[0], rest[1:]
    else:
        count_line = body[0][0]
    try:
        nv, nf = int(head[0]), int(head[1])
    except (ValueError, IndexError):
        return count_line, f"the count line must be 'V F E' integers, got {' '.join(head)!r}"
    if nv < 0 or nf < 0 or nv + nf > len(rest):
        return count_line, (f"the count line announces {nv} vertices and {nf} faces, the file "
                            f"holds {len(rest)} lines after it")
    for lineno, words in rest[:nv]:
        if len(words) < 3 or not _numbers(words[:3]):
            return lineno, f"a vertex line needs 3 numbers, got {' '.join(words)[:40]!r}"
    for lineno, words in rest[nv:nv + nf]:
        try:
            ids = [int(w) for w in words]
        except ValueError:
            return lineno, f"a face line needs integers 'n i1 … in', got {' '.join(words)[:40]!r}"
        if not ids or ids[0] < 3 or len(ids) < ids[0] + 1:
            return lineno, f"a face line 'n i1 … in' needs n ≥ 3 and n ids, got {ids[:8]}"
        bad = [i for i in ids[1:ids[0] + 1] if not 0 <= i < nv]
        if bad:
            return lineno, f"face uses vertex {bad[0]}, but the file has vertices 0..{nv - 1}"
    return None


PLY_TYPES = frozenset({"char", "uchar", "short", "ushort", "int", "uint", "float", "double",
                       "int8", "uint8", "int16", "uint16", "int32", "uint32", "float32",
                       "float64"})
PLY_FORMATS = frozenset({"ascii", "binary_little_endian", "binary_big_endian"})


def _ply_header(data: bytes) -> tuple[int, str] | None:
    """The header of a PLY (text up to ``end_header``, in every PLY variant)."""
    end = data.find(b"end_header")
    if end < 0:
        return 1, "no 'end_header' line: the PLY header is cut off or this is not a PLY"
    try:
        lines = data[:end].decode("utf-8").splitlines()
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        return line, f"the PLY header is not text (byte {exc.start} is not UTF-8)"
    if not lines or lines[0].strip() != "ply":
        return 1, "a PLY file starts with the line 'ply'"
    element = None
    for lineno, raw in enumerate(lines[1:], start=2):
        words = raw.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        key = words[0]
        if key == "format":
            if len(words) != 3 or words[1] not in PLY_FORMATS:
                return lineno, (f"format must be one of {', '.join(sorted(PLY_FORMATS))} and a "
                                f"version, got {raw.strip()[:40]!r}")
        elif key == "element":
            if len(words) != 3 or not words[2].isdigit():
                return lineno, f"an element line is 'element NAME COUNT', got {raw.strip()[:40]!r}"
            element = words[1]
        elif key == "property":
            if element is None:
                return lineno, "a property before any element"
            types = words[2:4] if len(words) == 5 and words[1] == "list" else words[1:2]
            if len(words) != (5 if words[1:2] == ["list"] else 3) or \
                    any(t not in PLY_TYPES for t in types):
                return lineno, (f"a property line is 'property TYPE NAME' or 'property list "
                                f"TYPE TYPE NAME' with PLY types, got {raw.strip()[:40]!r}")
        else:
            return lineno, f"unknown PLY header keyword {key[:20]!r}"
    return None


def _stl_ascii(data: bytes) -> tuple[int, str] | None:
    try:
        lines = data.decode("utf-8").splitlines()
    except UnicodeDecodeError as exc:
        return (data.count(b"\n", 0, exc.start) + 1,
                f"not text (byte {exc.start} is not UTF-8) in an ASCII STL")
    for lineno, raw in enumerate(lines, start=1):
        words = raw.split()
        if words[:1] == ["vertex"] and (len(words) != 4 or not _numbers(words[1:])):
            return lineno, f"a vertex line needs 3 numbers, got {raw.strip()[:40]!r}"
        if words[:2] == ["facet", "normal"] and (len(words) != 5 or not _numbers(words[2:])):
            return lineno, f"a facet normal needs 3 numbers, got {raw.strip()[:40]!r}"
    return None
