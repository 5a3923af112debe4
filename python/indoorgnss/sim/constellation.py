"""Satellites for the simulator: a built-in nominal GPS constellation, or the ephemerides of a RINEX
navigation file, and which satellites a receiver sees.

The nominal constellation is the baseline 24-slot constellation of the GPS Standard Positioning Service
Performance Standard (4th edition, September 2008, Table 3.2-1, "Baseline 24-Slot Constellation Slot
Locations as of the Defined Epoch"; the same values as Table 3-1 of the 3rd edition, October 2001):
six planes A-F with right ascensions of the ascending node (RAAN) 60 deg apart, four slots a plane, each
given by its RAAN and its argument of latitude at the defined epoch 1993-07-01 00:00 UTC, when the
Greenwich hour angle was 18 h 36 min 14.4 s. The orbits are circular (the standard allows e = 0 to
0.02), with semi-major axis 26 559.7 km and inclination 55 deg (Section 3.2 of the standard).

To place the slots at another time, each orbit is propagated as the standard maintains it: a repeat
ground track of two revolutions per (node-relative) sidereal day. The node regresses at the J2 rate
Omega_dot = -1.5 n J2 (R_e/a)^2 cos i ~ -7.83e-9 rad/s (-0.039 deg/day), and the mean motion is
n = 2 (omega_e - Omega_dot), which differs from the Keplerian sqrt(mu/a^3) by delta_n ~ -1.35e-9 rad/s.
The Earth-fixed geometry therefore repeats every ~23 h 56 min, at any date.

Each satellite becomes a ``GpsEphemeris`` (broadcast-ephemeris record) whose toe is the requested time
rounded down to the 16-s LNAV resolution, so ``gnss.orbits.satellite_state`` computes its position over
its 4-hour fit interval (toe +- 2 h) exactly as the model above: e = 0, argument of perigee 0, M0 = the
argument of latitude at toe, no harmonic corrections, clock terms zero, healthy, URA 2 m.

PRN assignment (ours, the standard assigns none): slots in the order A1, A2, A3, A4, B1, ..., F4 get
PRNs 1 to 24 (``NOMINAL_SLOTS``).
"""

from __future__ import annotations

import datetime as _dt
import math
from typing import TYPE_CHECKING

import numpy as np

from indoorgnss.errors import ConfigurationError, InputFileError
from indoorgnss.gnss.constants import EARTH_ROTATION_RATE_RADPS, GM_EARTH_M3PS2, SECONDS_PER_WEEK, WGS84_A_M
from indoorgnss.gnss.ephemeris import GpsEphemeris, KlobucharCoefficients, select
from indoorgnss.gnss.frames import azimuth_elevation, geodetic_to_ecef
from indoorgnss.gnss.orbits import transmit_time_iteration
from indoorgnss.gnss.time import gps_from_utc, gps_seconds, split_gps_seconds

if TYPE_CHECKING:  # pragma: no cover
    from indoorgnss.sim.scenario import Scenario

# SPS PS 2008 Table 3.2-1: (slot, RAAN deg, argument of latitude deg) at the defined epoch.
NOMINAL_SLOTS: tuple[tuple[str, float, float], ...] = (
    ("A1", 272.847, 268.126),
    ("A2", 272.847, 161.786),
    ("A3", 272.847, 11.676),
    ("A4", 272.847, 41.806),
    ("B1", 332.847, 80.956),
    ("B2", 332.847, 173.336),
    ("B3", 332.847, 309.976),
    ("B4", 332.847, 204.376),
    ("C1", 32.847, 111.876),
    ("C2", 32.847, 11.796),
    ("C3", 32.847, 339.666),
    ("C4", 32.847, 241.556),
    ("D1", 92.847, 135.226),
    ("D2", 92.847, 265.446),
    ("D3", 92.847, 35.156),
    ("D4", 92.847, 167.356),
    ("E1", 152.847, 197.046),
    ("E2", 152.847, 302.596),
    ("E3", 152.847, 66.066),
    ("E4", 152.847, 333.686),
    ("F1", 212.847, 238.886),
    ("F2", 212.847, 345.226),
    ("F3", 212.847, 105.206),
    ("F4", 212.847, 135.346),
)
"""The 24 baseline slots; the PRN of slot k (0-based, in this order) is k + 1."""

NOMINAL_EPOCH_UTC = _dt.datetime(1993, 7, 1, 0, 0, 0)
"""The defined epoch of SPS PS Table 3.2-1 (UTC)."""

NOMINAL_GHA_DEG = (18.0 + 36.0 / 60.0 + 14.4 / 3600.0) * 15.0
"""Greenwich hour angle at the defined epoch, 18 h 36 min 14.4 s = 279.06 deg."""

NOMINAL_SEMI_MAJOR_AXIS_M = 26_559_700.0
"""Semi-major axis of the reference orbits, m (SPS PS 2008 Section 3.2)."""

NOMINAL_INCLINATION_DEG = 55.0
"""Inclination of the reference orbits, deg (SPS PS 2008 Section 3.2)."""

EARTH_J2 = 1.08262668e-3
"""WGS-84 second zonal harmonic, for the nodal regression rate."""

