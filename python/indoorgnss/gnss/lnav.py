"""Decode GPS LNAV subframes 1-3 (clock and ephemeris) and subframe 4 page 18 (Klobuchar) into records.

Input is a subframe as ten 24-bit data words (the 30-bit words of IS-GPS-200 Figure 20-1 without their
six parity bits, already corrected for the D30* polarity), word 1 (TLM) first. Bit numbers below are
those of IS-GPS-200 Figure 20-1, counted 1..24 within a word. Scale factors are Tables 20-I and 20-III;
semicircles are converted to radians with the GPS value of pi.

Parity (IS-GPS-200 20.3.5, ``indoorgnss.gnss.lnav_parity``): ``check_subframe_parity`` checks the ten
30-bit words of a subframe, either as transmitted (data complemented after a word ending in D30 = 1) or,
with ``corrected=True``, with the data bits already restored as u-blox RXM-SFRBX reports them (parity
bits as transmitted). ``subframe_data_words`` turns such words into the 24-bit data words decoded here
and refuses (``LnavParityError``) a subframe with a failing word; ``LnavAssembler.add_words30`` is the
assembler's entry for 30-bit words, which drops and counts subframes that fail parity.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from indoorgnss.gnss.constants import GPS_PI, HALF_WEEK_S, LNAV_PREAMBLE, LNAV_SUBFRAME_S
from indoorgnss.gnss.ephemeris import GpsEphemeris, KlobucharCoefficients
from indoorgnss.gnss.lnav_parity import DATA_MASK, LnavParityError, decode_words, parity_bits
from indoorgnss.gnss.time import resolve_week_rollover


def _bits(words: list[int], word: int, first: int, length: int) -> int:
    """Unsigned value of ``length`` bits starting at bit ``first`` (1-based) of data word ``word`` (1-based)."""
    return (words[word - 1] >> (24 - first - length + 1)) & ((1 << length) - 1)


def _joined(words: list[int], parts: list[tuple[int, int, int]]) -> tuple[int, int]:
    """Concatenation (MSB part first) of several bit fields, and its total length."""
    value, total = 0, 0
    for word, first, length in parts:
        value = (value << length) | _bits(words, word, first, length)
        total += length
    return value, total


def _signed(value: int, length: int) -> int:
    """Two's complement interpretation of an unsigned ``length``-bit value."""
    return value - (1 << length) if value & (1 << (length - 1)) else value


def _field(words: list[int], parts: list[tuple[int, int, int]], scale: float, signed: bool) -> float:
    """A scaled parameter from its bit fields (IS-GPS-200 Tables 20-I, 20-III)."""
    value, length = _joined(words, parts)
    return (_signed(value, length) if signed else value) * scale


def subframe_id(words: list[int]) -> int:
    """Subframe ID (bits 20-22 of the HOW, word 2)."""
    return _bits(words, 2, 20, 3)


def how_tow_s(words: list[int]) -> float:
    """GPS time of week (s) of the start of the next subframe: the HOW's 17-bit TOW count times 6."""
    return float(_bits(words, 2, 1, 17) * LNAV_SUBFRAME_S)


def ura_metres(index: int) -> float:
    """Nominal URA (m) of a URA index (IS-GPS-200 20.3.3.3.1.3)."""
    if index <= 6:
        return {1: 2.8, 3: 5.7, 5: 11.3}.get(index, 2.0 ** (1 + index / 2))
    return 2.0 ** (index - 2) if index < 15 else 6144.0


def decode_subframe1(words: list[int]) -> dict:
    """Subframe 1 parameters (IS-GPS-200 20.3.3.3, Table 20-I) in SI units; week modulo 1024."""
    return {
        "week_mod_1024": _bits(words, 3, 1, 10),
        "ura_index": _bits(words, 3, 13, 4),
        "health": _bits(words, 3, 17, 6),
        "iodc": _joined(words, [(3, 23, 2), (8, 1, 8)])[0],
        "tgd_s": _field(words, [(7, 17, 8)], 2.0**-31, True),
        "toc_s": _field(words, [(8, 9, 16)], 16.0, False),
        "af2_sps2": _field(words, [(9, 1, 8)], 2.0**-55, True),
        "af1_sps": _field(words, [(9, 9, 16)], 2.0**-43, True),
        "af0_s": _field(words, [(10, 1, 22)], 2.0**-31, True),
    }


