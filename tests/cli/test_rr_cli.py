"""`indoorgnss rr` on the simulated open-sky recording (reference and rover streams of one metadata file):
the files it writes, and its refusal of inputs that mix the two ways of naming the streams."""

from __future__ import annotations

import pandas as pd
from click.testing import CliRunner

from indoorgnss.cli import main


def test_rr_command_writes_rover_observations_rinex_plots_and_reference_outputs(simulated, tmp_path):
    _, result = simulated
    out = tmp_path / "rr"
    args = [
        "rr",
        "--metadata",
        str(result.files["metadata"]),
        "--reference-stream",
        "reference",
        "--rover-stream",
        "rover",
        "--nav",
        str(result.files["navigation"]),
        "--duration",
        "8",
        "--out",
        str(out),
    ]
    outcome = CliRunner().invoke(main, args)
    assert outcome.exit_code == 0, outcome.output
    table = pd.read_csv(out / "rover_observations.csv")
    assert {
        "gps_week",
        "tow_s",
        "prn",
        "pseudorange_m",
        "doppler_hz",
        "carrier_cycles",
        "cn0_dbhz",
        "lock",
        "differential_doppler_hz",
        "differential_code_chips",
        "differential_code_m",
        "reference_cn0_dbhz",
        "detected",
    } <= set(table.columns)
    assert (out / "reference" / "observations.csv").exists() and list(out.glob("rr_PRN*.png"))
    assert len(list(out.glob("rr_PRN*.png"))) == table.prn.nunique()


def test_rr_command_refuses_mixed_inputs(tmp_path):
    outcome = CliRunner().invoke(main, ["rr", "--reference", "a.bin", "--out", str(tmp_path)])
    assert outcome.exit_code == 2 and "--rover" in outcome.output
