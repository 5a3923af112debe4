"""Build the GPS L1 C/A LNAV navigation message of a satellite from its ephemeris (IS-GPS-200 20.3).

The inverse of ``indoorgnss.gnss.lnav``: an ephemeris (``GpsEphemeris``, SI units, radians, full weeks)
is scaled to the broadcast LSBs of Tables 20-I and 20-III (angles in semicircles, with the GPS value of
pi that the decoder uses), rounded to the nearest integer and packed into the bit positions of Figure
20-1; the words get their parity (``indoorgnss.gnss.lnav_parity``), the HOW and word 10 their solved
t bits, so that each subframe ends with D29 = D30 = 0 and the next one starts upright.

Words are 30-bit ``int`` with IS-GPS-200 bit 1 as bit 29 (see ``lnav_parity``), as transmitted (data
complemented after a word ending in D30 = 1). What is filled in:

- TLM (word 1): preamble 10001011, TLM message 0, integrity status flag 0, reserved bit 0.
- HOW (word 2): the 17-bit TOW count of the start of the NEXT subframe (units of 6 s), alert flag 0,
  anti-spoof flag ``ANTI_SPOOF_FLAG`` (1: A-S on, as the operational satellites send), subframe ID.
- Subframe 1: week number of transmission modulo 1024, code on L2 = 01 (P code on), URA index from
  ``eph.ura_m`` (20.3.3.3.1.3), health, IODC, L2 P data flag 0, reserved bits 0, TGD, toc, af2, af1, af0.
- Subframe 2: IODE, Crs, delta n, M0, Cuc, e, Cus, sqrt A, toe, fit interval flag (1 when the fit
  interval exceeds 4 h), AODO = 11111 (27900 s: "NMCT not valid", as no NMCT is sent).
- Subframe 3: Cic, Omega0, Cis, i0, Crc, omega, Omega dot, IODE, IDOT.
- Subframe 4 page 18 (SV ID 56): Klobuchar alpha and beta (zeros without ``iono``) and UTC parameters:
  A0 = A1 = 0, tot/WNt at the transmission time, and delta t_LS, WN_LSF, DN, delta t_LSF of the latest
  leap second of ``indoorgnss.gnss.time.LEAP_SECONDS_TABLE``.
- Every other page of subframes 4 and 5 is a dummy page: data ID 01, the SV (page) ID of Table 20-V
  for pages that do not carry an almanac and SV ID 0 ("dummy SV") for the almanac pages, and the rest
  of words 3-10 alternating ones and zeros (starting with 1) with valid parity (20.3.3.5.1.2).

Timing: subframes start at GPS seconds that are multiples of 6. The subframe that starts at time of
week T has ID ((T / 6) mod 5) + 1, its HOW carries the TOW count of T + 6 s (0 across the end of the
week), and subframes 4 and 5 carry page ((T div 30) mod 25) + 1, so that the cycles restart with
subframe 1 and page 1 at the start of each week (20.3.4.1).
"""

from __future__ import annotations

import datetime as _dt
import math

import numpy as np

from indoorgnss.errors import ConfigurationError
from indoorgnss.gnss.constants import (
    GPS_PI,
    LNAV_BIT_RATE_BPS,
    LNAV_PREAMBLE,
    LNAV_SUBFRAME_S,
    LNAV_WEEK_MODULUS,
    SECONDS_PER_DAY,
    SECONDS_PER_WEEK,
)
from indoorgnss.gnss.ephemeris import GpsEphemeris, KlobucharCoefficients
from indoorgnss.gnss.lnav_parity import DATA_MASK, encode_words
from indoorgnss.gnss.time import LEAP_SECONDS_TABLE, datetime_from_gps, gps_from_datetime, leap_seconds_at_gps

ANTI_SPOOF_FLAG = 1
"""HOW bit 19 as sent by this encoder (1 = anti-spoofing on)."""
L2_CODES = 0b01
"""Subframe 1 "code(s) on L2" (01 = P code on)."""
AODO_NO_NMCT = 0b11111
"""Subframe 2 AODO: 27900 s, which tells the user the NMCT is not valid (20.3.3.5.1.9)."""
DATA_ID = 0b01
"""Data ID of subframes 4 and 5 (01: the LNAV data structure, 20.3.3.5.1.1)."""

ALTERNATING = 0xAAAAAA
"""24 data bits 1010...10."""

