"""GPS LNAV word parity: the (32,26) Hamming code of IS-GPS-200 20.3.5 and Table 20-XIV.

Word representation: a 30-bit word is an ``int`` whose bit 29 (value ``1 << 29``) is IS-GPS-200 bit 1
(transmitted first) and whose bit 0 is bit 30 (D30). The 24 data bits d1..d24 are an ``int`` with d1 as
its MSB (``1 << 23``) and d24 as its LSB: the representation that ``indoorgnss.gnss.lnav`` decodes.

Table 20-XIV, with D29* and D30* the last two transmitted bits of the previous word::

    D1..D24 = d1..d24 XOR D30*                       (the source data complemented when D30* = 1)
    D25 = D29* + d1 d2 d3 d5 d6 d10 d11 d12 d13 d14 d17 d18 d20 d23
    D26 = D30* + d2 d3 d4 d6 d7 d11 d12 d13 d14 d15 d18 d19 d21 d24
    D27 = D29* + d1 d3 d4 d5 d7 d8 d12 d13 d14 d15 d16 d19 d20 d22
    D28 = D30* + d2 d4 d5 d6 d8 d9 d13 d14 d15 d16 d17 d20 d21 d23
    D29 = D30* + d1 d3 d5 d6 d7 d9 d10 d14 d15 d16 d17 d18 d21 d22 d24
    D30 = D29* + d3 d5 d6 d8 d9 d10 d11 d13 d15 d19 d22 d23 d24

(sums modulo 2). The parity bits D25..D30 themselves are never complemented.

The two "t" bits (d23, d24 of the HOW, word 2, and of word 10) carry no information: the satellite
solves them so that D29 = D30 = 0 (IS-GPS-200 Figure 20-2 and 20.3.5). Then the word after the HOW and
the TLM word of the next subframe are sent upright, and every subframe starts with D29* = D30* = 0,
so that the preamble 10001011 appears uninverted. ``solve_t_bits`` does this: d24 is the only t bit in
the D29 equation, and d23 then fixes D30.
"""

from __future__ import annotations

from collections.abc import Sequence

from indoorgnss.errors import InputFileError

DATA_MASK = 0xFFFFFF
"""The 24 data bits of a word."""

WORD_MASK = 0x3FFFFFFF
"""The 30 bits of a word."""

# Source data bits (1-based, d1 = MSB) of each parity equation of Table 20-XIV, and which of D29*/D30*
# enters it.
_EQUATIONS: tuple[tuple[str, tuple[int, ...]], ...] = (
    ("D29", (1, 2, 3, 5, 6, 10, 11, 12, 13, 14, 17, 18, 20, 23)),  # D25
    ("D30", (2, 3, 4, 6, 7, 11, 12, 13, 14, 15, 18, 19, 21, 24)),  # D26
    ("D29", (1, 3, 4, 5, 7, 8, 12, 13, 14, 15, 16, 19, 20, 22)),  # D27
    ("D30", (2, 4, 5, 6, 8, 9, 13, 14, 15, 16, 17, 20, 21, 23)),  # D28
    ("D30", (1, 3, 5, 6, 7, 9, 10, 14, 15, 16, 17, 18, 21, 22, 24)),  # D29
    ("D29", (3, 5, 6, 8, 9, 10, 11, 13, 15, 19, 22, 23, 24)),  # D30
)


def _mask(bits: tuple[int, ...]) -> int:
    value = 0
    for n in bits:
        value |= 1 << (24 - n)
    return value


_MASKS: tuple[tuple[bool, int], ...] = tuple((star == "D29", _mask(bits)) for star, bits in _EQUATIONS)


class LnavParityError(InputFileError):
    """A navigation word whose transmitted parity does not match its data (IS-GPS-200 20.3.5.2)."""


def parity_bits(d24: int, d29_star: int, d30_star: int) -> int:
    """The six parity bits D25..D30 (D25 the MSB of the result) of the 24 source data bits ``d24``
    (d1 the MSB), given the previous word's last two transmitted bits D29* and D30* (Table 20-XIV)."""
    d24 &= DATA_MASK
    result = 0
    for uses_d29, mask in _MASKS:
        bit = ((d24 & mask).bit_count() + ((d29_star if uses_d29 else d30_star) & 1)) & 1
        result = (result << 1) | bit
    return result


