"""GPS time against calendar facts (IS-GPS-200 20.3.3.3.1.1, 20.3.3.5.2.4)."""

import datetime as dt

import numpy as np
import pytest

from indoorgnss.gnss import time as gt


def test_known_epochs():
    assert gt.gps_from_datetime(dt.datetime(1980, 1, 6)) == (0, 0.0)
    # 2019-04-28 (a Sunday) is the start of GPS week 2051; UrbanNav's file is in it
    assert gt.gps_from_datetime(dt.datetime(2019, 4, 28, 12, 44, 34)) == (2051, 45874.0)
    # first week rollover: 1999-08-22 is week 1024
    assert gt.gps_from_datetime(dt.datetime(1999, 8, 22))[0] == 1024


def test_round_trip_and_continuous_seconds():
    week, tow = gt.gps_from_datetime(dt.datetime(2022, 1, 1, 23, 59, 44, 250000))
    assert gt.datetime_from_gps(week, tow) == dt.datetime(2022, 1, 1, 23, 59, 44, 250000)
    assert gt.split_gps_seconds(gt.gps_seconds(week, tow)) == (week, pytest.approx(tow))


def test_split_seconds_of_week_past_the_week_end():
    # seconds counted from the start of a week fold into the next weeks, exactly (arrays and scalars)
    weeks, tows = gt.split_gps_seconds(np.array([0.0, 604_799.5, 604_800.0, 1_209_600.25]), from_week=2190)
    assert weeks.tolist() == [2190, 2190, 2191, 2192] and weeks.dtype == np.int64
    assert tows.tolist() == [0.0, 604_799.5, 0.0, 0.25]
    assert gt.split_gps_seconds(604_801.5, from_week=2190) == (2191, 1.5)
    assert gt.split_gps_seconds(-1.0, from_week=2190) == (2189, 604_799.0)


@pytest.mark.parametrize(
    "broadcast, reference, full",
    [(1023, 2051, 2047), (3, 2051, 2051), (1000, 1023, 1000), (5, 1023, 1029), (1020, 1026, 1020)],
)
def test_week_rollover(broadcast, reference, full):
    assert gt.resolve_week_rollover(broadcast, reference) == full
    assert full % 1024 == broadcast


def test_week_crossover_wrap():
    assert gt.wrap_week_crossover(302401.0) == pytest.approx(302401.0 - 604800)
    assert gt.wrap_week_crossover(-302401.0) == pytest.approx(-302401.0 + 604800)
    np.testing.assert_allclose(gt.wrap_week_crossover(np.array([0.0, 1000.0, -1000.0])), [0, 1000, -1000])


def test_leap_seconds_and_utc():
    assert gt.leap_seconds_at_utc(dt.datetime(2019, 4, 28)) == 18
    assert gt.leap_seconds_at_utc(dt.datetime(2016, 12, 31, 23, 59, 59)) == 17
    assert gt.leap_seconds_at_utc(dt.datetime(1980, 1, 6)) == 0
    # 2017-01-01 00:00:00 UTC was 00:00:18 GPST
    assert gt.gps_from_utc(dt.datetime(2017, 1, 1)) == gt.gps_from_datetime(dt.datetime(2017, 1, 1, 0, 0, 18))
    assert gt.utc_from_gps(2051, 45874.0) == dt.datetime(2019, 4, 28, 12, 44, 16)
    assert gt.utc_from_gps(2051, 45874.0, leap_seconds=17) == dt.datetime(2019, 4, 28, 12, 44, 17)
