"""Reference-rover figures per satellite, like thesis Figures 4-4 and 4-9: the rover's Doppler against
the reference's (blocks without a detected rover signal in red) and both C/N0 against time."""

from __future__ import annotations

import os

import pandas as pd

from indoorgnss.io.atomic import atomic_output


def plot_reference_rover(blocks: pd.DataFrame, path: str | os.PathLike, title: str = "") -> None:
    """Write a PNG of one satellite's blocks (`block_processing.BLOCK_COLUMNS`): (a) Doppler, Hz — the
    rover's f_rov = f_rr + f_ref and the reference's; (b) the differential Doppler f_rr; (c) C/N0 of the
    rover and the reference, dB-Hz."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    t = blocks["receiver_time_s"].to_numpy()
    detected = blocks["detected"].to_numpy(dtype=bool)
    axes[0].plot(t, blocks["reference_doppler_hz"], ".-", ms=3, lw=1.0, color="tab:gray", label="reference")
    axes[0].plot(t[detected], blocks["doppler_hz"][detected], ".", ms=3, color="tab:blue", label="rover (detected)")
    axes[0].plot(
        t[~detected], blocks["doppler_hz"][~detected], ".", ms=3, color="tab:red", label="rover (not detected)"
    )
    axes[0].set_ylabel("Doppler (Hz)")
    axes[1].plot(t[detected], blocks["differential_doppler_hz"][detected], ".", ms=3, color="tab:blue")
    axes[1].plot(t[~detected], blocks["differential_doppler_hz"][~detected], ".", ms=3, color="tab:red")
    axes[1].set_ylabel("f_rr = f_rov − f_ref (Hz)")
    axes[2].plot(t, blocks["reference_cn0_dbhz"], ".-", ms=3, lw=1.0, color="tab:gray", label="reference")
    axes[2].plot(t, blocks["cn0_dbhz"], ".", ms=3, color="tab:blue", label="rover")
    axes[2].set_ylabel("C/N0 (dB-Hz)")
    axes[2].set_xlabel("receiver time (s)")
    for axis in axes:
        axis.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[2].legend(loc="best", fontsize=8)
    figure.suptitle(title)
    figure.tight_layout()
    with atomic_output(path) as temporary:
        figure.savefig(temporary, dpi=100, format="png")
    plt.close(figure)
