"""Accuracy of the standard receiver on simulated open-sky data: what the tracking loops,
the pseudoranges and the positions deliver against the simulator's truth, next to theory.

    .venv/bin/python benchmarks/open_sky_accuracy.py [--quick] [--cn0 DBHZ ...] [--sweep-duration S] [--pvt-duration S]

(a) Doppler jitter versus C/N0. The simulator (`sim.simulate`) runs preset open-sky-static with its open-sky
    C/N0 model made flat (`cn0_model`: zenith_cn0_dbhz = the C/N0, horizon_drop_db = 0, so every satellite
    gets that C/N0 at every elevation, give or take the outdoor environment's ±0.6 dB static Rician gain).
    As in tests/receiver/test_tracking.py, the loops lock at 45 dB-Hz and the C/N0 then steps to the
    value under test: the reference stream of a 45 dB-Hz recording feeds the channels until --step-time,
    the reference stream of the recording at the test C/N0 (same scenario and seed, so the same geometry,
    clock, data bits and noise; only the amplitudes differ) from then on. The channels start from a
    search around the truth Doppler (±250 Hz, 10 ms × 10, every code delay). Doppler error = the channel's
    `doppler_hz` (the NCO frequency of the next integration) minus the truth Doppler at the middle of that
    integration; its standard deviation over the window from step + 1.2 s to the end, in the PLL state
    with 20-ms integrations, is compared with thesis Equation 3-5, with B_d from Equation 3-6 computed for
    our discrete loop (`_core.pll_doppler_bandwidth`, the same functions as the tracking test). Also: how many
    channels reach the PLL state when tracked from a search at the test C/N0 itself (pull-in without the lock).
(b) Pseudorange errors of the standard receiver (`runs.receiver.run_receiver`, cold acquisition) on
    open-sky-static with its elevation-dependent C/N0, against truth_observations.csv, after removing the
    per-epoch common part (the receiver clock), per satellite and pooled, next to the DLL thermal noise
    λc·sqrt(B_n·D/(2·C/N0)) with D the early-to-late spacing (the comparison of
    tests/runs/test_receiver_run.py, which writes d = 0.5 chip, the early or late offset).
(c) Position errors of the PVT of the same run against the truth trajectory (`positioning.evaluate`).

Units: C/N0 dB-Hz, Doppler Hz, ranges and positions m, times s.
"""

from __future__ import annotations

import argparse
import math
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from indoorgnss import _core
from indoorgnss.gnss.constants import CA_CHIP_M, GPS_L1_HZ
from indoorgnss.io.ifdata import open_if
from indoorgnss.io.rinex_nav import read_rinex_nav
from indoorgnss.io.sources import SampleSource
from indoorgnss.positioning.evaluate import enu_errors, evaluate
from indoorgnss.positioning.wls import SolverConfig
from indoorgnss.receiver.acquisition import AcquisitionSettings, AssistWindow, acquire_source
from indoorgnss.receiver.tracking import STATE_PLL, TrackingConfig, track
from indoorgnss.runs.receiver import run_receiver
from indoorgnss.sim.presets import preset
from indoorgnss.sim.scenario import scenario_from_dict
from indoorgnss.sim.simulate import simulate

PRESET = "open-sky-static"
LOCK_CN0_DBHZ = 45.0
"""C/N0 at which the loops lock before the step (as the tracking test)."""
SETTLE_S = 1.2
"""Time after the step before the window opens: the loop transient and the 1-s NWPR C/N0 window."""
CODE_PERIOD_HZ = 1000.0
"""C/A code repetition rate: the cross-correlation of two satellites has lines at their Doppler difference
plus multiples of it."""
TRUTH_RATE_HZ = 100.0
"""Rate of the sweep's truth_observations.csv (the Doppler truth is interpolated linearly between rows; the
oscillator's random-walk drift is piecewise linear on a 10-ms grid, so 100 Hz rows interpolate it exactly)."""
CONFIDENCE_Z = 1.96
"""95 % two-sided normal quantile for the confidence interval of a standard deviation."""


