"""The shared oscillator: drift = offset + frequency random walk, bias = its integral, fixed by the seed."""

import numpy as np
import pytest
from scipy import stats

from indoorgnss.errors import ConfigurationError
from indoorgnss.sim.oscillator import DEFAULT_STEP_S, clock_errors
from indoorgnss.sim.scenario import OscillatorConfig


def test_increment_variance_matches_random_walk():
    """Non-overlapping 1-s drift increments have variance q * 1 s, q = (ppb/sqrt(s) * 1e-9)^2; the
    sample variance of n increments lies within the chi-square 99.9 % interval."""
    config = OscillatorConfig(frequency_offset_ppm=0.5, random_walk_ppb_per_sqrt_s=0.2, initial_clock_bias_s=0.0)
    n = 4000
    tau = 1.0
    t = np.arange(n + 1) * tau
    drift = clock_errors(t, config, seed=7).drift_s_per_s
    increments = np.diff(drift)
    q = (0.2e-9) ** 2
    ratio = np.sum(increments**2) / (q * tau)  # chi-square with n degrees of freedom (zero-mean increments)
    low, high = stats.chi2.ppf([0.0005, 0.9995], n)
    assert low < ratio < high


def test_allan_deviation_of_random_walk_fm():
    """Allan variance of random-walk FM is q tau / 3; at tau = 10 s over 4000 s, from the bias (phase)
    data, within the tolerance of ~M/3 equivalent degrees of freedom for overlapping estimates."""
    config = OscillatorConfig(frequency_offset_ppm=-1.0, random_walk_ppb_per_sqrt_s=0.5, initial_clock_bias_s=0.0)
    q = (0.5e-9) ** 2
    tau = 10.0
    estimates = []
    for seed in range(20):
        t = np.arange(0.0, 4000.0 + tau / 2, tau)
        x = clock_errors(t, config, seed=seed).bias_s
        second_difference = x[2:] - 2 * x[1:-1] + x[:-2]
        estimates.append(np.mean(second_difference**2) / (2 * tau**2))
    avar = np.mean(estimates)
    expected = q * tau / 3
    # 20 runs x ~400 / 3 non-overlapping-equivalent dof for RWFM: relative sigma ~ sqrt(2 / 2600) = 2.8 %.
    assert avar == pytest.approx(expected, rel=0.12)


def test_bias_is_integral_of_drift():
    config = OscillatorConfig(frequency_offset_ppm=0.5, random_walk_ppb_per_sqrt_s=1.0, initial_clock_bias_s=2e-4)
    t = np.linspace(0.0, 30.0, 30001)
    errors = clock_errors(t, config, seed=3)
    assert errors.bias_s[0] == pytest.approx(2e-4, abs=1e-18)
    trapezoid = np.concatenate(
        [[0.0], np.cumsum(0.5 * (errors.drift_s_per_s[1:] + errors.drift_s_per_s[:-1]) * np.diff(t))]
    )
    np.testing.assert_allclose(errors.bias_s - 2e-4, trapezoid, rtol=0, atol=1e-15)
    # offset dominates: 0.5 ppm over 30 s = 15 us
    assert errors.bias_s[-1] - 2e-4 == pytest.approx(15e-6, rel=0.01)
    # and the numerical derivative of the bias is the drift
    mid = 0.5 * (t[1:] + t[:-1])
    derivative = np.diff(errors.bias_s) / np.diff(t)
    np.testing.assert_allclose(derivative, clock_errors(mid, config, seed=3).drift_s_per_s, rtol=0, atol=1e-14)


def test_deterministic_and_independent_of_query_times():
    config = OscillatorConfig()
    t = np.linspace(0.0, 20.0, 2001)
    a = clock_errors(t, config, seed=11)
    b = clock_errors(t, config, seed=11)
    np.testing.assert_array_equal(a.bias_s, b.bias_s)
    # the first half asked alone, or in reverse order, gives the same values
    half = clock_errors(t[:1000], config, seed=11)
    np.testing.assert_array_equal(half.bias_s, a.bias_s[:1000])
    reverse = clock_errors(t[::-1], config, seed=11)
    np.testing.assert_array_equal(reverse.drift_s_per_s[::-1], a.drift_s_per_s)
    other = clock_errors(t, config, seed=12)
    assert not np.allclose(other.drift_s_per_s, a.drift_s_per_s, rtol=0, atol=1e-13)


def test_no_random_walk_is_linear_bias():
    config = OscillatorConfig(frequency_offset_ppm=0.25, random_walk_ppb_per_sqrt_s=0.0, initial_clock_bias_s=-1e-3)
    t = np.array([0.0, 1.0, 7.3, 100.0])
    errors = clock_errors(t, config, seed=1)
    np.testing.assert_allclose(errors.drift_s_per_s, 0.25e-6, rtol=0, atol=0)
    np.testing.assert_allclose(errors.bias_s, -1e-3 + 0.25e-6 * t, rtol=0, atol=1e-18)


def test_smooth_at_track_rate():
    """At 1 kHz the drift changes by far less than its knot-to-knot step allows: continuous, no jumps."""
    config = OscillatorConfig(random_walk_ppb_per_sqrt_s=1.0)
    t = np.arange(0.0, 5.0, 1e-3)
    drift = clock_errors(t, config, seed=5).drift_s_per_s
    step = 1e-9 * np.sqrt(DEFAULT_STEP_S)
    assert np.max(np.abs(np.diff(drift))) < 6 * step * 1e-3 / DEFAULT_STEP_S


def test_negative_time_rejected():
    with pytest.raises(ConfigurationError, match=">= 0"):
        clock_errors(np.array([-1.0, 0.0]), OscillatorConfig(), seed=1)
