"""The speed of a cold acquisition search against a plain numpy implementation.

Synthesizes 10 ms of a 5 MHz complex signal (IF 0.42 MHz) with 8 satellites at 40 to 47 dB-Hz, then times
the cold search of PRNs 1 to 32 over ±10 kHz (500-Hz bins) and every code delay, 1 ms coherent × 10
non-coherent, with the Rust core on one thread and on every core and with the numpy reference
(tests/oracles/acquisition_reference.py), best of 3 repetitions each, all in this process. Checks that
the three detect the same PRNs, then prints a Markdown table: implementation, seconds, speed-up versus
numpy.

Run: .venv/bin/python benchmarks/acquisition_speed.py [--quick]   (--quick: 8 PRNs, one repetition)
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path

import numpy as np

from indoorgnss.receiver.acquisition import AcquisitionSettings, acquire
from indoorgnss.sim.tone_signal import ToneSignalConfig, random_satellites, synthesize_tone_signal

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from oracles import acquisition_reference  # noqa: E402  (the test oracle, not part of the package)

FS_HZ = 5e6
IF_HZ = 0.42e6
DURATION_S = 0.010
SATELLITES = 8
SEED = 2


def best_time(function, repetitions: int):
    """The shortest wall-clock time of `repetitions` calls, and the last call's result."""
    best = float("inf")
    for _ in range(repetitions):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="search 8 PRNs, one repetition (a smoke test)")
    args = parser.parse_args(argv)
    prns = list(range(1, 9 if args.quick else 33))
    repetitions = 1 if args.quick else 3

    config = ToneSignalConfig(fs_hz=FS_HZ, if_hz=IF_HZ, seed=SEED)
    satellites = [
        dataclasses.replace(s, cn0_dbhz=40.0 + i)
        for i, s in enumerate(random_satellites(SATELLITES, 40.0, SEED, doppler_halfwidth_hz=9000.0))
    ]
    samples = synthesize_tone_signal(satellites, config, DURATION_S)
    settings = AcquisitionSettings(coherent_ms=1, noncoherent=10, doppler_halfwidth_hz=10_000.0)

    runs = {
        "Rust core, 1 thread": lambda: acquire(samples, FS_HZ, IF_HZ, prns, settings, threads=1),
        f"Rust core, all cores ({os.cpu_count()})": lambda: acquire(samples, FS_HZ, IF_HZ, prns, settings, threads=0),
        "numpy reference": lambda: acquisition_reference.acquire(samples, FS_HZ, IF_HZ, prns, settings),
    }
    seconds, detected = {}, {}
    for name, run in runs.items():
        seconds[name], results = best_time(run, repetitions)
        detected[name] = sorted(r.prn for r in results if r.detected)

    present = sorted(s.prn for s in satellites if s.prn in prns)
    bins = len(np.arange(-settings.doppler_halfwidth_hz, settings.doppler_halfwidth_hz + 1, settings.step_hz))
    print(
        f"Cold search: {len(prns)} PRNs x {bins} Doppler bins ({settings.step_hz:.0f} Hz) "
        f"x {int(FS_HZ * 1e-3)} delays, "
        f"{settings.coherent_ms} ms x {settings.noncoherent} at {FS_HZ / 1e6:g} MHz; best of {repetitions}; "
        f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores.\n"
    )
    baseline = seconds["numpy reference"]
    print("| implementation | seconds | speed-up vs numpy |")
    print("|---|---:|---:|")
    for name, value in seconds.items():
        print(f"| {name} | {value:.3f} | {baseline / value:.1f} |")
    print(f"\nSynthesized PRNs {present}; detected {detected['numpy reference']}.")

    if len({tuple(d) for d in detected.values()}) != 1:
        print(f"The implementations disagree on the detected PRNs: {detected}", file=sys.stderr)
        return 1
    if detected["numpy reference"] != present:
        print("Warning: the detections differ from the synthesized satellites.", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
