"""RINEX observation reader (2.11, 3.0x) and 3.05 writer, checked against georinex."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from conftest import shared_file
from indoorgnss.errors import InputFileError
from indoorgnss.io.observations import OBSERVATION_COLUMNS, observation_table
from indoorgnss.io.rinex_obs import read_rinex_obs, read_rinex_obs_with_header, write_rinex_obs

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"


@pytest.mark.parametrize("name, skipped", [("tiny_v211.19o", {"R": 2}), ("tiny_v304.19o", {"E": 2})])
def test_fixture_values(name, skipped):
    table, header = read_rinex_obs_with_header(FIXTURES / name)
    assert tuple(table.columns[:8]) == OBSERVATION_COLUMNS
    assert header.skipped_systems == skipped
    np.testing.assert_allclose(header.approx_position_m, [-2419215.8865, 5385498.5603, 2405403.6314])
    assert list(table.prn) == [5, 12, 30, 5, 12]  # the event epoch and its comment are skipped
    assert list(table.tow_s) == [45874.0] * 3 + [45875.0] * 2 and set(table.gps_week) == {2051}
    first = table.iloc[0]
    assert (first.pseudorange_m, first.carrier_cycles, first.doppler_hz, first.cn0_dbhz) == (
        21000000.123,
        110355000.456,
        -1234.567,
        45.0,
    )
    assert list(table.lock) == [True, False, False, True, True]  # no phase / LLI bit 0 set
    assert np.isnan(table.carrier_cycles[1])


def _simulated_table():
    rng = np.random.default_rng(2)
    rows = []
    for epoch in range(3):
        for prn in (2, 5, 13, 29):
            rows.append(
                {
                    "gps_week": 2051,
                    "tow_s": 45874.0 + epoch + 0.25,
                    "prn": prn,
                    "pseudorange_m": round(2.1e7 + rng.uniform(0, 4e6), 3),
                    "doppler_hz": round(rng.uniform(-4e3, 4e3), 3),
                    "carrier_cycles": round(1.1e8 + rng.uniform(0, 2e7), 3) if prn != 13 else np.nan,
                    "cn0_dbhz": round(rng.uniform(20, 50), 3),
                    "lock": prn != 13 and not (prn == 29 and epoch == 1),
                }
            )
    return observation_table(pd.DataFrame(rows))


def test_write_then_read_back_identically(tmp_path):
    table = _simulated_table()
    path = tmp_path / "out.rnx"
    write_rinex_obs(table, path, approx_position_m=[1.0, 2.0, 3.0])
    back = read_rinex_obs(path)
    pd.testing.assert_frame_equal(back, table)
    assert [p.name for p in tmp_path.iterdir()] == ["out.rnx"]  # no temporary file left behind


def test_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    """The writer goes through io.atomic.atomic_output: a failure at the rename keeps the previous file."""
    path = tmp_path / "out.rnx"
    path.write_text("previous")

    def fail(*args):
        raise OSError("disk full")

    monkeypatch.setattr("indoorgnss.io.atomic.os.replace", fail)
    with pytest.raises(OSError, match="disk full"):
        write_rinex_obs(_simulated_table(), path)
    assert path.read_text() == "previous" and [p.name for p in tmp_path.iterdir()] == ["out.rnx"]


def test_georinex_reads_what_we_write(tmp_path):
    georinex = pytest.importorskip("georinex")
    table = _simulated_table()
    path = tmp_path / "out.rnx"
    write_rinex_obs(table, path)
    data = georinex.load(str(path), use="G")
    frame = data.to_dataframe().reset_index().dropna(subset=["C1C"])
    assert len(frame) == len(table)
    frame = frame.sort_values(["time", "sv"]).reset_index(drop=True)
    np.testing.assert_array_equal(frame["C1C"].to_numpy(), table.pseudorange_m.to_numpy())
    np.testing.assert_array_equal(frame["D1C"].to_numpy(), table.doppler_hz.to_numpy())
    np.testing.assert_array_equal(frame["S1C"].to_numpy(), table.cn0_dbhz.to_numpy())
    np.testing.assert_array_equal(frame["L1C"].to_numpy(), table.carrier_cycles.to_numpy())
    assert [int(s[1:]) for s in frame["sv"]] == list(table.prn)
    seconds = (frame["time"] - pd.Timestamp("2019-04-28")).dt.total_seconds().to_numpy()
    np.testing.assert_allclose(seconds, table.tow_s.to_numpy(), atol=1e-6)


def test_errors(tmp_path):
    bad = tmp_path / "bad.obs"
    lines = (FIXTURES / "tiny_v304.19o").read_text().splitlines()
    lines[7] = "> 2019 04 28 12 44 3x.0000000  0  4"
    bad.write_text("\n".join(lines))
    with pytest.raises(InputFileError, match=r"bad.obs: line 8"):
        read_rinex_obs(bad)
    with pytest.raises(InputFileError, match="expected an observation file"):
        read_rinex_obs(FIXTURES / "synthetic_gps.19n")


@pytest.mark.real
def test_urbannav_rinex303(shared_data):
    table, header = read_rinex_obs_with_header(
        shared_file(shared_data, "obs/urbannav-tst-20190428/COM3_190428_124409.obs")
    )
    assert header.version == 3.03 and header.gps_types == ["C1C", "L1C", "D1C", "S1C"]
    assert table.groupby(["gps_week", "tow_s"]).ngroups == 1758
    assert table.tow_s.min() == pytest.approx(45873.997) and set(table.gps_week) == {2051}
    assert (
        table.prn.between(1, 32).all() and table.pseudorange_m.between(1.8e7, 2.7e7).all()
    )  # ranges minus a -3.2 ms clock
    assert table.cn0_dbhz.between(10, 60).all()
