"""Weighted least squares: position and clock bias from pseudoranges, velocity and clock drift from
Doppler, and clock-free velocity from reference-rover differential Doppler (thesis Section 4.3.2.2).

All three solve x = (H^T W H)^-1 H^T W y (thesis Equations 4-17 and 4-22) with W = C^-1, C the diagonal
observation variances of a weighting model (``weighting``; thesis Equations 5-1 to 5-6):

- position (linearised, Gauss-Newton): rows of H are [-u^T, 1] in ECEF, u the unit vector from the
  receiver to the satellite; y = P - (range + c dt - c dt_sv + I + T); unknowns x, y, z, c dt (m);
- velocity with clock drift (Equations 4-19 to 4-22): rows [-u_ENU^T, 1]; y = -lambda f_D - u . v_sat
  + c dt_sv_dot; unknowns v_E, v_N, v_U (m/s) and c dt_dot (m/s);
- differential Doppler velocity (Equations 4-14 to 4-17): rows u_ENU^T; y = lambda f_rr with
  f_rr = f_rov - f_ref (Equation 4-1); unknowns v_E, v_N, v_U.

Before solving, observations below the C/N0 pre-filter (thesis Section 4.3.2.1, 25 dB-Hz) and below the
elevation mask are dropped. After solving, a residual test (Baarda's data snooping with the a priori
variances: w_i = v_i / sqrt((C - H N^-1 H^T)_ii), flagged when |w_i| > threshold) flags outliers and,
if asked, excludes the worst one and solves again while redundancy remains; if asked, a solution whose
outliers could not all be excluded gets the status RESIDUAL_TEST_FAILED. DOPs come from the
unweighted geometry in ENU. Too few observations give a status, not an exception.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from indoorgnss.gnss import atmosphere
from indoorgnss.gnss.constants import GPS_L1_WAVELENGTH_M, SPEED_OF_LIGHT_MPS
from indoorgnss.gnss.ephemeris import KlobucharCoefficients
from indoorgnss.gnss.frames import azimuth_elevation, ecef_to_enu_matrix, ecef_to_geodetic
from indoorgnss.gnss.orbits import SatelliteState, rotate_to_reception_frame
from indoorgnss.positioning.weighting import WeightingConfig, doppler_variance_hz2, pseudorange_variance_m2


class Status(str, Enum):
    """Outcome of one least-squares solution."""

    OK = "ok"
    TOO_FEW_SATELLITES = "too_few_satellites"
    SINGULAR_GEOMETRY = "singular_geometry"
    NOT_CONVERGED = "not_converged"
    RESIDUAL_TEST_FAILED = "residual_test_failed"


@dataclass(frozen=True)
class SolverConfig:
    """Settings of the least-squares solutions; defaults follow the thesis (Table 5.3 weighting,
    25 dB-Hz C/N0 pre-filter of Section 4.3.2.1)."""

    weighting: WeightingConfig = field(default_factory=WeightingConfig)
    cn0_mask_dbhz: float | None = 25.0
    elevation_mask_deg: float = 10.0
    residual_test: bool = True
    exclude_outliers: bool = False  # flag only by default: with 5-6 satellites exclusion often drops the wrong one
    outlier_threshold: float = 3.29  # |w| of a two-sided 0.1 % normal test
    max_exclusions: int = 3
    reject_failed_test: bool = False  # outliers remain after exclusion: status RESIDUAL_TEST_FAILED
    ionosphere: bool = True
    troposphere: bool = True
    max_iterations: int = 12
    convergence_m: float = 1e-4


@dataclass(frozen=True)
class Dops:
    """Dilutions of precision of the unweighted geometry (ENU; time row when a clock is estimated)."""

    gdop: float = np.nan
    pdop: float = np.nan
    hdop: float = np.nan
    vdop: float = np.nan
    tdop: float = np.nan


@dataclass
class Fit:
    """One weighted least-squares fit: estimate, its covariance (H^T W H)^-1, residuals y - H x, their
    standardized values, and the observations' labels (PRNs) kept, flagged and excluded."""

    status: Status
    x: np.ndarray | None = None
    covariance: np.ndarray | None = None
    residuals: np.ndarray | None = None
    standardized: np.ndarray | None = None
    used: list = field(default_factory=list)
    flagged: list = field(default_factory=list)
    excluded: list = field(default_factory=list)
    dops: Dops = field(default_factory=Dops)
    iterations: int = 0