class SteppedSource(SampleSource):
    """An IfSource-like reader that returns the samples of `before` up to sample `switch` and those of
    `after` from there on: two recordings of one scenario that differ only in C/N0 make a C/N0 step with
    continuous code, carrier and data bits. What `receiver.tracking.track` needs: fs_hz, if_hz,
    sample_count, read_samples."""

    def __init__(self, before, after, switch: int):
        self.before, self.after, self.switch = before, after, int(switch)
        self.fs_hz, self.if_hz = after.fs_hz, after.if_hz
        self.sample_count = min(before.sample_count, after.sample_count)

    def read_samples(self, start: int, count: int) -> np.ndarray:
        head = max(0, min(count, self.switch - start))
        parts = []
        if head:
            parts.append(self.before.read_samples(start, head))
        if count > head:
            parts.append(self.after.read_samples(start + head, count - head))
        if not parts:
            return np.zeros(0, dtype=np.complex64)
        return np.concatenate(parts) if len(parts) > 1 else parts[0]


def flat_cn0_scenario(cn0_dbhz: float, duration_s: float, seed: int):
    """Preset open-sky-static with every satellite at `cn0_dbhz` (flat open-sky C/N0 model) and the truth
    written at TRUTH_RATE_HZ."""
    data = preset(PRESET).model_dump()
    data.update(
        duration_s=duration_s,
        seed=seed,
        observation_rate_hz=TRUTH_RATE_HZ,
        cn0_model={"zenith_cn0_dbhz": cn0_dbhz, "horizon_drop_db": 0.0},
    )
    return scenario_from_dict(data, source=f"{PRESET} at {cn0_dbhz:g} dB-Hz")


def reference_truth(result) -> pd.DataFrame:
    """The reference antenna's rows of truth_observations.csv with t = seconds from the first sample."""
    truth = pd.read_csv(result.files["truth_observations"])
    truth = truth[truth.antenna == "reference"].copy()
    truth["t"] = np.round(truth.tow_s - truth.tow_s.min(), 6)  # the truth starts at the first sample
    return truth


def assisted_acquisition(source, truth: pd.DataFrame, prns):
    """A search around the truth Doppler at the first sample (±250 Hz, 10 ms × 10, every code delay)."""
    first = truth[truth.t == 0].set_index("prn")
    windows = [AssistWindow(prn, float(first.doppler_hz[prn]), 250.0) for prn in prns]
    return acquire_source(source, prns, AcquisitionSettings(coherent_ms=10, noncoherent=10), windows=windows)


def doppler_errors(frame: pd.DataFrame, truth_prn: pd.DataFrame, fs_hz: float, window_start_s: float):
    """Doppler error (Hz) of one channel's integrations ending after `window_start_s`, or None when the
    channel was not in the PLL state with 20-ms integrations throughout the window."""
    window = frame[frame.time_s > window_start_s]
    if window.empty or not ((window.state == STATE_PLL) & (window.integration_ms == 20)).all():
        return None
    # doppler_hz is the NCO frequency of the next integration: compare with the truth at its middle.
    middle_s = (window.epoch_sample.to_numpy(float) + window.integration_ms.to_numpy() * 0.5e-3 * fs_hz) / fs_hz
    return window.doppler_hz.to_numpy() - np.interp(middle_s, truth_prn.t, truth_prn.doppler_hz)


def effective_count(errors: list[np.ndarray], max_lag: int = 25) -> float:
    """Number of independent samples behind the pooled standard deviation of `errors` (one array per
    channel), N_eff = N / (1 + 2 Σ_{k≥1} ρ_k²).

    For a stationary Gaussian sequence, var(σ̂²) ≈ (2σ⁴/N)·Σ_k ρ_k², so σ̂ has a relative standard error of
    1/sqrt(2·N_eff); a ±10 % estimate at 95 % needs 1.96/sqrt(2·N_eff) ≤ 0.1, i.e. N_eff ≥ 192. The
    Doppler errors are correlated over about 1/B_d (B_d = 45.7 Hz: 22 ms, one 20-ms integration), but the
    discrete third-order loop at B_n·T = 0.3 rings over a few integrations (ρ_2 ≈ −0.4), so ρ_k is measured
    on the errors themselves (pooled over channels, lags up to `max_lag` integrations = 0.5 s) rather than
    assumed zero."""
    centred = [e - e.mean() for e in errors if e.size > max_lag + 1]
    n = sum(e.size for e in errors)
    if not centred:
        return float(n)
    variance = sum(np.sum(e * e) for e in centred) / sum(e.size for e in centred)
    rho2 = 0.0
    for k in range(1, max_lag + 1):
        rho = sum(np.sum(e[:-k] * e[k:]) for e in centred) / sum(e.size - k for e in centred) / variance
        rho2 += rho * rho
    return n / (1.0 + 2.0 * rho2)


