"""Differential Doppler accuracy of the reference-rover receiver versus C/N0 (thesis
Section 3.2.3, Equations 3-7 and 3-8).

    .venv/bin/python benchmarks/rr_doppler_accuracy.py [--quick] [--seconds S] [--losses DB ...] [--tc MS ...]

Data. The simulator (`sim.simulate`) runs preset open-sky-static (both antennas static, 5 m apart, ~8
satellites between 39 and 53 dB-Hz from the elevation-dependent open-sky C/N0 model) with both antennas in
the "line-of-sight" environment (no fading, no multipath) and the rover behind an attenuator
(`extra_loss_db`), once per loss of --losses, each with its own seed (independent noise). The default
losses, 0 to 32 dB, put the rover's satellites between ~7 and ~53 dB-Hz with no gap wider than ~3 dB
(the two groups of satellites, 39-40.5 and 48.6-52.7 dB-Hz, interleave).

Processing. The standard receiver tracks the reference (`runs.receiver.run_receiver`, cold start,
with the scenario's RINEX navigation file); each tracked channel gives a replica
(`block_processing.replica_from_tracking`), and both streams are correlated with it once
(`correlate_streams`, which depends on the code comb only); `estimate_blocks` and
`flag_cross_correlation` then run for every T_c of --tc on the same correlations, with non-overlapping
blocks (rate_hz = 1/T_c: every block is independent) and the Table 5.2 grid otherwise (±10 Hz in 0.2 Hz,
±0.24 chips in 0.02 chips, false-alarm probability 1e-3, 5-ms sub-blocks). This is what
`block_processing.process_rover` does for one BlockConfig.

Truth. truth_observations.csv (10 Hz, interpolated linearly at each block's receiver time) gives per antenna
and PRN the C/N0, the Doppler and the pseudorange: the true f_rr is the rover's Doppler minus the
reference's (both static: a few mHz), the true differential code delay the rover's pseudorange minus the
reference's, in chips.

Tables (one per T_c): blocks binned by the rover's truth C/N0 (--bin-db wide). Statistics of the f_rr error
and of the code-delay error are over the *detected* blocks (what the receiver outputs):
- det: fraction of all blocks detected;
- bias ± SE: mean f_rr error and its standard error std/sqrt(n);
- std: standard deviation of the f_rr error;
- Eq 3-7: σ_f = (1/T_c)·sqrt(B_d/(C/N0))/(2π) Hz with B_d = 6/T_c (Eq 3-8): the Cramér-Rao bound of a
  tone's frequency over T_c, 6/(C/N0·T_c³) rad²/s²; RMS over the bin's blocks (their C/N0 differ);
- 2-ant: sqrt(CRB(rover C/N0) + CRB(reference C/N0)): the reference's per-millisecond prompt phase wipes the
  rover, so its own phase noise (variance 1/(2·C/N0_ref·1 ms) per period) adds to the rover's
  (1/(2·C/N0_rov·1 ms)): the effective 1/(C/N0) is the sum. It is the bound this receiver can reach; it
  equals Eq 3-7 to within 1 % when the reference is 20 dB stronger and is sqrt(2) larger at equal C/N0;
- ratio: std / 2-ant, ± its standard error; ratio 3-7: std / Eq 3-7;
- >5σ: detected blocks whose error exceeds 5 × 2-ant (outliers: the grid maximum on a noise peak);
- x-corr: detected blocks that `flag_cross_correlation` flags (another satellite's C/A cross-correlation
  line, at their Doppler difference modulo 1 kHz, near the grid; Eq 3-7 assumes white noise only), and
  the ratio without them;
- code std: standard deviation of the differential code-delay error, chips;
- Ĉ/N0−C/N0: mean estimated minus truth rover C/N0, dB.

Precision. The blocks are independent, so a standard deviation from n of them has a relative standard
error of about 1/sqrt(2(n−1)): 10 % from 50 blocks, 5 % from 200, 3.2 % from 500, 2.2 % from 1000; a ±15 %
check at 3 standard errors needs n ≥ 200. At T_c = 100 ms a satellite gives 10 blocks per second, so the
default 20 s × 2-10 (loss, satellite) groups per bin gives 400-2000 blocks a bin (at 200 ms half that, at
50 ms twice). A bin's blocks come from a few groups, so a group-specific excess (below) moves a bin's
ratio by more than its standard error suggests.

Reading the ratio. Three things put it above 1: (1) C/A cross-correlation: another satellite whose Doppler
differs by nearly a multiple of 1 kHz puts a line into the grid (in open-sky-static PRN 22 and PRN 7 beat
at 5 Hz, PRN 23 and PRN 4 at 40 Hz, PRN 4 and PRN 7 at 37 Hz; the 50-bps data spread each line over
±50 Hz); its error is a floor in Hz (a fixed fraction of the signal), so its share grows with C/N0 (PRN
22: 1.3 at 28 dB-Hz, 1.9 at 40 dB-Hz); "ratio w/o x-corr" drops the blocks the receiver flags; (2) the
ML estimate's own excess over the bound at low block SNR: 3-8 % for C/N0·T_c of 12-15 dB, 1-3 % at
15-17 dB, under 1 % above (a white-noise Monte Carlo of the same search gives the same); (3) below detection the
detected blocks are mostly noise peaks, uniform over the ±10 Hz grid (std → 5.8 Hz, ratio < 1).

Detection. Per (loss, PRN), all of whose blocks share one C/N0, the detection rate; the C/N0 below which
it drops under 90 % and 50 % (the highest group below the level, interpolated to the next group above),
next to theory: the statistic of the cell at the true offsets is |sqrt(C/N0·T_c) + w|², w ~ CN(0, 1), so
P_d = Q_1(sqrt(2·C/N0·T_c), sqrt(2·threshold)) (non-central χ² with 2 degrees of freedom), the threshold
of `BlockConfig.threshold`. The needed C/N0 moves by 10·log10 of the T_c ratio (3 dB per
doubling), a little less because the threshold grows with the number of Doppler cells.

Units: C/N0 dB-Hz, Doppler Hz, code chips, T_c ms, losses dB, times s. About 2-4 s of wall time per
simulated second per loss (a third simulation, two thirds processing) on one core: the default 12 losses ×
20 s take 8-14 min; --quick (5 losses × 6 s) 1.5-3 min. The simulations are temporary unless --out; the
per-block table (--blocks-csv) can be printed again with --from-csv.
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import optimize, stats

from indoorgnss.gnss.constants import CA_CHIP_M
from indoorgnss.io.ifdata import open_if
from indoorgnss.io.rinex_nav import read_rinex_nav
from indoorgnss.receiver.block_processing import (
    BlockConfig,
    correlate_stream,
    correlate_streams,
    estimate_blocks,
    flag_cross_correlation,
    replica_from_tracking,
    shift_replica_if,
)
from indoorgnss.runs.receiver import run_receiver
from indoorgnss.sim.presets import preset
from indoorgnss.sim.scenario import scenario_from_dict
from indoorgnss.sim.simulate import simulate

PRESET = "open-sky-static"
DEFAULT_LOSSES_DB = [0, 4, 8, 12, 16, 20, 22, 24, 26, 28, 30, 32]
QUICK_LOSSES_DB = [10, 18, 22, 26, 30]
OUTLIER_SIGMAS = 5.0


def scenario(loss_db: float, duration_s: float, seed: int):
    """Preset open-sky-static, both antennas in "line-of-sight", the rover behind `loss_db` of attenuation."""
    data = preset(PRESET).model_dump()
    data.update(duration_s=duration_s, seed=seed)
    data["reference"].update(environment="line-of-sight")
    data["rover"].update(environment="line-of-sight", extra_loss_db=loss_db)
    return scenario_from_dict(data, source=f"{PRESET}, line of sight, rover -{loss_db:g} dB")


def crb_hz(cn0_dbhz, coherent_s: float):
    """Equations 3-7 and 3-8 in Hz: sqrt(B_d/(C/N0))/T_c/(2π) with B_d = 6/T_c."""
    return np.sqrt(6.0 / (coherent_s**3 * 10.0 ** (np.asarray(cn0_dbhz, dtype=float) / 10.0))) / (2 * math.pi)


def two_antenna_hz(rover_cn0_dbhz, reference_cn0_dbhz, coherent_s: float):
    """The bound with the reference's phase noise: sqrt(CRB(rover) + CRB(reference))."""
    return np.hypot(crb_hz(rover_cn0_dbhz, coherent_s), crb_hz(reference_cn0_dbhz, coherent_s))