# Table 20-V: SV (page) ID of each page of subframe 4; None where the page carries the almanac of an
# SV (sent here as the dummy SV 0).
SUBFRAME4_PAGE_SV_ID: dict[int, int | None] = {
    1: 57,
    2: None,
    3: None,
    4: None,
    5: None,
    6: 57,
    7: None,
    8: None,
    9: None,
    10: None,
    11: 57,
    12: 62,
    13: 52,
    14: 53,
    15: 54,
    16: 57,
    17: 55,
    18: 56,
    19: 58,
    20: 59,
    21: 57,
    22: 60,
    23: 61,
    24: 62,
    25: 63,
}
SUBFRAME5_PAGE_SV_ID: dict[int, int | None] = {**{page: None for page in range(1, 25)}, 25: 51}

# Upper URA bound (m) of URA index N = 0..14 (IS-GPS-200 20.3.3.3.1.3); above the last, N = 15.
_URA_BOUNDS_M = (2.40, 3.40, 4.85, 6.85, 9.65, 13.65, 24.0, 48.0, 96.0, 192.0, 384.0, 768.0, 1536.0, 3072.0, 6144.0)


def ura_index(ura_m: float) -> int:
    """URA index N (0..15) of a URA in metres: the smallest N whose range holds it (20.3.3.3.1.3);
    15 (no accuracy prediction) above 6144 m or for NaN."""
    if not ura_m <= _URA_BOUNDS_M[-1]:
        return 15
    return next(n for n, bound in enumerate(_URA_BOUNDS_M) if ura_m <= bound)


def _integer(name: str, value: float, scale: float, length: int, signed: bool, wrap: bool = False) -> int:
    """The broadcast integer of a parameter: value / LSB rounded to nearest, as an unsigned ``length``-bit
    field (two's complement when ``signed``). ``wrap`` folds angles modulo a full circle instead of
    refusing them when out of range."""
    if not math.isfinite(value):
        raise ConfigurationError(f"LNAV encoding: {name} = {value} is not a finite number")
    count = round(value / scale)
    low, high = (-(1 << (length - 1)), (1 << (length - 1)) - 1) if signed else (0, (1 << length) - 1)
    if wrap:
        count = (count - low) % (1 << length) + low
    if not low <= count <= high:
        raise ConfigurationError(
            f"LNAV encoding: {name} = {value} is outside the broadcast range "
            f"[{low * scale}, {high * scale}] ({length} bits of {scale})"
        )
    return count & ((1 << length) - 1)


class _Words:
    """Ten 24-bit data words being filled, addressed like IS-GPS-200 Figure 20-1 (word 1..10, bit 1..24)."""

    def __init__(self):
        self.data = [0] * 10

    def put(self, word: int, first: int, length: int, value: int) -> None:
        shift = 24 - first - length + 1
        mask = ((1 << length) - 1) << shift
        self.data[word - 1] = (self.data[word - 1] & ~mask) | ((value << shift) & mask)

    def put_split(self, parts: list[tuple[int, int, int]], value: int) -> None:
        """A field spread over several (word, first bit, length) parts, MSB part first."""
        remaining = sum(length for _w, _f, length in parts)
        for word, first, length in parts:
            remaining -= length
            self.put(word, first, length, (value >> remaining) & ((1 << length) - 1))


def _semicircles(rad: float) -> float:
    return rad / GPS_PI


def tlm_data() -> int:
    """24 data bits of the TLM word: preamble, TLM message 0, integrity flag 0, reserved 0."""
    return LNAV_PREAMBLE << 16


def how_data(tow_count_of_next_subframe: int, subframe_id: int) -> int:
    """24 data bits of the HOW with t bits (23-24) zero; ``solve_t_bits`` sets them."""
    if not 0 <= tow_count_of_next_subframe < SECONDS_PER_WEEK // LNAV_SUBFRAME_S:
        raise ConfigurationError(f"LNAV encoding: TOW count {tow_count_of_next_subframe} is not 0..100799")
    if not 1 <= subframe_id <= 5:
        raise ConfigurationError(f"LNAV encoding: subframe ID {subframe_id} is not 1..5")
    return (tow_count_of_next_subframe << 7) | (0 << 6) | (ANTI_SPOOF_FLAG << 5) | (subframe_id << 2)


