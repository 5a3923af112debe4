"""Errors of a trajectory against a reference trajectory: availability and RMS errors.

The reference (truth) is interpolated linearly in time (latitude, longitude, height) to each solution
epoch where two truth samples no more than ``max_gap_s`` apart bracket it. Errors are the ENU components
of (solution - truth) at the truth position; horizontal error sqrt(e^2 + n^2), vertical |u|, 3D the norm.
Availability is the fraction of truth epochs inside the solution's time span that have a solution
(status ok) within ``match_s`` seconds.

Velocity (``evaluate_velocity``, m/s): truth files hold positions only, so the truth velocity is the
central difference of the truth ECEF positions (``truth_velocity_enu``), interpolated linearly in time to
each solution epoch like the positions. The error is the solution velocity (ENU at the solution position,
taken to ECEF) minus the truth velocity, in ENU at the truth position.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from indoorgnss.gnss.frames import ecef_to_enu_matrix, ecef_to_geodetic, geodetic_to_ecef
from indoorgnss.gnss.time import gps_seconds


@dataclass(frozen=True)
class Evaluation:
    """Availability (0..1), the number of truth epochs it is counted over, the number of compared
    epochs, and the RMS of the horizontal, vertical and 3D position errors (m)."""

    availability: float
    truth_epochs: int
    compared: int
    rms_horizontal_m: float
    rms_vertical_m: float
    rms_3d_m: float


@dataclass(frozen=True)
class VelocityEvaluation:
    """Availability (0..1) of velocity solutions, the number of truth epochs it is counted over, the
    number of compared epochs, and the RMS of the horizontal, vertical and 3D velocity errors (m/s)."""

    availability: float
    truth_epochs: int
    compared: int
    rms_horizontal_mps: float
    rms_vertical_mps: float
    rms_3d_mps: float


def _valid(solution: pd.DataFrame, velocity: bool = False) -> pd.DataFrame:
    """Rows of a trajectory table with finite coordinates (and status ok when a status column exists);
    with ``velocity`` also finite ve/vn/vu_mps (and velocity_status ok when that column exists)."""
    ok = np.isfinite(solution["lat_deg"].to_numpy(float))
    if "status" in solution.columns:
        ok &= solution["status"].to_numpy() == "ok"
    if velocity:
        for column in ("ve_mps", "vn_mps", "vu_mps"):
            ok &= np.isfinite(solution[column].to_numpy(float))
        if "velocity_status" in solution.columns:
            ok &= solution["velocity_status"].to_numpy() == "ok"
    return solution[ok]


def _times(table: pd.DataFrame) -> np.ndarray:
    """Continuous GPS seconds of a table's gps_week and tow_s columns."""
    return gps_seconds(table["gps_week"].to_numpy(float), table["tow_s"].to_numpy(float))


def _bracket(t_truth: np.ndarray, t_sol: np.ndarray, max_gap_s: float):
    """For sorted truth times (at least two): the left and right bracketing indices of each solution time,
    its interpolation fraction, and whether a truth pair no more than ``max_gap_s`` apart brackets it."""
    right = np.clip(np.searchsorted(t_truth, t_sol), 1, len(t_truth) - 1)
    left = right - 1
    inside = (t_sol >= t_truth[0]) & (t_sol <= t_truth[-1]) & (t_truth[right] - t_truth[left] <= max_gap_s)
    fraction = np.where(inside, (t_sol - t_truth[left]) / np.maximum(t_truth[right] - t_truth[left], 1e-9), 0.0)
    return left, right, fraction, inside


def enu_errors(solution: pd.DataFrame, truth: pd.DataFrame, max_gap_s: float = 1.5) -> np.ndarray:
    """ENU errors (k x 3, m) of the valid solution rows against the interpolated truth; rows without a
    bracketing truth pair are left out."""
    solution = _valid(solution)
    t_truth = _times(truth)
    order = np.argsort(t_truth)
    t_truth = t_truth[order]
    if len(t_truth) < 2:
        return np.zeros((0, 3))
    left, right, fraction, inside = _bracket(t_truth, _times(solution), max_gap_s)
    columns = [truth[c].to_numpy(float)[order] for c in ("lat_deg", "lon_deg", "height_m")]
    interpolated = [c[left] + fraction * (c[right] - c[left]) for c in columns]
    lat_t, lon_t, h_t = (np.radians(interpolated[0]), np.radians(interpolated[1]), interpolated[2])
    sol_ecef = geodetic_to_ecef(
        np.radians(solution["lat_deg"].to_numpy(float)),
        np.radians(solution["lon_deg"].to_numpy(float)),
        solution["height_m"].to_numpy(float),
    )
    truth_ecef = geodetic_to_ecef(lat_t, lon_t, h_t)
    errors = [
        ecef_to_enu_matrix(la, lo) @ d
        for la, lo, d in zip(lat_t[inside], lon_t[inside], (sol_ecef - truth_ecef)[inside])
    ]
    return np.array(errors).reshape(-1, 3)


