"""Frames against closed forms and finite differences (thesis Equation 2-6)."""

import numpy as np
import pytest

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


def test_position_rate_matrix_against_finite_difference():
    """D^-1 v (thesis Eq 2-6) equals the change of (lat, lon, h) per second under an ENU velocity."""
    lat, lon, h = np.radians(51.08), np.radians(-114.13), 1100.0
    v_enu = np.array([3.0, -4.0, 0.5])
    rates = frames.position_rate_matrix(lat, h) @ v_enu
    dt = 1e-3
    p1 = frames.geodetic_to_ecef(lat, lon, h) + dt * frames.ecef_to_enu_matrix(lat, lon).T @ v_enu
    lat1, lon1, h1 = frames.ecef_to_geodetic(p1)
    np.testing.assert_allclose([(lat1 - lat) / dt, (lon1 - lon) / dt], rates[:2], rtol=1e-6)
    assert (h1 - h) / dt == pytest.approx(rates[2], abs=1e-5)  # ECEF rounding (1e-9 m) over dt
    spherical = frames.position_rate_matrix(lat, h, spherical_radius_m=6.371e6)
    assert spherical[0, 1] == pytest.approx(1 / (6.371e6 + h))
