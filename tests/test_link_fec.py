"""Reed-Solomon codec identities, checked against slow reference arithmetic written here."""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from drivers.link import fec


def _poly_mod(dividend: list[int], divisor: list[int]) -> list[int]:
    """Remainder of GF(256) polynomials (highest power first), by long division."""
    rem = list(dividend)
    for i in range(len(rem) - len(divisor) + 1):
        coef = rem[i]
        if coef:
            for j, g in enumerate(divisor):
                rem[i + j] ^= fec.gf_mul(coef, g)
    return rem[-(len(divisor) - 1):]


def _evaluate(word: bytes, x: int) -> int:
    """c(x) by Horner, first byte = highest power."""
    acc = 0
    for byte in word:
        acc = fec.gf_mul(acc, x) ^ byte
    return acc


def _alpha(i: int) -> int:
    out = 1
    for _ in range(i):
        out = fec.gf_mul(out, 2)
    return out


GENERATOR = [1]
for _i in range(fec.PARITY):  # prod (x - alpha^i), i = 0..15
    GENERATOR = [a ^ fec.gf_mul(b, _alpha(_i))
                 for a, b in zip(GENERATOR + [0], [0] + GENERATOR, strict=True)]


@pytest.mark.parametrize("n", [0, 1, 17, 238, 239, 240, 478, 1000])
def test_parity_is_the_remainder_by_the_generator_and_every_block_is_a_code_word(n):
    data = random.Random(n).randbytes(n)
    coded = fec.encode(data)
    assert len(coded) == fec.encoded_size(n)
    for start in range(0, len(coded), fec.BLOCK):
        block = coded[start:start + fec.BLOCK]
        body, parity = block[:-fec.PARITY], block[-fec.PARITY:]
        assert list(parity) == _poly_mod(list(body) + [0] * fec.PARITY, GENERATOR)
        assert all(_evaluate(block, _alpha(i)) == 0 for i in range(fec.PARITY))
    assert fec.decode(coded) == ((data, 0) if n else None)  # no data block: nothing to decode


@settings(max_examples=60, deadline=None)
@given(st.binary(min_size=17, max_size=800))
def test_vectorised_syndromes_are_the_code_word_polynomial_at_the_roots(word):
    synd = fec.syndromes(word)
    for b, start in enumerate(range(0, len(word), fec.BLOCK)):
        block = word[start:start + fec.BLOCK]
        assert synd[b].tolist() == [_evaluate(block, _alpha(i)) for i in range(fec.PARITY)]


def test_errors_in_a_shortened_last_block_and_clean_blocks_beside_them():
    rng = random.Random(4)
    data = rng.randbytes(2 * fec.DATA_PER_BLOCK + 50)
    coded = bytearray(fec.encode(data))
    last = 2 * fec.BLOCK
    for pos in rng.sample(range(last, len(coded)), 8):
        coded[pos] ^= rng.randrange(1, 256)
    assert fec.decode(bytes(coded)) == (data, 8)
    coded[last] ^= 1  # a ninth error in that block
    assert fec.decode(bytes(coded)) is None


def test_a_code_word_of_only_check_bytes_is_refused():
    assert fec.decode(bytes(fec.PARITY)) is None
    assert fec.decode(fec.encode(bytes(300))[:fec.BLOCK + fec.PARITY]) is None