def _truth_velocity_ecef(truth: pd.DataFrame, max_gap_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sorted truth times (s), ECEF positions (n x 3, m) and finite-difference ECEF velocities (n x 3, m/s;
    NaN for a sample with no neighbour within ``max_gap_s``)."""
    t = _times(truth)
    order = np.argsort(t, kind="stable")
    t = t[order]
    lat = np.radians(truth["lat_deg"].to_numpy(float)[order])
    lon = np.radians(truth["lon_deg"].to_numpy(float)[order])
    position = geodetic_to_ecef(lat, lon, truth["height_m"].to_numpy(float)[order]).reshape(-1, 3)
    n = len(t)
    velocity = np.full((n, 3), np.nan)
    if n < 2:
        return t, position, velocity
    step = np.diff(t)
    linked = (step > 0.0) & (step <= max_gap_s)  # sample k and k+1 are neighbours
    has_prev = np.concatenate([[False], linked])
    has_next = np.concatenate([linked, [False]])
    previous = np.maximum(np.arange(n) - 1, 0)
    following = np.minimum(np.arange(n) + 1, n - 1)
    first = np.where(has_prev, previous, np.arange(n))
    last = np.where(has_next, following, np.arange(n))
    usable = has_prev | has_next
    span = t[last] - t[first]
    velocity[usable] = (position[last] - position[first])[usable] / span[usable, None]
    return t, position, velocity


def truth_velocity_enu(truth: pd.DataFrame, max_gap_s: float = 1.5) -> pd.DataFrame:
    """The truth table (sorted by time) with ``ve_mps, vn_mps, vu_mps`` derived from its positions.

    Truth files carry positions only. The velocity at sample k is the central difference of the ECEF
    positions, (r[k+1] - r[k-1]) / (t[k+1] - t[k-1]); at the ends of the track, and next to a gap longer
    than ``max_gap_s`` seconds, the one-sided difference to the remaining neighbour; NaN for an isolated
    sample. The ECEF velocity is rotated into ENU at the truth position of sample k (m/s).

    The central difference is exact for motion at constant velocity; on a circle of speed v and angular
    rate w sampled every h seconds it gives the tangential velocity scaled by sin(w h)/(w h), an error of
    about v (w h)^2 / 6. The one-sided difference is first order: it is off by about a h / 2 for an
    acceleration a.
    """
    order = np.argsort(_times(truth), kind="stable")
    table = truth.iloc[order].reset_index(drop=True).copy()
    _, _, velocity = _truth_velocity_ecef(table, max_gap_s)
    lat = np.radians(table["lat_deg"].to_numpy(float))
    lon = np.radians(table["lon_deg"].to_numpy(float))
    enu = np.array([ecef_to_enu_matrix(la, lo) @ v for la, lo, v in zip(lat, lon, velocity)]).reshape(-1, 3)
    table["ve_mps"], table["vn_mps"], table["vu_mps"] = enu[:, 0], enu[:, 1], enu[:, 2]
    return table


def velocity_enu_errors(solution: pd.DataFrame, truth: pd.DataFrame, max_gap_s: float = 1.5) -> np.ndarray:
    """ENU velocity errors (k x 3, m/s) of the valid velocity rows of a solution against the truth
    velocity of ``truth_velocity_enu`` interpolated linearly in time; rows without a bracketing pair of
    truth samples (no more than ``max_gap_s`` apart, both with a velocity) are left out."""
    solution = _valid(solution, velocity=True)
    t_truth, position, velocity = _truth_velocity_ecef(truth, max_gap_s)
    if len(t_truth) < 2:
        return np.zeros((0, 3))
    left, right, fraction, inside = _bracket(t_truth, _times(solution), max_gap_s)
    inside &= np.isfinite(velocity[left, 0]) & np.isfinite(velocity[right, 0])
    f = fraction[:, None]
    truth_position = position[left] + f * (position[right] - position[left])
    truth_velocity = velocity[left] + f * (velocity[right] - velocity[left])
    lat_s = np.radians(solution["lat_deg"].to_numpy(float))
    lon_s = np.radians(solution["lon_deg"].to_numpy(float))
    v_sol_enu = solution[["ve_mps", "vn_mps", "vu_mps"]].to_numpy(float)
    errors = []
    for k in np.flatnonzero(inside):
        v_sol_ecef = ecef_to_enu_matrix(lat_s[k], lon_s[k]).T @ v_sol_enu[k]
        lat_t, lon_t = _geodetic_angles(truth_position[k])
        errors.append(ecef_to_enu_matrix(lat_t, lon_t) @ (v_sol_ecef - truth_velocity[k]))
    return np.array(errors).reshape(-1, 3)


def _geodetic_angles(ecef_m: np.ndarray) -> tuple[float, float]:
    """WGS-84 latitude and longitude (rad) of an ECEF point."""
    lat, lon, _ = ecef_to_geodetic(ecef_m)
    return float(lat), float(lon)


def _availability(all_t: np.ndarray, t_sol: np.ndarray, t_truth: np.ndarray, match_s: float) -> tuple[float, int]:
    """Fraction of truth times within the span of ``all_t`` that have a time of ``t_sol`` (sorted) within
    ``match_s``, and the number of those truth times."""
    if len(all_t) == 0:
        return 0.0, 0
    t_truth = t_truth[(t_truth >= all_t.min() - match_s) & (t_truth <= all_t.max() + match_s)]
    if len(t_truth) == 0:
        return float("nan"), 0
    if len(t_sol) == 0:
        return 0.0, len(t_truth)
    index = (
        np.clip(np.searchsorted(t_sol, t_truth), 1, len(t_sol) - 1) if len(t_sol) > 1 else np.zeros(len(t_truth), int)
    )
    nearest = np.minimum(np.abs(t_sol[index] - t_truth), np.abs(t_sol[np.maximum(index - 1, 0)] - t_truth))
    return float(np.mean(nearest <= match_s)), len(t_truth)


def availability(
    solution: pd.DataFrame, truth: pd.DataFrame, match_s: float = 0.5, velocity: bool = False
) -> tuple[float, int]:
    """Fraction of truth epochs within the solution's time span that have a valid solution (with
    ``velocity``: a valid velocity) within ``match_s``, and the number of those truth epochs."""
    return _availability(_times(solution), np.sort(_times(_valid(solution, velocity))), _times(truth), match_s)


def _rms(errors: np.ndarray) -> tuple[float, float, float]:
    """Horizontal, vertical and 3D RMS of ENU errors (k x 3)."""
    horizontal = np.hypot(errors[:, 0], errors[:, 1])
    return (
        float(np.sqrt(np.mean(horizontal**2))),
        float(np.sqrt(np.mean(errors[:, 2] ** 2))),
        float(np.sqrt(np.mean(np.sum(errors**2, axis=1)))),
    )


def evaluate(solution: pd.DataFrame, truth: pd.DataFrame, max_gap_s: float = 1.5, match_s: float = 0.5) -> Evaluation:
    """Availability and horizontal, vertical and 3D RMS position errors (m) of a trajectory table against truth."""
    errors = enu_errors(solution, truth, max_gap_s)
    avail, count = availability(solution, truth, match_s)
    if len(errors) == 0:
        return Evaluation(avail, count, 0, np.nan, np.nan, np.nan)
    return Evaluation(avail, count, len(errors), *_rms(errors))


def evaluate_velocity(
    solution: pd.DataFrame, truth: pd.DataFrame, max_gap_s: float = 1.5, match_s: float = 0.5
) -> VelocityEvaluation:
    """Availability of velocity solutions and horizontal, vertical and 3D RMS velocity errors (m/s) of a
    trajectory table (``ve_mps, vn_mps, vu_mps``) against the velocity derived from a truth track of
    positions (``truth_velocity_enu``). ``max_gap_s`` bounds both the finite differences and the
    interpolation."""
    errors = velocity_enu_errors(solution, truth, max_gap_s)
    avail, count = availability(solution, truth, match_s, velocity=True)
    if len(errors) == 0:
        return VelocityEvaluation(avail, count, 0, np.nan, np.nan, np.nan)
    return VelocityEvaluation(avail, count, len(errors), *_rms(errors))
