"""Frames against closed forms and round trips."""

import numpy as np

from indoorgnss.gnss import frames
from indoorgnss.gnss.constants import WGS84_A_M, WGS84_E2


def test_geodetic_to_ecef_known_points():
    np.testing.assert_allclose(frames.geodetic_to_ecef(0.0, 0.0, 0.0), [WGS84_A_M, 0, 0], atol=1e-9)
    b = WGS84_A_M * np.sqrt(1 - WGS84_E2)
    np.testing.assert_allclose(frames.geodetic_to_ecef(np.pi / 2, 0.3, 100.0), [0, 0, b + 100.0], atol=1e-6)


def test_round_trip_many_points():
    rng = np.random.default_rng(1)
    lat = rng.uniform(-np.pi / 2 + 1e-6, np.pi / 2 - 1e-6, 500)
    lon = rng.uniform(-np.pi, np.pi, 500)
    h = rng.uniform(-500, 2.0e7, 500)
    back = frames.ecef_to_geodetic(frames.geodetic_to_ecef(lat, lon, h))
    np.testing.assert_allclose(back[0], lat, atol=1e-11)
    np.testing.assert_allclose(np.angle(np.exp(1j * (back[1] - lon))), 0, atol=1e-12)
    np.testing.assert_allclose(back[2], h, atol=1e-4)


def test_enu_rotation_is_orthonormal_and_up_is_normal():
    lat, lon = np.radians(22.3), np.radians(114.18)
    r = frames.ecef_to_enu_matrix(lat, lon)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-15)
    p0 = frames.geodetic_to_ecef(lat, lon, 0.0)
    up = frames.geodetic_to_ecef(lat, lon, 1.0) - p0
    np.testing.assert_allclose(r @ up, [0, 0, 1], atol=1e-9)


def test_azimuth_elevation():
    lat, lon = np.radians(40.0), np.radians(-105.0)
    rx = frames.geodetic_to_ecef(lat, lon, 1600.0)
    r = frames.ecef_to_enu_matrix(lat, lon)
    targets = rx + np.array([r.T @ [0, 0, 2e7], r.T @ [1e7, 0, 1e7], r.T @ [0, -1e7, 0]])
    az, el = frames.azimuth_elevation(rx, targets)
    np.testing.assert_allclose(np.degrees(el), [90, 45, 0], atol=1e-9)
    np.testing.assert_allclose(np.degrees(az[1:]), [90, 180], atol=1e-9)