def transmission_week(eph: GpsEphemeris, tow_s: float) -> int:
    """The full GPS week of a time of week ``tow_s`` that lies within half a week of the record's toe."""
    if tow_s - eph.toe_s > SECONDS_PER_WEEK / 2:
        return eph.week - 1
    if eph.toe_s - tow_s > SECONDS_PER_WEEK / 2:
        return eph.week + 1
    return eph.week


def _subframe1(w: _Words, eph: GpsEphemeris, week: int) -> None:
    w.put(3, 1, 10, week % LNAV_WEEK_MODULUS)
    w.put(3, 11, 2, L2_CODES)
    w.put(3, 13, 4, ura_index(eph.ura_m))
    if not 0 <= eph.health < 64:
        raise ConfigurationError(f"LNAV encoding: health {eph.health} is not a 6-bit value")
    w.put(3, 17, 6, eph.health)
    if not 0 <= eph.iodc < 1024:
        raise ConfigurationError(f"LNAV encoding: IODC {eph.iodc} is not a 10-bit value")
    w.put_split([(3, 23, 2), (8, 1, 8)], eph.iodc)
    w.put(4, 1, 1, 0)  # L2 P data flag: NAV data on L2 P
    w.put(7, 17, 8, _integer("TGD", eph.tgd_s, 2.0**-31, 8, True))
    w.put(8, 9, 16, _integer("toc", eph.toc_s, 16.0, 16, False))
    w.put(9, 1, 8, _integer("af2", eph.af2_sps2, 2.0**-55, 8, True))
    w.put(9, 9, 16, _integer("af1", eph.af1_sps, 2.0**-43, 16, True))
    w.put(10, 1, 22, _integer("af0", eph.af0_s, 2.0**-31, 22, True))


def _subframe2(w: _Words, eph: GpsEphemeris) -> None:
    if not 0 <= eph.iode < 256:
        raise ConfigurationError(f"LNAV encoding: IODE {eph.iode} is not an 8-bit value")
    w.put(3, 1, 8, eph.iode)
    w.put(3, 9, 16, _integer("Crs", eph.crs_m, 2.0**-5, 16, True))
    w.put(4, 1, 16, _integer("delta n", _semicircles(eph.delta_n_radps), 2.0**-43, 16, True))
    w.put_split([(4, 17, 8), (5, 1, 24)], _integer("M0", _semicircles(eph.m0_rad), 2.0**-31, 32, True, wrap=True))
    w.put(6, 1, 16, _integer("Cuc", eph.cuc_rad, 2.0**-29, 16, True))
    w.put_split([(6, 17, 8), (7, 1, 24)], _integer("e", eph.e, 2.0**-33, 32, False))
    w.put(8, 1, 16, _integer("Cus", eph.cus_rad, 2.0**-29, 16, True))
    w.put_split([(8, 17, 8), (9, 1, 24)], _integer("sqrt A", eph.sqrt_a_sqrtm, 2.0**-19, 32, False))
    w.put(10, 1, 16, _integer("toe", eph.toe_s, 16.0, 16, False))
    w.put(10, 17, 1, 1 if eph.fit_interval_h > 4.0 else 0)
    w.put(10, 18, 5, AODO_NO_NMCT)


def _subframe3(w: _Words, eph: GpsEphemeris) -> None:
    w.put(3, 1, 16, _integer("Cic", eph.cic_rad, 2.0**-29, 16, True))
    w.put_split(
        [(3, 17, 8), (4, 1, 24)], _integer("Omega0", _semicircles(eph.omega0_rad), 2.0**-31, 32, True, wrap=True)
    )
    w.put(5, 1, 16, _integer("Cis", eph.cis_rad, 2.0**-29, 16, True))
    w.put_split([(5, 17, 8), (6, 1, 24)], _integer("i0", _semicircles(eph.i0_rad), 2.0**-31, 32, True))
    w.put(7, 1, 16, _integer("Crc", eph.crc_m, 2.0**-5, 16, True))
    w.put_split([(7, 17, 8), (8, 1, 24)], _integer("omega", _semicircles(eph.omega_rad), 2.0**-31, 32, True, wrap=True))
    w.put(9, 1, 24, _integer("Omega dot", _semicircles(eph.omega_dot_radps), 2.0**-43, 24, True))
    w.put(10, 1, 8, eph.iode)
    w.put(10, 9, 14, _integer("IDOT", _semicircles(eph.idot_radps), 2.0**-43, 14, True))


