"""Physical, signal and time constants (IS-GPS-200; WGS-84): the one definition of each.

Every value is SI unless its name carries another unit (``_CHIPS``, ``_BPS``, ...). Each docstring gives the
unit and the section of IS-GPS-200 (or the WGS-84 definition) the value comes from. The value of pi for the
orbit equations is the one IS-GPS-200 20.3.3.4.3.2 gives.
"""

# ------------------------------------------------------------------------------------ physics and Earth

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

# ------------------------------------------------------------------------------------ the L1 C/A signal

GPS_L1_HZ = 1_575.42e6
"""GPS L1 carrier frequency, Hz: 154 x 10.23 MHz (IS-GPS-200 3.3.1.1)."""

GPS_L1_WAVELENGTH_M = SPEED_OF_LIGHT_MPS / GPS_L1_HZ
"""GPS L1 carrier wavelength, m (about 0.1903 m)."""

CA_CHIP_RATE_CPS = 1.023e6
"""C/A code chipping rate, chips/s: 1023 kbps (IS-GPS-200 3.2.1.3)."""

CA_CODE_LENGTH_CHIPS = 1023
"""Chips in one period of a C/A code, a Gold code of 1023 bits (IS-GPS-200 3.2.1.3)."""

CA_CODE_PERIOD_S = CA_CODE_LENGTH_CHIPS / CA_CHIP_RATE_CPS
"""One C/A code period, s: 1 ms (IS-GPS-200 3.2.1.3)."""

CA_CHIP_M = SPEED_OF_LIGHT_MPS / CA_CHIP_RATE_CPS
"""The length of one C/A chip in range, m (about 293.05 m)."""

L1_CYCLES_PER_CA_CHIP = 1540
"""L1 carrier cycles per C/A chip: both derive from the 10.23 MHz clock, L1 = 1540 x 1.023 MHz
(IS-GPS-200 3.3.1.1)."""

CA_CHIPS_PER_L1_CYCLE = CA_CHIP_RATE_CPS / GPS_L1_HZ
"""Code drift, chips, per cycle of L1 carrier Doppler (1/1540): what carrier aiding of the code uses."""


def ca_code_rate_cps(doppler_hz):
    """The C/A code rate, chips/s, of a signal received with L1 carrier Doppler `doppler_hz` (Hz, float or
    array): code and carrier come from one clock, so the code rate scales with the carrier frequency
    (IS-GPS-200 3.3.1.1): CA_CHIP_RATE_CPS·(1 + doppler_hz/GPS_L1_HZ)."""
    return CA_CHIP_RATE_CPS * (1.0 + doppler_hz / GPS_L1_HZ)


CA_MAIN_LOBE_HZ = 2 * CA_CHIP_RATE_CPS
"""Null-to-null width of the main lobe of the C/A code's spectrum, Hz (2 x the chipping rate): the least
complex sampling rate that holds it."""

# ------------------------------------------------------------------------------------ the LNAV message

LNAV_BIT_RATE_BPS = 50
"""LNAV data rate, bits/s (IS-GPS-200 3.2.2)."""

LNAV_BIT_PERIOD_S = 1 / LNAV_BIT_RATE_BPS
"""One LNAV data bit, s: 20 ms (IS-GPS-200 3.2.2)."""

CA_CODE_PERIODS_PER_BIT = 20
"""C/A code periods in one LNAV data bit: 20 ms of 1-ms codes, the bit edges on code epochs (IS-GPS-200
3.2.2 and 3.2.1.3)."""

CA_CHIPS_PER_BIT = CA_CODE_PERIODS_PER_BIT * CA_CODE_LENGTH_CHIPS
"""C/A chips in one LNAV data bit (20460)."""

LNAV_PREAMBLE = 0x8B
"""The 8-bit preamble 10001011 that opens the TLM word of every subframe (IS-GPS-200 20.3.3.1)."""

LNAV_BITS_PER_WORD = 30
"""Bits in one LNAV word, 24 data and 6 parity bits (IS-GPS-200 20.3.2)."""

LNAV_BITS_PER_SUBFRAME = 300
"""Bits in one LNAV subframe, ten words (IS-GPS-200 20.3.2)."""

LNAV_SUBFRAME_S = 6
"""Duration of one LNAV subframe, s (IS-GPS-200 20.3.2); the HOW's TOW count is in these units."""

LNAV_WEEK_MODULUS = 1024
"""The broadcast LNAV week number is the GPS week modulo 1024, 10 bits (IS-GPS-200 20.3.3.3.1.1)."""

# ------------------------------------------------------------------------------------------------- time

SECONDS_PER_WEEK = 604_800
"""Seconds in a GPS week, s (IS-GPS-200 3.3.4: the time of week runs from 0 to 604800 s)."""

HALF_WEEK_S = 302_400
"""Half a GPS week, s: the bound of IS-GPS-200's week-crossover rule (Table 20-IV, note on t_k)."""

SECONDS_PER_DAY = 86_400
"""Seconds in a day, s (GPS time has no leap seconds; the Klobuchar local time runs over
0 <= t < 86400 s, IS-GPS-200 20.3.3.5.2.5)."""
