"""LNAV word parity (IS-GPS-200 20.3.5, Table 20-XIV) against an independent bit-string implementation of
the table, and against subframes received from real satellites."""

import random

import pytest

from indoorgnss.gnss import lnav
from indoorgnss.gnss.lnav_parity import (
    LnavParityError,
    check_word,
    check_words,
    decode_word,
    decode_words,
    encode_word,
    encode_words,
    parity_bits,
    solve_t_bits,
)

# Table 20-XIV typed in again as text (the "*" terms are the last two bits of the previous word).
TABLE_20_XIV = """
D25 = D29* d1 d2 d3 d5 d6 d10 d11 d12 d13 d14 d17 d18 d20 d23
D26 = D30* d2 d3 d4 d6 d7 d11 d12 d13 d14 d15 d18 d19 d21 d24
D27 = D29* d1 d3 d4 d5 d7 d8 d12 d13 d14 d15 d16 d19 d20 d22
D28 = D30* d2 d4 d5 d6 d8 d9 d13 d14 d15 d16 d17 d20 d21 d23
D29 = D30* d1 d3 d5 d6 d7 d9 d10 d14 d15 d16 d17 d18 d21 d22 d24
D30 = D29* d3 d5 d6 d8 d9 d10 d11 d13 d15 d19 d22 d23 d24
"""


def brute_force_word(d: str, d29s: str, d30s: str) -> str:
    """The 30 transmitted bits ('0'/'1' text) of source data d = 'd1...d24', straight from the table."""
    assert len(d) == 24
    terms = {"D29*": d29s, "D30*": d30s, **{f"d{n}": d[n - 1] for n in range(1, 25)}}
    parity = ""
    for line in TABLE_20_XIV.strip().splitlines():
        names = line.split("=")[1].split()
        parity += str(sum(int(terms[name]) for name in names) % 2)
    sent = "".join(str(int(bit) ^ int(d30s)) for bit in d)  # D_n = d_n XOR D30*
    return sent + parity


def to_bits(value: int, n: int) -> str:
    return format(value, f"0{n}b")


@pytest.mark.parametrize("d29s,d30s", [(0, 0), (0, 1), (1, 0), (1, 1)])
def test_parity_and_encoding_match_table_20_xiv(d29s, d30s):
    rng = random.Random(20 + 2 * d29s + d30s)
    samples = [0, 0xFFFFFF, 0x8B0000, 0xAAAAAA] + [rng.getrandbits(24) for _ in range(2000)]
    for data in samples:
        expected = brute_force_word(to_bits(data, 24), str(d29s), str(d30s))
        assert to_bits(parity_bits(data, d29s, d30s), 6) == expected[24:]
        word = encode_word(data, d29s, d30s)
        assert to_bits(word, 30) == expected
        assert check_word(word, d29s, d30s)
        assert decode_word(word, d29s, d30s, check=True) == data


def test_single_bit_errors_and_wrong_polarity_are_detected():
    rng = random.Random(7)
    for _ in range(300):
        data, d29s, d30s = rng.getrandbits(24), rng.getrandbits(1), rng.getrandbits(1)
        word = encode_word(data, d29s, d30s)
        for bit in range(30):
            assert not check_word(word ^ (1 << bit), d29s, d30s)
        # A word read with the wrong D30* (wrong polarity) fails, since D26, D28, D29 change.
        assert not check_word(word, d29s, 1 - d30s)
        with pytest.raises(LnavParityError):
            decode_word(word ^ 1, d29s, d30s, check=True)


def test_hand_checked_word():
    # TLM word, preamble 10001011 and zeros, after a word ending in 00: the parity by hand from the table
    # (d1 = d5 = d7 = d8 = 1): D25 = d1+d5 = 0, D26 = d7 = 1, D27 = d1+d5+d7+d8 = 0, D28 = d5+d8 = 0,
    # D29 = d1+d5+d7 = 1, D30 = d5+d8 = 0.
    assert parity_bits(0x8B0000, 0, 0) == 0b010010
    assert encode_word(0x8B0000, 0, 0) == (0x8B0000 << 6) | 0b010010
    # The same data after a word ending in D30* = 1 goes out complemented, with D26 D28 D29 flipped
    # (the equations of D26, D28 and D29 carry D30*).
    assert encode_word(0x8B0000, 0, 1) == ((0x8B0000 ^ 0xFFFFFF) << 6) | (0b010010 ^ 0b010110)


@pytest.mark.parametrize("d29s,d30s", [(0, 0), (0, 1), (1, 0), (1, 1)])
def test_t_bits_make_d29_d30_zero(d29s, d30s):
    rng = random.Random(11)
    for _ in range(1000):
        data = rng.getrandbits(24)
        solved = solve_t_bits(data, d29s, d30s)
        assert solved >> 2 == data >> 2  # bits 1..22 kept
        word = encode_word(solved, d29s, d30s)
        assert word & 0b11 == 0
        assert brute_force_word(to_bits(solved, 24), str(d29s), str(d30s))[-2:] == "00"


def test_chained_words_and_subframe_start():
    rng = random.Random(3)
    data = [0x8B0000] + [rng.getrandbits(24) for _ in range(9)]
    for d29s, d30s in [(0, 0), (1, 1)]:
        words = encode_words(data, d29s, d30s)
        assert words[1] & 3 == 0 and words[9] & 3 == 0  # HOW and word 10 end in 00
        assert check_words(words, d29s, d30s) == [True] * 10
        decoded = decode_words(words, d29s, d30s, check=True)
        assert [w >> 2 for w in decoded] == [w >> 2 for w in data]  # all but the solved t bits
        assert decoded[2:9] == data[2:9]
        # The word after the HOW and the next subframe's TLM are sent upright.
        assert (words[2] >> 6) == decoded[2]
        assert lnav.check_subframe_parity(words, d29s, d30s) == [True] * 10


