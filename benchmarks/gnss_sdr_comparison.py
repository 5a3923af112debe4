"""indoorgnss beside GNSS-SDR on one simulated open-sky recording: the position
error against the truth and the processing time of both receivers, from the same IF samples.

    .venv/bin/python benchmarks/gnss_sdr_comparison.py [--seconds S] [--out DIR] [--timeout S]

The simulator's open-sky-static preset (reference antenna: 5 MHz complex int16, IF 0.42 MHz, 8
satellites at 12-83 deg elevation, 40-53 dB-Hz) is received by

- indoorgnss (`runs.receiver.run_receiver`, default settings: acquisition, tracking, navigation
  message, observables, least squares at 10 Hz, identical weighting), with the ephemerides it decodes
  from the signal and again with the simulator's RINEX navigation file; each run's observations are also
  solved with elevation weighting, RTKLIB's kind of model (a row with accuracy only);
- GNSS-SDR (`gnss-sdr`, Debian package; 0.0.17 at the time of writing) with the configuration written by
  `gnss_sdr_configuration` (File_Signal_Source ishort, Freq_Xlating_Fir_Filter removing the IF, one GPS
  L1 C/A channel per simulated satellite, loops set like indoorgnss's, RTKLIB_PVT single point at 10 Hz,
  the same 10 deg elevation mask), its ephemerides decoded from the signal. Its GPX track is compared.

The rows come in groups with the same ionosphere information. 80 s of signal hold no subframe 4 page 18
(it comes every 12.5 min), so from the signal alone indoorgnss applies no ionospheric correction; GNSS-SDR
is run once with `iono_model=OFF` beside it and once with `Broadcast`, where RTKLIB falls back to its
built-in default Klobuchar coefficients (close to the simulator's), beside indoorgnss with the nav file's.

Errors are the distance of each solved epoch from the simulated (static) antenna position: 3D RMS, median
and 95th percentile, horizontal RMS. GNSS-SDR is causal and fixes once it holds subframes 1-3 of a
satellite (about 42 s into this recording, whose start is a frame boundary), whereas indoorgnss
post-processes the whole file and back-dates its first fix; a second table therefore compares all rows on
the epochs all solved with every satellite (the same geometry). GNSS-SDR's scheduling is multithreaded,
so which satellites it has in time for the first frame, and its first seconds of fixes, vary from run to
run. Times are wall clock and CPU (all threads) of each receiver alone, without the simulation; the
real-time factor is seconds of signal per wall second. Where gnss-sdr is not installed only the
indoorgnss rows are printed (exit status 0).
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import math
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from indoorgnss.gnss.frames import ecef_to_enu_matrix, geodetic_to_ecef
from indoorgnss.gnss.time import gps_from_utc
from indoorgnss.io.ifdata import open_if
from indoorgnss.io.rinex_nav import read_rinex_nav
from indoorgnss.positioning.epochs import solve_table
from indoorgnss.positioning.weighting import WeightingConfig
from indoorgnss.positioning.wls import SolverConfig
from indoorgnss.runs.receiver import run_receiver
from indoorgnss.sim.presets import preset
from indoorgnss.sim.scenario import with_overrides
from indoorgnss.sim.simulate import SimulationResult, simulate

PRESET = "open-sky-static"
ELEVATION_MASK_DEG = 10.0  # indoorgnss' default (SolverConfig), given to GNSS-SDR too (its default is 15)
EPOCH_S = 0.1  # both receivers solve at 10 Hz; epochs are matched on this grid


@dataclass
class Run:
    """One receiver's solutions (gps_week, tow_s, lat_deg, lon_deg, height_m, num_sats) and its cost (None
    for a re-solution of another row's observations)."""

    receiver: str
    ephemeris: str
    ionosphere: str
    weighting: str
    fixes: pd.DataFrame
    tracked: int
    wall_s: float | None
    cpu_s: float | None


