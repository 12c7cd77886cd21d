"""Reed-Solomon forward error correction for frame bodies on noisy lines.

Conventions: GF(2^8) with primitive polynomial x^8+x^4+x^3+x^2+1 (0x11D), generator element
alpha = 2; a code word of n <= 255 bytes is the polynomial c(x) = sum c[j] x^(n-1-j) (first byte
= highest power); generator g(x) = prod_{i=0}^{15} (x - alpha^i) (first consecutive root 0), so
``PARITY`` = 16 check bytes per block repair up to 8 wrong bytes anywhere in it. Data is cut into
blocks of at most ``DATA_PER_BLOCK`` = 239 bytes, each followed by its 16 check bytes (the last
block shortened). Decoding: syndromes, Berlekamp-Massey, Chien search, Forney. The bulk
arithmetic (parity, syndromes, Chien search) runs in numpy through log / antilog tables:
a*b = exp(log a + log b); parity = sum_j d_j * (x^(e_j+16) mod g), e_j = bytes after d_j.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

PARITY = 16
BLOCK = 255
DATA_PER_BLOCK = BLOCK - PARITY

_EXP = [0] * 512
_LOG = [0] * 256
_x = 1
for _i in range(255):
    _EXP[_i] = _x
    _LOG[_x] = _i
    _x <<= 1
    if _x & 0x100:
        _x ^= 0x11D
for _i in range(255, 512):
    _EXP[_i] = _EXP[_i - 255]


def gf_mul(a: int, b: int) -> int:
    if a == 0 or b == 0:
        return 0
    return _EXP[_LOG[a] + _LOG[b]]


def gf_div(a: int, b: int) -> int:
    if b == 0:
        raise ZeroDivisionError("division by zero in GF(256)")
    if a == 0:
        return 0
    return _EXP[(_LOG[a] - _LOG[b]) % 255]


def _mul_table(c: int) -> list[int]:
    return [gf_mul(c, x) for x in range(256)]


def _generator() -> list[int]:
    g = [1]
    for i in range(PARITY):
        root = _EXP[i]
        # multiply g by (x - root) == (x + root)
        g = [a ^ gf_mul(b, root) for a, b in zip(g + [0], [0] + g, strict=True)]
    return g


_GEN = _generator()  # descending powers, _GEN[0] == 1
_GEN_TABLES = [_mul_table(c) for c in _GEN[1:]]
_SYN_TABLES = [_mul_table(_EXP[i]) for i in range(PARITY)]

_NEXP = np.array(_EXP, dtype=np.uint8)
_NLOG = np.array(_LOG, dtype=np.int64)


def _remainder_rows() -> np.ndarray:
    """Row e: coefficients of x^(e+16) mod g(x) (16 bytes, highest power first)."""
    rows = []
    for e in range(DATA_PER_BLOCK):
        rows.append(list(_parity(bytes([1]) + bytes(e))))
    return np.array(rows, dtype=np.int64)


def _np_parity(block: bytes) -> bytes:
    d = np.frombuffer(block, dtype=np.uint8).astype(np.int64)
    k = len(d)
    rows = _REM[k - 1 - np.arange(k)]  # k x 16
    mask = (d[:, None] != 0) & (rows != 0)
    prod = _NEXP[(_NLOG[d][:, None] + _NLOG[rows]) % 255]
    prod = np.where(mask, prod, 0).astype(np.uint8)
    return np.bitwise_xor.reduce(prod, axis=0).tobytes() if k else bytes(PARITY)


_I = np.arange(PARITY, dtype=np.int64)


def _np_syndromes(block: bytes | bytearray) -> list[int]:
    c = np.frombuffer(bytes(block), dtype=np.uint8).astype(np.int64)
    n = len(c)
    nz = np.nonzero(c)[0]
    if len(nz) == 0:
        return [0] * PARITY
    powers = (n - 1 - nz)[None, :] * _I[:, None] + _NLOG[c[nz]][None, :]
    return np.bitwise_xor.reduce(_NEXP[powers % 255], axis=1).tolist()


def encoded_size(n: int) -> int:
    """Length of ``encode`` output for ``n`` data bytes."""
    blocks = max(1, -(-n // DATA_PER_BLOCK))
    return n + PARITY * blocks


def _parity(block: bytes) -> bytes:
    reg = [0] * PARITY
    tables = _GEN_TABLES
    for byte in block:
        fb = byte ^ reg[0]
        reg = reg[1:] + [0]
        if fb:
            for j in range(PARITY):
                reg[j] ^= tables[j][fb]
    return bytes(reg)


_REM = _remainder_rows()


def encode(data: bytes) -> bytes:
    """``data`` with 16 check bytes after every block of up to 239 bytes."""
    out = bytearray()
    for i in range(0, max(len(data), 1), DATA_PER_BLOCK):
        block = data[i:i + DATA_PER_BLOCK]
        out += block
        out += _np_parity(block)
    return bytes(out)


def _syndromes(block: bytes) -> list[int]:
    out = []
    for table in _SYN_TABLES:
        s = 0
        for byte in block:
            s = table[s] ^ byte
        out.append(s)
    return out


def _correct(block: bytearray) -> int | None:
    """Repair ``block`` in place; the number of bytes fixed, or None if beyond repair."""
    synd = _np_syndromes(block)
    if not any(synd):
        return 0
    # Berlekamp-Massey: error locator C (ascending powers, C[0] == 1)
    c, b = [1], [1]
    big_l, m, bb = 0, 1, 1
    for n in range(PARITY):
        d = synd[n]
        for i in range(1, big_l + 1):
            if i < len(c):
                d ^= gf_mul(c[i], synd[n - i])
        if d == 0:
            m += 1
            continue
        coef = gf_div(d, bb)
        shifted = [0] * m + [gf_mul(coef, x) for x in b]
        new_c = [(c[i] if i < len(c) else 0) ^ (shifted[i] if i < len(shifted) else 0)
                 for i in range(max(len(c), len(shifted)))]
        if 2 * big_l <= n:
            b, bb, big_l, m = c, d, n + 1 - big_l, 1
        else:
            m += 1
        c = new_c
    while len(c) > 1 and c[-1] == 0:
        c.pop()
    if big_l > PARITY // 2 or len(c) - 1 != big_l:
        return None
    n_len = len(block)
    # Chien search: position j (power p = n-1-j) is wrong when C(alpha^-p) == 0
    p = n_len - 1 - np.arange(n_len, dtype=np.int64)
    acc = np.zeros(n_len, dtype=np.uint8)
    for k, coef in enumerate(c):  # sum_k C_k * alpha^(-p k)
        if coef:
            acc ^= _NEXP[(_LOG[coef] - p * k) % 255]
    positions = np.nonzero(acc == 0)[0].tolist()
    if len(positions) != big_l:
        return None
    # Forney (first consecutive root 0): e = X * Omega(X^-1) / C'(X^-1)
    omega = [0] * PARITY
    for i, s in enumerate(synd):
        for k, coef in enumerate(c):
            if i + k < PARITY:
                omega[i + k] ^= gf_mul(s, coef)
    for j in positions:
        p = n_len - 1 - j
        x = _EXP[p % 255]
        xinv = _EXP[(255 - p) % 255]
        num = 0
        for coef in reversed(omega):
            num = gf_mul(num, xinv) ^ coef
        den = 0
        for k in range(1, len(c), 2):  # formal derivative keeps odd powers
            den ^= gf_mul(c[k], _EXP[(_LOG[xinv] * (k - 1)) % 255])
        if den == 0:
            return None
        block[j] ^= gf_mul(x, gf_div(num, den))
    if any(_np_syndromes(block)):
        return None
    return len(positions)


def decode(coded: bytes) -> tuple[bytes, int] | None:
    """Undo ``encode``: ``(data, bytes_corrected)``, or None when a block cannot be repaired."""
    data = bytearray()
    fixed = 0
    for i in range(0, len(coded), BLOCK):
        block = bytearray(coded[i:i + BLOCK])
        if len(block) <= PARITY:
            return None
        n = _correct(block)
        if n is None:
            return None
        fixed += n
        data += block[:-PARITY]
    return bytes(data), fixed


# --- decoding with repair of one-byte shifts ------------------------------------------------
# A damaged SLIP escape lengthens or shortens the unstuffed body by a byte, which no
# Reed-Solomon code can undo by itself. The places where that can happen are known: an extra
# byte sits at an ESC (0xDB) or at an ESC_END / ESC_ESC (0xDC / 0xDD) byte, a missing one next
# to an END (0xC0) or ESC byte that came out of a pair. So when a block fails, each such place
# in it is tried: remove (or add) one byte there and decode again; the block's own check bytes
# and the frame CRC-32 decide. A byte lost on the line may be anywhere: when the block is short,
# a byte is also added at every LOST_STEP-th place.

_EXTRA_AT = (0xDB, 0xDC, 0xDD)
_MISSING_AFTER = (0xC0, 0xDB)
MAX_SHIFT_REPAIRS = 4
LOST_STEP = 5


def _block_len(total: int | None, pos: int, available: int) -> int:
    """Length of the block at ``pos`` when the code word is ``total`` bytes long (None: not
    known yet, use what is there)."""
    if total is None:
        return min(BLOCK, available - pos)
    return min(BLOCK, total - pos)


def _shift_candidates(buf: bytearray, pos: int, blen: int, grow: bool | None):
    """Buffers with one byte removed (grow False) or added (grow True) at a likely place."""
    end = min(len(buf), pos + blen + 1)
    if grow is not True:
        for p in range(pos, end):
            if buf[p] in _EXTRA_AT:
                yield buf[:p] + buf[p + 1:]
    if grow is not False:
        for p in range(pos, end):
            if buf[p] in _MISSING_AFTER:
                yield buf[:p + 1] + b"\x00" + buf[p + 1:]
        # a byte lost on the line: an added byte within a few places of the gap leaves only
        # those few bytes misplaced, which the code repairs, so every LOST_STEP-th place is tried
        for p in range(pos + LOST_STEP // 2, min(len(buf), pos + blen), LOST_STEP):
            yield buf[:p] + b"\x00" + buf[p:]


def decode_with_repair(coded: bytes, total_from_first: Callable[[bytes], int | None]
                       ) -> tuple[bytes, int, int] | None:
    """Like ``decode``, also repairing up to ``MAX_SHIFT_REPAIRS`` one-byte shifts.

    ``total_from_first(first_block_data)`` gives the data length the frame header announces
    (None if it is unusable). Returns ``(data, bytes_corrected, shifts_repaired)`` or None.
    """
    buf = bytearray(coded)
    data = bytearray()
    fixed = shifts = 0
    pos = 0
    total: int | None = None  # code word length once the header is known
    while total is None or pos < total:
        blen = _block_len(total, pos, len(buf))
        if blen <= PARITY:
            return None
        block = bytearray(buf[pos:pos + blen])
        n = _correct(block) if len(block) == blen else None
        if n is None:
            if shifts >= MAX_SHIFT_REPAIRS:
                return None
            grow = None if total is None else len(buf) < total
            for candidate in _shift_candidates(buf, pos, blen, grow):
                clen = _block_len(total, pos, len(candidate))
                trial = bytearray(candidate[pos:pos + clen])
                if len(trial) == clen and clen > PARITY:
                    n = _correct(trial)
                    if n is not None:
                        buf, block, blen = candidate, trial, clen
                        shifts += 1
                        break
            if n is None:
                return None
        fixed += n
        data += block[:-PARITY]
        pos += blen
        if total is None:
            size = total_from_first(bytes(data))
            if size is None:
                return None
            total = encoded_size(size)
    if len(buf) != total:
        return None
    return bytes(data), fixed, shifts