def config_for(coherent_ms: float) -> BlockConfig:
    """Table 5.2's grid with non-overlapping blocks of T_c."""
    return BlockConfig(coherent_s=coherent_ms * 1e-3, rate_hz=1e3 / coherent_ms)


def truth_at(truth: pd.DataFrame, blocks: pd.DataFrame) -> pd.DataFrame:
    """The truth of each block (rover and reference C/N0, true f_rr and differential code delay), interpolated
    at its receiver time."""
    out = []
    reference = truth[truth.antenna == "reference"]
    prns = sorted(reference.prn.unique())
    for prn, rows in blocks.groupby("prn"):
        t = rows.receiver_time_s.to_numpy()
        series = {}
        # Distance of each other satellite's Doppler difference to the nearest multiple of the 1-kHz code
        # rate: the beat of the strongest C/A cross-correlation line in this PRN's correlations.
        own = np.interp(t, *_series(reference, prn, "doppler_hz"))
        beats = [
            np.abs((np.interp(t, *_series(reference, other, "doppler_hz")) - own + 500.0) % 1000.0 - 500.0)
            for other in prns
            if other != prn
        ]
        beat = np.min(beats, axis=0) if beats else np.full(len(t), np.inf)
        for antenna in ("reference", "rover"):
            mine = truth[(truth.prn == prn) & (truth.antenna == antenna)].sort_values("t")
            for column in ("cn0_dbhz", "doppler_hz", "pseudorange_m"):
                series[(antenna, column)] = np.interp(t, mine.t, mine[column])
        out.append(
            pd.DataFrame(
                {
                    "truth_cn0_dbhz": series[("rover", "cn0_dbhz")],
                    "truth_reference_cn0_dbhz": series[("reference", "cn0_dbhz")],
                    "truth_frr_hz": series[("rover", "doppler_hz")] - series[("reference", "doppler_hz")],
                    "truth_code_chips": (series[("rover", "pseudorange_m")] - series[("reference", "pseudorange_m")])
                    / CA_CHIP_M,
                    "beat_hz": beat,
                },
                index=rows.index,
            )
        )
    return pd.concat(out)