# --- the recording -------------------------------------------------------------------------------------


def simulated_recording(seconds: float, out: Path):
    """The open-sky scenario of `seconds` and its simulation in `out`; a completed simulation of the same
    preset and duration already there is reused (with --out, to rerun the receivers only)."""
    scenario = with_overrides(preset(PRESET), duration_s=seconds)
    summary_path = out / "summary.json"
    if summary_path.is_file():
        summary = json.loads(summary_path.read_text())
        if summary.get("completed") and summary.get("scenario") == PRESET and summary.get("duration_s") == seconds:
            names = {
                "reference": "reference.dat",
                "rover": "rover.dat",
                "metadata": "simulation.sdrx",
                "navigation": "navigation.rnx",
                "truth_observations": "truth_observations.csv",
                "truth_trajectory": "truth_trajectory.csv",
                "scenario": "scenario.toml",
                "summary": "summary.json",
            }
            files = {key: out / name for key, name in names.items()}
            if all(path.is_file() for path in files.values()):
                print(f"(reusing the simulation in {out})")
                return (
                    scenario,
                    summary,
                    SimulationResult(out, files, seconds, [s["prn"] for s in summary["satellites"]], True),
                )
    started = time.perf_counter()
    result = simulate(scenario, out)
    print(f"(simulated {seconds:g} s in {time.perf_counter() - started:.0f} s)")
    return scenario, json.loads(summary_path.read_text()), result


# --- indoorgnss ----------------------------------------------------------------------------------------


def solved(pvt: pd.DataFrame) -> pd.DataFrame:
    """The epochs of a solve_table result with a position."""
    pvt = pvt[pvt.status == "ok"] if not pvt.empty else pvt
    return pvt[["gps_week", "tow_s", "lat_deg", "lon_deg", "height_m", "num_sats"]].reset_index(drop=True)


def run_indoorgnss(result: SimulationResult, gps_week: int, with_nav_file: bool) -> list[Run]:
    """The standard receiver on the reference stream with its default settings (identical weighting), timed,
    and its observations solved again with elevation weighting, the model RTKLIB uses (a + b/sin(el)).
    `gps_week` only resolves the broadcast 10-bit week."""
    source = open_if(result.files["metadata"], stream="reference")
    navigation = read_rinex_nav(result.files["navigation"]) if with_nav_file else None
    wall, cpu = time.perf_counter(), time.process_time()
    run = run_receiver(source, navigation=navigation, receiver_week=gps_week)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    ephemeris = "RINEX nav file" if with_nav_file else "decoded"
    ionosphere = "Klobuchar of the nav file" if run.navigation.ionosphere else "none"
    elevation = SolverConfig(weighting=WeightingConfig(model="elevation"))
    resolved = (
        solve_table(run.observations, run.navigation, elevation) if not run.observations.empty else pd.DataFrame()
    )
    return [
        Run("indoorgnss", ephemeris, ionosphere, "identical (default)", solved(run.pvt), len(run.tracks), wall, cpu),
        Run("indoorgnss", ephemeris, ionosphere, "elevation", solved(resolved), len(run.tracks), None, None),
    ]


# --- GNSS-SDR ------------------------------------------------------------------------------------------


