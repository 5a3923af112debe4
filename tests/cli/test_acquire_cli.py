"""The `indoorgnss demo` and `indoorgnss acquire` commands, end to end on synthetic files."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from indoorgnss.cli import main
from indoorgnss.sim.tone_signal import ToneSatellite, ToneSignalConfig, synthesize_tone_signal

SATELLITES = [ToneSatellite(6, 2100.0, 250.5, 46.0), ToneSatellite(19, -3700.0, 901.2, 44.0)]


@pytest.fixture(scope="module")
def int16_file(tmp_path_factory):
    """12 ms of 5 MHz int16 I/Q (little-endian) with two satellites, scaled to a realistic gain."""
    samples = synthesize_tone_signal(SATELLITES, ToneSignalConfig(fs_hz=5e6, if_hz=0.0, seed=3), 0.012)
    scaled = np.round(samples * 300.0)
    interleaved = np.empty(2 * samples.size, dtype="<i2")
    interleaved[0::2], interleaved[1::2] = scaled.real, scaled.imag
    path = tmp_path_factory.mktemp("if") / "two_satellites.dat"
    interleaved.tofile(path)
    return path


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def test_demo_finds_the_six_satellites():
    result = run("demo")
    assert result.exit_code == 0
    assert "found 6 of 6 satellites, 0 false detections" in result.output


def test_acquire_json(int16_file):
    result = run("acquire", int16_file, "--fs", 5e6, "--if", 0, "--format", "int16-iq", "--json")
    assert result.exit_code == 0, result.output
    records = {r["prn"]: r for r in json.loads(result.output)}
    assert sorted(records) == list(range(1, 33))
    for key in ("prn", "detected", "doppler_hz", "code_phase_chips", "cn0_dbhz", "metric"):
        assert key in records[1]
    assert {p for p, r in records.items() if r["detected"]} == {6, 19}
    assert abs(records[6]["doppler_hz"] - 2100.0) < 250.0
    assert abs(records[19]["code_phase_chips"] - 901.2) < 0.3


def test_acquire_table_prn_list_and_plot(int16_file, tmp_path):
    plot = tmp_path / "acq.png"
    result = run(
        "acquire",
        int16_file,
        "--fs",
        5e6,
        "--if",
        0,
        "--format",
        "int16-iq",
        "--prn",
        "5-7,19",
        "--coherent-ms",
        2,
        "--noncoherent",
        5,
        "--plot",
        plot,
    )
    assert result.exit_code == 0, result.output
    assert "2 ms x 5" in " ".join(result.output.split())
    rows = [line for line in result.output.splitlines() if "│" in line and "yes" in line]
    assert len(rows) == 2
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*part*"))


@pytest.mark.parametrize(
    "arguments, message",
    [
        (["missing.dat", "--fs", "5e6", "--if", "0", "--format", "int8"], "missing.dat"),
        (["{file}", "--fs", "5e6", "--if", "0", "--format", "int16-iq", "--start", "0.01"], "acquisition needs 10 ms"),
        (["{file}", "--fs", "5e6", "--if", "0", "--format", "int16-iq", "--prn", "3,x"], "'x' is not a PRN"),
        (["{file}", "--fs", "5e6", "--if", "0", "--format", "int16-iq", "--prn", "40"], "outside 1 to 37"),
        (["{odd}", "--fs", "5e6", "--if", "0", "--format", "int16-iq"], "left over"),
    ],
)
def test_user_errors_print_one_line_and_exit_2(int16_file, tmp_path, arguments, message):
    odd = tmp_path / "odd.dat"
    odd.write_bytes(b"\x00" * 4003)
    arguments = [a.format(file=int16_file, odd=odd) for a in arguments]
    result = CliRunner().invoke(main, ["acquire", *arguments])
    assert result.exit_code == 2, result.output
    assert message in result.output
    assert "Traceback" not in result.output


def test_unknown_format_is_refused(int16_file):
    result = CliRunner().invoke(main, ["acquire", str(int16_file), "--fs", "5e6", "--if", "0", "--format", "int12"])
    assert result.exit_code == 2
    assert "int12" in result.output


def test_every_command_explains_its_options():
    for command in ("demo", "acquire"):
        result = run(command, "--help")
        assert result.exit_code == 0
    help_text = run("acquire", "--help").output
    for unit in ("Hz", "ms", " s."):
        assert unit in help_text