def decode_subframe2(words: list[int]) -> dict:
    """Subframe 2 parameters (IS-GPS-200 20.3.3.4, Table 20-III) in SI units."""
    return {
        "iode": _bits(words, 3, 1, 8),
        "crs_m": _field(words, [(3, 9, 16)], 2.0**-5, True),
        "delta_n_radps": _field(words, [(4, 1, 16)], 2.0**-43 * GPS_PI, True),
        "m0_rad": _field(words, [(4, 17, 8), (5, 1, 24)], 2.0**-31 * GPS_PI, True),
        "cuc_rad": _field(words, [(6, 1, 16)], 2.0**-29, True),
        "e": _field(words, [(6, 17, 8), (7, 1, 24)], 2.0**-33, False),
        "cus_rad": _field(words, [(8, 1, 16)], 2.0**-29, True),
        "sqrt_a_sqrtm": _field(words, [(8, 17, 8), (9, 1, 24)], 2.0**-19, False),
        "toe_s": _field(words, [(10, 1, 16)], 16.0, False),
        "fit_flag": _bits(words, 10, 17, 1),
    }


def decode_subframe3(words: list[int]) -> dict:
    """Subframe 3 parameters (IS-GPS-200 20.3.3.4, Table 20-III) in SI units."""
    return {
        "cic_rad": _field(words, [(3, 1, 16)], 2.0**-29, True),
        "omega0_rad": _field(words, [(3, 17, 8), (4, 1, 24)], 2.0**-31 * GPS_PI, True),
        "cis_rad": _field(words, [(5, 1, 16)], 2.0**-29, True),
        "i0_rad": _field(words, [(5, 17, 8), (6, 1, 24)], 2.0**-31 * GPS_PI, True),
        "crc_m": _field(words, [(7, 1, 16)], 2.0**-5, True),
        "omega_rad": _field(words, [(7, 17, 8), (8, 1, 24)], 2.0**-31 * GPS_PI, True),
        "omega_dot_radps": _field(words, [(9, 1, 24)], 2.0**-43 * GPS_PI, True),
        "iode": _bits(words, 10, 1, 8),
        "idot_radps": _field(words, [(10, 9, 14)], 2.0**-43 * GPS_PI, True),
    }


def decode_ionosphere(words: list[int]) -> KlobucharCoefficients | None:
    """Klobuchar alpha and beta of subframe 4 page 18 (SV ID 56; IS-GPS-200 20.3.3.5.1.7), else None.

    Kept in the broadcast units (s/semicircle^n), as IS-GPS-200 20.3.3.5.2.5 uses them."""
    if subframe_id(words) != 4 or _bits(words, 3, 3, 6) != 56:
        return None
    alpha = (
        _field(words, [(3, 9, 8)], 2.0**-30, True),
        _field(words, [(3, 17, 8)], 2.0**-27, True),
        _field(words, [(4, 1, 8)], 2.0**-24, True),
        _field(words, [(4, 9, 8)], 2.0**-24, True),
    )
    beta = (
        _field(words, [(4, 17, 8)], 2.0**11, True),
        _field(words, [(5, 1, 8)], 2.0**14, True),
        _field(words, [(5, 9, 8)], 2.0**16, True),
        _field(words, [(5, 17, 8)], 2.0**16, True),
    )
    return KlobucharCoefficients(alpha, beta)


def check_subframe_parity(
    words: list[int], d29_star: int = 0, d30_star: int = 0, corrected: bool = False
) -> list[bool]:
    """The parity check (IS-GPS-200 Table 20-XIV, Figure 20-5) of each 30-bit word of a subframe (bit 29
    of the int = IS-GPS-200 bit 1), D29*/D30* of word 1 given (0 at a subframe start, as word 10 of the
    previous subframe ends in 00), those of later words taken from the word before.

    ``corrected=False``: words as transmitted (D1..D24 complemented when D30* = 1). ``corrected=True``:
    the data bits have already been restored to d1..d24 (u-blox RXM-SFRBX), only D25..D30 are raw."""
    result = []
    for word in words:
        data24 = (word >> 6) & DATA_MASK
        if not corrected and d30_star & 1:
            data24 ^= DATA_MASK
        result.append(parity_bits(data24, d29_star, d30_star) == word & 0x3F)
        d29_star, d30_star = (word >> 1) & 1, word & 1
    return result


