"""`indoorgnss simulate`: presets, scenario files, overrides, errors."""

from __future__ import annotations

import json

from click.testing import CliRunner

from indoorgnss.cli import main


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def test_list_presets_names_every_experiment():
    result = run("simulate", "--list-presets")
    assert result.exit_code == 0
    for name in [
        "wh-1",
        "wh-8",
        "navlab-static",
        "navlab-walk",
        "house-main-floor-walk",
        "house-basement-walk",
        "open-sky-static",
    ]:
        assert name in result.output


def test_preset_run_writes_the_outputs_and_the_scenario_round_trips(tmp_path):
    out = tmp_path / "run"
    result = run("simulate", "--preset", "wh-2", "--duration", "0.2", "--seed", "7", "--out", out)
    assert result.exit_code == 0, result.output
    for name in (
        "reference.dat",
        "rover.dat",
        "simulation.sdrx",
        "truth_observations.csv",
        "truth_trajectory.csv",
        "scenario.toml",
        "summary.json",
    ):
        assert (out / name).is_file(), name
    summary = json.loads((out / "summary.json").read_text())
    assert summary["duration_s"] == 0.2 and summary["completed"]
    assert not list(out.glob(".*"))  # no partial files left
    # The resolved scenario file runs again and gives the same bytes.
    again = tmp_path / "again"
    result = run("simulate", out / "scenario.toml", "--out", again)
    assert result.exit_code == 0, result.output
    assert (again / "rover.dat").read_bytes() == (out / "rover.dat").read_bytes()


def test_print_scenario_gives_an_editable_template(tmp_path):
    result = run("simulate", "--preset", "open-sky-static", "--print-scenario")
    assert result.exit_code == 0
    path = tmp_path / "mine.toml"
    path.write_text(result.output.replace("duration_s = 120.0", "duration_s = 0.1"))
    assert run("simulate", path, "--out", tmp_path / "out").exit_code == 0


def test_user_errors_are_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nduration_s = -1\n')
    for arguments, message in (
        (["--preset", "nope", "--out", tmp_path], "nope"),
        ([bad, "--out", tmp_path], "duration_s"),
        (["--out", tmp_path], "either a scenario file or --preset"),
        (["--preset", "wh-1"], "--out"),
    ):
        result = run("simulate", *arguments)
        assert result.exit_code == 2, result.output
        assert message in result.output and "Traceback" not in result.output