def weighted_least_squares(
    h: np.ndarray, y: np.ndarray, variances: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """x = (H^T W H)^-1 H^T W y with W = diag(1/variances) (thesis Equations 4-17, 4-22); returns x, its
    covariance (H^T W H)^-1, residuals v = y - H x and standardized residuals v_i / sqrt(Q_vv,ii)."""
    weights = 1.0 / variances
    normal = h.T @ (weights[:, None] * h)
    covariance = np.linalg.inv(normal)
    x = covariance @ (h.T @ (weights * y))
    residuals = y - h @ x
    q_vv = variances - np.einsum("ij,jk,ik->i", h, covariance, h)
    with np.errstate(invalid="ignore", divide="ignore"):
        standardized = np.where(q_vv > 1e-12 * variances, residuals / np.sqrt(np.abs(q_vv)), 0.0)
    return x, covariance, residuals, standardized


def dilution_of_precision(h_enu: np.ndarray) -> Dops:
    """DOPs of an ENU design matrix with columns E, N, U (and a fourth, the clock, if present)."""
    q = np.linalg.inv(h_enu.T @ h_enu)
    d = np.diag(q)
    tdop = float(np.sqrt(d[3])) if len(d) > 3 else np.nan
    return Dops(
        gdop=float(np.sqrt(d.sum())),
        pdop=float(np.sqrt(d[:3].sum())),
        hdop=float(np.sqrt(d[:2].sum())),
        vdop=float(np.sqrt(d[2])),
        tdop=tdop,
    )


def snooping(solve: Callable[[np.ndarray], Fit], labels: list, n_unknowns: int, config: SolverConfig) -> Fit:
    """Solve with all observations, then the residual test: flag |w| > threshold and, when
    ``exclude_outliers``, drop the worst observation and solve again, while at least one redundant
    observation remains and fewer than ``max_exclusions`` were dropped."""
    keep = np.ones(len(labels), dtype=bool)
    excluded = []
    while True:
        if keep.sum() < n_unknowns:
            return Fit(
                Status.TOO_FEW_SATELLITES, used=[label for label, k in zip(labels, keep) if k], excluded=excluded
            )
        fit = solve(keep)
        fit.excluded = excluded
        if fit.status is not Status.OK or not config.residual_test or len(fit.used) <= n_unknowns:
            return fit
        kept = fit.used  # the observations the fit used, in the order of its residuals
        fit.flagged = [label for label, w in zip(kept, fit.standardized) if abs(w) > config.outlier_threshold]
        can_drop = config.exclude_outliers and len(kept) - 1 > n_unknowns and len(excluded) < config.max_exclusions
        if fit.flagged and not can_drop and config.reject_failed_test:
            fit.status = Status.RESIDUAL_TEST_FAILED
        if not fit.flagged or not can_drop:
            return fit
        worst = kept[int(np.argmax(np.abs(fit.standardized)))]
        keep[labels.index(worst)] = False
        excluded = excluded + [worst]


def _linear_fit(h: np.ndarray, y: np.ndarray, variances: np.ndarray, h_dop: np.ndarray, labels: list) -> Fit:
    """A Fit of a linear model, with SINGULAR_GEOMETRY when H^T W H cannot be inverted."""
    try:
        x, cov, v, w = weighted_least_squares(h, y, variances)
        dops = dilution_of_precision(h_dop)
    except np.linalg.LinAlgError:
        return Fit(Status.SINGULAR_GEOMETRY, used=labels)
    return Fit(Status.OK, x, cov, v, w, used=labels, dops=dops)


# ----------------------------------------------------------------------------------------------------
# Position from pseudoranges


@dataclass(frozen=True)
class PseudorangeInput:
    """One epoch's usable pseudoranges: PRNs, pseudoranges (m), C/N0 (dB-Hz) and the satellites' states
    at transmission (``orbits.transmit_state``, ECEF of the transmission instant)."""

    prns: list[int]
    pseudorange_m: np.ndarray
    cn0_dbhz: np.ndarray
    states: list[SatelliteState]
    tow_s: float


@dataclass
class Geometry:
    """Satellites seen from a receiver position: rotated positions and velocities (ECEF of reception),
    ranges, unit vectors receiver->satellite (ECEF and ENU), azimuth and elevation (rad)."""

    positions: np.ndarray
    velocities: np.ndarray
    ranges: np.ndarray
    unit_ecef: np.ndarray
    unit_enu: np.ndarray
    azimuth: np.ndarray
    elevation: np.ndarray
    on_earth: bool

    def subset(self, index: np.ndarray) -> Geometry:
        """The geometry of the satellites at ``index`` only."""
        return Geometry(
            self.positions[index],
            self.velocities[index],
            self.ranges[index],
            self.unit_ecef[index],
            self.unit_enu[index],
            self.azimuth[index],
            self.elevation[index],
            self.on_earth,
        )


def satellite_geometry(receiver_ecef: np.ndarray, states: list[SatelliteState]) -> Geometry:
    """Geometry of the satellites from a receiver position, with the Earth-rotation correction for the
    flight time |r_sat - r_rx| / c (0.075 s while the receiver is far from the Earth's surface)."""
    on_earth = float(np.linalg.norm(receiver_ecef)) > 6.0e6
    rotated = []
    for state in states:
        tau = np.linalg.norm(state.position_m - receiver_ecef) / SPEED_OF_LIGHT_MPS if on_earth else 0.075
        rotated.append(rotate_to_reception_frame(state, tau))
    positions = np.array([s.position_m for s in rotated])
    velocities = np.array([s.velocity_mps for s in rotated])
    los = positions - receiver_ecef
    ranges = np.linalg.norm(los, axis=1)
    unit = los / ranges[:, None]
    if on_earth:
        lat, lon, _ = ecef_to_geodetic(receiver_ecef)
        unit_enu = unit @ ecef_to_enu_matrix(float(lat), float(lon)).T
        azimuth, elevation = azimuth_elevation(receiver_ecef, positions)
    else:
        unit_enu = unit.copy()
        azimuth = np.zeros(len(states))
        elevation = np.full(len(states), np.pi / 2)
    return Geometry(positions, velocities, ranges, unit, unit_enu, azimuth, elevation, on_earth)


def atmospheric_delays_m(
    receiver_ecef: np.ndarray,
    geometry: Geometry,
    tow_s: float,
    ionosphere: KlobucharCoefficients | None,
    config: SolverConfig,
) -> np.ndarray:
    """Klobuchar ionosphere plus standard troposphere delays (m) of each satellite; zero while the
    receiver estimate is not yet near the Earth's surface."""
    delays = np.zeros(len(geometry.ranges))
    if not geometry.on_earth:
        return delays
    lat, lon, height = (float(v) for v in ecef_to_geodetic(receiver_ecef))
    for i, (az, el) in enumerate(zip(geometry.azimuth, geometry.elevation)):
        if config.ionosphere and ionosphere is not None:
            delays[i] += atmosphere.klobuchar_delay_m(ionosphere, lat, lon, az, el, tow_s)
        if config.troposphere:
            delays[i] += atmosphere.troposphere_delay_m(lat, height, el)
    return delays


def _position_gauss_newton(
    data: PseudorangeInput,
    keep: np.ndarray,
    x0: np.ndarray,
    ionosphere: KlobucharCoefficients | None,
    config: SolverConfig,
) -> Fit:
    """Gauss-Newton iterations of the linearised pseudorange equations on the kept satellites; the
    elevation mask and the elevation weighting apply once the estimate is near the Earth's surface."""
    x = x0.astype(float).copy()
    states = [s for s, k in zip(data.states, keep) if k]
    prns = [p for p, k in zip(data.prns, keep) if k]
    pseudorange, cn0 = data.pseudorange_m[keep], data.cn0_dbhz[keep]
    clock = np.array([s.clock_bias_s for s in states]) * SPEED_OF_LIGHT_MPS
    mask_rad = np.radians(config.elevation_mask_deg)
    for iteration in range(1, config.max_iterations + 1):
        geometry = satellite_geometry(x[:3], states)
        visible = geometry.elevation >= mask_rad if geometry.on_earth else np.ones(len(states), bool)
        if visible.sum() < 4:
            return Fit(Status.TOO_FEW_SATELLITES, used=[p for p, v in zip(prns, visible) if v], iterations=iteration)
        delays = atmospheric_delays_m(x[:3], geometry, data.tow_s, ionosphere, config)
        predicted = geometry.ranges + x[3] - clock + delays
        h = np.hstack([-geometry.unit_ecef, np.ones((len(states), 1))])
        elevation = geometry.elevation if geometry.on_earth else np.full(len(states), np.pi / 2)
        variances = pseudorange_variance_m2(config.weighting, elevation, cn0)
        h_dop = np.hstack([-geometry.unit_enu, np.ones((len(states), 1))])
        used = [p for p, v in zip(prns, visible) if v]
        fit = _linear_fit(h[visible], (pseudorange - predicted)[visible], variances[visible], h_dop[visible], used)
        if fit.status is not Status.OK:
            return fit
        x = x + fit.x
        if np.linalg.norm(fit.x) < config.convergence_m:
            fit.x, fit.iterations = x, iteration
            return fit
    return Fit(Status.NOT_CONVERGED, x=x, used=prns, iterations=config.max_iterations)


def solve_position(
    data: PseudorangeInput,
    ionosphere: KlobucharCoefficients | None = None,
    config: SolverConfig = SolverConfig(),
    initial: np.ndarray | None = None,
) -> Fit:
    """Receiver ECEF position and clock bias c dt (m), x = [x, y, z, c dt], from one epoch's
    pseudoranges by iterated weighted least squares with the residual test (see module docstring)."""
    x0 = np.zeros(4) if initial is None else np.asarray(initial, dtype=float)
    if len(data.prns) < 4:
        return Fit(Status.TOO_FEW_SATELLITES, used=list(data.prns))

    def solve(keep: np.ndarray) -> Fit:
        """Gauss-Newton on the kept satellites; from scratch if the previous epoch's start fails."""
        fit = _position_gauss_newton(data, keep, x0, ionosphere, config)
        if fit.status is Status.OK or initial is None or np.linalg.norm(x0[:3]) < 1.0:
            return fit
        return _position_gauss_newton(data, keep, np.zeros(4), ionosphere, config)  # retry from scratch

    return snooping(solve, list(data.prns), 4, config)


# ----------------------------------------------------------------------------------------------------
# Velocity from Doppler


def doppler_observations(
    geometry: Geometry, states: list[SatelliteState], doppler_hz: np.ndarray, wavelength_m: float = GPS_L1_WAVELENGTH_M
) -> np.ndarray:
    """y_i = -lambda f_D,i - u_i . v_sat,i + c dt_sv_dot,i (m/s): the Doppler range rate with the
    satellite motion and clock drift removed, the left side of thesis Equation 4-22."""
    drift = np.array([s.clock_drift_sps for s in states]) * SPEED_OF_LIGHT_MPS
    satellite_rate = np.einsum("ij,ij->i", geometry.unit_ecef, geometry.velocities)
    return -wavelength_m * doppler_hz - satellite_rate + drift


def solve_velocity(
    geometry: Geometry,
    states: list[SatelliteState],
    prns: list[int],
    doppler_hz: np.ndarray,
    cn0_dbhz: np.ndarray,
    config: SolverConfig = SolverConfig(),
    wavelength_m: float = GPS_L1_WAVELENGTH_M,
) -> Fit:
    """Receiver velocity (E, N, U, m/s) and clock drift c dt_dot (m/s), x = [v_E, v_N, v_U, c dt_dot],
    from Doppler at a known receiver position (thesis Equations 4-19 to 4-22), with the residual test."""
    y = doppler_observations(geometry, states, doppler_hz, wavelength_m)
    h = np.hstack([-geometry.unit_enu, np.ones((len(prns), 1))])
    variances = wavelength_m**2 * doppler_variance_hz2(config.weighting, geometry.elevation, cn0_dbhz)
    return snooping(
        lambda keep: _linear_fit(h[keep], y[keep], variances[keep], h[keep], [p for p, k in zip(prns, keep) if k]),
        list(prns),
        4,
        config,
    )


def solve_differential_velocity(
    unit_enu: np.ndarray,
    prns: list[int],
    differential_doppler_hz: np.ndarray,
    elevation_rad: np.ndarray,
    cn0_dbhz: np.ndarray,
    config: SolverConfig = SolverConfig(),
    wavelength_m: float = GPS_L1_WAVELENGTH_M,
) -> Fit:
    """Rover velocity (E, N, U, m/s) from reference-rover differential Doppler f_rr = f_rov - f_ref (Hz)
    with a static reference: V = (H^T Q^-1 H)^-1 H^T Q^-1 lambda f_rr, H = U (thesis Equations 4-14 to
    4-17); no clock term. ``unit_enu`` are receiver->satellite unit vectors (k x 3)."""
    h = np.asarray(unit_enu, dtype=float)
    y = wavelength_m * np.asarray(differential_doppler_hz, dtype=float)
    variances = wavelength_m**2 * doppler_variance_hz2(config.weighting, elevation_rad, cn0_dbhz)
    return snooping(
        lambda keep: _linear_fit(h[keep], y[keep], variances[keep], h[keep], [p for p, k in zip(prns, keep) if k]),
        list(prns),
        3,
        config,
    )
