"""The WGS-84 Earth model against closed forms, published values and finite differences: radii of
curvature, the position-rate matrix of thesis Equation 2-6, normal gravity, Earth and transport rates."""

import numpy as np
import pytest

from indoorgnss.gnss import earth, frames
from indoorgnss.gnss.constants import EARTH_ROTATION_RATE_RADPS, WGS84_A_M, WGS84_E2


def test_radii_of_curvature_at_equator_and_pole():
    assert earth.prime_vertical_radius(0.0) == pytest.approx(WGS84_A_M, rel=1e-15)
    assert earth.meridian_radius(0.0) == pytest.approx(WGS84_A_M * (1 - WGS84_E2), rel=1e-15)
    polar = WGS84_A_M / np.sqrt(1 - WGS84_E2)  # a^2 / b at the pole, both radii
    assert earth.prime_vertical_radius(np.pi / 2) == pytest.approx(polar, rel=1e-15)
    assert earth.meridian_radius(np.pi / 2) == pytest.approx(polar, rel=1e-15)
    assert polar == pytest.approx(WGS84_A_M**2 / earth.WGS84_B_M, rel=1e-15)


def test_radii_against_the_geometry_of_the_ellipse():
    """R_M is the radius of the meridian ellipse's osculating circle: ds/dlat along the meridian (finite
    difference of geodetic_to_ecef); R_N is the distance from the point to the polar axis along the
    normal: p / cos(lat)."""
    lat, d = np.radians(37.0), 1e-7
    north = frames.geodetic_to_ecef(lat + d, 0.0, 0.0) - frames.geodetic_to_ecef(lat - d, 0.0, 0.0)
    assert np.linalg.norm(north) / (2 * d) == pytest.approx(earth.meridian_radius(lat), rel=1e-9)
    point = frames.geodetic_to_ecef(lat, 0.3, 0.0)
    assert np.hypot(point[0], point[1]) / np.cos(lat) == pytest.approx(earth.prime_vertical_radius(lat), rel=1e-14)


def test_position_rate_matrix_against_finite_difference():
    """D^-1 v (thesis Eq 2-6) equals the change of (lat, lon, h) per second under an ENU velocity."""
    lat, lon, h = np.radians(51.08), np.radians(-114.13), 1100.0
    v_enu = np.array([3.0, -4.0, 0.5])
    rates = earth.position_rate_matrix(lat, h) @ v_enu
    dt = 1e-3
    p1 = frames.geodetic_to_ecef(lat, lon, h) + dt * frames.ecef_to_enu_matrix(lat, lon).T @ v_enu
    lat1, lon1, h1 = frames.ecef_to_geodetic(p1)
    np.testing.assert_allclose([(lat1 - lat) / dt, (lon1 - lon) / dt], rates[:2], rtol=1e-6)
    assert (h1 - h) / dt == pytest.approx(rates[2], abs=1e-5)  # ECEF rounding (1e-9 m) over dt
    spherical = earth.position_rate_matrix(lat, h, spherical_radius_m=6.371e6)
    assert spherical[0, 1] == pytest.approx(1 / (6.371e6 + h))


def test_normal_gravity_at_equator_and_pole():
    assert earth.normal_gravity_mps2(0.0) == pytest.approx(9.7803253359, abs=1e-12)
    assert earth.normal_gravity_mps2(np.pi / 2) == pytest.approx(9.8321849378, abs=1e-10)
    assert earth.normal_gravity_mps2(-np.pi / 2) == pytest.approx(9.8321849378, abs=1e-10)


def test_normal_gravity_constants_are_the_published_ones():
    """k and m as NIMA TR8350.2 Table 3.4 lists them: k to the 1e-10 that the 11 digits of gamma_e and
    gamma_p it is derived from allow, m to 1e-7 (the table's m uses the rounded 7.292115e-5 rad/s)."""
    assert earth.SOMIGLIANA_K == pytest.approx(0.00193185265241, abs=1e-10)
    assert earth.GRAVITY_RATIO_M == pytest.approx(0.00344978650684, rel=1e-7)


def test_normal_gravity_height_correction():
    """On the surface unchanged; the free-air gradient at h = 0 is -2 gamma (1 + f + m - 2 f sin^2 lat) / a
    (about -3.086e-6 s^-2 at 45 deg), and the second-order term is 3 gamma h^2 / a^2."""
    lat = np.radians(45.0)
    gamma = earth.normal_gravity_mps2(lat)
    assert earth.normal_gravity_mps2(lat, 0.0) == gamma
    d = 1.0
    gradient = (earth.normal_gravity_mps2(lat, d) - earth.normal_gravity_mps2(lat, -d)) / (2 * d)
    assert gradient == pytest.approx(-3.086e-6, rel=2e-3)
    curvature = earth.normal_gravity_mps2(lat, 1e4) + earth.normal_gravity_mps2(lat, -1e4) - 2 * gamma
    assert curvature / 1e8 == pytest.approx(6 * gamma / WGS84_A_M**2, rel=1e-6)
    vector = earth.gravity_enu_mps2(np.array([lat, 0.0]), 100.0)
    np.testing.assert_array_equal(vector[:, :2], 0.0)
    np.testing.assert_allclose(vector[:, 2], -earth.normal_gravity_mps2(np.array([lat, 0.0]), 100.0), rtol=0)


def test_earth_rate_is_the_ecef_spin_axis_in_enu():
    for lat in np.radians([0.0, 30.0, -51.08, 90.0]):
        expected = frames.ecef_to_enu_matrix(lat, 1.234) @ [0.0, 0.0, EARTH_ROTATION_RATE_RADPS]
        np.testing.assert_allclose(earth.earth_rate_enu_radps(lat), expected, atol=1e-20)
    assert earth.earth_rate_enu_radps(np.zeros(4)).shape == (4, 3)


def test_transport_rate_against_the_turning_of_the_local_frame():
    """omega_el^l from the change of R_e^l as a point moves with an ENU velocity (finite difference
    through geodetic <-> ECEF): R_e^l(t + dt) R_e^l(t)^T = I - [omega x] dt."""
    lat, lon, h = np.radians(51.08), np.radians(-114.13), 1100.0
    v_enu = np.array([30.0, -40.0, 5.0])
    dt = 1e-2
    r0 = frames.ecef_to_enu_matrix(lat, lon)
    lat1, lon1, _ = frames.ecef_to_geodetic(frames.geodetic_to_ecef(lat, lon, h) + dt * r0.T @ v_enu)
    turn = frames.ecef_to_enu_matrix(float(lat1), float(lon1)) @ r0.T
    skew = (turn.T - turn) / (2 * dt)
    omega = np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
    np.testing.assert_allclose(earth.transport_rate_enu_radps(lat, h, v_enu), omega, rtol=1e-5)
    rates = earth.position_rate_matrix(lat, h) @ v_enu
    np.testing.assert_allclose(
        earth.transport_rate_enu_radps(lat, h, v_enu),
        [-rates[0], rates[1] * np.cos(lat), rates[1] * np.sin(lat)],
        rtol=1e-14,
    )
