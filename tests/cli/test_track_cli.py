"""`indoorgnss track` on the simulated open-sky recording: the files it writes."""

from __future__ import annotations

from click.testing import CliRunner

from indoorgnss.cli import main


def test_track_command_writes_observations_rinex_pvt_and_plots(simulated, tmp_path):
    _, result = simulated
    out = tmp_path / "out"
    outcome = CliRunner().invoke(
        main,
        [
            "track",
            str(result.files["metadata"]),
            "--stream",
            "reference",
            "--nav",
            str(result.files["navigation"]),
            "--duration",
            "13",
            "--out",
            str(out),
        ],
    )
    assert outcome.exit_code == 0, outcome.output
    for name in (
        "observations.csv",
        "observations.rnx",
        "pvt.csv",
        "pvt.kml",
        "pvt.geojson",
        "pvt.nmea",
        "acquisition.csv",
    ):
        assert (out / name).is_file(), name
    assert len(list(out.glob("tracking_PRN*.png"))) == len(result.prns)
    assert "epochs solved" in outcome.output
