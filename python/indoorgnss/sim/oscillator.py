"""The receiver oscillator shared by the reference and rover front ends: clock bias and drift versus time.

In the thesis' hardware (NI PXI-5661, Section 5.2.1) "the same oscillator drives both channels", so the
reference and rover streams carry the same clock errors; the simulator evaluates ``clock_errors`` once and
uses the result for both antennas.

Model (``OscillatorConfig``): the fractional frequency error of the oscillator, which is the clock drift,
is a constant offset plus a frequency random walk (random-walk FM),

    drift(t) = frequency_offset_ppm * 1e-6 + w(t),   E[(w(t + tau) - w(t))^2] = q tau,
    q = (random_walk_ppb_per_sqrt_s * 1e-9)^2  (1/s),

and the clock bias is its integral, bias(t) = initial_clock_bias_s + int_0^t drift. Sign convention: the
bias is receiver clock time minus GPS time (s), the drift its rate (s/s, positive when the oscillator
runs fast); a modelled pseudorange is range + c (bias - satellite clock).

The random walk is drawn on a fixed grid t_k = k * step_s from t = 0 (the scenario start) by a generator
seeded from ``seed`` and is linear between knots; the bias integrates that piecewise-linear drift exactly
(a piecewise quadratic). Values at any time therefore depend on the seed only, not on which times are
asked for: the bias is continuously differentiable and the drift continuous, smooth enough for 1-kHz
tracking. The Allan variance of this drift is sigma_y^2(tau) = q tau / 3 for tau >> step_s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from indoorgnss.errors import ConfigurationError

if TYPE_CHECKING:  # pragma: no cover
    from indoorgnss.sim.scenario import OscillatorConfig

DEFAULT_STEP_S = 0.01
"""Knot spacing of the frequency random walk, s."""

_STREAM = 0x05C1  # separates this generator's stream from other users of the scenario seed


@dataclass(frozen=True)
class ClockErrors:
    """Receiver clock bias (s, receiver time minus GPS time) and drift (s/s) at the requested times."""

    t_s: np.ndarray
    bias_s: np.ndarray
    drift_s_per_s: np.ndarray


def random_walk_knots(n_knots: int, config: OscillatorConfig, seed: int, step_s: float = DEFAULT_STEP_S) -> np.ndarray:
    """The frequency random walk w(t_k) (s/s) at knots k = 0 .. n_knots - 1, w(0) = 0. The first m knots
    are the same for any n_knots >= m."""
    rng = np.random.default_rng([int(seed), _STREAM])
    sigma = config.random_walk_ppb_per_sqrt_s * 1e-9 * np.sqrt(step_s)
    increments = rng.standard_normal(max(n_knots - 1, 0)) * sigma
    return np.concatenate([[0.0], np.cumsum(increments)])


def clock_errors(t_s, config: OscillatorConfig, seed: int, step_s: float = DEFAULT_STEP_S) -> ClockErrors:
    """Clock bias and drift at times ``t_s`` (s since the scenario start, >= 0, any order) of the
    oscillator ``config`` with random-walk realization ``seed`` (see the module docstring)."""
    t = np.asarray(t_s, dtype=float)
    if step_s <= 0:
        raise ConfigurationError(f"oscillator: step_s must be > 0, got {step_s}")
    if t.size and (not np.all(np.isfinite(t)) or np.min(t) < 0):
        raise ConfigurationError("oscillator: times must be finite and >= 0 s (seconds since the scenario start)")
    offset = config.frequency_offset_ppm * 1e-6
    t_max = float(np.max(t)) if t.size else 0.0
    n_knots = int(np.floor(t_max / step_s)) + 2
    w = random_walk_knots(n_knots, config, seed, step_s)
    # Integral of the piecewise-linear walk from 0 to each knot (trapezoids).
    w_integral = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * step_s)])
    k = np.minimum(np.floor(t / step_s).astype(np.int64), n_knots - 2)
    dt = t - k * step_s
    slope = (w[k + 1] - w[k]) / step_s
    walk = w[k] + slope * dt
    walk_integral = w_integral[k] + w[k] * dt + 0.5 * slope * dt**2
    drift = offset + walk
    bias = config.initial_clock_bias_s + offset * t + walk_integral
    return ClockErrors(t_s=t, bias_s=bias, drift_s_per_s=drift)