def encode_word(data24: int, d29_star: int, d30_star: int) -> int:
    """The 30-bit word as transmitted: the source data complemented when D30* = 1, then D25..D30."""
    data24 &= DATA_MASK
    sent = data24 ^ DATA_MASK if d30_star & 1 else data24
    return (sent << 6) | parity_bits(data24, d29_star, d30_star)


def decode_word(word30: int, d29_star: int, d30_star: int, check: bool = False) -> int:
    """The 24 source data bits of a transmitted 30-bit word (the complement undone when D30* = 1).

    With ``check`` the parity is verified too and a ``LnavParityError`` raised when it fails; D29* only
    matters then."""
    data24 = (word30 >> 6) & DATA_MASK
    if d30_star & 1:
        data24 ^= DATA_MASK
    if check and parity_bits(data24, d29_star, d30_star) != word30 & 0x3F:
        raise LnavParityError(
            f"LNAV word {word30:#010x}: parity check failed (D29*={d29_star & 1}, D30*={d30_star & 1})"
        )
    return data24


def check_word(word30: int, d29_star: int, d30_star: int) -> bool:
    """True when the transmitted word's parity bits D25..D30 match its recovered data (Figure 20-5)."""
    data24 = decode_word(word30, d29_star, d30_star)
    return parity_bits(data24, d29_star, d30_star) == word30 & 0x3F


def solve_t_bits(data24: int, d29_star: int, d30_star: int) -> int:
    """``data24`` with its bits d23, d24 (the non-information t bits) set so that the word's computed
    D29 and D30 are zero (IS-GPS-200 Figure 20-2: "solved for bits to preserve parity check with zeros
    in bits 29 and 30"); the other 22 bits are kept."""
    data24 &= DATA_MASK & ~0b11
    # D29 = D30* + (d1 d3 ... d22) + d24: choose d24 so that D29 = 0.
    d24 = (parity_bits(data24, d29_star, d30_star) >> 1) & 1
    data24 |= d24
    # D30 = D29* + (... d22) + d23 + d24: choose d23 (d23 appears in D30 but not in D29).
    d23 = parity_bits(data24, d29_star, d30_star) & 1
    return data24 | (d23 << 1)


def encode_words(
    data_words: Sequence[int], d29_star: int = 0, d30_star: int = 0, t_bit_words: Sequence[int] = (2, 10)
) -> list[int]:
    """A sequence of data words (24 bits each) as transmitted 30-bit words, each word's parity chained
    to the previous one's last two bits, starting from ``d29_star``/``d30_star``. The words at the
    1-based positions ``t_bit_words`` (the HOW and word 10 of a subframe) get their t bits solved first,
    so that they end with D29 = D30 = 0."""
    words = []
    for index, data24 in enumerate(data_words, start=1):
        if index in t_bit_words:
            data24 = solve_t_bits(data24, d29_star, d30_star)
        word = encode_word(data24, d29_star, d30_star)
        words.append(word)
        d29_star, d30_star = (word >> 1) & 1, word & 1
    return words


def check_words(words30: Sequence[int], d29_star: int = 0, d30_star: int = 0) -> list[bool]:
    """The parity check of each transmitted 30-bit word, D29*/D30* taken from the previous word (the
    first word uses the given values: zero at the start of a subframe)."""
    result = []
    for word in words30:
        result.append(check_word(word, d29_star, d30_star))
        d29_star, d30_star = (word >> 1) & 1, word & 1
    return result


def decode_words(words30: Sequence[int], d29_star: int = 0, d30_star: int = 0, check: bool = False) -> list[int]:
    """The 24-bit source data of each transmitted 30-bit word (see ``decode_word``), chained."""
    result = []
    for word in words30:
        result.append(decode_word(word, d29_star, d30_star, check))
        d29_star, d30_star = (word >> 1) & 1, word & 1
    return result
