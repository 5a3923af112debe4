"""Weighted least squares against truth with known noise (thesis Eq 4-14..4-22, 5-1..5-6).

Monte Carlo: for an unbiased estimator with covariance C = (H^T W H)^-1 the statistic e^T C^-1 e of the
estimation error e is chi-square with m degrees of freedom, mean m and variance 2m. Over N trials the
sample mean has standard deviation sqrt(2m/N); the tests allow 4 of those (false alarm < 1e-4)."""

import numpy as np
import pytest
from positioning_simulation import TOW, WEEK, navigation, noise, sky, truth_ecef

from indoorgnss.gnss.orbits import transmit_state
from indoorgnss.positioning.weighting import WeightingConfig
from indoorgnss.positioning.wls import (
    PseudorangeInput,
    SolverConfig,
    Status,
    dilution_of_precision,
    satellite_geometry,
    solve_differential_velocity,
    solve_position,
    solve_velocity,
)

N_TRIALS = 200
NAV = navigation()
EPH = {e.prn: e for e in NAV.ephemerides}


def _input(s, pseudorange):
    states = [transmit_state(EPH[p], WEEK, TOW + 1500.0 / 299792458.0, r)[0] for p, r in zip(s.prns, pseudorange)]
    return PseudorangeInput(list(s.prns), np.asarray(pseudorange), s.cn0_dbhz, states, TOW)


def _chi2_bound(m):
    return 4.0 * np.sqrt(2.0 * m / N_TRIALS)


@pytest.mark.parametrize("model", ["identical", "elevation", "cn0"])
def test_position_error_covariance(model):
    config = SolverConfig(
        weighting=WeightingConfig(model), residual_test=False, cn0_mask_dbhz=None, elevation_mask_deg=5.0
    )
    truth = truth_ecef()
    s = sky(NAV, truth)
    assert len(s.prns) >= 6
    rng = np.random.default_rng(7)
    statistics, errors = [], []
    for _ in range(N_TRIALS):
        pr_noise, _ = noise(rng, config.weighting, s)
        fit = solve_position(_input(s, s.pseudorange_m + pr_noise), NAV.ionosphere, config)
        assert fit.status is Status.OK
        error = fit.x - np.append(truth, 1500.0)
        statistics.append(error @ np.linalg.solve(fit.covariance, error))
        errors.append(error)
    assert np.mean(statistics) == pytest.approx(4.0, abs=_chi2_bound(4))
    # each component's sample variance against the predicted one: relative standard error sqrt(2/N)
    ratio = np.var(errors, axis=0) / np.diag(fit.covariance)
    np.testing.assert_allclose(ratio, 1.0, atol=4 * np.sqrt(2 / N_TRIALS))


def test_position_noise_free_is_exact_and_dops():
    truth = truth_ecef()
    s = sky(NAV, truth)
    fit = solve_position(
        _input(s, s.pseudorange_m), NAV.ionosphere, SolverConfig(cn0_mask_dbhz=None, elevation_mask_deg=5.0)
    )
    np.testing.assert_allclose(fit.x, np.append(truth, 1500.0), atol=1e-3)
    assert fit.dops.pdop**2 == pytest.approx(fit.dops.hdop**2 + fit.dops.vdop**2)
    assert fit.iterations > 3 and not fit.flagged


def test_dop_closed_form():
    """One satellite at zenith and n equally spaced on the horizon: HDOP = sqrt(4/n),
    VDOP = sqrt((n+1)/n), TDOP = sqrt(1/n)."""
    n = 3
    az = 2 * np.pi * np.arange(n) / n
    h = np.vstack([[0, 0, -1, 1], np.column_stack([-np.sin(az), -np.cos(az), np.zeros(n), np.ones(n)])])
    dops = dilution_of_precision(h)
    assert (dops.hdop, dops.vdop, dops.tdop) == pytest.approx((np.sqrt(4 / n), np.sqrt((n + 1) / n), np.sqrt(1 / n)))


