"""Reed-Solomon forward error correction for frame bodies on noisy lines.

Conventions: GF(2^8) with primitive polynomial x^8+x^4+x^3+x^2+1 (0x11D), generator element
alpha = 2; a code word of n <= 255 bytes is the polynomial c(x) = sum c[j] x^(n-1-j) (first byte
= highest power); generator g(x) = prod_{i=0}^{15} (x - alpha^i) (first consecutive root 0), so
``PARITY`` = 16 check bytes per block repair up to 8 wrong bytes anywhere in it. Data is cut into
blocks of at most ``DATA_PER_BLOCK`` = 239 bytes, each followed by its 16 check bytes (the last
block shortened). A shortened block is a full one with leading zero bytes (they add nothing to
the polynomial), which lets every block of a buffer go through one vectorised step.

Encoding and syndromes are GF(256) matrix products over whole blocks, evaluated in numpy through
per-position product tables built from the log / antilog tables (a*b = exp(log a + log b)):
parity = sum_j d_j * (x^(e_j+16) mod g), e_j = data bytes after d_j; syndrome S_i = c(alpha^i) =
sum_j c_j * alpha^(i*p_j), p_j = bytes after c_j. A table row holds, for one position and each
byte value, the 16 products packed into two 64-bit words, so a product is a gather plus an XOR
reduction. Only blocks whose syndromes are not all zero are decoded (Berlekamp-Massey, Chien
search, Forney).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

PARITY = 16
BLOCK = 255
DATA_PER_BLOCK = BLOCK - PARITY
_BATCH = 256  # blocks per vectorised step: bounds the temporary arrays to a few MB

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

_NEXP = np.array(_EXP, dtype=np.uint8)
_NLOG = np.array(_LOG, dtype=np.int64)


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


def _generator() -> list[int]:
    g = [1]
    for i in range(PARITY):
        root = _EXP[i]
        # multiply g by (x - root) == (x + root)
        g = [a ^ gf_mul(b, root) for a, b in zip(g + [0], [0] + g, strict=True)]
    return g


_GEN = _generator()  # descending powers, _GEN[0] == 1


def _remainder_rows() -> np.ndarray:
    """Row e: coefficients of x^(e+16) mod g(x) (16 bytes, highest power first)."""
    rows = [_GEN[1:]]  # x^16 = sum_{i>=1} g_i x^(16-i) mod g (characteristic 2, g monic)
    for _ in range(1, DATA_PER_BLOCK):
        prev = rows[-1]
        nxt = prev[1:] + [0]  # times x
        if prev[0]:
            nxt = [a ^ gf_mul(prev[0], b) for a, b in zip(nxt, _GEN[1:], strict=True)]
        rows.append(nxt)
    return np.array(rows, dtype=np.int64)


def _product_table(logs: np.ndarray) -> np.ndarray:
    """``logs`` (positions x 16, log of the coefficient or -1 for zero) -> table
    [position, byte value] = the 16 products byte value * coefficient, as 2 packed uint64."""
    v = _NLOG[np.arange(1, 256)]  # logs of the nonzero byte values
    prod = _NEXP[(logs[:, None, :] + v[None, :, None]) % 255]  # positions x 255 x 16
    prod[np.broadcast_to(logs[:, None, :] < 0, prod.shape)] = 0
    table = np.zeros((logs.shape[0], 256, PARITY), dtype=np.uint8)
    table[:, 1:, :] = prod
    return np.ascontiguousarray(table).view(np.uint64)  # positions x 256 x 2


def _log_or_minus_one(coef: np.ndarray) -> np.ndarray:
    return np.where(coef != 0, _NLOG[coef], -1)


# parity: data position j of a full block has 238 - j data bytes after it
_ENC_TABLE = _product_table(_log_or_minus_one(_remainder_rows()[::-1]))
# syndromes: code position j of a full block has p = 254 - j bytes after it; S_i uses alpha^(i p)
_SYN_TABLE = _product_table((np.arange(BLOCK - 1, -1, -1)[:, None] * np.arange(PARITY)[None, :])
                            % 255)


_ROW_BASE = np.arange(BLOCK, dtype=np.intp) * 256  # where each position's table rows start


def _blocks(flat: np.ndarray, width: int) -> np.ndarray:
    """``flat`` cut into rows of ``width`` bytes; the short last row is padded in front with
    zeros (the polynomial, hence parity and syndromes, does not change)."""
    full, rest = divmod(len(flat), width)
    rows = np.zeros((full + (1 if rest or not full else 0), width), dtype=np.uint8)
    rows[:full] = flat[:full * width].reshape(full, width)
    if rest:
        rows[full, width - rest:] = flat[full * width:]
    return rows


def _products(rows: np.ndarray, table: np.ndarray) -> np.ndarray:
    """GF(256) product of ``rows`` (blocks x positions) with the table's matrix: blocks x 16."""
    out = np.empty((len(rows), 2), dtype=np.uint64)
    flat = table.reshape(-1, 2)
    base = _ROW_BASE[:rows.shape[1]]
    for i in range(0, len(rows), _BATCH):
        index = base + rows[i:i + _BATCH]
        out[i:i + _BATCH] = np.bitwise_xor.reduce(np.take(flat, index, axis=0), axis=1)
    return out.view(np.uint8).reshape(len(rows), PARITY)


