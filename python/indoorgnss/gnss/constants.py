"""Physical and GPS constants (IS-GPS-200 Table 20-IV and 20.3.3.3.3.1; WGS-84).

Every value is SI. The value of pi for the orbit equations is the one IS-GPS-200 20.3.3.4.3.2 gives.
"""

SPEED_OF_LIGHT_MPS = 299_792_458.0
"""c, m/s (IS-GPS-200 20.3.4.3)."""

GM_EARTH_M3PS2 = 3.986005e14
"""WGS-84 Earth gravitational constant for the GPS user, m^3/s^2 (IS-GPS-200 Table 20-IV)."""

EARTH_ROTATION_RATE_RADPS = 7.2921151467e-5
"""WGS-84 Earth rotation rate, rad/s (IS-GPS-200 Table 20-IV)."""

RELATIVISTIC_F_SPM = -4.442807633e-10
"""F = -2 sqrt(mu) / c^2, s/m^(1/2), of the relativistic clock term (IS-GPS-200 20.3.3.3.3.1)."""

GPS_PI = 3.1415926535898
"""pi as used by the GPS control segment's curve fit (IS-GPS-200 20.3.3.4.3.2)."""

WGS84_A_M = 6_378_137.0
"""WGS-84 semi-major axis, m."""

WGS84_F = 1.0 / 298.257223563
"""WGS-84 flattening."""

WGS84_E2 = WGS84_F * (2.0 - WGS84_F)
"""WGS-84 first eccentricity squared."""

GPS_L1_HZ = 1_575.42e6
"""GPS L1 carrier frequency, Hz."""

GPS_L1_WAVELENGTH_M = SPEED_OF_LIGHT_MPS / GPS_L1_HZ
"""GPS L1 carrier wavelength, m (about 0.1903 m)."""

SECONDS_PER_WEEK = 604_800
"""Seconds in a GPS week."""

HALF_WEEK_S = 302_400
"""Half a GPS week: the bound of IS-GPS-200's week-crossover rule (Table 20-IV, note on t_k)."""
