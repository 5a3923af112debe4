"""Theoretical detection and false-alarm probabilities of the acquisition detector.

The test statistic of a cell is S = Σ_{k=1..K} |C_k|² over K non-coherent windows of coherent
integration T. With complex Gaussian noise of variance σ² per correlation, 2S/σ² is central χ²(2K)
without signal and non-central χ²(2K, λ) with signal, λ = 2K·(C/N0)·T·L, where L ≤ 1 is the power loss
of the residual code-delay and Doppler offsets of the nearest cell (Kaplan & Hegarty, Ch. 8;
Borre et al., Ch. 6). The detector divides S by the noise floor Kσ², so the metric threshold γ
corresponds to 2S/σ² > 2Kγ.
"""

from __future__ import annotations

import numpy as np
from scipy import stats

from indoorgnss.gnss.constants import CA_CHIP_RATE_CPS


def per_cell_false_alarm(false_alarm_probability: float, cells: int) -> float:
    """Per-cell false-alarm probability for a search of `cells` independent cells: 1 − (1 − P)^(1/cells)."""
    return -np.expm1(np.log1p(-false_alarm_probability) / max(cells, 1))


def metric_threshold(false_alarm_probability: float, cells: int, noncoherent: float) -> float:
    """Threshold on the peak-to-noise-floor metric: the Gamma(K, 1)/K quantile at the per-cell probability."""
    return float(stats.gamma.isf(per_cell_false_alarm(false_alarm_probability, cells), noncoherent) / noncoherent)


def cell_detection_probability(cn0_dbhz, coherent_s: float, noncoherent: int, threshold: float, loss=1.0):
    """Probability that a cell holding the signal with power loss `loss` exceeds the metric threshold."""
    snr = 10.0 ** (np.asarray(cn0_dbhz, dtype=float) / 10.0) * coherent_s * np.asarray(loss, dtype=float)
    return stats.ncx2.sf(2.0 * noncoherent * threshold, 2 * noncoherent, 2.0 * noncoherent * snr)


def offset_losses(fs_hz: float, doppler_step_hz: float, coherent_s: float, points: int = 15) -> np.ndarray:
    """Power losses of the nearest cell for code offsets uniform in ±half a sample and Doppler offsets
    uniform in ±half a bin (triangle correlation × sinc² of the frequency error)."""
    samples_per_chip = fs_hz / CA_CHIP_RATE_CPS
    code = (np.arange(points) + 0.5) / points - 0.5  # samples
    doppler = ((np.arange(points) + 0.5) / points - 0.5) * doppler_step_hz
    code_loss = (1.0 - np.abs(code) / samples_per_chip) ** 2
    doppler_loss = np.sinc(doppler * coherent_s) ** 2
    return np.outer(code_loss, doppler_loss).ravel()


def detection_probability(
    cn0_dbhz,
    coherent_ms: int,
    noncoherent: int,
    false_alarm_probability: float,
    cells: int,
    fs_hz: float,
    doppler_step_hz: float | None = None,
):
    """Theoretical probability of detecting a signal at `cn0_dbhz` in a search of `cells` cells, averaged
    over uniformly distributed residual code and Doppler offsets (the nearest cell only: a bound
    from below, since neighbouring cells also hold signal)."""
    coherent_s = coherent_ms * 1e-3
    step = doppler_step_hz or 1.0 / (2.0 * coherent_s)
    threshold = metric_threshold(false_alarm_probability, cells, noncoherent)
    losses = offset_losses(fs_hz, step, coherent_s)
    cn0 = np.atleast_1d(np.asarray(cn0_dbhz, dtype=float))
    probability = np.array(
        [cell_detection_probability(c, coherent_s, noncoherent, threshold, losses).mean() for c in cn0]
    )
    return probability if np.ndim(cn0_dbhz) else float(probability[0])
