"""Ephemeris selection: health, fit interval, nearest toe."""

import dataclasses
from pathlib import Path

from indoorgnss.gnss.ephemeris import EphemerisStore, NavigationData, select
from indoorgnss.io.rinex_nav import read_rinex_nav

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"


def _base():
    return read_rinex_nav(FIXTURES / "synthetic_gps.19n").ephemerides[0]


def test_nearest_toe_within_fit_interval():
    eph = _base()
    later = dataclasses.replace(eph, toe_s=eph.toe_s + 7200, iodc=eph.iodc + 1)
    assert select([eph, later], 2051, eph.toe_s + 3000) is eph
    assert select([eph, later], 2051, eph.toe_s + 4000) is later
    assert select([eph, later], 2051, eph.toe_s + 7200 + 7201) is None  # beyond toe + 2 h of a 4 h fit


def test_unhealthy_is_skipped_unless_allowed():
    eph = dataclasses.replace(_base(), health=1)
    assert select([eph], 2051, eph.toe_s) is None
    assert select([eph], 2051, eph.toe_s, require_healthy=False) is eph


def test_longer_fit_interval_and_week_crossing():
    eph = dataclasses.replace(_base(), fit_interval_h=6.0, toe_s=604768.0, week=2050)
    assert select([eph], 2051, 10000.0) is eph  # 2.8 h after toe, in the next week
    store = EphemerisStore(NavigationData([eph]))
    assert store.prns == [eph.prn]
    assert store.select(eph.prn, 2051, 10900.0) is None  # beyond toe + 3 h of a 6 h fit