def gnss_sdr_configuration(
    samples: Path, fs_hz: float, if_hz: float, channels: int, output: Path, iono_model: str
) -> str:
    """A GNSS-SDR 0.0.17 configuration receiving `samples` (interleaved int16 I/Q) as indoorgnss does where
    its keys allow: 1 ms x 10 non-coherent acquisition, FLL pull-in, PLL 15 Hz and carrier-aided DLL 2 Hz
    (1-chip early-late spacing) on 20-ms integrations after bit synchronization, single-point RTKLIB PVT
    at 10 Hz with `iono_model` (Broadcast or OFF) and Saastamoinen; dumps off."""
    fs = f"{fs_hz:.0f}"
    return f"""\
[GNSS-SDR]
; written by indoorgnss benchmarks/gnss_sdr_comparison.py
GNSS-SDR.internal_fs_sps={fs}
ControlThread.wait_for_flowgraph=false

SignalSource.implementation=File_Signal_Source
SignalSource.filename={samples}
SignalSource.item_type=ishort
SignalSource.sampling_frequency={fs}
SignalSource.samples=0
SignalSource.repeat=false
SignalSource.enable_throttle_control=false
SignalSource.dump=false

; ishort -> complex, then the IF moved to 0 Hz and a +-1.125 MHz low-pass (bands in units of fs/2)
SignalConditioner.implementation=Signal_Conditioner
DataTypeAdapter.implementation=Ishort_To_Complex
InputFilter.implementation=Freq_Xlating_Fir_Filter
InputFilter.input_item_type=gr_complex
InputFilter.output_item_type=gr_complex
InputFilter.taps_item_type=float
InputFilter.number_of_taps=31
InputFilter.number_of_bands=2
InputFilter.band1_begin=0.0
InputFilter.band1_end=0.45
InputFilter.band2_begin=0.55
InputFilter.band2_end=1.0
InputFilter.ampl1_begin=1.0
InputFilter.ampl1_end=1.0
InputFilter.ampl2_begin=0.0
InputFilter.ampl2_end=0.0
InputFilter.band1_error=1.0
InputFilter.band2_error=1.0
InputFilter.filter_type=bandpass
InputFilter.grid_density=16
InputFilter.sampling_frequency={fs}
InputFilter.IF={if_hz:.1f}
InputFilter.decimation_factor=1
InputFilter.dump=false
Resampler.implementation=Pass_Through
Resampler.item_type=gr_complex

Channels_1C.count={channels}
Channels.in_acquisition=1
Channel.signal=1C

Acquisition_1C.implementation=GPS_L1_CA_PCPS_Acquisition
Acquisition_1C.item_type=gr_complex
Acquisition_1C.coherent_integration_time_ms=1
Acquisition_1C.max_dwells=10
Acquisition_1C.pfa=0.01
Acquisition_1C.doppler_max=10000
Acquisition_1C.doppler_step=250
Acquisition_1C.blocking=true
Acquisition_1C.dump=false

Tracking_1C.implementation=GPS_L1_CA_DLL_PLL_Tracking
Tracking_1C.item_type=gr_complex
Tracking_1C.enable_fll_pull_in=true
Tracking_1C.fll_bw_hz=10.0
Tracking_1C.pll_bw_hz=35.0
Tracking_1C.dll_bw_hz=2.0
Tracking_1C.early_late_space_chips=0.5
Tracking_1C.extend_correlation_symbols=20
Tracking_1C.pll_bw_narrow_hz=15.0
Tracking_1C.dll_bw_narrow_hz=2.0
Tracking_1C.early_late_space_narrow_chips=0.5
Tracking_1C.dump=false

TelemetryDecoder_1C.implementation=GPS_L1_CA_Telemetry_Decoder
TelemetryDecoder_1C.dump=false

Observables.implementation=Hybrid_Observables
Observables.dump=false

PVT.implementation=RTKLIB_PVT
PVT.positioning_mode=Single
PVT.iono_model={iono_model}
PVT.trop_model=Saastamoinen
PVT.elevation_mask={ELEVATION_MASK_DEG:g}
PVT.output_rate_ms={EPOCH_S * 1000:.0f}
PVT.display_rate_ms=1000
PVT.gpx_rate_ms={EPOCH_S * 1000:.0f}
PVT.nmea_rate_ms={EPOCH_S * 1000:.0f}
PVT.kml_rate_ms=1000
PVT.geojson_rate_ms=1000
PVT.output_path={output}
PVT.dump=false
"""


