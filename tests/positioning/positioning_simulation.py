"""Simulated GPS observations with known truth and noise for the positioning tests.

Pseudoranges: P = |R3(w tau) r_sat(t - tau) - r_rx| + c dt_rx - c dt_sv + I + T + noise, from the
transmit-time iteration; Doppler: f = -(u . (v_sat - v_rx) + c dt_rx_dot - c dt_sv_dot) / lambda + noise.
The noise standard deviations are sigma * sqrt(Q) of the chosen weighting model (thesis Eq 5-1..5-6).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from indoorgnss.gnss import atmosphere
from indoorgnss.gnss.constants import GPS_L1_WAVELENGTH_M, SPEED_OF_LIGHT_MPS
from indoorgnss.gnss.ephemeris import EphemerisStore, NavigationData
from indoorgnss.gnss.frames import azimuth_elevation, ecef_to_enu_matrix, geodetic_to_ecef
from indoorgnss.gnss.orbits import transmit_time_iteration
from indoorgnss.io.rinex_nav import read_rinex_nav
from indoorgnss.positioning.weighting import WeightingConfig, doppler_variance_hz2, pseudorange_variance_m2

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
WEEK, TOW = 2051, 50400.0 + 900.0
LAT, LON, HEIGHT = np.radians(22.3), np.radians(114.18), 30.0


def navigation() -> NavigationData:
    return read_rinex_nav(FIXTURES / "synthetic_gps.19n")


@dataclass
class Sky:
    """Noise-free observables of the visible satellites at one epoch."""

    prns: list
    pseudorange_m: np.ndarray
    doppler_hz: np.ndarray
    cn0_dbhz: np.ndarray
    elevation_rad: np.ndarray
    unit_enu: np.ndarray


def sky(
    nav: NavigationData,
    receiver_ecef,
    velocity_enu=(0.0, 0.0, 0.0),
    clock_bias_m=1500.0,
    clock_drift_mps=40.0,
    tow=TOW,
    mask_deg=12.0,
) -> Sky:
    store = EphemerisStore(nav)
    receiver_ecef = np.asarray(receiver_ecef, float)
    rotation = ecef_to_enu_matrix(LAT, LON)
    v_ecef = rotation.T @ np.asarray(velocity_enu, float)
    out = {k: [] for k in ("prn", "pr", "dop", "cn0", "el", "u")}
    from indoorgnss.gnss.frames import ecef_to_geodetic

    lat, lon, height = (float(v) for v in ecef_to_geodetic(receiver_ecef))
    for prn in store.prns:
        eph = store.select(prn, WEEK, tow)
        state, tau = transmit_time_iteration(eph, WEEK, tow, receiver_ecef)
        az, el = (float(v[0]) for v in azimuth_elevation(receiver_ecef, state.position_m[None, :]))
        if el < np.radians(mask_deg):
            continue
        los = state.position_m - receiver_ecef
        unit = los / np.linalg.norm(los)
        delay = atmosphere.troposphere_delay_m(lat, height, el)
        if nav.ionosphere is not None:
            delay += atmosphere.klobuchar_delay_m(nav.ionosphere, lat, lon, az, el, tow)
        out["prn"].append(prn)
        out["pr"].append(np.linalg.norm(los) + clock_bias_m - SPEED_OF_LIGHT_MPS * state.clock_bias_s + delay)
        rate = unit @ (state.velocity_mps - v_ecef) + clock_drift_mps - SPEED_OF_LIGHT_MPS * state.clock_drift_sps
        out["dop"].append(-rate / GPS_L1_WAVELENGTH_M)
        out["cn0"].append(28.0 + 20.0 * np.sin(el) + 3.0 * np.cos(3.0 * prn))
        out["el"].append(el)
        out["u"].append(rotation @ unit)
    return Sky(
        out["prn"],
        np.array(out["pr"]),
        np.array(out["dop"]),
        np.array(out["cn0"]),
        np.array(out["el"]),
        np.array(out["u"]),
    )


def noise(rng, weighting: WeightingConfig, s: Sky) -> tuple[np.ndarray, np.ndarray]:
    """Pseudorange (m) and Doppler (Hz) noise drawn with the model's variances."""
    pr = rng.normal(size=len(s.prns)) * np.sqrt(pseudorange_variance_m2(weighting, s.elevation_rad, s.cn0_dbhz))
    dop = rng.normal(size=len(s.prns)) * np.sqrt(doppler_variance_hz2(weighting, s.elevation_rad, s.cn0_dbhz))
    return pr, dop


def truth_ecef() -> np.ndarray:
    return geodetic_to_ecef(LAT, LON, HEIGHT)
