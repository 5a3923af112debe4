"""GPS time: week and seconds of week, calendar conversion, week rollover, leap seconds.

GPS time started at 1980-01-06 00:00:00 UTC and has no leap seconds; UTC = GPS - leap seconds
(IS-GPS-200 20.3.3.5.2.4). Calendar datetimes here are naive ``datetime.datetime`` values in the time
scale the function names (GPS or UTC). The broadcast LNAV week number is modulo 1024
(IS-GPS-200 20.3.3.3.1.1); ``resolve_week_rollover`` restores the full week.
"""

from __future__ import annotations

import datetime as _dt

import numpy as np

from indoorgnss.gnss.constants import HALF_WEEK_S, LNAV_WEEK_MODULUS, SECONDS_PER_DAY, SECONDS_PER_WEEK

GPS_EPOCH = _dt.datetime(1980, 1, 6)
"""Start of GPS time (week 0, second 0)."""

# UTC dates (first day of validity) and GPS - UTC in seconds after them (IERS Bulletin C; IS-GPS-200
# 20.3.3.5.2.4 broadcasts the current value). The last entry holds until the next announced leap second.
LEAP_SECONDS_TABLE: tuple[tuple[_dt.datetime, int], ...] = (
    (_dt.datetime(1981, 7, 1), 1),
    (_dt.datetime(1982, 7, 1), 2),
    (_dt.datetime(1983, 7, 1), 3),
    (_dt.datetime(1985, 7, 1), 4),
    (_dt.datetime(1988, 1, 1), 5),
    (_dt.datetime(1990, 1, 1), 6),
    (_dt.datetime(1991, 1, 1), 7),
    (_dt.datetime(1992, 7, 1), 8),
    (_dt.datetime(1993, 7, 1), 9),
    (_dt.datetime(1994, 7, 1), 10),
    (_dt.datetime(1996, 1, 1), 11),
    (_dt.datetime(1997, 7, 1), 12),
    (_dt.datetime(1999, 1, 1), 13),
    (_dt.datetime(2006, 1, 1), 14),
    (_dt.datetime(2009, 1, 1), 15),
    (_dt.datetime(2012, 7, 1), 16),
    (_dt.datetime(2015, 7, 1), 17),
    (_dt.datetime(2017, 1, 1), 18),
)


def gps_from_datetime(gps_datetime: _dt.datetime) -> tuple[int, float]:
    """GPS week and seconds of week of a calendar instant given in the GPS time scale."""
    delta = gps_datetime - GPS_EPOCH
    total_s = delta.days * SECONDS_PER_DAY + delta.seconds + delta.microseconds * 1e-6
    week = int(total_s // SECONDS_PER_WEEK)
    return week, total_s - week * SECONDS_PER_WEEK


def datetime_from_gps(gps_week: int, tow_s: float) -> _dt.datetime:
    """Calendar instant, in the GPS time scale, of a GPS week and seconds of week (rounded to 1 us)."""
    return GPS_EPOCH + _dt.timedelta(weeks=int(gps_week), microseconds=round(float(tow_s) * 1e6))


def gps_seconds(gps_week, tow_s):
    """Continuous seconds since the GPS epoch: week * 604800 + seconds of week (arrays accepted)."""
    return gps_week * SECONDS_PER_WEEK + tow_s


def split_gps_seconds(seconds, from_week: int = 0):
    """GPS week and seconds of week, in [0, 604800), of ``seconds`` counted from the start of GPS week
    ``from_week`` (by default continuous seconds since the GPS epoch). A scalar gives an int week and a
    float; an array gives arrays (int64 weeks)."""
    if np.ndim(seconds) == 0:
        week = int(seconds // SECONDS_PER_WEEK)
        return from_week + week, seconds - week * SECONDS_PER_WEEK
    seconds = np.asarray(seconds, dtype=float)
    weeks = np.floor_divide(seconds, SECONDS_PER_WEEK).astype(np.int64)
    return from_week + weeks, seconds - weeks * SECONDS_PER_WEEK


def wrap_week_crossover(dt_s):
    """A time difference folded into [-302400, 302400] s, the week-crossover rule of IS-GPS-200
    Table 20-IV (note on t_k) and 20.3.3.3.3.1 (note on t - toc). Arrays accepted."""
    return dt_s - SECONDS_PER_WEEK * ((dt_s + HALF_WEEK_S) // SECONDS_PER_WEEK)


def resolve_week_rollover(week_mod_1024: int, reference_week: int) -> int:
    """Full GPS week of a 10-bit broadcast week number (IS-GPS-200 20.3.3.3.1.1): the week congruent to
    it modulo 1024 that is nearest ``reference_week`` (for example the receiver's full week)."""
    if not 0 <= week_mod_1024 < LNAV_WEEK_MODULUS:
        raise ValueError(f"a broadcast week number is 0..{LNAV_WEEK_MODULUS - 1}, got {week_mod_1024}")
    base = reference_week - (reference_week % LNAV_WEEK_MODULUS)
    candidates = [base + shift + week_mod_1024 for shift in (-LNAV_WEEK_MODULUS, 0, LNAV_WEEK_MODULUS)]
    return min(candidates, key=lambda week: abs(week - reference_week))


def leap_seconds_at_utc(utc: _dt.datetime) -> int:
    """GPS - UTC in whole seconds at a UTC instant (table up to the leap second of 2017-01-01)."""
    value = 0
    for start, leap in LEAP_SECONDS_TABLE:
        if utc >= start:
            value = leap
    return value


def leap_seconds_at_gps(gps_datetime: _dt.datetime) -> int:
    """GPS - UTC in whole seconds at an instant given in GPS time."""
    value = 0
    for start, leap in LEAP_SECONDS_TABLE:
        if gps_datetime >= start + _dt.timedelta(seconds=leap):
            value = leap
    return value


def utc_from_gps(gps_week: int, tow_s: float, leap_seconds: int | None = None) -> _dt.datetime:
    """UTC calendar instant of a GPS week and seconds of week; ``leap_seconds`` (GPS - UTC, for example
    from a navigation file's header) overrides the built-in table."""
    gps = datetime_from_gps(gps_week, tow_s)
    leap = leap_seconds_at_gps(gps) if leap_seconds is None else leap_seconds
    return gps - _dt.timedelta(seconds=leap)


def gps_from_utc(utc: _dt.datetime, leap_seconds: int | None = None) -> tuple[int, float]:
    """GPS week and seconds of week of a UTC calendar instant."""
    leap = leap_seconds_at_utc(utc) if leap_seconds is None else leap_seconds
    return gps_from_datetime(utc + _dt.timedelta(seconds=leap))
