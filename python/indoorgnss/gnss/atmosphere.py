"""Propagation delays for the single-frequency L1 user: the Klobuchar ionosphere (IS-GPS-200
20.3.3.5.2.5, Figure 20-4) and a standard troposphere (Saastamoinen zenith delays with the standard
atmosphere, mapped by 1/cos z; the model RTKLIB's ``tropmodel`` uses). Delays are positive, in metres
(``*_delay_m``) or seconds (``*_delay_s``)."""

from __future__ import annotations

import math

from indoorgnss.gnss.constants import SECONDS_PER_DAY, SPEED_OF_LIGHT_MPS
from indoorgnss.gnss.ephemeris import KlobucharCoefficients


def klobuchar_delay_s(
    coefficients: KlobucharCoefficients,
    lat_rad: float,
    lon_rad: float,
    azimuth_rad: float,
    elevation_rad: float,
    gps_tow_s: float,
) -> float:
    """L1 ionospheric group delay T_iono (s) of IS-GPS-200 20.3.3.5.2.5 (Figure 20-4) for a user at
    (lat, lon), a satellite at (azimuth, elevation), at GPS time of week."""
    elevation_sc = elevation_rad / math.pi
    psi = 0.0137 / (elevation_sc + 0.11) - 0.022
    lat_i = lat_rad / math.pi + psi * math.cos(azimuth_rad)
    lat_i = min(max(lat_i, -0.416), 0.416)
    lon_i = lon_rad / math.pi + psi * math.sin(azimuth_rad) / math.cos(lat_i * math.pi)
    lat_m = lat_i + 0.064 * math.cos((lon_i - 1.617) * math.pi)
    local_time = math.fmod(4.32e4 * lon_i + gps_tow_s, SECONDS_PER_DAY)
    if local_time < 0:
        local_time += SECONDS_PER_DAY
    slant = 1.0 + 16.0 * (0.53 - elevation_sc) ** 3
    amplitude = max(sum(a * lat_m**n for n, a in enumerate(coefficients.alpha)), 0.0)
    period = max(sum(b * lat_m**n for n, b in enumerate(coefficients.beta)), 72000.0)
    x = 2.0 * math.pi * (local_time - 50400.0) / period
    if abs(x) < 1.57:
        return slant * (5e-9 + amplitude * (1.0 - x**2 / 2.0 + x**4 / 24.0))
    return slant * 5e-9


def klobuchar_delay_m(
    coefficients: KlobucharCoefficients,
    lat_rad: float,
    lon_rad: float,
    azimuth_rad: float,
    elevation_rad: float,
    gps_tow_s: float,
) -> float:
    """The Klobuchar L1 delay (``klobuchar_delay_s``) times c, in metres."""
    return SPEED_OF_LIGHT_MPS * klobuchar_delay_s(coefficients, lat_rad, lon_rad, azimuth_rad, elevation_rad, gps_tow_s)


def troposphere_delay_m(lat_rad: float, height_m: float, elevation_rad: float, relative_humidity: float = 0.7) -> float:
    """Slant tropospheric delay (m): Saastamoinen hydrostatic + wet zenith delays with the standard
    atmosphere (P = 1013.25 (1 - 2.2557e-5 h)^5.2568 hPa, T = 15 - 6.5e-3 h deg C) and mapping 1/cos z.

    Zero below -100 m, above 10 km or for satellites at or below the horizon.
    """
    if height_m < -100.0 or height_m > 1e4 or elevation_rad <= 0.0:
        return 0.0
    h = max(height_m, 0.0)
    pressure_hpa = 1013.25 * (1.0 - 2.2557e-5 * h) ** 5.2568
    temperature_k = 15.0 - 6.5e-3 * h + 273.16
    vapour_hpa = 6.108 * relative_humidity * math.exp((17.15 * temperature_k - 4684.0) / (temperature_k - 38.45))
    cos_z = math.cos(math.pi / 2 - elevation_rad)
    hydrostatic = 0.0022768 * pressure_hpa / (1.0 - 0.00266 * math.cos(2.0 * lat_rad) - 0.00028 * h / 1e3) / cos_z
    wet = 0.002277 * (1255.0 / temperature_k + 0.05) * vapour_hpa / cos_z
    return hydrostatic + wet
