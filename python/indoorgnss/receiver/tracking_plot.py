"""Tracking figures per channel: C/N0, Doppler, lock state and the prompt I/Q."""

from __future__ import annotations

import os

import numpy as np
import pandas as pd

from indoorgnss.io.atomic import atomic_output
from indoorgnss.receiver.tracking import STATE_NAMES


def plot_channel(frame: pd.DataFrame, path: str | os.PathLike, title: str = "") -> None:
    """Write a PNG of one channel: C/N0 (dB-Hz), Doppler (Hz) and state against time, and the prompt
    correlations in the I/Q plane (20-ms integrations)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(2, 2, figsize=(12, 7))
    t = frame["time_s"].to_numpy()
    axes[0, 0].plot(t, frame["cn0_dbhz"], lw=0.8)
    axes[0, 0].set_ylabel("C/N0 (dB-Hz)")
    axes[0, 1].plot(t, frame["doppler_hz"], lw=0.8)
    axes[0, 1].set_ylabel("Doppler (Hz)")
    axes[1, 0].step(t, frame["state"], where="post")
    axes[1, 0].set_yticks(list(STATE_NAMES), list(STATE_NAMES.values()))
    axes[1, 0].set_ylabel("state")
    for axis in (axes[0, 0], axes[0, 1], axes[1, 0]):
        axis.set_xlabel("receiver time (s)")
        axis.grid(alpha=0.3)
    long = frame[frame["integration_ms"] == frame["integration_ms"].max()]
    axes[1, 1].plot(long["prompt_i"], long["prompt_q"], ".", ms=2)
    limit = float(np.nanmax(np.abs(long[["prompt_i", "prompt_q"]].to_numpy()))) if len(long) else 1.0
    axes[1, 1].set_xlim(-limit, limit)
    axes[1, 1].set_ylim(-limit, limit)
    axes[1, 1].set_aspect("equal")
    axes[1, 1].set_xlabel("prompt I")
    axes[1, 1].set_ylabel("prompt Q")
    figure.suptitle(title)
    figure.tight_layout()
    with atomic_output(path) as temporary:
        figure.savefig(temporary, dpi=100, format="png")
    plt.close(figure)