def _latest_leap_second(gps_week: int, tow_s: float) -> tuple[int, int, int]:
    """(delta t_LS, WN_LSF full week, DN) of the latest leap second at a GPS time: the leap second took
    effect at the end of day DN (1 = Sunday .. 7 = Saturday) of week WN_LSF (20.3.3.5.2.4)."""
    gps_time = datetime_from_gps(gps_week, tow_s)
    leap = leap_seconds_at_gps(gps_time)
    starts = [start for start, value in LEAP_SECONDS_TABLE if value == leap]
    if not starts:  # before the first leap second
        return 0, 0, 1
    last_day = starts[0] - _dt.timedelta(days=1)  # the UTC day that ended with the leap second
    week, tow = gps_from_datetime(last_day + _dt.timedelta(hours=12))
    return leap, week, int(tow // SECONDS_PER_DAY) + 1


def _subframe4_page18(w: _Words, iono: KlobucharCoefficients | None, gps_week: int, tow_s: float) -> None:
    alpha = iono.alpha if iono is not None else (0.0, 0.0, 0.0, 0.0)
    beta = iono.beta if iono is not None else (0.0, 0.0, 0.0, 0.0)
    w.put(3, 1, 2, DATA_ID)
    w.put(3, 3, 6, SUBFRAME4_PAGE_SV_ID[18])
    places = [(3, 9), (3, 17), (4, 1), (4, 9), (4, 17), (5, 1), (5, 9), (5, 17)]
    scales = [2.0**-30, 2.0**-27, 2.0**-24, 2.0**-24, 2.0**11, 2.0**14, 2.0**16, 2.0**16]
    names = ["alpha0", "alpha1", "alpha2", "alpha3", "beta0", "beta1", "beta2", "beta3"]
    for (word, first), scale, name, value in zip(places, scales, names, (*alpha, *beta)):
        w.put(word, first, 8, _integer(f"Klobuchar {name}", value, scale, 8, True))
    delta_t_ls, wn_lsf, dn = _latest_leap_second(gps_week, tow_s)
    w.put(6, 1, 24, 0)  # A1 (s/s)
    w.put_split([(7, 1, 24), (8, 1, 8)], 0)  # A0 (s)
    w.put(8, 9, 8, int(tow_s // 4096) & 0xFF)  # tot, units of 4096 s
    w.put(8, 17, 8, gps_week % 256)  # WNt
    w.put(9, 1, 8, delta_t_ls & 0xFF)  # delta t_LS
    w.put(9, 9, 8, wn_lsf % 256)  # WN_LSF
    w.put(9, 17, 8, dn)  # DN
    w.put(10, 1, 8, delta_t_ls & 0xFF)  # delta t_LSF: no leap second announced
    w.put(10, 9, 14, 0)  # reserved for system use


def _dummy_page(w: _Words, sv_id: int) -> None:
    for word in range(3, 11):
        w.data[word - 1] = ALTERNATING
    w.put(3, 1, 2, DATA_ID)
    w.put(3, 3, 6, sv_id)


def page_number(tow_s: float) -> int:
    """Page (1..25) of subframes 4 and 5 sent in the frame that holds time of week ``tow_s``."""
    return int((tow_s % SECONDS_PER_WEEK) // (5 * LNAV_SUBFRAME_S)) % 25 + 1


def build_data_words(
    subframe_id: int,
    tow_of_next_subframe_s: float,
    eph: GpsEphemeris,
    iono: KlobucharCoefficients | None = None,
    page: int | None = None,
    week: int | None = None,
) -> list[int]:
    """The ten 24-bit data words of a subframe before parity (t bits of words 2 and 10 still zero).

    ``tow_of_next_subframe_s`` is the time of week of the start of the next subframe (the HOW value, a
    multiple of 6 s); ``page`` (subframes 4 and 5) defaults to the page of the 25-page cycle at that
    time; ``week`` is the full GPS week of transmission (default: the week, within half a week of toe,
    of the subframe's start)."""
    tow_count = round(tow_of_next_subframe_s / LNAV_SUBFRAME_S)
    if abs(tow_count * LNAV_SUBFRAME_S - tow_of_next_subframe_s) > 1e-6:
        raise ConfigurationError(f"LNAV encoding: HOW time {tow_of_next_subframe_s} s is not a multiple of 6 s")
    tow_count %= SECONDS_PER_WEEK // LNAV_SUBFRAME_S
    start_tow_s = (tow_count * LNAV_SUBFRAME_S - LNAV_SUBFRAME_S) % SECONDS_PER_WEEK
    if week is None:
        week = transmission_week(eph, start_tow_s)
    w = _Words()
    w.data[0] = tlm_data()
    w.data[1] = how_data(tow_count, subframe_id)
    if subframe_id == 1:
        _subframe1(w, eph, week)
    elif subframe_id == 2:
        _subframe2(w, eph)
    elif subframe_id == 3:
        _subframe3(w, eph)
    else:
        page = page_number(start_tow_s) if page is None else page
        if not 1 <= page <= 25:
            raise ConfigurationError(f"LNAV encoding: page {page} is not 1..25")
        if subframe_id == 4 and page == 18:
            _subframe4_page18(w, iono, week, start_tow_s)
        else:
            sv_id = (SUBFRAME4_PAGE_SV_ID if subframe_id == 4 else SUBFRAME5_PAGE_SV_ID)[page]
            _dummy_page(w, 0 if sv_id is None else sv_id)
    return [value & DATA_MASK for value in w.data]


def encode_subframe(
    subframe_id: int,
    tow_of_next_subframe_s: float,
    eph: GpsEphemeris,
    iono: KlobucharCoefficients | None = None,
    page: int | None = None,
    *,
    week: int | None = None,
    d29_star: int = 0,
    d30_star: int = 0,
) -> list[int]:
    """Ten 30-bit words of a subframe as transmitted (parity applied, data complemented where the
    previous word ended in D30 = 1, t bits of the HOW and word 10 solved so both end in D29 = D30 = 0).

    ``d29_star``/``d30_star`` are the last two bits of the previous subframe: 0 for any subframe built
    here, as word 10 always ends in 00. See ``build_data_words`` for the other arguments."""
    data = build_data_words(subframe_id, tow_of_next_subframe_s, eph, iono, page, week)
    return encode_words(data, d29_star, d30_star)


def words_to_bits(words30: list[int]) -> np.ndarray:
    """The bits (0/1, uint8) of 30-bit words, MSB (IS-GPS-200 bit 1) of the first word first."""
    shifts = np.arange(29, -1, -1)
    return ((np.asarray(words30, dtype=np.int64)[:, None] >> shifts) & 1).astype(np.uint8).ravel()


def navigation_bits(
    eph: GpsEphemeris, iono: KlobucharCoefficients | None, start_gps_week: int, start_tow_s: float, duration_s: float
) -> tuple[np.ndarray, int]:
    """The LNAV data bits that a satellite sends over [start, start + duration], rounded out to whole
    subframes, as BPSK symbols: +1 for logic 0 and -1 for logic 1 (int8; the mapping of the C/A code
    chips in crates/core/src/codes.rs), so a sample's signal is code chip x data symbol.

    Returns ``(bits, first_bit_index)``: ``bits[k]`` is data bit ``first_bit_index + k``, and data bit i
    begins at GPS time i * 0.02 s since the GPS epoch (i = floor(gps_seconds / 0.02)), i.e. at week
    ``i // 30240000``, second of week ``(i % 30240000) * 0.02``. The first bit starts a subframe (a
    multiple of 6 s); the parity chain runs across all words and subframes, starting from
    D29* = D30* = 0."""
    if not duration_s >= 0:
        raise ConfigurationError(f"navigation bits: the duration must be >= 0 s, got {duration_s}")
    start_s = start_gps_week * SECONDS_PER_WEEK + start_tow_s
    first = math.floor(start_s / LNAV_SUBFRAME_S)
    last = math.floor((start_s + duration_s) / LNAV_SUBFRAME_S)
    words: list[int] = []
    d29_star = d30_star = 0
    for index in range(first, last + 1):
        week, tow_s = divmod(index * LNAV_SUBFRAME_S, SECONDS_PER_WEEK)
        subframe_id = (tow_s // LNAV_SUBFRAME_S) % 5 + 1
        next_tow_s = (tow_s + LNAV_SUBFRAME_S) % SECONDS_PER_WEEK
        sub = encode_subframe(subframe_id, next_tow_s, eph, iono, week=week, d29_star=d29_star, d30_star=d30_star)
        d29_star, d30_star = (sub[-1] >> 1) & 1, sub[-1] & 1
        words.extend(sub)
    logic = words_to_bits(words)
    return (1 - 2 * logic.astype(np.int8)).astype(np.int8), first * LNAV_SUBFRAME_S * LNAV_BIT_RATE_BPS