def read_gpx(path: Path) -> pd.DataFrame:
    """GNSS-SDR's GPX track (UTC time, latitude, longitude, ellipsoidal height) in GPS week and seconds."""
    ns = {"gpx": "http://www.topografix.com/GPX/1/1"}
    rows = []
    for point in ET.parse(path).getroot().iterfind(".//gpx:trkpt", ns):
        utc = dt.datetime.strptime(point.find("gpx:time", ns).text, "%Y-%m-%dT%H:%M:%S.%fZ")
        week, tow = gps_from_utc(utc)
        rows.append(
            {
                "gps_week": week,
                "tow_s": tow,
                "utc_time": utc.strftime("%H%M%S.%f")[:9],
                "lat_deg": float(point.get("lat")),
                "lon_deg": float(point.get("lon")),
                "height_m": float(point.find("gpx:ele", ns).text),
            }
        )
    return pd.DataFrame(rows, columns=["gps_week", "tow_s", "utc_time", "lat_deg", "lon_deg", "height_m"])


def read_gga_satellites(path: Path) -> dict[str, int]:
    """Satellites used per epoch (UTC hhmmss.ss) from the GGA sentences of GNSS-SDR's NMEA file."""
    used = {}
    for line in path.read_text(errors="replace").splitlines():
        fields = line.split(",")
        if fields[0].endswith("GGA") and len(fields) > 7 and fields[7].isdigit():
            used[fields[1][:9]] = int(fields[7])
    return used


def run_gnss_sdr(
    executable: str, result: SimulationResult, summary: dict, work: Path, timeout_s: float, iono_model: str
) -> Run:
    """GNSS-SDR on the reference stream, its files in work/gnss-sdr-IONO_MODEL; RuntimeError with the
    reason when it fails or yields no fix."""
    output = work / f"gnss-sdr-{iono_model.lower()}"
    output.mkdir(parents=True, exist_ok=True)
    conf, log = output / "gnss-sdr.conf", output / "gnss-sdr.log"
    for old in output.glob("*.gpx"):
        old.unlink()  # a rerun in the same --out folder must not read the previous track
    conf.write_text(
        gnss_sdr_configuration(
            result.files["reference"].resolve(),
            summary["fs_hz"],
            summary["if_hz"],
            len(result.prns),
            output.resolve(),
            iono_model,
        )
    )
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall = time.perf_counter()
    try:
        with open(log, "w") as stdout:
            # glog: warnings and errors only (the INFO log is megabytes), into the work folder
            completed = subprocess.run(
                [executable, f"--config_file={conf}", f"--log_dir={output}", "--minloglevel=1"],
                stdin=subprocess.DEVNULL,
                stdout=stdout,
                stderr=subprocess.STDOUT,
                timeout=timeout_s,
            )
    except subprocess.TimeoutExpired:
        raise RuntimeError(f"gnss-sdr did not finish within {timeout_s:g} s (log: {log})") from None
    wall = time.perf_counter() - wall
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if completed.returncode != 0:
        raise RuntimeError(f"gnss-sdr exited with status {completed.returncode} (log: {log})")
    gpx = sorted(output.glob("*.gpx"))
    if not gpx:
        raise RuntimeError(f"gnss-sdr wrote no GPX track, so no position fix (log: {log})")
    fixes = read_gpx(gpx[-1])
    nmea = sorted(output.glob("*.nmea"))
    used = read_gga_satellites(nmea[-1]) if nmea else {}
    fixes["num_sats"] = [used.get(t, np.nan) for t in fixes.utc_time]
    tracked = len(
        set(
            re.findall(
                r"Tracking of GPS L1 C/A signal started on channel \d+ for satellite GPS PRN (\d+)",
                log.read_text(errors="replace"),
            )
        )
    )
    # With iono_model=Broadcast and no decoded coefficients (subframe 4 page 18 comes every 12.5 min), RTKLIB
    # uses its built-in default Klobuchar coefficients.
    ionosphere = "RTKLIB's default Klobuchar" if iono_model == "Broadcast" else "none"
    return Run(
        "GNSS-SDR " + gnss_sdr_version(executable),
        "decoded",
        ionosphere,
        "RTKLIB (elevation)",
        fixes.drop(columns="utc_time"),
        tracked,
        wall,
        cpu,
    )


