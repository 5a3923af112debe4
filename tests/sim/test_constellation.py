"""The built-in nominal constellation (GPS SPS PS 2008 Table 3.2-1) through gnss/orbits.py, visibility,
and the choice of ephemerides and start time of a scenario."""

import math

import numpy as np
import pytest

from conftest import shared_file
from indoorgnss.errors import ConfigurationError, InputFileError
from indoorgnss.gnss.constants import EARTH_ROTATION_RATE_RADPS
from indoorgnss.gnss.frames import azimuth_elevation, geodetic_to_ecef
from indoorgnss.gnss.orbits import satellite_state
from indoorgnss.sim.constellation import (
    NOMINAL_NODE_RATE_RADPS,
    NOMINAL_SEMI_MAJOR_AXIS_M,
    NOMINAL_SLOTS,
    default_klobuchar,
    load_ephemerides,
    nominal_constellation,
    visible_satellites,
)
from indoorgnss.sim.scenario import Scenario, StartConfig

WEEK, TOW = 2190, 518400.0  # 2022-01-01 00:00 GPST
CALGARY = geodetic_to_ecef(math.radians(51.08), math.radians(-114.13), 1100.0)


def _plane_normal(ephemerides, week, tow):
    """Unit normal of the orbit plane of four satellites of one plane at one instant (from positions only:
    r_1 x r_2, oriented along the inertial angular momentum), and the coplanarity residual of all four, m."""
    states = [satellite_state(e, week, tow) for e in ephemerides]
    r = np.array([s.position_m for s in states])
    normal = np.cross(r[0], r[1])
    normal /= np.linalg.norm(normal)
    inertial_v = states[0].velocity_mps + np.cross([0.0, 0.0, EARTH_ROTATION_RATE_RADPS], r[0])
    if np.dot(np.cross(r[0], inertial_v), normal) < 0:
        normal = -normal
    return normal, float(np.max(np.abs(r @ normal))), r


def test_twenty_four_healthy_records():
    ephemerides = nominal_constellation(WEEK, TOW + 5.0)
    assert len(ephemerides) == 24
    assert sorted(e.prn for e in ephemerides) == list(range(1, 25))
    assert all(e.healthy and e.ura_m == 2.0 and e.e == 0.0 for e in ephemerides)
    assert all(e.toe_s == TOW and e.week == WEEK for e in ephemerides)  # rounded down to 16 s


def test_semi_major_axis_and_inclination_from_orbit_positions():
    """Over the 4-h fit interval orbits.py puts every satellite at 26 559.7 km (circular orbits:
    |r| = a), the four satellites of a plane in one plane inclined 55 deg."""
    ephemerides = nominal_constellation(WEEK, TOW)
    for offset in np.linspace(-7200.0, 7200.0, 9):
        for eph in ephemerides:
            state = satellite_state(eph, WEEK, TOW + offset)
            assert np.linalg.norm(state.position_m) == pytest.approx(NOMINAL_SEMI_MAJOR_AXIS_M, abs=1e-3)
            assert state.clock_bias_s == 0.0
        for plane in range(6):
            normal, residual_m, _ = _plane_normal(ephemerides[4 * plane : 4 * plane + 4], WEEK, TOW + offset)
            assert residual_m < 1e-3
            assert math.degrees(math.acos(normal[2])) == pytest.approx(55.0, abs=1e-9)


def test_six_planes_sixty_degrees_apart_four_satellites_each():
    ephemerides = nominal_constellation(WEEK, TOW)
    nodes, phases = [], []
    for plane in range(6):
        normal, _, r = _plane_normal(ephemerides[4 * plane : 4 * plane + 4], WEEK, TOW)
        node = np.cross([0.0, 0.0, 1.0], normal)
        node /= np.linalg.norm(node)
        nodes.append(math.degrees(math.atan2(node[1], node[0])))
        for position in r:
            unit = position / np.linalg.norm(position)
            phases.append(math.degrees(math.atan2(np.dot(np.cross(node, unit), normal), np.dot(unit, node))))
    spacing = np.diff(nodes) % 360.0
    assert spacing == pytest.approx(np.full(5, 60.0), abs=1e-9)
    # the table's arguments of latitude are kept, up to one common rotation (time moves all alike)
    table = np.array([slot[2] for slot in NOMINAL_SLOTS])
    relative = (np.array(phases) - phases[0] - (table - table[0]) + 180.0) % 360.0 - 180.0
    assert relative == pytest.approx(np.zeros(24), abs=1e-9)


