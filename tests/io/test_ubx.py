"""UBX reader: RXM-RAWX observations and RXM-SFRBX LNAV subframes, on synthetic UBX streams built with
pyubx2. The LNAV encoder below is written from IS-GPS-200 Figure 20-1 and Tables 20-I / 20-III
independently of the decoder (bit offsets counted over the 300-bit subframe, parity bits included)."""

from pathlib import Path

import numpy as np
import pytest

from conftest import shared_file
from indoorgnss.errors import InputFileError
from indoorgnss.gnss.constants import GPS_PI
from indoorgnss.io.rinex_nav import read_rinex_nav
from indoorgnss.io.ubx import is_ubx_file, read_ubx

pyubx2 = pytest.importorskip("pyubx2")
FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
SC = GPS_PI  # semicircles to radians

# (name, subframe, [(first bit in the 300-bit subframe, length), ...] MSB part first, scale, signed, unit)
LAYOUT = [
    ("week10", 1, [(61, 10)], 1, False, 1),
    ("health", 1, [(77, 6)], 1, False, 1),
    ("iodc", 1, [(83, 2), (211, 8)], 1, False, 1),
    ("tgd_s", 1, [(197, 8)], 2**-31, True, 1),
    ("toc_s", 1, [(219, 16)], 16, False, 1),
    ("af2_sps2", 1, [(241, 8)], 2**-55, True, 1),
    ("af1_sps", 1, [(249, 16)], 2**-43, True, 1),
    ("af0_s", 1, [(271, 22)], 2**-31, True, 1),
    ("iode", 2, [(61, 8)], 1, False, 1),
    ("crs_m", 2, [(69, 16)], 2**-5, True, 1),
    ("delta_n_radps", 2, [(91, 16)], 2**-43, True, SC),
    ("m0_rad", 2, [(107, 8), (121, 24)], 2**-31, True, SC),
    ("cuc_rad", 2, [(151, 16)], 2**-29, True, 1),
    ("e", 2, [(167, 8), (181, 24)], 2**-33, False, 1),
    ("cus_rad", 2, [(211, 16)], 2**-29, True, 1),
    ("sqrt_a_sqrtm", 2, [(227, 8), (241, 24)], 2**-19, False, 1),
    ("toe_s", 2, [(271, 16)], 16, False, 1),
    ("cic_rad", 3, [(61, 16)], 2**-29, True, 1),
    ("omega0_rad", 3, [(77, 8), (91, 24)], 2**-31, True, SC),
    ("cis_rad", 3, [(121, 16)], 2**-29, True, 1),
    ("i0_rad", 3, [(137, 8), (151, 24)], 2**-31, True, SC),
    ("crc_m", 3, [(181, 16)], 2**-5, True, 1),
    ("omega_rad", 3, [(197, 8), (211, 24)], 2**-31, True, SC),
    ("omega_dot_radps", 3, [(241, 24)], 2**-43, True, SC),
    ("iode3", 3, [(271, 8)], 1, False, 1),
    ("idot_radps", 3, [(279, 14)], 2**-43, True, SC),
]


def _integer(value, scale, unit):
    return round(value / unit / scale)


