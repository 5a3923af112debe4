"""Rover availability of the reference-rover receiver on the simulated house-basement walk, beside the
standard receiver on the same rover stream: per satellite, the share of blocks with a detected
rover signal over the whole run and while the rover is in the basement, and the standard receiver's
availability over the same epochs.

    .venv/bin/python benchmarks/rr_basement_availability.py [--work DIR] [--duration S] [--quick] [--save]

The `house-basement-walk` preset (529 s of signal, about 3 minutes in the basement from t ~ 220 s to
~ 400 s) is simulated once into --work and reused by later runs of the same duration (the two streams
take 40 MB per second of signal: about 21 GB for the whole preset). The reference-rover receiver
(`run_reference_rover`) tracks the reference with the standard receiver (RINEX ephemerides) and
block-processes the rover at the default BlockConfig (thesis Table 5.2: T_c 100 ms, ±10 Hz in 0.2 Hz,
±0.24 chip in 0.02 chip, P_fa 1e-3, one block per 100-ms epoch). The standard receiver is the one of
`house_walk_availability.py` (acquisition at the start outdoors, tracking with reacquisition); it is
"available" at an epoch where its channel is in the PLL state.

Epochs are the simulator's 10-Hz truth epochs of the rover; "in the basement" is the truth's
environment column ("basement": below the middle of the stairs inside the house's footprint), "indoors"
any environment but "outdoor". "rr detected" is detected blocks over blocks; "rr blocks" how many of the
interval's epochs have a block (none where the reference is not usable). C/N0 values are the truth's
direct-path C/N0 of the rover antenna (dB-Hz), averaged in dB. Two more tables bin the blocks by that
C/N0 (the truth's instantaneous value at the block's centre epoch), and by the power sum of the direct
and the indoor secondary (NLOS, 10 to 25 m late, inside the code grid) paths, beside the detection
probability of the block's test on one grid cell (non-central chi-square, λ = C/N0·T_c, no grid, fading
or wipe loss) and the standard receiver's availability in the same bins.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
from house_walk_availability import pll_at, rover_tracks  # noqa: E402  (the standard receiver's part)
from indoorgnss.io.ifdata import open_if  # noqa: E402
from indoorgnss.io.rinex_nav import read_rinex_nav  # noqa: E402
from indoorgnss.receiver.block_processing import BlockConfig  # noqa: E402
from indoorgnss.runs.reference_rover import run_reference_rover  # noqa: E402
from indoorgnss.sim.presets import preset  # noqa: E402
from indoorgnss.sim.scenario import with_overrides  # noqa: E402
from indoorgnss.sim.simulate import simulate  # noqa: E402

PRESET = "house-basement-walk"
QUICK_DURATION_S = 260.0
"""--quick: long enough for the alignment, the walk in and the first basement stop (from ~220 s)."""


def cached_simulation(duration_s: float | None, work: Path) -> tuple[dict[str, Path], float, bool]:
    """The preset's files in work/<preset>-<duration>s, simulated there unless a completed run is there.
    Returns the files, the simulation's wall seconds (0 when reused) and whether it was reused."""
    scenario = with_overrides(preset(PRESET), duration_s=duration_s)
    folder = work / f"{PRESET}-{scenario.duration_s:g}s"
    names = {
        "metadata": "simulation.sdrx",
        "navigation": "navigation.rnx",
        "truth_observations": "truth_observations.csv",
    }
    files = {key: folder / name for key, name in names.items()}
    summary = folder / "summary.json"
    if summary.exists():
        done = json.loads(summary.read_text())
        if (
            done.get("completed")
            and abs(done.get("duration_s", -1) - scenario.duration_s) < 1e-9
            and all(p.exists() for p in files.values())
        ):
            return files, 0.0, True
    started = time.perf_counter()
    result = simulate(scenario, folder)
    if not result.completed:
        raise SystemExit(f"the simulation into {folder} did not complete")
    return {key: Path(result.files[key]) for key in names}, time.perf_counter() - started, False