def test_earth_fixed_geometry_repeats_every_node_day():
    """Two revolutions per rotation of the Earth relative to the regressing node: the Earth-fixed
    positions repeat after 2 pi / (omega_e - Omega_dot), whichever day is asked for."""
    period = 2 * math.pi / (EARTH_ROTATION_RATE_RADPS - NOMINAL_NODE_RATE_RADPS)
    first = nominal_constellation(WEEK, TOW)
    later_tow = TOW + 7 * period - 604800.0  # seven node days later, in the next week
    later = nominal_constellation(WEEK + 1, later_tow)
    for a, b in zip(first, later):
        pa = satellite_state(a, WEEK, TOW).position_m
        pb = satellite_state(b, WEEK + 1, later_tow).position_m
        assert np.linalg.norm(pa - pb) < 1e-3
    # and a record serves its fit interval: positions from records 1 h apart agree
    hour = nominal_constellation(WEEK, TOW + 3600.0)
    for a, b in zip(first, hour):
        pa = satellite_state(a, WEEK, TOW + 1800.0).position_m
        pb = satellite_state(b, WEEK, TOW + 1800.0).position_m
        assert np.linalg.norm(pa - pb) < 1e-3


def test_four_or_more_visible_everywhere_all_day():
    """With a 10 deg mask, at least four satellites are in view on a 10 x 20 deg grid every 15 min of a
    day (the baseline constellation's design goal; the minimum is four)."""
    lat = np.radians(np.arange(-80.0, 81.0, 10.0))
    lon = np.radians(np.arange(-180.0, 180.0, 20.0))
    lat_grid, lon_grid = (g.ravel() for g in np.meshgrid(lat, lon, indexing="ij"))
    receivers = geodetic_to_ecef(lat_grid, lon_grid, 0.0)
    up = np.stack([np.cos(lat_grid) * np.cos(lon_grid), np.cos(lat_grid) * np.sin(lon_grid), np.sin(lat_grid)], axis=1)
    fewest = 24
    for k in range(96):
        tow = 900.0 * k
        ephemerides = nominal_constellation(WEEK, tow)
        satellites = np.array([satellite_state(e, WEEK, tow).position_m for e in ephemerides])
        los = satellites[None, :, :] - receivers[:, None, :]
        sin_el = np.einsum("gsk,gk->gs", los, up) / np.linalg.norm(los, axis=2)
        fewest = min(fewest, int((sin_el >= math.sin(math.radians(10.0))).sum(axis=1).min()))
    assert fewest >= 4


def test_visible_satellites_agrees_with_frames():
    ephemerides = nominal_constellation(WEEK, TOW)
    visible = visible_satellites(ephemerides, CALGARY, WEEK, TOW + 60.0, 10.0)
    assert len(visible) >= 4
    assert [p for p, _, _ in visible] == sorted(p for p, _, _ in visible)
    for prn, azimuth_deg, elevation_deg in visible:
        state = satellite_state(ephemerides[prn - 1], WEEK, TOW + 60.0 - 0.07)
        az, el = azimuth_elevation(CALGARY, state.position_m)
        assert elevation_deg >= 10.0
        assert elevation_deg == pytest.approx(math.degrees(el[0]), abs=0.05)
        assert (azimuth_deg - math.degrees(az[0]) + 180) % 360 - 180 == pytest.approx(0.0, abs=0.1)
    everything = visible_satellites(ephemerides, CALGARY, WEEK, TOW + 60.0, -90.0)
    assert len(everything) == 24
    # a record outside its fit interval does not serve
    assert visible_satellites(ephemerides, CALGARY, WEEK, TOW + 3 * 3600.0, -90.0) == []


def test_bad_time_rejected():
    with pytest.raises(ConfigurationError, match="tow_s"):
        nominal_constellation(WEEK, 700000.0)


def test_load_ephemerides_without_nav_file_uses_nominal_constellation_at_default_start():
    ephemerides, ionosphere, week, tow = load_ephemerides(Scenario(name="t"))
    assert (week, tow) == (WEEK, TOW)
    assert len(ephemerides) == 24
    assert ionosphere == default_klobuchar()
    ephemerides, _, week, tow = load_ephemerides(Scenario(name="t", start=StartConfig(gps_week=2200, tow_s=1000.0)))
    assert (week, tow) == (2200, 1000.0)
    assert ephemerides[0].week == 2200 and ephemerides[0].toe_s == 992.0


def test_load_ephemerides_from_rinex_nav(shared_data):
    path = shared_file(shared_data, "nav/brdc0010.22n")
    ephemerides, ionosphere, week, tow = load_ephemerides(Scenario(name="t", nav_file=path))
    assert (week, tow) == (WEEK, TOW)  # the file's first toe, 2022-01-01 00:00 GPST
    assert len({e.prn for e in ephemerides}) >= 24
    assert ionosphere.alpha[0] == pytest.approx(0.1211e-7)
    assert len(visible_satellites(ephemerides, CALGARY, week, tow, 10.0)) >= 4
    later = Scenario(name="t", nav_file=path, start=StartConfig(gps_week=WEEK, tow_s=TOW + 3600.0))
    assert load_ephemerides(later)[2:] == (WEEK, TOW + 3600.0)
    outside = Scenario(name="t", nav_file=path, start=StartConfig(gps_week=WEEK - 10, tow_s=0.0))
    with pytest.raises(InputFileError, match="brdc0010.22n"):
        load_ephemerides(outside)