# Subframes received from GPS satellites, as used by Orekit's tests (CS-SI/Orekit,
# src/test/java/org/orekit/gnss/rflink/gps/SubFramesTest.java): 300 bits in hex, the data bits already
# restored (not complemented), parity bits as transmitted -- the u-blox RXM-SFRBX convention.
REAL_SUBFRAMES = {
    "subframe1": "8b030854068892030900060162f57126c4c680d21f5fdfcc40a7978070bc00ffd4307a443c40",
    "subframe2": "8b0308540d2ea746b030f34bb0912d308f53300904199380148d3fca68580d378bd40e11fd40",
    "subframe3": "8b0308540326b70ffe3cceee041fc9004128d12d58220319126b123f7db4ffa35bbd7be89080",
    "sf4_page1": "8b0308540008c3c7978c9dcda8a6533a6f2ca78c052ab26a21a7f17a01ce0526c4732e9bb840",
    "sf4_page5_dummy": "8b0308540030c2040aaaab2aaaaabcaaaaaaf2aaaaabcaaaaaaf2aaaaabcaaaaaaf2aaaaabc0",
    "sf4_page18": "8b03085400b2c647811ff03fc08ff7f301051fffffea4ffffff0ffc930b7128907c048000f00",
}


def real_words(name: str) -> list[int]:
    text = REAL_SUBFRAMES[name]
    value = int(text, 16) >> (4 * len(text) - 300)
    return [(value >> (30 * (9 - k))) & 0x3FFFFFFF for k in range(10)]


def as_transmitted(corrected: list[int]) -> list[int]:
    """Complement the data bits of each word whose previous word ends in D30 = 1, as the satellite sent."""
    out, d30 = [], 0
    for word in corrected:
        out.append(word ^ (0xFFFFFF << 6) if d30 else word)
        d30 = word & 1
    return out


@pytest.mark.parametrize("name", sorted(REAL_SUBFRAMES))
def test_real_subframes_pass_parity(name):
    words = real_words(name)
    assert lnav.check_subframe_parity(words, corrected=True) == [True] * 10
    sent = as_transmitted(words)
    assert check_words(sent) == [True] * 10
    assert lnav.check_subframe_parity(sent) == [True] * 10
    assert words[1] & 3 == 0 and words[9] & 3 == 0  # the satellite solved the t bits for D29 = D30 = 0
    assert lnav.subframe_data_words(sent) == lnav.subframe_data_words(words, corrected=True)
    # every word's parity bits are those computed from its data (independent implementation)
    d29s = d30s = "0"
    for word in sent:
        data = decode_word(word, int(d29s), int(d30s))
        assert brute_force_word(to_bits(data, 24), d29s, d30s) == to_bits(word, 30)
        d29s, d30s = str((word >> 1) & 1), str(word & 1)


def test_real_subframes_decode():
    sf1 = lnav.subframe_data_words(real_words("subframe1"), corrected=True)
    assert lnav.subframe_id(sf1) == 1 and lnav.how_tow_s(sf1) == 5016.0
    c1 = lnav.decode_subframe1(sf1)
    assert (c1["week_mod_1024"], c1["iodc"], c1["toc_s"], c1["ura_index"], c1["health"]) == (194, 94, 7200.0, 0, 0)
    assert c1["af0_s"] == pytest.approx(2.3320456966757774e-4, abs=1e-15)
    sf3 = lnav.subframe_data_words(real_words("subframe3"), corrected=True)
    c3 = lnav.decode_subframe3(sf3)
    assert c3["iode"] == 94
    assert c3["omega0_rad"] == pytest.approx(-1.2586250585571226, abs=1e-12)
    assert c3["i0_rad"] == pytest.approx(0.9889704584978043, abs=1e-12)
    assert c3["crc_m"] == 396.53125
    page18 = lnav.subframe_data_words(real_words("sf4_page18"), corrected=True)
    assert lnav.how_tow_s(page18) == 534.0  # subframe 4 starting at 528 s: page (528 // 30) % 25 + 1 = 18
    iono = lnav.decode_ionosphere(page18)
    assert iono.alpha[0] == pytest.approx(1.5832483768463135e-8, abs=1e-20)
    assert iono.beta[0] == 129024.0
    dummy = lnav.subframe_data_words(real_words("sf4_page5_dummy"), corrected=True)
    assert dummy[2] == 0x40AAAA and dummy[3:9] == [0xAAAAAA] * 6  # data ID 01, SV ID 0, 1010...


def test_decoder_refuses_a_subframe_with_bad_parity():
    words = as_transmitted(real_words("sf4_page18"))
    damaged = list(words)
    damaged[4] ^= 1 << 20
    assert lnav.check_subframe_parity(damaged) == [True] * 4 + [False] + [True] * 5
    with pytest.raises(LnavParityError, match=r"word\(s\) \[5\]"):
        lnav.subframe_data_words(damaged)
    assembler = lnav.LnavAssembler()
    assert assembler.add_words30(5, damaged, 2200) is None
    assert assembler.parity_failures == 1 and assembler.ionosphere is None
    assembler.add_words30(5, words, 2200)
    assert assembler.parity_failures == 1 and assembler.ionosphere is not None
