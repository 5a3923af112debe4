"""The speed of the simulator's IF engine (synth::paths) against the tone generator.

Synthesizes 2 antennas (reference and rover, independent noise) × 5 MHz × 10 satellites with 1 direct path
each plus 5 reflections per antenna (1.5 paths per satellite on average, 15 per antenna), pedestrian-like
tracks (Doppler wandering with accelerations up to ~10 m/s², fading NLOS amplitudes, data bits), 1 s per
antenna streamed in pieces of 100 ms on one core, and prints seconds of signal made per second of wall time
(the real-time factor, both antennas: above 1 is faster than real time) for the full engine, the paths
without noise and the noise alone, next to the tone generator (synth::tone, 10 constant-Doppler satellites
per antenna) in the same run, best of 5 (round robin), plus the int16 quantization throughput.

Run: .venv/bin/python benchmarks/sim_speed.py [--quick]   (--quick: 0.3 s of signal, one repetition)
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from indoorgnss.gnss.constants import CA_CHIPS_PER_BIT
from indoorgnss.sim.paths import PathTrack, amplitude_for_cn0, quantize, synthesize
from indoorgnss.sim.tone_signal import ToneSatellite, ToneSignalConfig, synthesize_tone_signal

FS_HZ = 5e6
IF_HZ = 0.42e6
SATELLITES = 10
NLOS_PER_ANTENNA = 5
ANTENNAS = 2
PIECE_S = 0.1
LAMBDA_M = 299_792_458.0 / 1575.42e6


def motion_tracks(rng: np.random.Generator, duration_s: float, stream: int) -> list[PathTrack]:
    """15 paths of one antenna: 10 direct paths and 5 reflections with pedestrian-like motion."""
    dt = 1e-3
    epochs = int(round(duration_s / dt)) + 2
    t = np.arange(epochs) * dt
    prns = rng.choice(np.arange(1, 33), size=SATELLITES, replace=False)
    paths = []
    for index, prn in enumerate(prns):
        for reflection in range(2 if index < NLOS_PER_ANTENNA else 1):
            doppler0 = rng.uniform(-4000.0, 4000.0)
            # Range-rate wander of a walker: 1.5 m/s swings at 2 Hz (accelerations up to ~9.4 m/s²).
            range_rate = 1.5 * np.sin(2 * np.pi * 2.0 * t + rng.uniform(0, 2 * np.pi))
            doppler = doppler0 - range_rate / LAMBDA_M
            carrier = np.concatenate([[0.0], np.cumsum(0.5 * (doppler[1:] + doppler[:-1]) * dt)])
            code = 1.023e6 * t + carrier / 1540.0 - rng.uniform(0, 1023) - 3.0 * reflection
            cn0 = rng.uniform(35.0, 48.0) - 8.0 * reflection
            amplitude = amplitude_for_cn0(cn0, FS_HZ) * (1.0 + 0.3 * np.sin(2 * np.pi * 3.0 * t) * reflection)
            first_bit = int(np.floor(code[0] / CA_CHIPS_PER_BIT)) - 1
            bits = np.where(rng.random(int(duration_s * 50) + 4) < 0.5, 1, -1).astype(np.int8)
            paths.append(
                PathTrack(int(prn), code, carrier, amplitude.astype(np.float32), bits=bits, bits_first_index=first_bit)
            )
    return paths


def best_time(function, repetitions: int) -> float:
    best = float("inf")
    for _ in range(repetitions):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="0.3 s of signal, one repetition (a smoke test)")
    args = parser.parse_args(argv)
    duration_s = 0.3 if args.quick else 1.0
    repetitions = 1 if args.quick else 5
    rng = np.random.default_rng(4)
    antennas = [motion_tracks(rng, duration_s, stream) for stream in range(ANTENNAS)]
    piece = int(PIECE_S * FS_HZ)
    total = int(duration_s * FS_HZ)

    def stream(noise_sigma: float, with_paths: bool) -> None:
        for stream_id, paths in enumerate(antennas):
            for first in range(0, total, piece):
                synthesize(
                    paths if with_paths else [],
                    FS_HZ,
                    IF_HZ,
                    noise_sigma,
                    7,
                    stream_id,
                    first,
                    min(piece, total - first),
                )

    tone_satellites = [
        ToneSatellite(int(p), float(rng.uniform(-4000, 4000)), float(rng.uniform(0, 1023)), 45.0)
        for p in rng.choice(np.arange(1, 33), size=SATELLITES, replace=False)
    ]

    def tone() -> None:
        for stream_id in range(ANTENNAS):
            config = ToneSignalConfig(fs_hz=FS_HZ, if_hz=IF_HZ, noise_sigma=1.0, seed=7 + stream_id)
            for first in range(0, total, piece):
                synthesize_tone_signal(tone_satellites, config, min(piece, total - first) / FS_HZ, first_sample=first)

    one_piece = synthesize(antennas[0], FS_HZ, IF_HZ, 1.0, 7, 0, 0, piece)
    runs = {
        f"paths engine: {len(antennas[0])} paths + noise per antenna": lambda: stream(1.0, True),
        f"paths engine: {len(antennas[0])} paths, no noise": lambda: stream(0.0, True),
        "paths engine: noise only": lambda: stream(1.0, False),
        f"tone generator (baseline): {SATELLITES} satellites + noise per antenna": tone,
        "int16 quantization of the engine's output": lambda: [
            quantize(one_piece, 16, input_rms=1.0) for _ in range(int(duration_s / PIECE_S) * ANTENNAS)
        ],
    }
    # Round robin: each repetition times every run once, so that a burst of load on the shared machine
    # does not fall on one run's repetitions only; the best of each run is kept.
    seconds = {name: float("inf") for name in runs}
    for _ in range(repetitions):
        for name, run in runs.items():
            seconds[name] = min(seconds[name], best_time(run, 1))
    paths_per_antenna = len(antennas[0])
    print(
        f"{ANTENNAS} antennas x {FS_HZ / 1e6:g} MHz x {SATELLITES} satellites ({paths_per_antenna} paths per antenna: "
        f"{SATELLITES} direct + {paths_per_antenna - SATELLITES} NLOS), {duration_s:g} s of signal per antenna in "
        f"{PIECE_S * 1e3:.0f}-ms pieces, one core, best of {repetitions}; load average {os.getloadavg()[0]:.1f} on "
        f"{os.cpu_count()} cores.\n"
    )
    baseline = seconds[f"tone generator (baseline): {SATELLITES} satellites + noise per antenna"]
    print(
        "| run | wall s | real-time factor (signal s / wall s, both antennas) | ns per path-sample | vs tone generator |"
    )
    print("|---|---:|---:|---:|---:|")
    for name, value in seconds.items():
        paths = paths_per_antenna if "paths," in name or "paths +" in name else (SATELLITES if "tone" in name else 0)
        per = f"{value / (ANTENNAS * total * paths) * 1e9:.2f}" if paths else "–"
        print(f"| {name} | {value:.3f} | {duration_s / value:.2f} | {per} | {baseline / value:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
