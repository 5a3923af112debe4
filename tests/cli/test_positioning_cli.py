"""The ``position`` and ``velocity`` commands on a simulated RINEX file with truth (CliRunner; the
command objects are invoked directly, without the main group that loads the Rust extension)."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from indoorgnss.cli.positioning import position, velocity
from indoorgnss.errors import ConfigurationError, InputFileError
from indoorgnss.gnss.constants import SPEED_OF_LIGHT_MPS
from indoorgnss.io.observations import observation_table
from indoorgnss.io.rinex_obs import write_rinex_obs
from indoorgnss.positioning.weighting import WeightingConfig

TESTS = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location(
    "positioning_simulation", TESTS / "positioning" / "positioning_simulation.py"
)
simulation = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("positioning_simulation", simulation)
_spec.loader.exec_module(simulation)
NAV_FILE = TESTS / "fixtures" / "synthetic_gps.19n"
CLOCK_M = 3000.0


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A static receiver: 10 epochs of simulated L1 observations (5 m / 0.2 Hz noise) and its truth."""
    folder = tmp_path_factory.mktemp("sim")
    nav = simulation.navigation()
    truth = simulation.truth_ecef()
    rng = np.random.default_rng(9)
    rows = []
    for k in range(10):
        tow = simulation.TOW + k
        sky = simulation.sky(nav, truth, clock_bias_m=CLOCK_M, clock_drift_mps=0.0, tow=tow)
        pr_noise, dop_noise = simulation.noise(rng, WeightingConfig(), sky)
        for i, prn in enumerate(sky.prns):
            rows.append(
                {
                    "gps_week": simulation.WEEK,
                    "tow_s": tow + CLOCK_M / SPEED_OF_LIGHT_MPS,
                    "prn": prn,
                    "pseudorange_m": sky.pseudorange_m[i] + pr_noise[i],
                    "doppler_hz": sky.doppler_hz[i] + dop_noise[i],
                    "carrier_cycles": np.nan,
                    "cn0_dbhz": sky.cn0_dbhz[i],
                    "lock": False,
                }
            )
    obs = folder / "sim.rnx"
    write_rinex_obs(observation_table(pd.DataFrame(rows)), obs)
    truth_csv = folder / "truth.csv"
    lines = [
        f"{simulation.WEEK} {simulation.TOW + k:.3f} {np.degrees(simulation.LAT):.10f} {np.degrees(simulation.LON):.10f} {simulation.HEIGHT}"
        for k in range(-1, 12)
    ]
    truth_csv.write_text("\n".join(lines) + "\n")  # whitespace separated, no header
    return obs, truth_csv, folder


def test_position_with_truth(files):
    obs, truth_csv, folder = files
    out = folder / "pos.csv"
    result = CliRunner().invoke(
        position,
        [
            str(obs),
            "--nav",
            str(NAV_FILE),
            "--weighting",
            "elevation",
            "--cn0-mask",
            "0",
            "--truth",
            str(truth_csv),
            "--out",
            str(out),
        ],
    )
    assert result.exit_code == 0, result.output
    assert "10 of 10 epochs solved" in result.output and "availability 100.0 %" in result.output
    table = pd.read_csv(out)
    for column in (
        "gps_week",
        "tow_s",
        "lat_deg",
        "lon_deg",
        "height_m",
        "ve_mps",
        "clock_bias_m",
        "pdop",
        "hdop",
        "num_sats",
        "status",
    ):
        assert column in table.columns
    assert (table.status == "ok").all() and table.ve_mps.isna().all()
    # 3D error of a 5 m, PDOP ~2 solution: well inside 6 sigma
    horizontal = float(result.output.split("horizontal ")[1].split(" m")[0])
    assert horizontal < 6 * 5.0 * table.hdop.max()
    np.testing.assert_allclose(table.clock_bias_m, CLOCK_M, atol=6 * 5.0 * table.tdop.max())


def test_velocity(files):
    obs, truth_csv, folder = files
    out = folder / "vel.csv"
    result = CliRunner().invoke(velocity, [str(obs), "--nav", str(NAV_FILE), "--out", str(out)])
    assert result.exit_code == 0, result.output
    table = pd.read_csv(out)
    speed = np.sqrt(table.ve_mps**2 + table.vn_mps**2 + table.vu_mps**2)
    lam_sigma = 0.19 * 0.2
    assert (speed < 6 * lam_sigma * 4).all()  # static receiver: velocity noise of a few cm/s
    np.testing.assert_allclose(table.clock_drift_mps, 0.0, atol=0.3)


def test_velocity_with_truth_prints_velocity_errors(files):
    """With --truth the velocity command reports velocity errors in m/s, not position errors in m."""
    obs, truth_csv, folder = files
    out = folder / "vel_truth.csv"
    result = CliRunner().invoke(
        velocity, [str(obs), "--nav", str(NAV_FILE), "--cn0-mask", "0", "--truth", str(truth_csv), "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    assert "m/s" in result.output and "RMS velocity error" in result.output
    assert "availability 100.0 %" in result.output and "(10 epochs compared" in result.output
    table = pd.read_csv(out)
    # static truth: its differenced velocity is zero, so the RMS is that of the solutions' speed
    speed = np.sqrt(table.ve_mps**2 + table.vn_mps**2 + table.vu_mps**2)
    rms_3d = float(result.output.split("3D ")[1].split(" m/s")[0])
    assert rms_3d == pytest.approx(np.sqrt(np.mean(speed**2)), abs=1e-3)


def test_user_errors(files, tmp_path):
    obs, truth_csv, folder = files
    runner = CliRunner()
    result = runner.invoke(position, [str(obs), "--out", str(tmp_path / "x.csv")])
    assert isinstance(result.exception, InputFileError) and "--nav" in str(result.exception)
    result = runner.invoke(position, [str(obs), "--nav", str(NAV_FILE), "--elevation-mask", "95"])
    assert isinstance(result.exception, ConfigurationError)
    result = runner.invoke(position, [str(obs), "--weighting", "snr"])
    assert result.exit_code == 2 and "snr" in result.output
    bad_truth = tmp_path / "truth.csv"
    bad_truth.write_text("2051,1,2\n")
    result = runner.invoke(position, [str(obs), "--nav", str(NAV_FILE), "--truth", str(bad_truth)])
    assert isinstance(result.exception, InputFileError) and "line 1" in str(result.exception)
    assert not (tmp_path / "x.csv").exists()


def test_help_names_units():
    text = CliRunner().invoke(position, ["--help"]).output
    for unit in ("dB-Hz", "degrees", " m ", "Hz"):
        assert unit in text.replace("\n", " ")


def test_ubx_input_uses_its_own_ephemeris(tmp_path):
    """A UBX file without --nav: its decoded subframes serve (one satellite here: too few, a status)."""
    pytest.importorskip("pyubx2")
    spec = importlib.util.spec_from_file_location("ubx_test_helpers", TESTS / "io" / "test_ubx.py")
    helpers = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("ubx_test_helpers", helpers)
    spec.loader.exec_module(helpers)
    eph = helpers._reference_ephemeris()
    path = tmp_path / "rx.ubx"
    path.write_bytes(helpers._ubx_bytes(eph, eph.toe_s - 20.0))
    out = tmp_path / "rx.csv"
    result = CliRunner().invoke(position, [str(path), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "0 of 3 epochs solved" in result.output
    assert set(pd.read_csv(out).status) == {"too_few_satellites"}
