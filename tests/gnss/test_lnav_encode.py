"""LNAV encoder: subframes built from ephemerides decode back (indoorgnss.gnss.lnav) to the same
parameters within half their LSB, with every parity check passing, the right TOW and subframe/page
sequence, and a bit stream whose subframes start with the upright preamble."""

import math
from pathlib import Path

import numpy as np
import pytest

from conftest import shared_file
from indoorgnss.gnss import lnav
from indoorgnss.gnss.constants import GPS_PI, LNAV_PREAMBLE
from indoorgnss.gnss.ephemeris import KlobucharCoefficients
from indoorgnss.gnss.lnav_encode import (
    SUBFRAME4_PAGE_SV_ID,
    encode_subframe,
    navigation_bits,
    page_number,
    ura_index,
)
from indoorgnss.gnss.lnav_parity import check_words, decode_words
from indoorgnss.io.rinex_nav import read_rinex_nav

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
WEEK_S = 604800
PREAMBLE_BITS = [1, 0, 0, 0, 1, 0, 1, 1]

SC = GPS_PI  # radians per semicircle
# (decoded key, ephemeris attribute, LSB in the decoded unit, angle that may wrap by 2 pi)
FIELDS = {
    1: [
        ("tgd_s", "tgd_s", 2.0**-31, False),
        ("toc_s", "toc_s", 16.0, False),
        ("af2_sps2", "af2_sps2", 2.0**-55, False),
        ("af1_sps", "af1_sps", 2.0**-43, False),
        ("af0_s", "af0_s", 2.0**-31, False),
    ],
    2: [
        ("crs_m", "crs_m", 2.0**-5, False),
        ("delta_n_radps", "delta_n_radps", 2.0**-43 * SC, False),
        ("m0_rad", "m0_rad", 2.0**-31 * SC, True),
        ("cuc_rad", "cuc_rad", 2.0**-29, False),
        ("e", "e", 2.0**-33, False),
        ("cus_rad", "cus_rad", 2.0**-29, False),
        ("sqrt_a_sqrtm", "sqrt_a_sqrtm", 2.0**-19, False),
        ("toe_s", "toe_s", 16.0, False),
    ],
    3: [
        ("cic_rad", "cic_rad", 2.0**-29, False),
        ("omega0_rad", "omega0_rad", 2.0**-31 * SC, True),
        ("cis_rad", "cis_rad", 2.0**-29, False),
        ("i0_rad", "i0_rad", 2.0**-31 * SC, False),
        ("crc_m", "crc_m", 2.0**-5, False),
        ("omega_rad", "omega_rad", 2.0**-31 * SC, True),
        ("omega_dot_radps", "omega_dot_radps", 2.0**-43 * SC, False),
        ("idot_radps", "idot_radps", 2.0**-43 * SC, False),
    ],
}
KLOBUCHAR_LSB = ((2.0**-30, 2.0**-27, 2.0**-24, 2.0**-24), (2.0**11, 2.0**14, 2.0**16, 2.0**16))


def within_half_lsb(decoded: float, original: float, lsb: float, angle: bool = False) -> bool:
    error = decoded - original
    if angle:
        error = math.remainder(error, 2 * GPS_PI)
    return abs(error) <= 0.5 * lsb * (1 + 1e-9) + 1e-12 * abs(original)


def assert_fields(sid: int, decoded: dict, eph, week: int) -> None:
    for key, attribute, lsb, angle in FIELDS[sid]:
        assert within_half_lsb(decoded[key], getattr(eph, attribute), lsb, angle), (
            f"PRN {eph.prn} subframe {sid} {key}: {decoded[key]!r} vs {getattr(eph, attribute)!r}"
        )
    if sid == 1:
        assert decoded["week_mod_1024"] == week % 1024
        assert decoded["ura_index"] == ura_index(eph.ura_m)
        assert (decoded["health"], decoded["iodc"]) == (eph.health, eph.iodc)
    elif sid == 2:
        assert decoded["iode"] == eph.iode
        assert decoded["fit_flag"] == (1 if eph.fit_interval_h > 4 else 0)
    else:
        assert decoded["iode"] == eph.iode


def fixture_ephemerides():
    return read_rinex_nav(FIXTURES / "synthetic_gps.19n")


@pytest.fixture(params=["synthetic", "brdc0010.22n"])
def navigation(request):
    if request.param == "synthetic":
        return fixture_ephemerides()
    return read_rinex_nav(shared_file(request.getfixturevalue("shared_data"), "nav/brdc0010.22n"))