def test_residual_test_flags_and_excludes_a_blunder():
    truth = truth_ecef()
    s = sky(NAV, truth, mask_deg=5.0)
    assert len(s.prns) >= 6
    rng = np.random.default_rng(3)
    pr_noise, _ = noise(rng, WeightingConfig(), s)
    pseudorange = s.pseudorange_m + pr_noise
    pseudorange[2] += 150.0
    config = SolverConfig(cn0_mask_dbhz=None, elevation_mask_deg=5.0, exclude_outliers=True)
    fit = solve_position(_input(s, pseudorange), NAV.ionosphere, config)
    assert fit.excluded == [s.prns[2]] and fit.status is Status.OK
    error = fit.x - np.append(truth, 1500.0)
    assert error @ np.linalg.solve(fit.covariance, error) < 23.5  # chi-square(4) 99.99 % quantile
    kept = solve_position(
        _input(s, pseudorange), NAV.ionosphere, SolverConfig(cn0_mask_dbhz=None, elevation_mask_deg=5.0)
    )
    assert s.prns[2] in kept.flagged and not kept.excluded and kept.status is Status.OK
    rejected = solve_position(
        _input(s, pseudorange),
        NAV.ionosphere,
        SolverConfig(cn0_mask_dbhz=None, elevation_mask_deg=5.0, reject_failed_test=True),
    )
    assert rejected.status is Status.RESIDUAL_TEST_FAILED


def test_too_few_satellites_is_a_status():
    truth = truth_ecef()
    s = sky(NAV, truth)
    data = _input(s, s.pseudorange_m)
    three = PseudorangeInput(data.prns[:3], data.pseudorange_m[:3], data.cn0_dbhz[:3], data.states[:3], TOW)
    assert solve_position(three, NAV.ionosphere).status is Status.TOO_FEW_SATELLITES
    masked = solve_position(data, NAV.ionosphere, SolverConfig(elevation_mask_deg=80.0, cn0_mask_dbhz=None))
    assert masked.status is Status.TOO_FEW_SATELLITES


@pytest.mark.parametrize("model", ["identical", "cn0"])
def test_velocity_with_drift_error_covariance(model):
    config = SolverConfig(weighting=WeightingConfig(model), residual_test=False)
    truth = truth_ecef()
    velocity = np.array([1.2, -0.7, 0.1])
    s = sky(NAV, truth, velocity_enu=velocity, clock_drift_mps=40.0)
    data = _input(s, s.pseudorange_m)
    geometry = satellite_geometry(truth, data.states)
    rng = np.random.default_rng(11)
    statistics = []
    for _ in range(N_TRIALS):
        _, dop_noise = noise(rng, config.weighting, s)
        fit = solve_velocity(geometry, data.states, s.prns, s.doppler_hz + dop_noise, s.cn0_dbhz, config)
        error = fit.x - np.append(velocity, 40.0)
        statistics.append(error @ np.linalg.solve(fit.covariance, error))
    assert np.mean(statistics) == pytest.approx(4.0, abs=_chi2_bound(4) + 0.05)  # + model error of the mm/s Sagnac rate


def test_differential_doppler_velocity_error_covariance():
    """Equation 4-17 on f_rr = U.V / lambda + noise (static reference, no clock term)."""
    config = SolverConfig(weighting=WeightingConfig("cn0"), residual_test=False)
    s = sky(NAV, truth_ecef())
    velocity = np.array([0.3, 0.5, 0.0])
    rng = np.random.default_rng(5)
    statistics = []
    for _ in range(N_TRIALS):
        _, dop_noise = noise(rng, config.weighting, s)
        f_rr = s.unit_enu @ velocity / 0.19029367279836487 + dop_noise
        fit = solve_differential_velocity(s.unit_enu, s.prns, f_rr, s.elevation_rad, s.cn0_dbhz, config)
        error = fit.x - velocity
        statistics.append(error @ np.linalg.solve(fit.covariance, error))
    assert len(fit.x) == 3
    assert np.mean(statistics) == pytest.approx(3.0, abs=_chi2_bound(3))
