"""GPS LNAV broadcast ephemeris records and the choice of the record that serves a given time.

A record holds subframes 1-3 (IS-GPS-200 Tables 20-I and 20-III) in SI units: angles in radians (the
broadcast semicircles times pi), times in seconds, with full (not modulo 1024) GPS weeks. ``select``
returns, for a satellite and a time, the healthy record whose fit interval covers the time and whose toe
is nearest to it (IS-GPS-200 20.3.3.4.3.1 and 20.3.4.4).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from indoorgnss.gnss.time import gps_seconds


@dataclass(frozen=True)
class GpsEphemeris:
    """One LNAV clock and ephemeris data set of one satellite (IS-GPS-200 20.3.3.3 and 20.3.3.4)."""

    prn: int
    week: int  # full GPS week of toe
    toe_s: float
    toc_week: int
    toc_s: float
    af0_s: float
    af1_sps: float
    af2_sps2: float
    iode: int
    iodc: int
    crs_m: float
    crc_m: float
    cus_rad: float
    cuc_rad: float
    cis_rad: float
    cic_rad: float
    delta_n_radps: float
    m0_rad: float
    e: float
    sqrt_a_sqrtm: float
    omega0_rad: float
    i0_rad: float
    omega_rad: float
    omega_dot_radps: float
    idot_radps: float
    tgd_s: float
    health: int
    ura_m: float = 2.0
    fit_interval_h: float = 4.0
    transmit_tow_s: float | None = None

    @property
    def healthy(self) -> bool:
        """True when the six-bit SV health word is zero (IS-GPS-200 20.3.3.3.1.4)."""
        return self.health == 0


@dataclass(frozen=True)
class KlobucharCoefficients:
    """Ionosphere parameters of subframe 4 page 18 (IS-GPS-200 20.3.3.5.1.7): alpha_n in s/semicircle^n,
    beta_n in s/semicircle^n."""

    alpha: tuple[float, float, float, float]
    beta: tuple[float, float, float, float]


@dataclass
class NavigationData:
    """What a navigation source gives: GPS ephemerides, ionosphere coefficients if broadcast, GPS - UTC
    leap seconds if known, and how many records of other systems were skipped (by system letter)."""

    ephemerides: list[GpsEphemeris] = field(default_factory=list)
    ionosphere: KlobucharCoefficients | None = None
    leap_seconds: int | None = None
    skipped: dict[str, int] = field(default_factory=dict)

    def by_prn(self) -> dict[int, list[GpsEphemeris]]:
        """The ephemerides grouped by PRN, each list in increasing toe."""
        groups: dict[int, list[GpsEphemeris]] = {}
        for eph in self.ephemerides:
            groups.setdefault(eph.prn, []).append(eph)
        for group in groups.values():
            group.sort(key=lambda e: gps_seconds(e.week, e.toe_s))
        return groups


def seconds_from_toe(eph: GpsEphemeris, gps_week: int, tow_s: float) -> float:
    """t - toe in seconds, across weeks, for a time given as GPS week and seconds of week."""
    return gps_seconds(gps_week, tow_s) - gps_seconds(eph.week, eph.toe_s)


def covers(eph: GpsEphemeris, gps_week: int, tow_s: float) -> bool:
    """True when the time lies within the record's curve-fit interval, taken as centred on toe
    (IS-GPS-200 20.3.3.4.3.1 and 20.3.4.4: a 4-hour fit spans toe -2 h to toe +2 h)."""
    fit_h = eph.fit_interval_h if eph.fit_interval_h > 0 else 4.0
    return abs(seconds_from_toe(eph, gps_week, tow_s)) <= fit_h * 1800.0


def select(
    candidates: list[GpsEphemeris], gps_week: int, tow_s: float, require_healthy: bool = True
) -> GpsEphemeris | None:
    """The record of ``candidates`` (one satellite) that serves the time: healthy (unless not required),
    fit interval covering the time, toe nearest; None when no record qualifies."""
    usable = [e for e in candidates if (e.healthy or not require_healthy) and covers(e, gps_week, tow_s)]
    if not usable:
        return None
    return min(usable, key=lambda e: (abs(seconds_from_toe(e, gps_week, tow_s)), -e.iodc))


class EphemerisStore:
    """Per-PRN lookup of the serving ephemeris (``select``) over a NavigationData."""

    def __init__(self, navigation: NavigationData, require_healthy: bool = True):
        self.navigation = navigation
        self.require_healthy = require_healthy
        self._by_prn = navigation.by_prn()

    @property
    def prns(self) -> list[int]:
        """PRNs with at least one record."""
        return sorted(self._by_prn)

    def select(self, prn: int, gps_week: int, tow_s: float) -> GpsEphemeris | None:
        """The serving record of one satellite at a time (see module ``select``)."""
        return select(self._by_prn.get(prn, []), gps_week, tow_s, self.require_healthy)