def test_subframes_1_to_3_decode_back(navigation):
    assert navigation.ephemerides
    for eph in navigation.ephemerides:
        # a frame starting an hour before toe (in the previous week when toe is early in the week)
        start = (math.floor(eph.toe_s / 30) * 30 - 3600) % WEEK_S
        week = eph.week - 1 if start > eph.toe_s else eph.week
        assembler, result = lnav.LnavAssembler(), None
        for sid, decode in ((1, lnav.decode_subframe1), (2, lnav.decode_subframe2), (3, lnav.decode_subframe3)):
            words = encode_subframe(sid, start + 6 * sid, eph)
            assert lnav.check_subframe_parity(words) == [True] * 10
            assert words[9] & 3 == 0  # the next subframe starts with D29* = D30* = 0
            data = lnav.subframe_data_words(words)
            assert data[0] >> 16 == LNAV_PREAMBLE and data[0] & 0xFFFF == 0  # TLM message, flags 0
            assert lnav.subframe_id(data) == sid
            assert lnav.how_tow_s(data) == start + 6 * sid
            assert (data[1] >> 5) & 0b11 == 0b01  # alert 0, anti-spoof 1
            assert_fields(sid, decode(data), eph, week)
            result = assembler.add_words30(eph.prn, words, week)
        assert assembler.parity_failures == 0
        assert result is not None, f"PRN {eph.prn}: no ephemeris assembled"
        assert (result.prn, result.week, result.toc_week, result.iode, result.iodc) == (
            eph.prn,
            eph.week,
            eph.toc_week,
            eph.iode,
            eph.iodc,
        )
        assert result.transmit_tow_s == start  # subframe 1 starts at the frame start


def test_ura_index_boundaries():
    assert [ura_index(x) for x in (0.0, 2.0, 2.4, 2.41, 2.8, 2.82842707634, 4.0, 24.0, 6144.0, 6145.0, math.nan)] == [
        0,
        0,
        0,
        1,
        1,
        1,
        2,
        6,
        14,
        15,
        15,
    ]
    for index in range(15):  # the decoder's nominal value maps back to its index
        assert ura_index(lnav.ura_metres(index)) == index


def bits_to_words(symbols: np.ndarray) -> list[int]:
    """±1 symbols (logic 0 -> +1) to 30-bit words, written independently of the encoder."""
    logic = (symbols < 0).astype(int)
    assert set(np.unique(symbols)) <= {-1, 1} and symbols.dtype == np.int8
    assert len(logic) % 30 == 0
    return [int("".join(map(str, logic[k : k + 30])), 2) for k in range(0, len(logic), 30)]


def decode_stream(symbols: np.ndarray, first_bit_index: int):
    """Check a bit stream subframe by subframe with the parity chained over every word boundary, and
    return the sequence of (start seconds since the epoch, data words)."""
    assert len(symbols) % 300 == 0 and first_bit_index % 300 == 0
    words = bits_to_words(symbols)
    assert check_words(words) == [True] * len(words)  # D29*/D30* carried across all boundaries
    out = []
    d29s = d30s = 0
    for k in range(0, len(words), 10):
        sub = words[k : k + 10]
        start_s = (first_bit_index + 30 * k) // 50
        bits = symbols[30 * k : 30 * k + 8]
        assert list((bits < 0).astype(int)) == PREAMBLE_BITS, f"no upright preamble at {start_s} s"
        assert (d29s, d30s) == (0, 0)
        assert lnav.check_subframe_parity(sub, d29s, d30s) == [True] * 10
        out.append((start_s, decode_words(sub, d29s, d30s, check=True)))
        d29s, d30s = (sub[-1] >> 1) & 1, sub[-1] & 1
    return out


def test_navigation_bits_one_frame_in_order():
    nav = fixture_ephemerides()
    for eph in nav.ephemerides:
        frame_s = math.floor(eph.toe_s / 30) * 30 + 300
        symbols, first = navigation_bits(eph, nav.ionosphere, eph.week, frame_s + 0.5, 29.0)
        assert first == (eph.week * WEEK_S + frame_s) * 50  # bit i starts at i * 0.02 s
        assert len(symbols) == 1500
        subframes = decode_stream(symbols, first)
        assert [lnav.subframe_id(d) for _s, d in subframes] == [1, 2, 3, 4, 5]
        assembler = lnav.LnavAssembler()
        results = []
        for start_s, data in subframes:
            tow = start_s % WEEK_S
            assert lnav.how_tow_s(data) == (tow + 6) % WEEK_S
            results.append(assembler.add(eph.prn, data, eph.week))
        decoded = [
            f(d) for f, (_s, d) in zip((lnav.decode_subframe1, lnav.decode_subframe2, lnav.decode_subframe3), subframes)
        ]
        for sid in (1, 2, 3):
            assert_fields(sid, decoded[sid - 1], eph, eph.week)
        assert results[2] is not None and results[2].iode == eph.iode