def subframe_data_words(
    words: list[int], d29_star: int = 0, d30_star: int = 0, corrected: bool = False, check: bool = True
) -> list[int]:
    """The ten 24-bit data words (the decoders' input) of ten 30-bit words (see
    ``check_subframe_parity``); with ``check`` a ``LnavParityError`` names the words that fail parity."""
    if len(words) != 10:
        raise ValueError(f"an LNAV subframe has 10 words, got {len(words)}")
    if check:
        passed = check_subframe_parity(words, d29_star, d30_star, corrected)
        if not all(passed):
            failed = [k + 1 for k, ok in enumerate(passed) if not ok]
            raise LnavParityError(f"LNAV subframe: parity check failed in word(s) {failed}")
    if corrected:
        return [(word >> 6) & DATA_MASK for word in words]
    return decode_words(words, d29_star, d30_star)


def _full_week(reference_week: int, reference_tow_s: float, tow_s: float) -> int:
    """Week of a time of week that lies within half a week of a reference time."""
    if tow_s - reference_tow_s > HALF_WEEK_S:
        return reference_week - 1
    if reference_tow_s - tow_s > HALF_WEEK_S:
        return reference_week + 1
    return reference_week


@dataclass
class LnavAssembler:
    """Collects subframes 1-3 per satellite and emits an ephemeris when a consistent set is complete
    (IODE of subframes 2 and 3 equal to the 8 LSBs of the IODC; IS-GPS-200 20.3.4.4)."""

    pending: dict[int, dict[int, tuple[dict, float]]] = field(default_factory=dict)
    ionosphere: KlobucharCoefficients | None = None
    parity_failures: int = 0  # subframes refused by add_words30

    def add_words30(
        self,
        prn: int,
        words: list[int],
        receiver_week: int,
        d29_star: int = 0,
        d30_star: int = 0,
        corrected: bool = False,
    ) -> GpsEphemeris | None:
        """Like ``add`` for ten 30-bit words with parity (see ``check_subframe_parity``); a subframe with
        any word failing parity is refused (counted in ``parity_failures``, None returned)."""
        try:
            data = subframe_data_words(words, d29_star, d30_star, corrected)
        except LnavParityError:
            self.parity_failures += 1
            return None
        return self.add(prn, data, receiver_week)

    def add(self, prn: int, words: list[int], receiver_week: int) -> GpsEphemeris | None:
        """Feed one subframe of a satellite; return a new ephemeris when one completes, else None."""
        if _bits(words, 1, 1, 8) != LNAV_PREAMBLE:
            return None
        sid = subframe_id(words)
        if sid == 4:
            self.ionosphere = decode_ionosphere(words) or self.ionosphere
            return None
        decoders = {1: decode_subframe1, 2: decode_subframe2, 3: decode_subframe3}
        if sid not in decoders:
            return None
        slot = self.pending.setdefault(prn, {})
        slot[sid] = (decoders[sid](words), how_tow_s(words) - LNAV_SUBFRAME_S)
        if len(slot) < 3:
            return None
        (sf1, tow1), (sf2, _), (sf3, _) = slot[1], slot[2], slot[3]
        if not (sf2["iode"] == sf3["iode"] == sf1["iodc"] & 0xFF):
            return None
        del self.pending[prn]
        tx_week = resolve_week_rollover(sf1["week_mod_1024"], receiver_week)
        return GpsEphemeris(
            prn=prn,
            week=_full_week(tx_week, tow1, sf2["toe_s"]),
            toe_s=sf2["toe_s"],
            toc_week=_full_week(tx_week, tow1, sf1["toc_s"]),
            toc_s=sf1["toc_s"],
            af0_s=sf1["af0_s"],
            af1_sps=sf1["af1_sps"],
            af2_sps2=sf1["af2_sps2"],
            iode=sf2["iode"],
            iodc=sf1["iodc"],
            crs_m=sf2["crs_m"],
            crc_m=sf3["crc_m"],
            cus_rad=sf2["cus_rad"],
            cuc_rad=sf2["cuc_rad"],
            cis_rad=sf3["cis_rad"],
            cic_rad=sf3["cic_rad"],
            delta_n_radps=sf2["delta_n_radps"],
            m0_rad=sf2["m0_rad"],
            e=sf2["e"],
            sqrt_a_sqrtm=sf2["sqrt_a_sqrtm"],
            omega0_rad=sf3["omega0_rad"],
            i0_rad=sf3["i0_rad"],
            omega_rad=sf3["omega_rad"],
            omega_dot_radps=sf3["omega_dot_radps"],
            idot_radps=sf3["idot_radps"],
            tgd_s=sf1["tgd_s"],
            health=sf1["health"],
            ura_m=ura_metres(sf1["ura_index"]),
            fit_interval_h=4.0 if sf2["fit_flag"] == 0 else 6.0,
            transmit_tow_s=tow1,
        )