def cross_correlation_gap_hz(doppler_hz: dict[int, float]) -> dict[int, float]:
    """For each PRN, the distance (Hz) from its Doppler difference to every other satellite to the nearest
    multiple of the 1-kHz code rate: the beat frequency of the strongest C/A cross-correlation line that
    reaches its prompt correlator."""
    gaps = {}
    for prn, f in doppler_hz.items():
        beats = [
            abs((f - g + CODE_PERIOD_HZ / 2) % CODE_PERIOD_HZ - CODE_PERIOD_HZ / 2)
            for other, g in doppler_hz.items()
            if other != prn
        ]
        gaps[prn] = min(beats) if beats else math.inf
    return gaps


def markdown(headers: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(str(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def _pooled_std(errors: list[np.ndarray]) -> float:
    """Standard deviation about each channel's own mean, pooled over channels."""
    return math.sqrt(sum(np.sum((e - e.mean()) ** 2) for e in errors) / sum(e.size for e in errors))


def doppler_sweep(cn0_values, duration_s: float, step_s: float, seed: int, folder: Path, config: TrackingConfig):
    """Rows of table (a) and the per-channel detail."""
    t_s = config.coherent_ms * 1e-3
    bd_hz = _core.pll_doppler_bandwidth(config.pll_order, config.pll_bandwidth_hz, t_s)
    lock = simulate(flat_cn0_scenario(LOCK_CN0_DBHZ, duration_s, seed), folder / "lock")
    lock_source = open_if(lock.files["metadata"], stream="reference")
    lock_truth = reference_truth(lock)
    found = assisted_acquisition(lock_source, lock_truth, lock.prns)
    start = lock_truth[lock_truth.t == 0].set_index("prn")
    times = np.sort(lock_truth.t.unique())
    middle = lock_truth[lock_truth.t == times[len(times) // 2]].set_index("prn")
    gaps = cross_correlation_gap_hz(middle.doppler_hz.to_dict())
    # A beat within 1/T (50 Hz) of the carrier passes the 20-ms integration (the main lobe of its sinc).
    clean = {prn for prn, gap in gaps.items() if gap >= 1.0 / t_s}
    rows, detail = [], []
    window_start_s = step_s + SETTLE_S
    for cn0 in cn0_values:
        if cn0 == LOCK_CN0_DBHZ:
            result, truth, source = lock, lock_truth, lock_source
        else:
            result = simulate(flat_cn0_scenario(cn0, duration_s, seed), folder / f"cn0_{cn0:g}")
            truth = reference_truth(result)
            source = open_if(result.files["metadata"], stream="reference")
        stepped = SteppedSource(lock_source, source, round(step_s * source.fs_hz))
        tracks = track(stepped, None, None, found, None, config)
        # Pull-in at this C/N0 from a search at this C/N0 (no lock at 45 dB-Hz first).
        direct = assisted_acquisition(source, truth, result.prns)
        direct_tracks = track(source, None, None, direct, None, config)
        pulled_in = sum(
            1
            for f in direct_tracks.values()
            if not f.empty and f.state.iloc[-1] == STATE_PLL and f.integration_ms.iloc[-1] == 20
        )
        errors_all, errors_clean, predicted_var, predicted_var_clean, estimates, applied = [], [], [], [], [], []
        in_lock = 0
        for prn, frame in sorted(tracks.items()):
            truth_prn = truth[truth.prn == prn]
            error = None if frame.empty else doppler_errors(frame, truth_prn, source.fs_hz, window_start_s)
            if error is None:
                detail.append((cn0, prn, gaps[prn], None))
                continue
            in_lock += 1
            window = truth_prn[truth_prn.t > window_start_s]
            true_cn0 = float(10 * np.log10(np.mean(10 ** (window.cn0_dbhz / 10))))
            sigma = _core.doppler_std_eq_3_5_hz(bd_hz, t_s, true_cn0)
            errors_all.append(error)
            predicted_var.append(sigma**2 * error.size)
            if prn in clean:
                errors_clean.append(error)
                predicted_var_clean.append(sigma**2 * error.size)
                estimates.append(frame[frame.time_s > window_start_s].cn0_dbhz.mean())
                applied.append(true_cn0)
            detail.append((cn0, prn, gaps[prn], (float(np.std(error)), sigma, float(np.mean(error)))))
        row = {
            "cn0": cn0,
            "channels": len(tracks),
            "in_lock": in_lock,
            "pulled_in": pulled_in,
            "detected_direct": sum(r.detected for r in direct),
        }
        if errors_clean:
            n = sum(e.size for e in errors_clean)
            n_eff = effective_count(errors_clean)
            measured = _pooled_std(errors_clean)
            predicted = math.sqrt(sum(predicted_var_clean) / n)
            half = CONFIDENCE_Z / math.sqrt(2 * n_eff)
            row.update(
                n=n,
                n_eff=n_eff,
                measured=measured,
                predicted=predicted,
                ratio=measured / predicted,
                ratio_low=measured * (1 - half) / predicted,
                ratio_high=measured * (1 + half) / predicted,
                mean=float(np.mean(np.concatenate(errors_clean))),
                cn0_est=float(np.mean(estimates)),
                cn0_true=float(np.mean(applied)),
                clean_channels=len(errors_clean),
            )
        if errors_all:
            n_all = sum(e.size for e in errors_all)
            row.update(
                measured_all=_pooled_std(errors_all),
                ratio_all=_pooled_std(errors_all) / math.sqrt(sum(predicted_var) / n_all),
            )
        rows.append(row)
        if result is not lock:
            shutil.rmtree(result.out_dir, ignore_errors=True)  # 0.5 GB a recording
    return rows, detail, bd_hz, gaps, clean, start


def pseudorange_and_position(duration_s: float, seed: int, folder: Path, config: TrackingConfig):
    """Tables (b) and (c) from one run of the standard receiver on open-sky-static."""
    data = preset(PRESET).model_dump()
    data.update(duration_s=duration_s, seed=seed)
    scenario = scenario_from_dict(data, source=PRESET)
    result = simulate(scenario, folder / "pvt")
    source = open_if(result.files["metadata"], stream="reference")
    run = run_receiver(
        source,
        navigation=read_rinex_nav(result.files["navigation"]),
        tracking=config,
        solver=SolverConfig(cn0_mask_dbhz=None, elevation_mask_deg=0),
    )
    truth = reference_truth(result)
    truth["t"] = np.round(truth.t, 3)
    observations = run.observations.assign(t=np.round(run.observations.receiver_time_s, 3))
    merged = observations.merge(
        truth[["t", "prn", "pseudorange_m", "cn0_dbhz", "elevation_deg", "doppler_hz"]],
        on=["t", "prn"],
        suffixes=("", "_true"),
    )
    difference = merged.pseudorange_m - merged.pseudorange_m_true
    common = difference.groupby(merged.t).mean()  # per epoch: the receiver clock, m
    merged = merged.assign(error=difference - difference.groupby(merged.t).transform("mean"))
    # DLL thermal noise at the applied C/N0, early-to-late spacing D (chips), m².
    spacing = 2 * config.correlator_offset_chips
    variance = CA_CHIP_M**2 * config.dll_bandwidth_hz * spacing / (2 * 10 ** (merged.cn0_dbhz_true / 10))
    # Removing the per-epoch mean of N independent errors leaves σ_i²(1 − 2/N) + Σ_j σ_j² / N² for satellite i.
    satellites = merged.groupby("t").prn.transform("size")
    after = variance * (1 - 2 / satellites) + variance.groupby(merged.t).transform("sum") / satellites**2
    merged = merged.assign(variance=variance, variance_after=after)
    rows = []

    gaps = cross_correlation_gap_hz(merged.groupby("prn").doppler_hz_true.mean().to_dict())

    def row(label, epochs, elevation="", applied="", measured="", slide="", gap=""):
        rms = float(np.sqrt(np.mean(epochs.error**2)))
        predicted = float(np.sqrt(epochs.variance.mean()))
        predicted_after = float(np.sqrt(epochs.variance_after.mean()))
        # The DLL's errors are correlated over about 1/(4·B_n) = 0.125 s, a few 10-Hz epochs: lags up to 1 s.
        n_eff = sum(effective_count([e.error.to_numpy()], max_lag=10) for _, e in epochs.groupby("prn"))
        half = CONFIDENCE_Z / math.sqrt(2 * n_eff)
        ratio = rms / predicted_after
        return [
            label,
            elevation,
            applied,
            measured,
            slide,
            gap,
            len(epochs),
            f"{n_eff:.0f}",
            f"{epochs.error.mean():+.2f}",
            f"{epochs.error.std():.2f}",
            f"{rms:.2f}",
            f"{predicted:.2f}",
            f"{predicted_after:.2f}",
            f"{ratio:.2f}",
            f"{ratio * (1 - half):.2f}–{ratio * (1 + half):.2f}",
        ]

    for prn, epochs in merged.groupby("prn"):
        # The code moves over the sample grid at f_D·fs/f_L1 samples/s (code Doppler × samples per chip).
        slide = abs(epochs.doppler_hz_true.mean()) * source.fs_hz / GPS_L1_HZ
        rows.append(
            row(
                prn,
                epochs,
                f"{epochs.elevation_deg.mean():.0f}",
                f"{10 * np.log10(np.mean(10 ** (epochs.cn0_dbhz_true / 10))):.1f}",
                f"{epochs.cn0_dbhz.mean():.1f}",
                f"{slide:.1f}",
                f"{gaps[prn]:.0f}",
            )
        )
    rows.append(row("pooled", merged))
    trajectory = pd.read_csv(result.files["truth_trajectory"])
    trajectory = trajectory[trajectory.antenna == "reference"]
    errors = enu_errors(run.pvt, trajectory)
    summary = evaluate(run.pvt, trajectory)
    norm = np.linalg.norm(errors, axis=1)
    position = {
        "epochs": len(run.pvt),
        "compared": summary.compared,
        "availability": summary.availability,
        "rms": summary.rms_3d_m,
        "median": float(np.median(norm)),
        "p95": float(np.percentile(norm, 95)),
        "max": float(norm.max()),
        "horizontal": summary.rms_horizontal_m,
        "vertical": summary.rms_vertical_m,
        "mean_enu": errors.mean(axis=0),
    }
    return rows, position, run, common, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="shorter runs: a 7-s sweep and a 14-s PVT run")
    parser.add_argument(
        "--cn0",
        type=float,
        nargs="+",
        default=[25.0, 27.5, 30.0, 35.0, 40.0, 45.0, 50.0],
        help="C/N0 values of the Doppler sweep, dB-Hz (default 25 27.5 30 35 40 45 50)",
    )
    parser.add_argument(
        "--sweep-duration",
        type=float,
        default=None,
        help="length of each sweep recording, s (default 12; 7 with --quick)",
    )
    parser.add_argument(
        "--step-time",
        type=float,
        default=3.0,
        help="time at which the C/N0 steps from 45 dB-Hz to the test value, s (default 3)",
    )
    parser.add_argument(
        "--pvt-duration",
        type=float,
        default=None,
        help="length of the pseudorange and position run, s (default 60; 14 with --quick)",
    )
    parser.add_argument("--seed", type=int, default=1, help="simulator seed (default 1)")
    args = parser.parse_args()
    sweep_s = args.sweep_duration or (7.0 if args.quick else 12.0)
    pvt_s = args.pvt_duration or (14.0 if args.quick else 60.0)
    if sweep_s < args.step_time + SETTLE_S + 1.0:
        parser.error(f"--sweep-duration must be at least --step-time + {SETTLE_S + 1.0:g} s")
    config = TrackingConfig()
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        rows, detail, bd_hz, gaps, clean, start = doppler_sweep(
            args.cn0, sweep_s, args.step_time, args.seed, folder, config
        )
        sweep_done = time.perf_counter()
        pr_rows, position, run, common, result = pseudorange_and_position(pvt_s, args.seed, folder, config)
    finished = time.perf_counter()

    t_s = config.coherent_ms * 1e-3
    print(f"## (a) Doppler jitter versus C/N0 ({sweep_s - args.step_time - SETTLE_S:g}-s window per C/N0)\n")
    print(
        f"Simulator: preset {PRESET} with a flat open-sky C/N0 (scenario field cn0_model), {len(start)} satellites, "
        f"seed {args.seed}, {sweep_s:g} s, reference stream; locked at {LOCK_CN0_DBHZ:g} dB-Hz, C/N0 stepped to the "
        f"value at {args.step_time:g} s, window from {args.step_time + SETTLE_S:g} s to the end (PLL state, "
        f"{config.coherent_ms}-ms integrations). Loop: PLL order {config.pll_order}, {config.pll_bandwidth_hz:g} Hz, "
        f"T = {config.coherent_ms} ms; B_d (Eq 3-6, discrete loop with its one-integration delay) = {bd_hz:.1f} Hz. "
        f"Eq 3-5 at each channel's applied C/N0 (simulator truth, ±0.6 dB about the nominal value).\n"
    )
    print(
        f"Channels compared with Eq 3-5: PRN {', '.join(str(p) for p in sorted(clean))} — the others "
        f"(PRN {', '.join(str(p) for p in sorted(set(gaps) - clean))}) have another satellite whose Doppler is "
        f"within 1/T = {1 / t_s:g} Hz of theirs modulo 1 kHz, so a C/A cross-correlation line falls inside the "
        "loop; they are in the 'all channels' columns.\n"
    )
    headers = [
        "C/N0 (dB-Hz)",
        "measured C/N0 (dB-Hz)",
        "channels in lock",
        "samples",
        "independent samples",
        "σ_f measured (Hz)",
        "σ_f Eq 3-5 (Hz)",
        "ratio",
        "ratio 95% CI",
        "mean error (Hz)",
        "σ_f all channels (Hz)",
        "ratio all channels",
        "PLL from pull-in at this C/N0",
    ]
    table = []
    for r in rows:
        pull = f"{r['pulled_in']} of {r['detected_direct']} detected"
        lock_text = f"{r['in_lock']} of {r['channels']}"
        if "measured" not in r:
            table.append([f"{r['cn0']:g}", "–", lock_text, 0, "–", "–", "–", "–", "–", "–", "–", "–", pull])
            continue
        table.append(
            [
                f"{r['cn0']:g}",
                f"{r['cn0_est']:.1f}",
                lock_text,
                r["n"],
                f"{r['n_eff']:.0f}",
                f"{r['measured']:.3f}",
                f"{r['predicted']:.3f}",
                f"{r['ratio']:.2f}",
                f"{r['ratio_low']:.2f}–{r['ratio_high']:.2f}",
                f"{r['mean']:+.3f}",
                f"{r['measured_all']:.3f}",
                f"{r['ratio_all']:.2f}",
                pull,
            ]
        )
    print(markdown(headers, table))
    print(
        "\n'measured C/N0' is the channels' NWPR estimate over the window (mean); 'independent samples' is "
        "N/(1 + 2Σρ_k²) (see effective_count); 'PLL from pull-in' counts the channels in the PLL state with "
        "20-ms integrations at the end of the recording when tracked from a search at that C/N0 instead of "
        "the 45 dB-Hz lock.\n"
    )
    ratios = {(cn0, prn): ("lost" if v is None else f"{v[0] / v[1]:.2f}") for cn0, prn, _, v in detail}
    per_prn = [
        [prn, f"{start.doppler_hz[prn]:.0f}", f"{gaps[prn]:.0f}", "yes" if prn in clean else "no"]
        + [ratios.get((cn0, prn), "–") for cn0 in args.cn0]
        for prn in sorted(gaps)
    ]
    print("Per channel: σ_f measured / Eq 3-5 ('lost': not in the PLL state throughout the window):\n")
    print(
        markdown(
            ["PRN", "Doppler (Hz)", "nearest cross-correlation beat (Hz)", "compared"]
            + [f"{cn0:g} dB-Hz" for cn0 in args.cn0],
            per_prn,
        )
    )

    print(f"\n## (b) Pseudorange errors ({pvt_s:g} s of {PRESET}, elevation-dependent C/N0, seed {args.seed})\n")
    print(
        f"Standard receiver (run_receiver: cold acquisition, tracking, frame sync, observables at 10 Hz), "
        f"reference stream; {len(run.observations)} observations. Error = pseudorange − truth, minus its mean over "
        f"the satellites of each epoch (the receiver clock; that common part: mean {common.mean():+.1f} m, "
        f"std {common.std():.2f} m over {len(common)} epochs). DLL: order {config.dll_order}, "
        f"B_n = {config.dll_bandwidth_hz:g} Hz, early-late spacing D = {2 * config.correlator_offset_chips:g} chip, "
        f"σ = λc·sqrt(B_n·D/(2·C/N0)) at the applied C/N0; 'after common removal' is that σ propagated through "
        f"the subtraction of the per-epoch mean (σ_i²(1 − 2/N) + Σσ_j²/N²).\n"
    )
    print(
        markdown(
            [
                "PRN",
                "elevation (deg)",
                "applied C/N0 (dB-Hz)",
                "measured C/N0 (dB-Hz)",
                "code slide over the samples (samples/s)",
                "nearest cross-correlation beat (Hz)",
                "epochs",
                "independent samples",
                "mean (m)",
                "std (m)",
                "RMS (m)",
                "DLL σ (m)",
                "DLL σ after common removal (m)",
                "RMS / prediction",
                "ratio 95% CI",
            ],
            pr_rows,
        )
    )
    print(
        f"\n(With the early or late offset d = {config.correlator_offset_chips:g} chip in place of the early-late spacing D, "
        "as tests/runs/test_receiver_run.py writes it, every prediction would be 1/√2 of the above. The RMS is over "
        "the epochs; 'independent samples' as in (a), per satellite with lags up to 1 s. 'Code slide': how fast the "
        "code delay moves over the sample grid; below the DLL bandwidth the small bias of the sampled correlators "
        "that depends on the code's sub-sample alignment is not averaged out. 'Beat': as in (a), the frequency at "
        "which another satellite's C/A cross-correlation line reaches this channel.)"
    )

    print("\n## (c) Position errors (same run, code-only WLS, identical weighting, no masks)\n")
    print(
        markdown(
            [
                "epochs solved",
                "compared with truth",
                "availability",
                "3D RMS (m)",
                "3D median (m)",
                "3D 95% (m)",
                "3D max (m)",
                "horizontal RMS (m)",
                "vertical RMS (m)",
                "mean E/N/U (m)",
            ],
            [
                [
                    position["epochs"],
                    position["compared"],
                    f"{100 * position['availability']:.1f} %",
                    f"{position['rms']:.2f}",
                    f"{position['median']:.2f}",
                    f"{position['p95']:.2f}",
                    f"{position['max']:.2f}",
                    f"{position['horizontal']:.2f}",
                    f"{position['vertical']:.2f}",
                    "/".join(f"{v:+.2f}" for v in position["mean_enu"]),
                ]
            ],
        )
    )
    print(
        f"\n(sweep {sweep_done - started:.0f} s, pseudorange and position run {finished - sweep_done:.0f} s, "
        f"total {finished - started:.0f} s)"
    )


if __name__ == "__main__":
    main()