def test_navigation_bits_cover_the_interval_and_cross_the_week():
    nav = fixture_ephemerides()
    eph = nav.ephemerides[0]
    week = eph.week
    # 20 s from 604790 s: subframes starting at 604788, 604794 (week w) and 0, 6 (week w + 1)
    symbols, first = navigation_bits(eph, nav.ionosphere, week, 604790.0, 20.0)
    assert first == (week * WEEK_S + 604788) * 50 and len(symbols) == 4 * 300
    subframes = decode_stream(symbols, first)
    starts = [s for s, _d in subframes]
    assert starts == [week * WEEK_S + 604788, week * WEEK_S + 604794, (week + 1) * WEEK_S, (week + 1) * WEEK_S + 6]
    assert [lnav.subframe_id(d) for _s, d in subframes] == [4, 5, 1, 2]  # 604788 / 6 = 100798 -> ID 4
    assert [lnav.how_tow_s(d) for _s, d in subframes] == [604794.0, 0.0, 6.0, 12.0]
    # the subframe 1 sent in week w + 1 carries that week number
    assert lnav.decode_subframe1(subframes[2][1])["week_mod_1024"] == (week + 1) % 1024
    # a closed interval ending on a subframe boundary includes the subframe that starts there
    symbols, first = navigation_bits(eph, nav.ionosphere, week, 60.0, 6.0)
    assert first == (week * WEEK_S + 60) * 50 and len(symbols) == 600
    symbols, first = navigation_bits(eph, nav.ionosphere, week, 61.0, 0.0)
    assert first == (week * WEEK_S + 60) * 50 and len(symbols) == 300


def test_all_pages_of_subframes_4_and_5():
    nav = fixture_ephemerides()
    eph = nav.ephemerides[0]
    symbols, first = navigation_bits(eph, nav.ionosphere, eph.week, 0.0, 750.0 - 1)  # one 12.5 min cycle
    subframes = decode_stream(symbols, first)
    assert len(subframes) == 125
    seen = {4: [], 5: []}
    for start_s, data in subframes:
        sid = lnav.subframe_id(data)
        assert sid == (start_s % WEEK_S // 6) % 5 + 1
        if sid in (4, 5):
            page = page_number(start_s % WEEK_S)
            seen[sid].append(page)
            data_id, sv_id = data[2] >> 22, (data[2] >> 16) & 0x3F
            assert data_id == 0b01
            if sid == 4:
                assert sv_id == (SUBFRAME4_PAGE_SV_ID[page] or 0)
            else:
                assert sv_id == (51 if page == 25 else 0)
            if not (sid == 4 and page == 18):  # dummy: alternating 1/0 after the IDs, t bits aside
                assert data[2] & 0xFFFF == 0xAAAA and data[3:9] == [0xAAAAAA] * 6 and data[9] >> 2 == 0xAAAAAA >> 2
    assert seen[4] == list(range(1, 26)) and seen[5] == list(range(1, 26))


@pytest.mark.parametrize("source", ["synthetic", "brdc0010.22n", "none"])
def test_page_18_carries_klobuchar_and_utc(source, request):
    nav = fixture_ephemerides()
    eph = nav.ephemerides[0]
    if source == "brdc0010.22n":
        iono = read_rinex_nav(shared_file(request.getfixturevalue("shared_data"), "nav/brdc0010.22n")).ionosphere
    elif source == "synthetic":
        iono = nav.ionosphere
    else:
        iono = None
    assert page_number(528.0) == 18
    symbols, first = navigation_bits(eph, iono, eph.week, 528.0, 0.0)  # subframe 4 of the 18th frame
    [(start_s, data)] = decode_stream(symbols, first)
    decoded = lnav.decode_ionosphere(data)
    assert decoded is not None
    expected = iono if iono is not None else KlobucharCoefficients((0.0,) * 4, (0.0,) * 4)
    for got, want, lsb in zip(
        (*decoded.alpha, *decoded.beta), (*expected.alpha, *expected.beta), (*KLOBUCHAR_LSB[0], *KLOBUCHAR_LSB[1])
    ):
        assert within_half_lsb(got, want, lsb)
    # UTC parameters (Figure 20-1 sheet 8): delta t_LS = 18 s, WN_LSF = 1929 mod 256, DN = 7
    # (the leap second at the end of Saturday 2016-12-31), A0 = A1 = 0, WNt = week mod 256.
    assert data[5] == 0 and data[6] == 0 and data[7] >> 16 == 0
    assert data[7] & 0xFF == eph.week % 256
    assert (data[8] >> 16, (data[8] >> 8) & 0xFF, data[8] & 0xFF) == (18, 1929 % 256, 7)
    assert data[9] >> 16 == 18


def test_toe_in_the_next_week():
    """Sent at the end of week w, an ephemeris whose toe and toc are at the start of week w + 1: the
    subframe 1 week number is w, and the decoder puts toe and toc back in week w + 1."""
    import dataclasses

    base = fixture_ephemerides().ephemerides[0]
    eph = dataclasses.replace(base, week=base.week + 1, toe_s=0.0, toc_week=base.week + 1, toc_s=0.0)
    start = WEEK_S - 3600
    assembler, result = lnav.LnavAssembler(), None
    for sid in (1, 2, 3):
        words = encode_subframe(sid, start + 6 * sid, eph)
        if sid == 1:
            assert lnav.decode_subframe1(lnav.subframe_data_words(words))["week_mod_1024"] == base.week % 1024
        result = assembler.add_words30(eph.prn, words, base.week)
    assert (result.week, result.toe_s, result.toc_week, result.toc_s) == (base.week + 1, 0.0, base.week + 1, 0.0)
