"""RINEX 3.05 navigation output reads back to the same ephemerides (with this project's reader and,
independently, with georinex)."""

from __future__ import annotations

from pathlib import Path

import pytest

from indoorgnss.io.rinex_nav import read_rinex_nav, write_rinex_nav

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "synthetic_gps.19n"
FIELDS = (
    "week",
    "toe_s",
    "toc_week",
    "toc_s",
    "af0_s",
    "af1_sps",
    "af2_sps2",
    "iode",
    "iodc",
    "crs_m",
    "crc_m",
    "cus_rad",
    "cuc_rad",
    "cis_rad",
    "cic_rad",
    "delta_n_radps",
    "m0_rad",
    "e",
    "sqrt_a_sqrtm",
    "omega0_rad",
    "i0_rad",
    "omega_rad",
    "omega_dot_radps",
    "idot_radps",
    "tgd_s",
    "health",
    "ura_m",
    "fit_interval_h",
)


def test_round_trip(tmp_path):
    original = read_rinex_nav(FIXTURE)
    path = tmp_path / "out.rnx"
    write_rinex_nav(original.ephemerides, path, original.ionosphere)
    again = read_rinex_nav(path)
    assert len(again.ephemerides) == len(original.ephemerides)
    by_prn = {e.prn: e for e in again.ephemerides}
    for e in original.ephemerides:
        for name in FIELDS:
            # 12 decimals of mantissa: relative 1e-12.
            assert getattr(by_prn[e.prn], name) == pytest.approx(getattr(e, name), rel=1e-11, abs=1e-20), name
    assert again.ionosphere.alpha == pytest.approx(original.ionosphere.alpha, rel=1e-4)
    assert again.ionosphere.beta == pytest.approx(original.ionosphere.beta, rel=1e-4)


def test_georinex_reads_it(tmp_path):
    georinex = pytest.importorskip("georinex")
    original = read_rinex_nav(FIXTURE)
    path = tmp_path / "out.rnx"
    write_rinex_nav(original.ephemerides, path, original.ionosphere)
    data = georinex.load(path)
    assert sorted(int(sv[1:]) for sv in data.sv.values) == sorted(e.prn for e in original.ephemerides)
    e = original.ephemerides[0]
    row = data.sel(sv=f"G{e.prn:02d}").dropna(dim="time", how="all")
    assert float(row["sqrtA"].values[0]) == pytest.approx(e.sqrt_a_sqrtm, rel=1e-12)
    assert float(row["Eccentricity"].values[0]) == pytest.approx(e.e, rel=1e-11)
