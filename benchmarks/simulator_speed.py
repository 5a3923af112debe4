"""End-to-end speed of the IF simulator: seconds of signal made per second of wall time (the real-time
factor) for 2 antennas x 5 MHz x 10 satellites with the indoor channel, on one core, split into the
Rust synthesis engine and the per-millisecond signal parameters (geometry, channel) in Python.

    .venv/bin/python benchmarks/simulator_speed.py [--seconds S]

Scenario: preset wh-7 (a 51 cm turntable at 15 turns/min on the residential main floor, so the rover's
channel fades and has secondary paths) with a 0 deg mask to get 10 satellites at the default start. Set
the thread counts of numpy's BLAS to one; the engine itself is single-threaded.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import indoorgnss.sim.simulate as simulate_module  # noqa: E402
from indoorgnss.sim.presets import preset  # noqa: E402
from indoorgnss.sim.scenario import with_overrides  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=5.0, help="seconds of signal to make")
    args = parser.parse_args()
    scenario = with_overrides(preset("wh-7").model_copy(update={"elevation_mask_deg": 0.0}), duration_s=args.seconds)
    spent = {"engine": 0.0, "quantize": 0.0, "tracks": 0.0}

    def timed(name, function):
        def wrapper(*a, **k):
            started = time.perf_counter()
            try:
                return function(*a, **k)
            finally:
                spent[name] += time.perf_counter() - started

        return wrapper

    simulate_module.synthesize = timed("engine", simulate_module.synthesize)
    simulate_module.quantize = timed("quantize", simulate_module.quantize)
    simulate_module.Simulator.block_tracks = timed("tracks", simulate_module.Simulator.block_tracks)
    with tempfile.TemporaryDirectory() as folder:
        started = time.perf_counter()
        result = simulate_module.simulate(scenario, folder)
        total = time.perf_counter() - started
    paths = sum(1 for _ in result.prns)
    print(
        f"Simulator: {scenario.name}, {len(result.prns)} satellites, 2 antennas, "
        f"{scenario.front_end.fs_hz / 1e6:g} MHz int16 I/Q, {args.seconds:g} s of signal ({paths} PRNs)\n"
    )
    print("| part | wall seconds | seconds of signal per second |")
    print("|---|---:|---:|")
    for name, label in (
        ("tracks", "signal parameters (Python: geometry, channel)"),
        ("engine", "synthesis (Rust engine)"),
        ("quantize", "quantization (Rust)"),
    ):
        print(f"| {label} | {spent[name]:.2f} | {args.seconds / spent[name]:.2f} |")
    print(f"| **whole run** (incl. setup and files) | {total:.2f} | **{args.seconds / total:.2f}** |")


if __name__ == "__main__":
    main()