def _series(table: pd.DataFrame, prn: int, column: str) -> tuple[np.ndarray, np.ndarray]:
    mine = table[table.prn == prn].sort_values("t")
    return mine.t.to_numpy(), mine[column].to_numpy()


def run_loss(loss_db: float, duration_s: float, seed: int, tc_ms: list[float], folder: Path) -> pd.DataFrame:
    """Simulate one loss, process it at every T_c; one row per (T_c, PRN, block) with its errors."""
    started = time.perf_counter()
    result = simulate(scenario(loss_db, duration_s, seed), folder)
    simulated = time.perf_counter() - started
    reference = open_if(result.files["metadata"], stream="reference")
    rover = open_if(result.files["metadata"], stream="rover")
    fs = reference.fs_hz
    count = min(reference.sample_count, rover.sample_count)
    run = run_receiver(reference, navigation=read_rinex_nav(result.files["navigation"]), duration_s=count / fs)
    configs = {tc: config_for(tc) for tc in tc_ms}
    comb = configs[tc_ms[0]]  # correlate_stream uses only the code comb and the chunk length

    def reader(source):
        return lambda first, n: np.ascontiguousarray(
            source.read_samples(first, min(n, count - first)), dtype=np.complex64
        )

    tables: dict[float, list[pd.DataFrame]] = {}
    for _prn, frame in run.tracks.items():
        if len(frame) < 2:
            continue
        replica = replica_from_tracking(frame, fs, reference.if_hz)
        if rover.if_hz == reference.if_hz:
            ref_table, rov_table = correlate_streams([reader(reference), reader(rover)], replica, fs, comb)
        else:
            ref_table = correlate_stream(reader(reference), replica, fs, comb)
            rov_table = correlate_stream(reader(rover), shift_replica_if(replica, rover.if_hz, fs), fs, comb)
        for tc, config in configs.items():
            blocks = estimate_blocks(rov_table, ref_table, replica, fs, config)
            if not blocks.empty:
                tables.setdefault(tc, []).append(blocks)
    if not tables:
        return pd.DataFrame()
    blocks = pd.concat(
        [
            flag_cross_correlation(pd.concat(parts, ignore_index=True), configs[tc]).assign(tc_ms=tc)
            for tc, parts in tables.items()
        ],
        ignore_index=True,
    )
    truth = pd.read_csv(result.files["truth_observations"])
    truth["t"] = np.round(truth.tow_s - truth.tow_s.min(), 6)  # the truth starts at the first sample
    blocks = blocks.join(truth_at(truth, blocks))
    blocks["loss_db"] = loss_db
    blocks["frr_error_hz"] = blocks.differential_doppler_hz - blocks.truth_frr_hz
    blocks["code_error_chips"] = blocks.differential_code_chips - blocks.truth_code_chips
    blocks["cn0_error_db"] = blocks.cn0_dbhz - blocks.truth_cn0_dbhz
    blocks["crb_hz"] = crb_hz(blocks.truth_cn0_dbhz, 1e-3 * blocks.tc_ms)
    blocks["two_antenna_hz"] = two_antenna_hz(
        blocks.truth_cn0_dbhz, blocks.truth_reference_cn0_dbhz, 1e-3 * blocks.tc_ms
    )
    print(
        f"loss {loss_db:g} dB: simulated {duration_s:g} s in {simulated:.0f} s, processed in "
        f"{time.perf_counter() - started - simulated:.0f} s; {len(run.tracks)} channels, rover C/N0 "
        f"{blocks.truth_cn0_dbhz.min():.1f}-{blocks.truth_cn0_dbhz.max():.1f} dB-Hz",
        file=sys.stderr,
        flush=True,
    )
    return blocks


