"""Tracking throughput: the real-time factor of 10 channels at 5 MHz on one core (target: at
least 3), with the acquisition of the same signal as a reference cost measured in the same run.

    .venv/bin/python benchmarks/tracking_speed.py [--seconds S]

Ten satellites at 45 dB-Hz (the test-signal generator), each channel started from an acquisition-level
error (+50 Hz, +0.2 chip) and fed 100-ms blocks, as `receiver.tracking.track` does. The channels run
one after the other on the calling thread.
"""

from __future__ import annotations

import argparse
import time

from indoorgnss.receiver.acquisition import AcquisitionSettings, acquire
from indoorgnss.receiver.tracking import new_channel
from indoorgnss.sim.tone_signal import ToneSignalConfig, random_satellites, synthesize_tone_signal

FS_HZ = 5e6
IF_HZ = 0.42e6


def test_signal(seconds: float):
    """The benchmark's signal (ten satellites at 45 dB-Hz, complex64 at FS_HZ) and its satellites."""
    satellites = random_satellites(10, 45.0, seed=2)
    return synthesize_tone_signal(satellites, ToneSignalConfig(fs_hz=FS_HZ, if_hz=IF_HZ, seed=1), seconds), satellites


def time_tracking(samples, satellites) -> tuple[float, list]:
    """Wall seconds for one channel per satellite fed 100-ms blocks one after the other, and the channels."""
    channels = [new_channel(s.prn, FS_HZ, IF_HZ, s.doppler_hz + 50.0, s.code_phase_chips + 0.2) for s in satellites]
    block = int(0.1 * FS_HZ)
    started = time.perf_counter()
    for first in range(0, samples.size, block):
        for channel in channels:
            channel.process(samples[first : first + block], first)
    return time.perf_counter() - started, channels


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=4.0, help="seconds of signal to track")
    args = parser.parse_args()
    samples, satellites = test_signal(args.seconds)
    tracking_s, channels = time_tracking(samples, satellites)
    started = time.perf_counter()
    acquire(samples, FS_HZ, IF_HZ, [s.prn for s in satellites], AcquisitionSettings(), threads=1)
    acquisition_s = time.perf_counter() - started
    in_pll = sum(channel.state == 3 for channel in channels)  # 0 pull-in, 1 FLL, 2 FLL+PLL, 3 PLL, 4 lost
    print(f"Tracking: 10 channels, {FS_HZ / 1e6:g} MHz complex, {args.seconds:g} s of signal at 45 dB-Hz, one core\n")
    print("| work | wall s | real-time factor |")
    print("|---|---:|---:|")
    print(f"| track 10 channels | {tracking_s:.2f} | **{args.seconds / tracking_s:.2f}** |")
    print(f"| acquire the same 10 PRNs once (1 ms x 10, ±10 kHz), reference cost | {acquisition_s:.2f} | – |")
    print(f"\n{in_pll} of {len(channels)} channels in the PLL state at the end")


if __name__ == "__main__":
    main()
