"""Figures of an acquisition: the metric of each PRN against its threshold, and the correlation surface
(Doppler × code delay) of the strongest satellite."""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from indoorgnss.gnss.constants import CA_CODE_LENGTH_CHIPS
from indoorgnss.io.atomic import atomic_output
from indoorgnss.receiver.acquisition import AcquisitionResult


def plot_acquisition(
    results: Sequence[AcquisitionResult], strongest: AcquisitionResult, path: str | os.PathLike, title: str = ""
) -> None:
    """Write a PNG: bars of metric/threshold per PRN (detected in colour) and the strongest PRN's surface."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if strongest.surface is None:
        raise ValueError("the strongest result must carry its correlation surface (keep_surface=True)")
    figure, (bars, surface_axes) = plt.subplots(1, 2, figsize=(13, 4.8), gridspec_kw={"width_ratios": [1.1, 1]})
    prns = [r.prn for r in results]
    ratio = [r.metric / r.threshold for r in results]
    colours = ["tab:green" if r.detected else "tab:gray" for r in results]
    bars.bar(prns, ratio, color=colours)
    bars.axhline(1.0, color="tab:red", linestyle="--", label="threshold")
    bars.set_xlabel("PRN")
    bars.set_ylabel("peak metric / threshold")
    bars.set_xticks(prns)
    bars.tick_params(axis="x", labelsize=7)
    bars.legend(loc="upper right")
    bars.set_title("Acquisition metric (green: detected)")

    surface = np.asarray(strongest.surface, dtype=np.float64)
    surface = surface / np.median(surface)
    # Max-pool the code delays to at most 600 columns so that the one-chip peak survives the drawing.
    pool = max(1, surface.shape[1] // 600)
    columns = surface.shape[1] // pool
    pooled = surface[:, : columns * pool].reshape(surface.shape[0], columns, pool).max(axis=2)
    chips = (np.arange(columns) * pool + pool / 2) * CA_CODE_LENGTH_CHIPS / surface.shape[1]
    code_grid, doppler_grid = np.meshgrid(chips, strongest.doppler_bins_hz)
    surface_axes.remove()
    surface_axes = figure.add_subplot(1, 2, 2, projection="3d")
    surface_axes.plot_surface(
        code_grid, doppler_grid, pooled, cmap="viridis", linewidth=0, antialiased=False, rstride=1, cstride=1
    )
    surface_axes.set_xlabel("code delay (chips)")
    surface_axes.set_ylabel("Doppler (Hz)")
    surface_axes.set_zlabel("power / median")
    surface_axes.set_title(
        f"PRN {strongest.prn}: {strongest.doppler_hz:.0f} Hz, {strongest.code_phase_chips:.1f} chips, "
        f"{strongest.cn0_dbhz:.1f} dB-Hz"
    )
    if title:
        figure.suptitle(title)
    figure.tight_layout()
    with atomic_output(path) as temporary:
        figure.savefig(temporary, dpi=110, format="png")
    plt.close(figure)