def fmt(value, digits: int) -> str:
    return "–" if value is None or not np.isfinite(value) else f"{value:.{digits}f}"


def markdown(headers: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---:" for _ in headers) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def accuracy_table(blocks: pd.DataFrame, bin_db: float, min_blocks: int = 10) -> str:
    headers = [
        "C/N0 bin (dB-Hz)",
        "blocks",
        "det",
        "bias ± SE (Hz)",
        "std (Hz)",
        "Eq 3-7 σ (Hz)",
        "2-ant σ (Hz)",
        "ratio ± SE",
        "ratio 3-7",
        ">5σ",
        "x-corr",
        "ratio w/o x-corr",
        "code std (chips)",
        "Ĉ/N0−C/N0 (dB)",
    ]
    rows = []
    low = np.floor(blocks.truth_cn0_dbhz / bin_db) * bin_db
    for edge, group in blocks.groupby(low):
        detected = group[group.detected]
        n = len(detected)
        if len(group) < min_blocks:
            continue
        row = [f"{edge:.1f}–{edge + bin_db:.1f}", len(group), f"{len(detected) / len(group):.3f}"]
        if n >= 2:
            error = detected.frr_error_hz
            std = error.std(ddof=1)
            sigma_crb = math.sqrt(np.mean(detected.crb_hz**2))
            sigma_two = math.sqrt(np.mean(detected.two_antenna_hz**2))
            ratio = std / sigma_two
            outliers = int(np.sum(np.abs(error) > OUTLIER_SIGMAS * detected.two_antenna_hz))
            near = detected.cross_correlation_prn != 0
            clean = detected[~near]
            clean_ratio = (
                f"{clean.frr_error_hz.std(ddof=1) / math.sqrt(np.mean(clean.two_antenna_hz**2)):.3f}"
                if len(clean) >= 2
                else "–"
            )
            row += [
                f"{error.mean():+.4f} ± {std / math.sqrt(n):.4f}",
                fmt(std, 4),
                fmt(sigma_crb, 4),
                fmt(sigma_two, 4),
                f"{ratio:.3f} ± {ratio / math.sqrt(2 * (n - 1)):.3f}",
                f"{std / sigma_crb:.3f}",
                outliers,
                int(near.sum()),
                clean_ratio,
                fmt(detected.code_error_chips.std(ddof=1), 4),
                f"{detected.cn0_error_db.mean():+.2f}",
            ]
        else:
            row += ["–"] * 11
        rows.append(row)
    return markdown(headers, rows)


def detection_probability(cn0_dbhz: float, coherent_s: float, threshold: float) -> float:
    snr = coherent_s * 10.0 ** (cn0_dbhz / 10.0)
    return float(stats.ncx2.sf(2 * threshold, 2, 2 * snr))


def theory_cn0(level: float, coherent_s: float, threshold: float) -> float:
    """The C/N0 at which the true cell's statistic exceeds the threshold with probability `level`."""
    return optimize.brentq(lambda c: detection_probability(c, coherent_s, threshold) - level, -10.0, 60.0)


def crossing(groups: pd.DataFrame, level: float) -> float:
    """The C/N0 below which the detection rate of the (loss, PRN) groups drops under `level`: between the
    highest group under the level and the next group above it (linear interpolation)."""
    groups = groups.sort_values("cn0")
    below = groups[groups.rate < level]
    if below.empty:
        return -math.inf
    worst = below.iloc[-1]
    above = groups[groups.cn0 > worst.cn0]
    if above.empty:
        return math.inf
    nxt = above.iloc[0]
    if nxt.rate == worst.rate:
        return float(worst.cn0)
    return float(worst.cn0 + (level - worst.rate) * (nxt.cn0 - worst.cn0) / (nxt.rate - worst.rate))


def detection_table(blocks: pd.DataFrame, tc_ms: list[float]) -> str:
    headers = [
        "T_c (ms)",
        "threshold",
        "C/N0 at det 90 % (dB-Hz)",
        "theory 90 %",
        "C/N0 at det 50 %",
        "theory 50 %",
        "shift 90 % vs previous T_c (dB)",
        "10·log10 T_c ratio (dB)",
    ]
    rows = []
    previous = None
    for tc in tc_ms:
        mine = blocks[blocks.tc_ms == tc]
        groups = (
            mine.groupby(["loss_db", "prn"])
            .agg(cn0=("truth_cn0_dbhz", "mean"), rate=("detected", "mean"))
            .reset_index()
        )
        threshold = config_for(tc).threshold()
        at90, at50 = crossing(groups, 0.9), crossing(groups, 0.5)
        shift = "" if previous is None else fmt(previous[1] - at90, 1)
        ratio = "" if previous is None else fmt(10 * math.log10(tc / previous[0]), 1)
        rows.append(
            [
                f"{tc:g}",
                f"{threshold:.2f}",
                fmt(at90, 1),
                fmt(theory_cn0(0.9, tc * 1e-3, threshold), 1),
                fmt(at50, 1),
                fmt(theory_cn0(0.5, tc * 1e-3, threshold), 1),
                shift,
                ratio,
            ]
        )
        previous = (tc, at90)
    return markdown(headers, rows)


def report(blocks: pd.DataFrame, losses, seconds: float, tc_ms, bin_db: float, started: float) -> None:
    print(
        f"# Reference-rover differential Doppler accuracy ({PRESET}, line of sight, rover losses "
        f"{', '.join(f'{x:g}' for x in losses)} dB, {seconds:.0f} s each, non-overlapping blocks)\n"
    )
    for tc in tc_ms:
        mine = blocks[blocks.tc_ms == tc]
        print(f"## T_c = {tc:g} ms ({len(mine)} blocks; statistics over detected blocks; ratio = std / 2-ant σ)\n")
        print(accuracy_table(mine, bin_db))
        print()
    print("## Where detection starts to fail (per loss and PRN; theory: the true cell's statistic, P_fa 1e-3)\n")
    print(detection_table(blocks, tc_ms))
    print(f"\n(total {time.perf_counter() - started:.0f} s)")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "--quick",
        action="store_true",
        help=f"a short run: losses {' '.join(map(str, QUICK_LOSSES_DB))} dB, 6 s each (1.5-3 min)",
    )
    parser.add_argument(
        "--seconds", type=float, default=None, help="simulated duration per loss, s (default 20; 6 with --quick)"
    )
    parser.add_argument(
        "--losses",
        type=float,
        nargs="+",
        default=None,
        help=f"rover attenuations extra_loss_db, dB (default {' '.join(map(str, DEFAULT_LOSSES_DB))})",
    )
    parser.add_argument(
        "--tc",
        type=float,
        nargs="+",
        default=[50.0, 100.0, 200.0],
        help="coherent integration times T_c, ms (20 to 500; default 50 100 200)",
    )
    parser.add_argument("--bin-db", type=float, default=2.5, help="width of the C/N0 bins, dB (default 2.5)")
    parser.add_argument(
        "--seed", type=int, default=1, help="simulator seed of the first loss; loss i uses seed + i (default 1)"
    )
    parser.add_argument(
        "--out", type=Path, default=None, help="keep each loss's simulation in OUT/loss_<dB> (default: temporary)"
    )
    parser.add_argument(
        "--blocks-csv", type=Path, default=None, help="write every block with its truth and errors to this CSV"
    )
    parser.add_argument(
        "--from-csv",
        type=Path,
        default=None,
        help="print the tables of an earlier run's --blocks-csv file instead of simulating",
    )
    args = parser.parse_args()
    seconds = args.seconds if args.seconds is not None else (6.0 if args.quick else 20.0)
    losses = args.losses if args.losses is not None else (QUICK_LOSSES_DB if args.quick else DEFAULT_LOSSES_DB)
    tc_ms = sorted(args.tc)
    started = time.perf_counter()
    if args.from_csv is not None:
        blocks = pd.read_csv(args.from_csv)
        losses, tc_ms = sorted(blocks.loss_db.unique()), sorted(blocks.tc_ms.unique())
        seconds = blocks.groupby(["loss_db", "prn", "tc_ms"]).receiver_time_s.max().max()
        report(blocks, losses, seconds, tc_ms, args.bin_db, started)
        return 0
    tables = []
    for i, loss in enumerate(losses):
        if args.out is not None:
            folder = args.out / f"loss_{loss:g}"
            tables.append(run_loss(loss, seconds, args.seed + i, tc_ms, folder))
        else:
            folder = Path(tempfile.mkdtemp(prefix=f"rr_accuracy_{loss:g}_"))
            try:
                tables.append(run_loss(loss, seconds, args.seed + i, tc_ms, folder))
            finally:
                shutil.rmtree(folder, ignore_errors=True)
    blocks = pd.concat([t for t in tables if not t.empty], ignore_index=True)
    if args.blocks_csv is not None:
        blocks.to_csv(args.blocks_csv, index=False)
    report(blocks, losses, seconds, tc_ms, args.bin_db, started)
    return 0


if __name__ == "__main__":
    sys.exit(main())