def syndromes(coded: bytes | bytearray) -> np.ndarray:
    """Syndromes of every 255-byte block of ``coded`` (the last may be short): blocks x 16."""
    return _products(_blocks(np.frombuffer(bytes(coded), dtype=np.uint8), BLOCK), _SYN_TABLE)


def encoded_size(n: int) -> int:
    """Length of ``encode`` output for ``n`` data bytes."""
    blocks = max(1, -(-n // DATA_PER_BLOCK))
    return n + PARITY * blocks


def encode(data: bytes) -> bytes:
    """``data`` with 16 check bytes after every block of up to 239 bytes."""
    flat = np.frombuffer(bytes(data), dtype=np.uint8)
    parity = _products(_blocks(flat, DATA_PER_BLOCK), _ENC_TABLE)
    full = len(flat) // DATA_PER_BLOCK
    head = np.concatenate([flat[:full * DATA_PER_BLOCK].reshape(full, DATA_PER_BLOCK),
                           parity[:full]], axis=1).tobytes()
    if full == len(parity):
        return head
    return head + bytes(flat[full * DATA_PER_BLOCK:]) + parity[full].tobytes()


def _chien_tables() -> list[list[int]]:
    """[k][v]: the 255 bytes v * alpha^(-p k) of a full block (byte j has power p = 254 - j)
    as one integer, so C(alpha^-p) for every position is an XOR of at most 9 integers."""
    p = np.arange(BLOCK - 1, -1, -1)
    tables = []
    for k in range(PARITY // 2 + 1):
        logs = (_NLOG[1:, None] - p[None, :] * k) % 255  # byte values 1..255 x positions
        rows = np.zeros((256, BLOCK), dtype=np.uint8)
        rows[1:] = _NEXP[logs]
        tables.append([int.from_bytes(r.tobytes(), "big") for r in rows])
    return tables


_CHIEN = _chien_tables()


def _berlekamp_massey(synd: list[int]) -> list[int] | None:
    """Error locator C (ascending powers, C[0] == 1) of degree <= 8, or None."""
    exp, log = _EXP, _LOG
    c, b = [1], [1]
    big_l, m, bb = 0, 1, 1
    for n in range(PARITY):
        d = synd[n]
        for i in range(1, min(big_l, len(c) - 1) + 1):
            if c[i] and synd[n - i]:
                d ^= exp[log[c[i]] + log[synd[n - i]]]
        if d == 0:
            m += 1
            continue
        coef = (log[d] - log[bb]) % 255  # log of d / bb
        new_c = c + [0] * max(0, len(b) + m - len(c))
        for i, bi in enumerate(b):  # C -= (d / bb) x^m B
            if bi:
                new_c[i + m] ^= exp[coef + log[bi]]
        if 2 * big_l <= n:
            b, bb, big_l, m = c, d, n + 1 - big_l, 1
        else:
            m += 1
        c = new_c
    while len(c) > 1 and c[-1] == 0:
        c.pop()
    if big_l > PARITY // 2 or len(c) - 1 != big_l:
        return None
    return c


def _correct(block: bytearray, synd: list[int] | None = None) -> int | None:
    """Repair ``block`` in place given its syndromes (computed when None); the number of bytes
    fixed, or None if beyond repair."""
    if synd is None:
        synd = syndromes(block)[0].tolist()
    if not any(synd):
        return 0
    c = _berlekamp_massey(synd)
    if c is None:
        return None
    exp, log = _EXP, _LOG
    n_len = len(block)
    # Chien search: position j (power p = n-1-j) is wrong when C(alpha^-p) == 0
    acc = 0
    for k, coef in enumerate(c):
        if coef:
            acc ^= _CHIEN[k][coef]
    values = acc.to_bytes(BLOCK, "big")
    pad = BLOCK - n_len  # a short block is the tail of a full one
    positions = []
    at = values.find(0, pad)
    while at >= 0:
        positions.append(at - pad)
        at = values.find(0, at + 1)
    if len(positions) != len(c) - 1:
        return None
    # Forney (first consecutive root 0): e = X * Omega(X^-1) / C'(X^-1), Omega = S C mod x^16;
    # for a true locator of degree L, Omega has degree < L (a wrong one fails the check below)
    degree = len(c) - 1
    omega = [0] * degree
    for i in range(degree):
        for k in range(i + 1):
            if c[k] and synd[i - k]:
                omega[i] ^= exp[log[synd[i - k]] + log[c[k]]]
    synd_left = list(synd)  # syndromes of the block once repaired: must all vanish
    for j in positions:
        p = (n_len - 1 - j) % 255
        xinv = (255 - p) % 255  # log of X^-1
        num = 0
        for coef in reversed(omega):  # Horner in X^-1
            num = (exp[log[num] + xinv] if num else 0) ^ coef
        den = 0
        for k in range(1, len(c), 2):  # formal derivative keeps odd powers
            if c[k]:
                den ^= exp[log[c[k]] + xinv * (k - 1) % 255]
        if den == 0:
            return None
        if num == 0:
            return None  # a zero error value: not a real error position
        err = exp[(p + log[num] - log[den]) % 255]
        block[j] ^= err
        for i in range(PARITY):
            synd_left[i] ^= exp[(log[err] + i * p) % 255]
    if any(synd_left):
        return None
    return len(positions)

def decode(coded: bytes) -> tuple[bytes, int] | None:
    """Undo ``encode``: ``(data, bytes_corrected)``, or None when a block cannot be repaired."""
    if len(coded) % BLOCK and len(coded) % BLOCK <= PARITY or not coded:
        return None
    synd = syndromes(coded)
    data = bytearray()
    fixed = 0
    for b, i in enumerate(range(0, len(coded), BLOCK)):
        block = coded[i:i + BLOCK]
        if synd[b].any():  # only damaged blocks are decoded
            block = bytearray(block)
            n = _correct(block, synd[b].tolist())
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


def _syndromes_ahead(buf: bytearray, pos: int, total: int) -> dict[int, list[int]]:
    """Syndromes of the whole blocks of ``buf`` from ``pos`` on (code word ``total`` bytes)."""
    end = min(total, len(buf))
    if end - pos <= PARITY:
        return {}
    synd = syndromes(buf[pos:end])
    starts = range(pos, end, BLOCK)
    return {p: synd[b].tolist() for b, p in enumerate(starts)
            if p + _block_len(total, p, len(buf)) <= end}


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
    # syndromes of the blocks ahead at the current alignment; all at once when the length is
    # right (the usual case), so a clean frame costs one vectorised step
    ahead = _syndromes_ahead(buf, 0, len(buf))
    while total is None or pos < total:
        blen = _block_len(total, pos, len(buf))
        if blen <= PARITY:
            return None
        block = bytearray(buf[pos:pos + blen])
        n = _correct(block, ahead.pop(pos, None)) if len(block) == blen else None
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
                        ahead = {}  # the bytes after the repair moved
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
                ahead = {}  # the last block computed does not end where the frame does
        if not ahead and pos < total:
            ahead = _syndromes_ahead(buf, pos, total)
    if len(buf) != total:
        return None
    return bytes(data), fixed, shifts