def _subframes(eph, tow_first_s):
    """The three subframes of an ephemeris as lists of ten 30-bit words (parity bits left zero)."""
    values = {f.name: getattr(eph, f.name) for f in eph.__dataclass_fields__.values()}
    values.update(week10=eph.week % 1024, iode3=eph.iode)
    frames = {sid: [0] * 300 for sid in (1, 2, 3)}
    for name, sid, parts, scale, _signed, unit in LAYOUT:
        integer = _integer(values[name], scale, unit)
        total = sum(length for _, length in parts)
        integer &= (1 << total) - 1
        bits = [(integer >> (total - 1 - k)) & 1 for k in range(total)]
        for first, length in parts:
            frames[sid][first - 1 : first - 1 + length], bits = bits[:length], bits[length:]
    words = {}
    for sid, bits in frames.items():
        bits[0:8] = [1, 0, 0, 0, 1, 0, 1, 1]  # preamble
        tow_count = int((tow_first_s + 6 * sid) // 6)  # HOW: TOW of the next subframe
        bits[30:47] = [(tow_count >> (16 - k)) & 1 for k in range(17)]
        bits[49:52] = [(sid >> (2 - k)) & 1 for k in range(3)]
        words[sid] = [int("".join(map(str, bits[30 * w : 30 * w + 30])), 2) for w in range(10)]
    return words


def _ubx_bytes(eph, tow):
    from pyubx2 import GET, UBXMessage

    out = b""
    measurement = dict(
        prMes_01=2.1e7,
        cpMes_01=1.1e8,
        doMes_01=-1234.5,
        gnssId_01=0,
        svId_01=eph.prn,
        sigId_01=0,
        freqId_01=0,
        locktime_01=5000,
        cno_01=41,
        prValid_01=1,
        cpValid_01=1,
        halfCyc_01=1,
        prMes_02=2.3e7,
        cpMes_02=0.0,
        doMes_02=99.0,
        gnssId_02=6,
        svId_02=3,
        sigId_02=0,
        freqId_02=7,
        locktime_02=0,
        cno_02=30,
        prValid_02=1,
        cpValid_02=0,
    )
    for k in range(3):
        out += UBXMessage(
            "RXM", "RXM-RAWX", GET, rcvTow=tow + k, week=eph.week, leapS=18, numMeas=2, version=1, **measurement
        ).serialize()
    for _sid, words in _subframes(eph, eph.toe_s - 18.0).items():
        dwrd = {f"dwrd_{w + 1:02d}": word << 0 for w, word in enumerate(words)}  # 30 bits in bits 29..0
        out += UBXMessage(
            "RXM", "RXM-SFRBX", GET, gnssId=0, svId=eph.prn, freqId=0, numWords=10, chn=1, version=2, **dwrd
        ).serialize()
    return out


def _reference_ephemeris():
    """A synthetic ephemeris rounded to the LNAV resolution (what a satellite could broadcast)."""
    eph = read_rinex_nav(FIXTURES / "synthetic_gps.19n").ephemerides[6]
    import dataclasses

    rounded = {}
    for name, _sid, _parts, scale, _signed, unit in LAYOUT:
        if hasattr(eph, name):
            rounded[name] = _integer(getattr(eph, name), scale, unit) * scale * unit
    rounded["iodc"] = eph.iode  # IODC 8 LSBs must equal IODE
    return dataclasses.replace(eph, **rounded)


def test_rawx_and_sfrbx(tmp_path):
    eph = _reference_ephemeris()
    path = tmp_path / "synthetic.ubx"
    path.write_bytes(_ubx_bytes(eph, eph.toe_s - 20.0))
    assert is_ubx_file(path) and not is_ubx_file(FIXTURES / "tiny_v304.19o")
    table, navigation = read_ubx(path)
    assert list(table.prn) == [eph.prn] * 3  # the GLONASS measurement is skipped
    np.testing.assert_allclose(table.tow_s, eph.toe_s - 20.0 + np.arange(3))
    row = table.iloc[0]
    assert (row.pseudorange_m, row.carrier_cycles, row.doppler_hz, row.cn0_dbhz, row.lock) == (
        2.1e7,
        1.1e8,
        -1234.5,
        41.0,
        True,
    )
    assert len(navigation.ephemerides) == 1
    decoded = navigation.ephemerides[0]
    for name in (
        "m0_rad",
        "e",
        "sqrt_a_sqrtm",
        "omega0_rad",
        "i0_rad",
        "omega_rad",
        "omega_dot_radps",
        "idot_radps",
        "delta_n_radps",
        "crs_m",
        "crc_m",
        "cus_rad",
        "cuc_rad",
        "cis_rad",
        "cic_rad",
        "af0_s",
        "af1_sps",
        "af2_sps2",
        "tgd_s",
        "toe_s",
        "toc_s",
    ):
        assert getattr(decoded, name) == pytest.approx(getattr(eph, name), rel=1e-12, abs=1e-25), name
    assert (decoded.week, decoded.toc_week, decoded.iode, decoded.iodc, decoded.health) == (
        eph.week,
        eph.toc_week,
        eph.iode,
        eph.iodc,
        0,
    )


def test_not_ubx(tmp_path):
    path = tmp_path / "noise.ubx"
    path.write_bytes(b"\xb5\x62" + bytes(range(200)))
    with pytest.raises(InputFileError):
        read_ubx(path)


@pytest.mark.real
def test_scale_factors_make_broadcast_values_integers(shared_data):
    """Independent check of Table 20-I/20-III scale factors: real broadcast values are integers in them."""
    nav = read_rinex_nav(shared_file(shared_data, "nav/brdc0010.22n"))
    for eph in nav.ephemerides[:40]:
        for name, _sid, _parts, scale, _signed, unit in LAYOUT:
            if name in ("week10", "iode3", "health", "iodc", "iode") or not hasattr(eph, name):
                continue
            ratio = getattr(eph, name) / unit / scale
            assert abs(ratio - round(ratio)) < 1e-10 * abs(ratio) + 1e-3, (eph.prn, name, ratio)  # 12 printed digits
