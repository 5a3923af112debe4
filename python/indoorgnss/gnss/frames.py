"""Frames: WGS-84 geodetic and ECEF coordinates, the ECEF-to-ENU rotation, azimuth and elevation. The
radii of curvature and the l-frame position equation (thesis Equation 2-6) are in ``gnss.earth``.

Angles are radians, lengths metres. The local-level frame is East-North-Up (DESIGN.md). Functions accept
scalars or numpy arrays where it is natural (``geodetic_to_ecef``, ``ecef_to_geodetic``).
"""

from __future__ import annotations

import numpy as np

from indoorgnss.gnss.constants import WGS84_E2
from indoorgnss.gnss.earth import prime_vertical_radius


def geodetic_to_ecef(lat_rad, lon_rad, height_m) -> np.ndarray:
    """ECEF x, y, z (m) of WGS-84 latitude, longitude (rad) and ellipsoidal height (m); shape (..., 3)."""
    n = prime_vertical_radius(lat_rad)
    cos_lat = np.cos(lat_rad)
    x = (n + height_m) * cos_lat * np.cos(lon_rad)
    y = (n + height_m) * cos_lat * np.sin(lon_rad)
    z = (n * (1.0 - WGS84_E2) + height_m) * np.sin(lat_rad)
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1).astype(float)


def ecef_to_geodetic(ecef_m) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """WGS-84 latitude (rad), longitude (rad) and ellipsoidal height (m) of ECEF points (..., 3).

    Fixed-point iteration on latitude; converges to below 1e-12 rad (6 um) in a few steps for points
    near the Earth's surface and up to GPS orbit heights.
    """
    xyz = np.asarray(ecef_m, dtype=float)
    x, y, z = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    p = np.hypot(x, y)
    lon = np.arctan2(y, x)
    lat = np.arctan2(z, p * (1.0 - WGS84_E2))
    height = np.zeros_like(p)
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(10):
            n = prime_vertical_radius(lat)
            near_equator = np.abs(lat) < np.pi / 4
            height = np.where(near_equator, p / np.cos(lat) - n, z / np.sin(lat) - n * (1 - WGS84_E2))
            lat = np.arctan2(z, p * (1.0 - WGS84_E2 * n / (n + height)))
    return lat, lon, height


def ecef_to_enu_matrix(lat_rad: float, lon_rad: float) -> np.ndarray:
    """Rotation R_e^l (3x3) taking ECEF vector components to East, North, Up at (lat, lon)."""
    sl, cl = np.sin(lat_rad), np.cos(lat_rad)
    so, co = np.sin(lon_rad), np.cos(lon_rad)
    return np.array(
        [
            [-so, co, 0.0],
            [-sl * co, -sl * so, cl],
            [cl * co, cl * so, sl],
        ]
    )


def azimuth_elevation(receiver_ecef_m, satellite_ecef_m) -> tuple[np.ndarray, np.ndarray]:
    """Azimuth (rad, clockwise from north, 0..2pi) and elevation (rad) of satellites (k, 3) seen from a
    receiver (3,), both in ECEF."""
    receiver = np.asarray(receiver_ecef_m, dtype=float)
    lat, lon, _ = ecef_to_geodetic(receiver)
    los = np.atleast_2d(np.asarray(satellite_ecef_m, dtype=float) - receiver)
    enu = los @ ecef_to_enu_matrix(float(lat), float(lon)).T
    azimuth = np.mod(np.arctan2(enu[:, 0], enu[:, 1]), 2 * np.pi)
    elevation = np.arctan2(enu[:, 2], np.hypot(enu[:, 0], enu[:, 1]))
    return azimuth, elevation