def gnss_sdr_version(executable: str) -> str:
    """`0.0.17` from `gnss-sdr --version`, or an empty string."""
    try:
        text = subprocess.run([executable, "--version"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        return ""
    found = re.search(r"version\s+(\S+)", text)
    return found.group(1) if found else ""


# --- errors and the tables -----------------------------------------------------------------------------


def enu_errors(fixes: pd.DataFrame, site) -> np.ndarray:
    """East, north, up error (m) of each fix from the static truth position."""
    lat, lon = math.radians(site.lat_deg), math.radians(site.lon_deg)
    truth = geodetic_to_ecef(lat, lon, site.height_m)
    ecef = np.array(
        [geodetic_to_ecef(math.radians(r.lat_deg), math.radians(r.lon_deg), r.height_m) for r in fixes.itertuples()]
    )
    return (ecef.reshape(-1, 3) - truth) @ ecef_to_enu_matrix(lat, lon).T


def error_cells(enu: np.ndarray) -> str:
    """3D RMS, median and 95th percentile, horizontal RMS (m), as table cells."""
    if len(enu) == 0:
        return "– | – | – | –"
    d3 = np.linalg.norm(enu, axis=1)
    horizontal = np.hypot(enu[:, 0], enu[:, 1])
    return (
        f"{np.sqrt(np.mean(d3**2)):.2f} | {np.median(d3):.2f} | {np.percentile(d3, 95):.2f} | "
        f"{np.sqrt(np.mean(horizontal**2)):.2f}"
    )


def epoch_keys(fixes: pd.DataFrame) -> np.ndarray:
    """Epochs as integer multiples of EPOCH_S since the GPS epoch (both receivers' tags round onto them)."""
    return np.round((fixes.gps_week.to_numpy() * 604800.0 + fixes.tow_s.to_numpy()) / EPOCH_S).astype(np.int64)


def print_tables(runs: list[Run], site, seconds: float, start_key: int, satellites: int) -> None:
    print(
        "| receiver | ephemeris | ionosphere | weighting | satellites tracked / used (median) | epochs solved | "
        "first fix (s of signal) | 3D RMS (m) | 3D median (m) | 3D 95 % (m) | horizontal RMS (m) | wall s | CPU s | "
        "real-time factor |"
    )
    print("|---|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for run in runs:
        keys = epoch_keys(run.fixes)
        first = f"{(keys.min() - start_key) * EPOCH_S:.1f}" if len(keys) else "–"
        used = f"{np.nanmedian(run.fixes.num_sats):.0f}" if run.fixes.num_sats.notna().any() else "–"
        cost = (
            "same run, re-solved | | |"
            if run.wall_s is None
            else f"{run.wall_s:.1f} | {run.cpu_s:.1f} | **{seconds / run.wall_s:.2f}** |"
        )
        print(
            f"| {run.receiver} | {run.ephemeris} | {run.ionosphere} | {run.weighting} | {run.tracked} / {used} | "
            f"{len(run.fixes)} | {first} | {error_cells(enu_errors(run.fixes, site))} | {cost}"
        )
    if len(runs) < 2:
        return
    # Same epochs and the same satellites (GNSS-SDR adds satellites as their ephemerides complete), so that
    # the geometry is common and the errors differ by the measurements and the solver only.
    common = set.intersection(
        *(set(epoch_keys(run.fixes[run.fixes.num_sats.fillna(satellites) >= satellites])) for run in runs)
    )
    print(f"\nOn the {len(common)} epochs every receiver solved with all {satellites} satellites:\n")
    print(
        "| receiver | ephemeris | ionosphere | weighting | 3D RMS (m) | 3D median (m) | 3D 95 % (m) | horizontal RMS (m) |"
    )
    print("|---|---|---|---|---:|---:|---:|---:|")
    for run in runs:
        keys = epoch_keys(run.fixes)
        fixes = run.fixes[[k in common for k in keys]]
        print(
            f"| {run.receiver} | {run.ephemeris} | {run.ionosphere} | {run.weighting} | {error_cells(enu_errors(fixes, site))} |"
        )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "--seconds",
        type=float,
        default=80.0,
        help="seconds of signal to simulate and receive (default 80: GNSS-SDR's first fix comes "
        "about 42 s in, when it holds subframes 1-3)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="folder for the simulation, the GNSS-SDR configurations, logs and outputs (kept; a "
        "completed simulation of the same duration there is reused); default: a temporary "
        "folder, deleted at the end (the simulation takes 40 MB per second of signal)",
    )
    parser.add_argument("--timeout", type=float, default=1800.0, help="seconds after which gnss-sdr is stopped")
    parser.add_argument("--gnss-sdr", default="gnss-sdr", help="the gnss-sdr executable (name on PATH or path)")
    args = parser.parse_args()

    with tempfile.TemporaryDirectory(prefix="gnss_sdr_comparison_") as temporary:
        work = args.out if args.out is not None else Path(temporary)
        work.mkdir(parents=True, exist_ok=True)
        scenario, summary, result = simulated_recording(args.seconds, work / "simulation")
        site = scenario.site
        start_key = round((summary["gps_week"] * 604800.0 + summary["start_tow_s"]) / EPOCH_S)
        os.sync()  # the simulation's gigabytes written back now, not during the timed runs
        load_before = os.getloadavg()

        # Rows in groups with the same ionosphere information: none (the fair group: nothing but the signal),
        # then indoorgnss with the nav file's Klobuchar beside GNSS-SDR with RTKLIB's default Klobuchar.
        executable = shutil.which(args.gnss_sdr)
        missing = (
            None
            if executable
            else (
                f"GNSS-SDR rows missing: `{args.gnss_sdr}` is not installed "
                "(Debian: apt-get install gnss-sdr, or `make peers`)"
            )
        )
        runs = []
        for with_nav_file, iono_model in ((False, "OFF"), (True, "Broadcast")):
            runs.extend(run_indoorgnss(result, summary["gps_week"], with_nav_file))
            if executable and not missing:
                try:
                    runs.append(run_gnss_sdr(executable, result, summary, work, args.timeout, iono_model))
                except RuntimeError as error:
                    missing = f"GNSS-SDR rows missing: {error}"
        load_after = os.getloadavg()

        print(
            f"\n{PRESET}, reference antenna: {args.seconds:g} s of signal at {summary['fs_hz'] / 1e6:g} MHz "
            f"complex int16, IF {summary['if_hz'] / 1e6:g} MHz, {len(result.prns)} satellites "
            f"(PRN {', '.join(map(str, result.prns))}); errors against the simulated position "
            f"({site.lat_deg:g}, {site.lon_deg:g}, {site.height_m:g} m), elevation mask {ELEVATION_MASK_DEG:g} deg, "
            f"10 Hz solutions\n"
        )
        print_tables(runs, site, args.seconds, start_key, len(result.prns))
        if missing:
            print(f"\n{missing}")
        print(
            f"\nLoad average (1 min) {load_before[0]:.2f} before and {load_after[0]:.2f} after the receivers, "
            f"on {os.cpu_count()} cores: wall times move with it."
        )
        if args.out is not None and executable:
            print(f"GNSS-SDR configurations, logs and outputs: {work}/gnss-sdr-off/, {work}/gnss-sdr-broadcast/")
    return 1 if executable and missing else 0


if __name__ == "__main__":
    sys.exit(main())
