"""Satellite position, velocity and clock from a broadcast ephemeris; transmit time; Earth rotation.

- ``satellite_state``: ECEF position and velocity (IS-GPS-200 20.3.3.4.3, Table 20-IV; the velocity is
  the analytic time derivative of the same equations) and the SV clock offset and drift with the
  relativistic term and the L1 group delay TGD (IS-GPS-200 20.3.3.3.3.1 and 20.3.3.3.3.2).
- ``transmit_state``: the state at the transmission time implied by a pseudorange,
  t = t_rx - P/c - dt_sv (IS-GPS-200 20.3.3.3.3.1 Equation 1), independent of the receiver position.
- ``rotate_to_reception_frame``: the Earth-rotation (Sagnac) correction, the rotation of the ECEF frame
  during the signal flight time.
- ``transmit_time_iteration``: the geometric flight time to a known receiver position, iterated to
  convergence (for simulation and for truth).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from indoorgnss.gnss.constants import (
    EARTH_ROTATION_RATE_RADPS,
    GM_EARTH_M3PS2,
    RELATIVISTIC_F_SPM,
    SPEED_OF_LIGHT_MPS,
)
from indoorgnss.gnss.ephemeris import GpsEphemeris
from indoorgnss.gnss.time import SECONDS_PER_WEEK, wrap_week_crossover


@dataclass(frozen=True)
class SatelliteState:
    """Satellite ECEF position (m) and velocity (m/s), and clock offset (s) and drift (s/s) at a time.

    ``clock_bias_s`` is Delta t_sv of IS-GPS-200 20.3.3.3.3.1 for the L1 C/A user (polynomial +
    relativistic term - TGD): the modelled pseudorange is range + c (dt_receiver - clock_bias_s).
    """

    position_m: np.ndarray
    velocity_mps: np.ndarray
    clock_bias_s: float
    clock_drift_sps: float
    relativistic_s: float


def solve_kepler(mean_anomaly_rad: float, e: float, tolerance_rad: float = 1e-14) -> float:
    """Eccentric anomaly E of M = E - e sin E (IS-GPS-200 Table 20-IV), by Newton iteration."""
    ecc_anomaly = mean_anomaly_rad
    for _ in range(30):
        step = (ecc_anomaly - e * math.sin(ecc_anomaly) - mean_anomaly_rad) / (1.0 - e * math.cos(ecc_anomaly))
        ecc_anomaly -= step
        if abs(step) < tolerance_rad:
            break
    return ecc_anomaly


def satellite_state(eph: GpsEphemeris, gps_week: int, tow_s: float) -> SatelliteState:
    """Position, velocity and clock of the satellite at GPS system time (week, seconds of week) of
    transmission, in the ECEF frame of that instant (IS-GPS-200 Table 20-IV and 20.3.3.3.3.1)."""
    a = eph.sqrt_a_sqrtm**2
    tk = wrap_week_crossover((gps_week - eph.week) * SECONDS_PER_WEEK + tow_s - eph.toe_s)
    n = math.sqrt(GM_EARTH_M3PS2 / a**3) + eph.delta_n_radps
    ecc_anomaly = solve_kepler(eph.m0_rad + n * tk, eph.e)
    sin_e, cos_e = math.sin(ecc_anomaly), math.cos(ecc_anomaly)
    one_minus = 1.0 - eph.e * cos_e
    ecc_anomaly_rate = n / one_minus
    root = math.sqrt(1.0 - eph.e**2)
    true_anomaly = math.atan2(root * sin_e, cos_e - eph.e)
    true_anomaly_rate = ecc_anomaly_rate * root / one_minus

    phi = true_anomaly + eph.omega_rad
    s2, c2 = math.sin(2 * phi), math.cos(2 * phi)
    u = phi + eph.cus_rad * s2 + eph.cuc_rad * c2
    r = a * one_minus + eph.crs_m * s2 + eph.crc_m * c2
    i = eph.i0_rad + eph.cis_rad * s2 + eph.cic_rad * c2 + eph.idot_radps * tk
    u_rate = true_anomaly_rate * (1.0 + 2.0 * (eph.cus_rad * c2 - eph.cuc_rad * s2))
    r_rate = a * eph.e * sin_e * ecc_anomaly_rate + 2.0 * true_anomaly_rate * (eph.crs_m * c2 - eph.crc_m * s2)
    i_rate = eph.idot_radps + 2.0 * true_anomaly_rate * (eph.cis_rad * c2 - eph.cic_rad * s2)

    xp, yp = r * math.cos(u), r * math.sin(u)
    xp_rate = r_rate * math.cos(u) - r * u_rate * math.sin(u)
    yp_rate = r_rate * math.sin(u) + r * u_rate * math.cos(u)

    node_rate = eph.omega_dot_radps - EARTH_ROTATION_RATE_RADPS
    node = eph.omega0_rad + node_rate * tk - EARTH_ROTATION_RATE_RADPS * eph.toe_s
    sn, cn = math.sin(node), math.cos(node)
    si, ci = math.sin(i), math.cos(i)
    x = xp * cn - yp * ci * sn
    y = xp * sn + yp * ci * cn
    z = yp * si
    vx = xp_rate * cn - yp_rate * ci * sn + yp * si * sn * i_rate - y * node_rate
    vy = xp_rate * sn + yp_rate * ci * cn - yp * si * cn * i_rate + x * node_rate
    vz = yp_rate * si + yp * ci * i_rate

    tc = wrap_week_crossover((gps_week - eph.toc_week) * SECONDS_PER_WEEK + tow_s - eph.toc_s)
    relativistic = RELATIVISTIC_F_SPM * eph.e * eph.sqrt_a_sqrtm * sin_e
    relativistic_rate = RELATIVISTIC_F_SPM * eph.e * eph.sqrt_a_sqrtm * cos_e * ecc_anomaly_rate
    bias = eph.af0_s + eph.af1_sps * tc + eph.af2_sps2 * tc**2 + relativistic - eph.tgd_s
    drift = eph.af1_sps + 2.0 * eph.af2_sps2 * tc + relativistic_rate
    return SatelliteState(np.array([x, y, z]), np.array([vx, vy, vz]), bias, drift, relativistic)


def transmit_state(
    eph: GpsEphemeris, gps_week: int, receive_tow_s: float, pseudorange_m: float, iterations: int = 3
) -> tuple[SatelliteState, float]:
    """Satellite state at the GPS time of transmission of a pseudorange received at receiver-clock time
    (week, seconds of week), and that transmit time (s of week, may lie in the previous week's range).

    The satellite clock read t_sv = t_rx - P / c at transmission; GPS time is t = t_sv - dt_sv(t)
    (IS-GPS-200 20.3.3.3.3.1 Equation 1), iterated because dt_sv depends on t.
    """
    t_sv = receive_tow_s - pseudorange_m / SPEED_OF_LIGHT_MPS
    t = t_sv
    for _ in range(iterations):
        state = satellite_state(eph, gps_week, t)
        t = t_sv - state.clock_bias_s
    return satellite_state(eph, gps_week, t), t


def rotate_to_reception_frame(state: SatelliteState, flight_time_s: float) -> SatelliteState:
    """The state expressed in the ECEF frame of the reception instant: a rotation by
    omega_e * flight time about the z axis (Earth-rotation, or Sagnac, correction)."""
    theta = EARTH_ROTATION_RATE_RADPS * flight_time_s
    c, s = math.cos(theta), math.sin(theta)
    rotation = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    return SatelliteState(
        rotation @ state.position_m,
        rotation @ state.velocity_mps,
        state.clock_bias_s,
        state.clock_drift_sps,
        state.relativistic_s,
    )


def transmit_time_iteration(
    eph: GpsEphemeris, gps_week: int, receive_tow_s: float, receiver_ecef_m, tolerance_s: float = 1e-12
) -> tuple[SatelliteState, float]:
    """Satellite state, in the reception-instant ECEF frame, at the transmission of a signal that reaches
    a known receiver position at GPS time (week, seconds of week); returns it and the flight time (s).

    Iterates tau = |R3(omega_e tau) r_sat(t - tau) - r_rx| / c from tau = 0.075 s.
    """
    receiver = np.asarray(receiver_ecef_m, dtype=float)
    tau = 0.075
    for _ in range(10):
        state = rotate_to_reception_frame(satellite_state(eph, gps_week, receive_tow_s - tau), tau)
        new_tau = float(np.linalg.norm(state.position_m - receiver)) / SPEED_OF_LIGHT_MPS
        converged = abs(new_tau - tau) < tolerance_s
        tau = new_tau
        if converged:
            break
    return rotate_to_reception_frame(satellite_state(eph, gps_week, receive_tow_s - tau), tau), tau
