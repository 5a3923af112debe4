"""Single-point positioning on UrbanNav TST (GPS only) against its ground truth.

For each weighting model (thesis Eq 5-2, 5-4, 5-6), with and without the 25 dB-Hz C/N0 pre-filter, prints
availability and horizontal, vertical and 3D RMS error as a Markdown table; beside them the same file
through RTKLIB's single-point mode (rnx2rtkp single mode, GPS, broadcast ionosphere, Saastamoinen, the same elevation mask) where it is
installed. Run: PYTHONPATH=python python3 benchmarks/positioning_urbannav.py [DATA_FOLDER]
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from indoorgnss.io.rinex_nav import read_rinex_nav
from indoorgnss.io.rinex_obs import read_rinex_obs
from indoorgnss.io.trajectory import read_truth
from indoorgnss.positioning.epochs import solve_table
from indoorgnss.positioning.evaluate import Evaluation, evaluate
from indoorgnss.positioning.weighting import WeightingConfig
from indoorgnss.positioning.wls import SolverConfig

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_FOLDER = (
    Path(os.environ.get("INDOORGNSS_SHARED_DATA", ROOT.parent / "shared" / "data")) / "obs" / "urbannav-tst-20190428"
)
OBS, NAV, TRUTH = "COM3_190428_124409.obs", "hksc1180.19n", "groundTruth_TST.csv"
ELEVATION_MASK_DEG = 10.0


def read_rtklib_pos(path: Path) -> pd.DataFrame:
    """An rnx2rtkp solution file (GPST week, tow, lat, lon, height, Q, ns ...) as a trajectory table."""
    rows = []
    for line in path.read_text().splitlines():
        if line.startswith("%") or not line.strip():
            continue
        f = line.split()
        rows.append(
            {
                "gps_week": int(f[0]),
                "tow_s": float(f[1]),
                "lat_deg": float(f[2]),
                "lon_deg": float(f[3]),
                "height_m": float(f[4]),
                "num_sats": int(f[6]),
                "status": "ok",
            }
        )
    return pd.DataFrame(rows, columns=["gps_week", "tow_s", "lat_deg", "lon_deg", "height_m", "num_sats", "status"])


def run_rtklib(folder: Path) -> pd.DataFrame | None:
    """RTKLIB single-point solutions of the file (GPS only, broadcast ionosphere, Saastamoinen troposphere,
    the same elevation mask; rnx2rtkp's command-line defaults would switch both corrections off), or
    None where rnx2rtkp is not installed."""
    executable = shutil.which("rnx2rtkp")
    if executable is None:
        return None
    with tempfile.TemporaryDirectory() as work:
        out, conf = Path(work) / "rtklib.pos", Path(work) / "single.conf"
        conf.write_text(
            f"pos1-posmode=single\npos1-elmask={ELEVATION_MASK_DEG:g}\npos1-ionoopt=brdc\npos1-tropopt=saas\n"
            "pos1-navsys=1\nout-timef=tow\nout-solformat=llh\n"
        )
        subprocess.run(
            [executable, "-k", str(conf), "-o", str(out), str(folder / OBS), str(folder / NAV)],
            check=True,
            capture_output=True,
        )
        return read_rtklib_pos(out)


def row(solver: str, weighting: str, prefilter: str, test: str, result: Evaluation, seconds: float) -> str:
    """One Markdown table row."""
    return (
        f"| {solver} | {weighting} | {prefilter} | {test} | {100 * result.availability:.1f} % | {result.rms_horizontal_m:.1f} | "
        f"{result.rms_vertical_m:.1f} | {result.rms_3d_m:.1f} | {result.compared} | {seconds:.1f} |"
    )


def main(folder: Path = DEFAULT_FOLDER) -> None:
    if not (folder / OBS).exists():
        print(f"UrbanNav folder {folder} is absent: nothing to measure")
        return
    observations, navigation, truth = (
        read_rinex_obs(folder / OBS),
        read_rinex_nav(folder / NAV),
        read_truth(folder / TRUTH),
    )
    print(
        f"UrbanNav TST 2019-04-28, GPS L1 C/A only, {observations.groupby(['gps_week', 'tow_s']).ngroups} epochs, "
        f"{len(truth)} truth epochs; elevation mask {ELEVATION_MASK_DEG:g} deg, Klobuchar + Saastamoinen, "
        f"RMS errors in m over the epochs with truth; availability over the truth epochs.\n"
    )
    print(
        "| solver | weighting | C/N0 pre-filter | residual test | availability | horizontal RMS (m) | vertical RMS (m) | 3D RMS (m) | epochs compared | run time (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    runs = [(model, mask, "flag") for model in ("identical", "elevation", "cn0") for mask in (None, 25.0)]
    runs += [(model, None, "exclude") for model in ("identical", "elevation", "cn0")] + [("elevation", None, "reject")]
    trajectories = {}
    for model, mask, test in runs:
        config = SolverConfig(
            weighting=WeightingConfig(model),
            cn0_mask_dbhz=mask,
            elevation_mask_deg=ELEVATION_MASK_DEG,
            exclude_outliers=test == "exclude",
            reject_failed_test=test == "reject",
        )
        start = time.perf_counter()
        trajectories[(model, mask, test)] = trajectory = solve_table(observations, navigation, config)
        seconds = time.perf_counter() - start
        print(
            row(
                "indoorgnss WLS",
                model,
                "off" if mask is None else f"{mask:g} dB-Hz",
                test,
                evaluate(trajectory, truth),
                seconds,
            ),
            flush=True,
        )
    start = time.perf_counter()
    rtklib = run_rtklib(folder)
    if rtklib is None:
        print("\nrtklib not installed (Debian package `rtklib`): no RTKLIB row")
    else:
        print(
            row(
                "RTKLIB rnx2rtkp single",
                "RTKLIB default (elevation)",
                "off",
                "chi-square, reject",
                evaluate(rtklib, truth),
                time.perf_counter() - start,
            )
        )
        ours = trajectories[("elevation", None, "flag")]
        solved = np.round(rtklib.tow_s.to_numpy(), 1)
        same = ours[np.isin(np.round(ours.tow_s.to_numpy(), 1), solved)]
        result = evaluate(same, truth)
        print(
            f"| indoorgnss WLS, on the epochs RTKLIB solved | elevation | off | flag | – | {result.rms_horizontal_m:.1f} | "
            f"{result.rms_vertical_m:.1f} | {result.rms_3d_m:.1f} | {result.compared} | – |"
        )


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else DEFAULT_FOLDER)
