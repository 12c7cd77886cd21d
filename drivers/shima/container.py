"""The ``.dat`` container (dat-format.md §2.1): header, palette and run-length pixel rows.

Layout: u16 little-endian x-min, y-min, x-max, y-max at 0, 2, 4, 6; the magic 1000 at 8 and at
16; zeros up to 0x200; the palette (256 red, 256 green, 256 blue bytes, each plane stored with
byte pairs swapped) at 0x200-0x4FF; zeros to 0x600; then (colour, run length) byte pairs, row
after row from the bottom row up, left to right. Runs are 1..255 pixels and never cross a row
end. Decoding also accepts zero-length pairs (one converter writes them after a run of 255).
"""

from __future__ import annotations

import struct

import numpy as np

from drivers.shima.errors import DatFormatError

MAGIC = 1000
PALETTE_AT = 0x200
PIXELS_AT = 0x600
MAX_RUN = 255

#: Palette entries with a known meaning in KnitPaint's stock palette (only indices matter to the
#: machine; these make a viewer show the usual colours).
KNOWN_COLOURS = {0: (0, 0, 0), 1: (255, 0, 0), 2: (0, 255, 0), 3: (255, 255, 0),
                 6: (0, 255, 255), 7: (255, 255, 255), 13: (128, 128, 128)}


def palette() -> np.ndarray:
    """256 × 3 RGB entries: the known colours, the rest spread over the colour cube."""
    i = np.arange(256)
    rgb = np.stack([(i * 37) % 256, (i * 91 + 64) % 256, (i * 173 + 128) % 256], axis=1)
    for index, colour in KNOWN_COLOURS.items():
        rgb[index] = colour
    return rgb.astype(np.uint8)


def _swap_pairs(plane: np.ndarray) -> np.ndarray:
    return plane.reshape(-1, 2)[:, ::-1].reshape(-1)


def encode_container(img: np.ndarray) -> bytes:
    """Header + palette + run-length rows of ``img`` (uint8, ``img[0]`` the bottom row)."""
    height, width = img.shape
    if not (1 <= width <= 0xFFFF and 1 <= height <= 0xFFFF):
        raise ValueError(f"raster {width}x{height} does not fit the u16 .dat bounds")
    header = bytearray(PIXELS_AT)
    struct.pack_into("<5H", header, 0, 0, 0, width - 1, height - 1, MAGIC)
    struct.pack_into("<H", header, 16, MAGIC)
    rgb = palette()
    for plane in range(3):
        start = PALETTE_AT + 256 * plane
        header[start:start + 256] = _swap_pairs(rgb[:, plane]).tobytes()
    return bytes(header) + _rle(img)


def _rle(img: np.ndarray) -> bytes:
    height, width = img.shape
    flat = img.reshape(-1)
    total = flat.size
    starts_mask = np.empty(total, dtype=bool)
    starts_mask[0] = True
    np.not_equal(flat[1:], flat[:-1], out=starts_mask[1:])
    starts_mask[::width] = True  # every row starts a run
    starts = np.flatnonzero(starts_mask)
    lengths = np.diff(np.append(starts, total))
    values = flat[starts]
    pieces = (lengths + MAX_RUN - 1) // MAX_RUN  # runs longer than 255 split into pieces
    out_values = np.repeat(values, pieces)
    out_lengths = np.full(out_values.size, MAX_RUN, dtype=np.int64)
    ends = np.cumsum(pieces) - 1
    out_lengths[ends] = lengths - MAX_RUN * (pieces - 1)
    pairs = np.empty((out_values.size, 2), dtype=np.uint8)
    pairs[:, 0] = out_values
    pairs[:, 1] = out_lengths
    return pairs.tobytes()


def decode_container(data: bytes) -> np.ndarray:
    """The raster of a ``.dat`` file; a ``DatFormatError`` names the offending byte offset."""
    if len(data) < PIXELS_AT:
        raise DatFormatError(f"file is {len(data)} bytes, shorter than the {PIXELS_AT}-byte "
                             "header and palette: truncated or not a .dat", offset=len(data))
    x_min, y_min, x_max, y_max, magic1 = struct.unpack_from("<5H", data, 0)
    (magic2,) = struct.unpack_from("<H", data, 16)
    if magic1 != MAGIC:
        raise DatFormatError(f"magic is {magic1}, expected {MAGIC}: not a .dat file", offset=8)
    if magic2 != MAGIC:
        raise DatFormatError(f"second magic is {magic2}, expected {MAGIC}: not a .dat file",
                             offset=16)
    if x_min != 0 or y_min != 0:
        raise DatFormatError(f"origin is ({x_min}, {y_min}), expected (0, 0)",
                             offset=0 if x_min else 2)
    width, height = x_max + 1, y_max + 1
    body = data[PIXELS_AT:]
    if len(body) % 2:
        raise DatFormatError("the last run is cut off (pixel data must be (colour, run) byte "
                             "pairs): truncated file", offset=len(data) - 1)
    pairs = np.frombuffer(body, dtype=np.uint8).reshape(-1, 2)
    values = pairs[:, 0]
    lengths = pairs[:, 1].astype(np.int64)
    ends = np.cumsum(lengths)
    total = width * height
    decoded = int(ends[-1]) if ends.size else 0
    if decoded < total:
        row = decoded // width
        raise DatFormatError(f"pixel data ends after {decoded} of {width}x{height} = {total} "
                             f"pixels, in row {row}: truncated file, or the header's size does "
                             "not match the data", offset=len(data), row=row)
    over = np.flatnonzero(ends > total)
    if over.size:
        i = int(over[0])
        raise DatFormatError(f"pixel data holds more than the header's {width}x{height} = "
                             f"{total} pixels (run {i} goes past the last row): the sizes do not"
                             " multiply out", offset=PIXELS_AT + 2 * i)
    starts = ends - lengths
    crossing = np.flatnonzero((lengths > 0) & (starts // width != (ends - 1) // width))
    if crossing.size:
        i = int(crossing[0])
        row = int(starts[i] // width)
        raise DatFormatError(f"a run of {lengths[i]} pixels starting at x={starts[i] % width} "
                             f"crosses the end of row {row} (each row is encoded on its own)",
                             offset=PIXELS_AT + 2 * i, row=row)
    return np.repeat(values, lengths).reshape(height, width)
