"""The WGS-84 Earth model of local-level (ENU) navigation: the radii of curvature and the position-rate
matrix of thesis Equation 2-6, normal gravity, and the Earth and transport rates in the l-frame.

Angles are radians, lengths metres, rates rad/s. The l-frame is East-North-Up (DESIGN.md). The
ellipsoid (a, e^2) and the Earth rotation rate are those of ``indoorgnss.gnss.constants``; the normal
gravity field's own constants (NIMA TR8350.2, Table 3.4 and Equations 4-1 and 4-3) are defined here.
"""

from __future__ import annotations

import numpy as np

from indoorgnss.gnss.constants import EARTH_ROTATION_RATE_RADPS, WGS84_A_M, WGS84_E2, WGS84_F

WGS84_EQUATORIAL_GRAVITY_MPS2 = 9.7803253359
"""Normal gravity on the ellipsoid at the equator, gamma_e, m/s^2 (NIMA TR8350.2 Table 3.4)."""

WGS84_POLAR_GRAVITY_MPS2 = 9.8321849378
"""Normal gravity on the ellipsoid at the poles, gamma_p, m/s^2 (NIMA TR8350.2 Table 3.4)."""

WGS84_GM_M3PS2 = 3.986004418e14
"""WGS-84 Earth gravitational constant (with the atmosphere), m^3/s^2, of the normal gravity field; the
GPS orbit equations use IS-GPS-200's value, ``constants.GM_EARTH_M3PS2``."""

WGS84_B_M = WGS84_A_M * (1.0 - WGS84_F)
"""WGS-84 semi-minor axis, m."""

SOMIGLIANA_K = WGS84_B_M * WGS84_POLAR_GRAVITY_MPS2 / (WGS84_A_M * WGS84_EQUATORIAL_GRAVITY_MPS2) - 1.0
"""k = b gamma_p / (a gamma_e) - 1 of Somigliana's formula (about 0.00193185)."""

GRAVITY_RATIO_M = EARTH_ROTATION_RATE_RADPS**2 * WGS84_A_M**2 * WGS84_B_M / WGS84_GM_M3PS2
"""m = omega^2 a^2 b / GM of the height correction of normal gravity (about 0.00344979)."""


def prime_vertical_radius(lat_rad):
    """Radius of curvature in the prime vertical, R_N = a / sqrt(1 - e^2 sin^2 lat), m."""
    return WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * np.sin(lat_rad) ** 2)


def meridian_radius(lat_rad):
    """Radius of curvature in the meridian, R_M = a (1 - e^2) / (1 - e^2 sin^2 lat)^(3/2), m."""
    return WGS84_A_M * (1.0 - WGS84_E2) / (1.0 - WGS84_E2 * np.sin(lat_rad) ** 2) ** 1.5


def position_rate_matrix(lat_rad: float, height_m: float, spherical_radius_m: float | None = None) -> np.ndarray:
    """D^-1 of thesis Equation 2-6: maps l-frame velocity (v_e, v_n, v_u) to the rates of
    (latitude, longitude, height) in rad/s, rad/s, m/s.

    The thesis writes it with a spherical Earth radius R_E; by default this uses the WGS-84 radii of
    curvature (R_M for latitude, R_N for longitude), which is what the ellipsoidal geodetic coordinates
    need. Pass ``spherical_radius_m`` to get the thesis' spherical form exactly.
    """
    r_m = meridian_radius(lat_rad) if spherical_radius_m is None else spherical_radius_m
    r_n = prime_vertical_radius(lat_rad) if spherical_radius_m is None else spherical_radius_m
    return np.array(
        [
            [0.0, 1.0 / (r_m + height_m), 0.0],
            [1.0 / ((r_n + height_m) * np.cos(lat_rad)), 0.0, 0.0],
            [0.0, 0.0, 1.0],
        ]
    )


def normal_gravity_mps2(lat_rad, height_m=0.0):
    """Magnitude of WGS-84 normal gravity, m/s^2, at geodetic latitude and ellipsoidal height: Somigliana's
    closed formula gamma = gamma_e (1 + k sin^2 lat) / sqrt(1 - e^2 sin^2 lat) on the ellipsoid (NIMA
    TR8350.2 Eq 4-1) times the second-order height correction
    1 - 2 (1 + f + m - 2 f sin^2 lat) h / a + 3 h^2 / a^2 (Eq 4-3), valid to some 20 km above it."""
    sin2 = np.sin(lat_rad) ** 2
    surface = WGS84_EQUATORIAL_GRAVITY_MPS2 * (1.0 + SOMIGLIANA_K * sin2) / np.sqrt(1.0 - WGS84_E2 * sin2)
    h = np.asarray(height_m, dtype=float)
    correction = 1.0 - 2.0 / WGS84_A_M * (1.0 + WGS84_F + GRAVITY_RATIO_M - 2.0 * WGS84_F * sin2) * h
    return surface * (correction + 3.0 * h**2 / WGS84_A_M**2)


def gravity_enu_mps2(lat_rad, height_m=0.0) -> np.ndarray:
    """Normal gravity as an l-frame vector (..., 3), m/s^2: (0, 0, -gamma), along the ellipsoid normal
    (the deflection of the normal gravity vector from it, below 1e-3 arcsec near the surface, neglected)."""
    gamma = np.asarray(normal_gravity_mps2(lat_rad, height_m))
    zero = np.zeros_like(gamma)
    return np.stack([zero, zero, -gamma], axis=-1)


def earth_rate_enu_radps(lat_rad) -> np.ndarray:
    """omega_ie^l (..., 3), rad/s: the Earth's rotation in the l-frame, omega_e (0, cos lat, sin lat)."""
    lat = np.asarray(lat_rad, dtype=float)
    return EARTH_ROTATION_RATE_RADPS * np.stack([np.zeros_like(lat), np.cos(lat), np.sin(lat)], axis=-1)


def transport_rate_enu_radps(lat_rad, height_m, velocity_enu_mps) -> np.ndarray:
    """omega_el^l (..., 3), rad/s: the l-frame's rotation relative to the Earth as it moves with the ENU
    velocity (v_e, v_n, v_u): (-v_n / (R_M + h), v_e / (R_N + h), v_e tan(lat) / (R_N + h)), the rates
    of latitude and longitude of Equation 2-6 seen in the l-frame."""
    v = np.asarray(velocity_enu_mps, dtype=float)
    lat = np.asarray(lat_rad, dtype=float)
    h = np.asarray(height_m, dtype=float)
    r_m = meridian_radius(lat) + h
    r_n = prime_vertical_radius(lat) + h
    v_e, v_n = v[..., 0], v[..., 1]
    return np.stack([-v_n / r_m, v_e / r_n, v_e * np.tan(lat) / r_n], axis=-1)
