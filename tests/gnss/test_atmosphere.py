"""Ionosphere and troposphere against closed forms of their definitions."""

import math

import pytest

from indoorgnss.gnss.atmosphere import klobuchar_delay_s, troposphere_delay_m
from indoorgnss.gnss.ephemeris import KlobucharCoefficients


def test_klobuchar_night_floor_and_afternoon_peak():
    """IS-GPS-200 20.3.3.5.2.5: F * 5 ns at night; F * (5 ns + AMP) at 14:00 local time at the IPP."""
    coefficients = KlobucharCoefficients((2.0e-8, 0.0, 0.0, 0.0), (100800.0, 0.0, 0.0, 0.0))
    elevation = math.pi / 2
    slant = 1.0 + 16.0 * (0.53 - 0.5) ** 3
    psi = 0.0137 / (0.5 + 0.11) - 0.022
    lon_i = 0.0 + psi * math.sin(0.0)
    # local time t = 4.32e4 * lon_i + tow: choose tow so that t = 50400 s (14:00) and 3 h before midnight
    noon = klobuchar_delay_s(coefficients, 0.0, 0.0, 0.0, elevation, 50400.0 - 4.32e4 * lon_i)
    night = klobuchar_delay_s(coefficients, 0.0, 0.0, 0.0, elevation, 10800.0)
    assert noon == pytest.approx(slant * (5e-9 + 2.0e-8), rel=1e-12)
    assert night == pytest.approx(slant * 5e-9, rel=1e-12)


def test_klobuchar_obliquity_grows_towards_horizon():
    coefficients = KlobucharCoefficients((1.1e-8, 7.5e-9, -6e-8, -6e-8), (90112.0, 16384.0, -196608.0, -65536.0))
    delays = [klobuchar_delay_s(coefficients, 0.39, 1.99, 1.0, math.radians(e), 40000.0) for e in (90, 45, 20, 5)]
    assert delays == sorted(delays)
    night = klobuchar_delay_s(coefficients, 0.39, 0.0, 0.0, math.radians(5), 3600.0)  # IPP at 01:00 local
    assert night == pytest.approx((1 + 16 * (0.53 - 5 / 180) ** 3) * 5e-9)  # F at 5 deg is about 3


def test_troposphere_zenith_and_mapping():
    zenith = troposphere_delay_m(math.radians(45.0), 0.0, math.pi / 2)
    assert 2.3 < zenith < 2.6  # sea-level zenith delay of the standard atmosphere (about 2.4 m)
    assert troposphere_delay_m(math.radians(45.0), 0.0, math.radians(30)) == pytest.approx(2 * zenith)
    assert troposphere_delay_m(math.radians(45.0), 3000.0, math.pi / 2) < 0.75 * zenith
    assert troposphere_delay_m(0.0, 0.0, -0.1) == 0.0
