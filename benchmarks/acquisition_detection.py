"""Detection probability and false-alarm rate of the acquisition versus C/N0, by Monte Carlo, next to
the theoretical curves (central and non-central chi-square), for 1 ms x 10 and 10 ms x 10.

    .venv/bin/python benchmarks/acquisition_detection.py [--trials N] [--pfa P]

Theory: "Pd theory" averages the nearest cell's non-central chi-square law over uniform code and
Doppler offsets (a lower bound: the neighbouring cells also hold signal); "Pd no loss" puts the signal
in the cell centre (an upper bound). The searched windows differ (±10 kHz at 1 ms, ±2 kHz at 10 ms,
to keep the run short) and so do their cell counts and thresholds.
"""

from __future__ import annotations

import argparse
import time

from indoorgnss.analysis.detection_monte_carlo import binomial_interval, run_point
from indoorgnss.analysis.detection_theory import cell_detection_probability, detection_probability, metric_threshold
from indoorgnss.receiver.acquisition import AcquisitionSettings

FS_HZ = 5e6
CN0_GRID_DBHZ = (25.0, 27.5, 30.0, 32.5, 35.0, 37.5, 40.0, 42.5, 45.0)
CONFIGURATIONS = (
    (1, 10, 10_000.0, CN0_GRID_DBHZ),
    (10, 10, 2_000.0, CN0_GRID_DBHZ),
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--trials", type=int, default=100, help="trials per C/N0 point")
    parser.add_argument("--pfa", type=float, default=1e-2, help="false-alarm probability per PRN search")
    args = parser.parse_args()
    started = time.perf_counter()
    print(f"Acquisition detection by Monte Carlo, {args.trials} trials a point, 5 MHz, Pfa {args.pfa:g} per search")
    for coherent_ms, noncoherent, halfwidth, grid in CONFIGURATIONS:
        settings = AcquisitionSettings(
            coherent_ms=coherent_ms,
            noncoherent=noncoherent,
            doppler_halfwidth_hz=halfwidth,
            false_alarm_probability=args.pfa,
        )
        print(
            f"\n### {coherent_ms} ms x {noncoherent}, Doppler ±{halfwidth:.0f} Hz in {settings.step_hz:.0f} Hz bins\n"
        )
        print(
            "| C/N0 dB-Hz | Pd MC (95% CI) | Pd theory | Pd no loss | Pd MC with data bits | Pfa MC (95% CI) | Pfa nominal |"
        )
        print("|---|---|---|---|---|---|---|")
        for index, cn0 in enumerate(grid):
            point = run_point(cn0, settings, args.trials, fs_hz=FS_HZ, seed=index)
            with_data = run_point(cn0, settings, args.trials, fs_hz=FS_HZ, seed=1000 + index, with_data=True)
            theory = detection_probability(
                cn0, coherent_ms, noncoherent, args.pfa, point.cells, FS_HZ, settings.step_hz
            )
            threshold = metric_threshold(args.pfa, point.cells, noncoherent)
            no_loss = float(cell_detection_probability(cn0, coherent_ms * 1e-3, noncoherent, threshold))
            low, high = binomial_interval(point.detections, point.trials)
            f_low, f_high = binomial_interval(point.false_alarms, point.false_alarm_searches)
            print(
                f"| {cn0:.1f} | {point.detection_probability:.3f} ({low:.3f}–{high:.3f}) | {theory:.3f} | {no_loss:.3f} "
                f"| {with_data.detection_probability:.3f} | {point.false_alarm_probability:.4f} ({f_low:.4f}–{f_high:.4f}) "
                f"| {args.pfa:g} |",
                flush=True,
            )
    print(f"\n{time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