NOMINAL_NODE_RATE_RADPS = (
    -1.5
    * math.sqrt(GM_EARTH_M3PS2 / NOMINAL_SEMI_MAJOR_AXIS_M**3)
    * EARTH_J2
    * (WGS84_A_M / NOMINAL_SEMI_MAJOR_AXIS_M) ** 2
    * math.cos(math.radians(NOMINAL_INCLINATION_DEG))
)
"""Secular J2 regression of the node, rad/s (about -7.83e-9, i.e. -0.039 deg/day)."""

NOMINAL_MEAN_MOTION_RADPS = 2.0 * (EARTH_ROTATION_RATE_RADPS - NOMINAL_NODE_RATE_RADPS)
"""Mean motion of a two-revolutions-a-day repeat ground track, rad/s."""

NOMINAL_URA_M = 2.0
"""User range accuracy given to the nominal satellites, m."""


def _nominal_epoch_gps_s() -> float:
    week, tow = gps_from_utc(NOMINAL_EPOCH_UTC)
    return gps_seconds(week, tow)


def nominal_constellation(gps_week: int, tow_s: float) -> list[GpsEphemeris]:
    """The 24 satellites of the SPS PS baseline constellation as broadcast-ephemeris records valid at and
    around GPS time (week, seconds of week): toe = the time rounded down to 16 s, fit interval 4 h
    (toe +- 2 h), PRN 1 to 24 in slot order A1 ... F4 (see the module docstring)."""
    if not math.isfinite(tow_s) or tow_s < 0 or tow_s >= SECONDS_PER_WEEK:
        raise ConfigurationError(f"nominal constellation: tow_s must lie in [0, {SECONDS_PER_WEEK}) s, got {tow_s}")
    if gps_week < 0:
        raise ConfigurationError(f"nominal constellation: gps_week must be >= 0, got {gps_week}")
    toe_s = math.floor(tow_s / 16.0) * 16.0
    elapsed_s = gps_seconds(gps_week, toe_s) - _nominal_epoch_gps_s()
    a = NOMINAL_SEMI_MAJOR_AXIS_M
    n_kepler = math.sqrt(GM_EARTH_M3PS2 / a**3)
    delta_n = NOMINAL_MEAN_MOTION_RADPS - n_kepler
    # Angles advance by rate * elapsed; reduce the products modulo 2 pi (elapsed is ~1e9 s).
    node_advance = math.fmod((NOMINAL_NODE_RATE_RADPS - EARTH_ROTATION_RATE_RADPS) * elapsed_s, 2 * math.pi)
    latitude_advance = math.fmod(NOMINAL_MEAN_MOTION_RADPS * elapsed_s, 2 * math.pi)
    iode = int(toe_s // 16) % 256
    records = []
    for index, (_slot, raan_deg, arg_lat_deg) in enumerate(NOMINAL_SLOTS):
        node_longitude = math.radians(raan_deg - NOMINAL_GHA_DEG) + node_advance  # Earth-fixed, at toe
        arg_lat = math.radians(arg_lat_deg) + latitude_advance
        # orbits.py: Earth-fixed node at toe = omega0 - omega_e * toe  =>  omega0 = node + omega_e * toe.
        omega0 = _wrap_pi(node_longitude + EARTH_ROTATION_RATE_RADPS * toe_s)
        records.append(
            GpsEphemeris(
                prn=index + 1,
                week=gps_week,
                toe_s=toe_s,
                toc_week=gps_week,
                toc_s=toe_s,
                af0_s=0.0,
                af1_sps=0.0,
                af2_sps2=0.0,
                iode=iode,
                iodc=iode,
                crs_m=0.0,
                crc_m=0.0,
                cus_rad=0.0,
                cuc_rad=0.0,
                cis_rad=0.0,
                cic_rad=0.0,
                delta_n_radps=delta_n,
                m0_rad=_wrap_pi(arg_lat),
                e=0.0,
                sqrt_a_sqrtm=math.sqrt(a),
                omega0_rad=omega0,
                i0_rad=math.radians(NOMINAL_INCLINATION_DEG),
                omega_rad=0.0,
                omega_dot_radps=NOMINAL_NODE_RATE_RADPS,
                idot_radps=0.0,
                tgd_s=0.0,
                health=0,
                ura_m=NOMINAL_URA_M,
                fit_interval_h=4.0,
            )
        )
    return records


def _wrap_pi(angle_rad: float) -> float:
    """An angle folded into [-pi, pi)."""
    return (angle_rad + math.pi) % (2 * math.pi) - math.pi


def default_klobuchar() -> KlobucharCoefficients:
    """Typical broadcast Klobuchar coefficients (the ION ALPHA / ION BETA of the IGS broadcast file
    brdc0010.22n, 2022-01-01, a moderate-activity day): alpha in s, s/sc, s/sc^2, s/sc^3; beta in s,
    s/sc, s/sc^2, s/sc^3 (IS-GPS-200 20.3.3.5.1.7)."""
    return KlobucharCoefficients(
        alpha=(1.211e-08, -7.451e-09, -5.960e-08, 1.192e-07),
        beta=(1.167e05, -2.458e05, -6.554e04, 1.114e06),
    )


def _serving(ephemerides: list[GpsEphemeris], gps_week: int, tow_s: float) -> dict[int, GpsEphemeris]:
    """The serving healthy record of each PRN at a time (``gnss.ephemeris.select``)."""
    by_prn: dict[int, list[GpsEphemeris]] = {}
    for eph in ephemerides:
        by_prn.setdefault(eph.prn, []).append(eph)
    serving = {}
    for prn, candidates in by_prn.items():
        chosen = select(candidates, gps_week, tow_s)
        if chosen is not None:
            serving[prn] = chosen
    return serving


def visible_satellites(
    ephemerides: list[GpsEphemeris], receiver_ecef_m, gps_week: int, tow_s: float, mask_deg: float
) -> list[tuple[int, float, float]]:
    """(PRN, azimuth deg, elevation deg) of the satellites above ``mask_deg`` seen from a receiver (ECEF,
    m) at GPS time (week, seconds of week), in increasing PRN. Each PRN's serving healthy record
    (``gnss.ephemeris.select``) is used; the satellite is taken at its transmit time, in the ECEF frame of
    reception (``gnss.orbits.transmit_time_iteration``)."""
    receiver = np.asarray(receiver_ecef_m, dtype=float).reshape(3)
    visible = []
    for prn, eph in sorted(_serving(ephemerides, gps_week, tow_s).items()):
        state, _tau = transmit_time_iteration(eph, gps_week, tow_s, receiver, tolerance_s=1e-9)
        azimuth, elevation = azimuth_elevation(receiver, state.position_m)
        elevation_deg = math.degrees(float(elevation[0]))
        if elevation_deg >= mask_deg:
            visible.append((prn, math.degrees(float(azimuth[0])), elevation_deg))
    return visible


MIN_USABLE_SATELLITES = 4
"""Satellites above the mask needed for a time to count as usable (a position fix)."""


def load_ephemerides(scenario: Scenario) -> tuple[list[GpsEphemeris], KlobucharCoefficients, int, float]:
    """The ephemerides, ionosphere coefficients and start time (GPS week, seconds of week) of a scenario.

    With ``scenario.nav_file``: every GPS record of the RINEX navigation file (several per PRN; choose
    with ``gnss.ephemeris.select``), the file's ION ALPHA/BETA (``default_klobuchar()`` when absent), and
    the scenario's start, or, when ``scenario.start`` gives none, the file's first usable time: the
    earliest toe of a healthy record at which at least four satellites with covering records are above
    the elevation mask at the site. Without a nav file: ``nominal_constellation`` at the scenario's start
    (default 2022-01-01 00:00 GPST) and ``default_klobuchar()``.

    Raises InputFileError when the nav file has no GPS record covering the start, or fewer than four
    satellites above the mask at the start.
    """
    site = scenario.site
    site_ecef = geodetic_to_ecef(math.radians(site.lat_deg), math.radians(site.lon_deg), site.height_m)
    mask = scenario.elevation_mask_deg
    if scenario.nav_file is None:
        week, tow = scenario.start.resolved()
        return nominal_constellation(week, tow), default_klobuchar(), week, tow

    from indoorgnss.io.rinex_nav import read_rinex_nav

    path = scenario.nav_file
    navigation = read_rinex_nav(path)
    ephemerides = navigation.ephemerides
    healthy = [e for e in ephemerides if e.healthy]
    if not healthy:
        raise InputFileError(f"{path}: no healthy GPS ephemeris record (needed by the simulator)")
    ionosphere = navigation.ionosphere if navigation.ionosphere is not None else default_klobuchar()
    if scenario.start.gps_week is not None:
        week, tow = scenario.start.gps_week, float(scenario.start.tow_s)
        count = len(visible_satellites(ephemerides, site_ecef, week, tow, mask))
        if count < MIN_USABLE_SATELLITES:
            first = min(gps_seconds(e.week, e.toe_s) for e in healthy)
            last = max(gps_seconds(e.week, e.toe_s) for e in healthy)
            (w0, t0), (w1, t1) = split_gps_seconds(first), split_gps_seconds(last)
            raise InputFileError(
                f"{path}: start.gps_week = {week}, start.tow_s = {tow:g}: only {count} satellites with a "
                f"covering record are above the {mask:g} deg mask at the site (need {MIN_USABLE_SATELLITES}); "
                f"the file's toe span week {w0} {t0:g} s to week {w1} {t1:g} s"
            )
        return ephemerides, ionosphere, week, tow
    for seconds in sorted({gps_seconds(e.week, e.toe_s) for e in healthy}):
        week, tow = split_gps_seconds(seconds)
        if len(visible_satellites(ephemerides, site_ecef, week, tow, mask)) >= MIN_USABLE_SATELLITES:
            return ephemerides, ionosphere, week, float(tow)
    raise InputFileError(
        f"{path}: at no toe of the file are {MIN_USABLE_SATELLITES} satellites above the {mask:g} deg mask "
        f"at the site (lat {site.lat_deg:g} deg, lon {site.lon_deg:g} deg)"
    )
