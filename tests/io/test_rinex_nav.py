"""RINEX 2.11 / 3.0x navigation reader."""

from pathlib import Path

import numpy as np
import pytest

from conftest import shared_file
from indoorgnss.errors import InputFileError
from indoorgnss.io.rinex_nav import read_rinex_nav

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"


def test_rinex2_fixture():
    nav = read_rinex_nav(FIXTURES / "synthetic_gps.19n")
    assert len(nav.ephemerides) == 24 and nav.skipped == {}
    assert nav.leap_seconds == 18
    assert nav.ionosphere.alpha == (0.1118e-07, 0.7451e-08, -0.5960e-07, -0.5960e-07)
    assert nav.ionosphere.beta[0] == 90110.0
    first = nav.ephemerides[0]
    assert (first.prn, first.week, first.toe_s, first.toc_week, first.toc_s) == (1, 2051, 50400.0, 2051, 50400.0)
    assert first.af0_s == pytest.approx(-1.21e-4) and first.sqrt_a_sqrtm == pytest.approx(5153.65)
    assert first.iode == 41 and first.healthy and first.fit_interval_h == 4.0


def test_rinex210_header_reads_the_same(tmp_path):
    text = (FIXTURES / "synthetic_gps.19n").read_text().replace("     2.11", "     2.10", 1)
    (tmp_path / "v210.19n").write_text(text)
    assert (
        read_rinex_nav(tmp_path / "v210.19n").ephemerides == read_rinex_nav(FIXTURES / "synthetic_gps.19n").ephemerides
    )


def test_rinex3_mixed_skips_other_systems_and_short_last_line():
    nav = read_rinex_nav(FIXTURES / "synthetic_mixed.rnx")
    assert [e.prn for e in nav.ephemerides] == [3, 7, 19]
    assert nav.skipped == {"R": 1, "E": 1}
    assert nav.ionosphere.alpha[0] == pytest.approx(1.118e-8) and nav.ionosphere.beta[3] == pytest.approx(-65540.0)
    reference = {e.prn: e for e in read_rinex_nav(FIXTURES / "synthetic_gps.19n").ephemerides}
    for eph in nav.ephemerides:
        assert eph == reference[eph.prn]


def test_errors_name_file_and_line(tmp_path):
    bad = tmp_path / "bad.nav"
    text = (FIXTURES / "synthetic_gps.19n").read_text().splitlines()
    text[8] = text[8][:22] + "   not-a-number    " + text[8][41:]
    bad.write_text("\n".join(text))
    with pytest.raises(InputFileError, match=r"bad.nav: line 9: expected a number"):
        read_rinex_nav(bad)
    obs = FIXTURES / "tiny_v304.19o"
    with pytest.raises(InputFileError, match="expected a navigation file"):
        read_rinex_nav(obs)
    with pytest.raises(InputFileError, match="cannot read"):
        read_rinex_nav(tmp_path / "missing.nav")


def test_against_georinex():
    georinex = pytest.importorskip("georinex")
    data = georinex.load(str(FIXTURES / "synthetic_gps.19n"))
    nav = {e.prn: e for e in read_rinex_nav(FIXTURES / "synthetic_gps.19n").ephemerides}
    for sv in data.sv.values:
        record = data.sel(sv=sv).dropna(dim="time", how="all")
        eph = nav[int(sv[1:])]
        assert float(record["M0"].values[0]) == eph.m0_rad
        assert float(record["Toe"].values[0]) == eph.toe_s
        assert float(record["SVclockBias"].values[0]) == eph.af0_s


@pytest.mark.real
@pytest.mark.parametrize(
    "relative, count", [("nav/brdc0010.22n", 422), ("obs/urbannav-tst-20190428/hksc1180.19n", 203)]
)
def test_real_files(shared_data, relative, count):
    nav = read_rinex_nav(shared_file(shared_data, relative))
    assert len(nav.ephemerides) == count
    assert nav.ionosphere is not None and nav.leap_seconds == 18
    assert all(0 < e.e < 0.03 and 5150 < e.sqrt_a_sqrtm < 5160 for e in nav.ephemerides)
    assert np.all(np.diff([e.prn for e in nav.ephemerides]) >= -32)