def block_detected(blocks: pd.DataFrame, epochs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For epoch indices (round(10·t)): whether a block is centred there and whether it was detected."""
    keys = np.round(blocks["receiver_time_s"].to_numpy(dtype=float) * 10).astype(np.int64)
    detected = dict(zip(keys, blocks["detected"].astype(bool)))
    has = np.array([k in detected for k in epochs], dtype=bool)
    hit = np.array([detected.get(k, False) for k in epochs], dtype=bool)
    return has, hit


def share(hit: np.ndarray, of: np.ndarray) -> str:
    n = int(of.sum())
    return f"{100 * hit[of].mean():.0f}%" if n else "–"


def table_rows(
    truth: pd.DataFrame, blocks: pd.DataFrame, tracks: dict[int, pd.DataFrame]
) -> tuple[list[dict], pd.DataFrame]:
    """Per PRN rows (and the pooled epoch table they come from)."""
    t0 = truth["tow_s"].min()
    rover = truth[truth.antenna == "rover"].assign(t=lambda d: d.tow_s - t0)
    rover = rover.assign(epoch=np.round(rover.t.to_numpy() * 10).astype(np.int64))
    pooled = []
    rows = []
    for prn, epochs in rover.groupby("prn"):
        mine = blocks[blocks.prn == prn] if not blocks.empty else blocks
        has, hit = block_detected(mine, epochs.epoch.to_numpy())
        pll = pll_at(tracks.get(prn, pd.DataFrame()), epochs.t.to_numpy())
        indoor = (epochs.environment != "outdoor").to_numpy()
        basement = (epochs.environment == "basement").to_numpy()
        whole = np.ones(len(epochs), dtype=bool)
        cn0 = epochs.cn0_dbhz.to_numpy()
        nlos = np.nan_to_num(10 ** (epochs.nlos_cn0_dbhz.to_numpy() / 10), nan=0.0)
        total = 10 * np.log10(10 ** (cn0 / 10) + nlos)
        pooled.append(
            pd.DataFrame(
                {
                    "prn": prn,
                    "cn0": cn0,
                    "total": total,
                    "has": has,
                    "hit": hit,
                    "pll": pll,
                    "indoor": indoor,
                    "basement": basement,
                }
            )
        )
        rows.append(
            {
                "PRN": prn,
                "elevation (deg)": round(epochs.elevation_deg.mean()),
                "rover C/N0 indoors (dB-Hz)": round(cn0[indoor].mean(), 1) if indoor.any() else float("nan"),
                "rover C/N0 basement (dB-Hz)": round(cn0[basement].mean(), 1) if basement.any() else float("nan"),
                "rr blocks whole": share(has, whole),
                "rr detected whole": share(hit, has),
                "rr blocks basement": share(has, basement),
                "rr detected basement": share(hit, has & basement),
                "standard whole": share(pll, whole),
                "standard basement": share(pll, basement),
            }
        )
    pooled = pd.concat(pooled, ignore_index=True)
    p = pooled
    rows.append(
        {
            "PRN": "all",
            "elevation (deg)": "",
            "rover C/N0 indoors (dB-Hz)": round(p.cn0[p.indoor].mean(), 1) if p.indoor.any() else float("nan"),
            "rover C/N0 basement (dB-Hz)": round(p.cn0[p.basement].mean(), 1) if p.basement.any() else float("nan"),
            "rr blocks whole": share(p.has.to_numpy(), np.ones(len(p), bool)),
            "rr detected whole": share(p.hit.to_numpy(), p.has.to_numpy()),
            "rr blocks basement": share(p.has.to_numpy(), p.basement.to_numpy()),
            "rr detected basement": share(p.hit.to_numpy(), (p.has & p.basement).to_numpy()),
            "standard whole": share(p.pll.to_numpy(), np.ones(len(p), bool)),
            "standard basement": share(p.pll.to_numpy(), p.basement.to_numpy()),
        }
    )
    return rows, pooled


def single_cell_pd(cn0_dbhz: float, config: BlockConfig) -> float:
    """Detection probability of one grid cell on the signal: |Z|²/σ² against the threshold, with the signal's
    λ = C/N0·T_c (2|Z|²/σ² is non-central chi-square with 2 degrees of freedom and non-centrality 2λ)."""
    from scipy.stats import ncx2

    return float(ncx2.sf(2 * config.threshold(), 2, 2 * 10 ** (cn0_dbhz / 10) * config.coherent_s))


def markdown(rows: list[dict]) -> str:
    columns = list(rows[0])
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(str(r[c]) for c in columns) + " |" for r in rows]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "--work",
        type=Path,
        default=Path(tempfile.gettempdir()) / "indoorgnss-rr-basement",
        help="folder that keeps the simulated streams between runs (about 40 MB per s of signal) "
        "[default: %(default)s]",
    )
    parser.add_argument(
        "--duration",
        type=float,
        default=None,
        help=f"shorten the scenario to this many seconds of signal, s [default: the whole preset, 529 s; --quick: {QUICK_DURATION_S:g} s]",
    )
    parser.add_argument(
        "--save",
        action="store_true",
        help="also write the rover's blocks (rr_blocks.csv) and the standard receiver's records "
        "(standard_tracks.csv: prn, time_s, state, cn0_dbhz) beside the simulation",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help=f"{QUICK_DURATION_S:g} s of signal (to the first basement stop) unless --duration is given",
    )
    args = parser.parse_args()
    duration = args.duration if args.duration is not None else (QUICK_DURATION_S if args.quick else None)
    args.work.mkdir(parents=True, exist_ok=True)
    files, simulation_s, reused = cached_simulation(duration, args.work)
    config = BlockConfig()
    reference = open_if(files["metadata"], stream="reference")
    rover = open_if(files["metadata"], stream="rover")
    started = time.perf_counter()
    run = run_reference_rover(reference, rover, config=config, navigation=read_rinex_nav(files["navigation"]))
    rr_s = time.perf_counter() - started
    started = time.perf_counter()
    found, tracks = rover_tracks(rover)
    standard_s = time.perf_counter() - started
    if args.save:
        folder = files["metadata"].parent
        run.blocks.to_csv(folder / "rr_blocks.csv", index=False)
        frames = [f[["prn", "time_s", "state", "cn0_dbhz"]] for f in tracks.values() if not f.empty]
        if frames:
            pd.concat(frames, ignore_index=True).to_csv(folder / "standard_tracks.csv", index=False)
    truth = pd.read_csv(files["truth_observations"])
    rows, pooled = table_rows(truth, run.blocks, tracks)
    rover_truth = truth[truth.antenna == "rover"]
    basement_t = rover_truth[rover_truth.environment == "basement"].tow_s - truth.tow_s.min()
    load = os.getloadavg()
    print(
        f"{PRESET}: {rover.duration_s:g} s of signal, {'reused from' if reused else f'simulated in {simulation_s:.0f} s into'} "
        f"{files['metadata'].parent}; reference-rover run {rr_s:.0f} s ({len(run.replicas)} reference channels, "
        f"{len(run.blocks)} blocks); standard receiver on the rover {standard_s:.0f} s "
        f"({sum(r.detected for r in found)} satellites acquired at the start); load average "
        f"{load[0]:.1f} {load[1]:.1f} {load[2]:.1f}"
    )
    if basement_t.empty:
        print("the rover never reached the basement in this duration (give a longer --duration)")
    else:
        print(
            f"in the basement (truth environment): t = {basement_t.min():.1f} to {basement_t.max():.1f} s "
            f"({basement_t.nunique() / 10:.0f} s)"
        )
    print(
        f"T_c {config.coherent_s * 1e3:g} ms, ±{config.doppler_span_hz:g} Hz / {config.doppler_step_hz:g} Hz, "
        f"±{config.code_span_chips:g} / {config.code_step_chips:g} chip, P_fa {config.false_alarm_probability:g} "
        f"(threshold {config.threshold():.2f} on E/(N·σ²))\n"
    )
    print(markdown(rows))
    for column, what in (("cn0", "direct path"), ("total", "direct and indoor secondary (NLOS) paths, power sum")):
        print(
            f"\nDetection by the rover's truth C/N0 ({what}; all blocks of all PRNs, all epochs for the standard receiver):\n"
        )
        print(markdown(binned_rows(pooled, column, config)))


def binned_rows(pooled: pd.DataFrame, column: str, config: BlockConfig) -> list[dict]:
    """Detection share in 2-dB bins of a truth C/N0 column, beside the one-cell theory and the standard receiver."""
    edges = np.concatenate([[-np.inf], np.arange(10.0, np.ceil(pooled[column].max() / 2) * 2 + 2, 2.0)])
    p = pooled[pooled.has]
    rows = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        inside = (p[column] >= lo) & (p[column] < hi)
        everything = (pooled[column] >= lo) & (pooled[column] < hi)
        if not inside.any():
            continue
        rows.append(
            {
                "rover truth C/N0 (dB-Hz)": f"{lo:g}–{hi:g}" if np.isfinite(lo) else f"below {hi:g}",
                "blocks": int(inside.sum()),
                "rr detected": f"{100 * p.hit[inside].mean():.1f}%",
                "one-cell theory": f"{100 * single_cell_pd(0.5 * (lo + hi), config):.1f}%" if np.isfinite(lo) else "–",
                "standard (epochs)": f"{100 * pooled.pll[everything].mean():.1f}%",
            }
        )
    return rows


if __name__ == "__main__":
    main()
