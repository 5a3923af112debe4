"""Satellite orbits and clocks (IS-GPS-200 20.3.3.4.3, 20.3.3.3.3.1) against gnss_lib_py and theory."""

from pathlib import Path

import numpy as np
import pytest

from conftest import shared_file
from indoorgnss.gnss.constants import EARTH_ROTATION_RATE_RADPS, SPEED_OF_LIGHT_MPS
from indoorgnss.gnss.frames import geodetic_to_ecef
from indoorgnss.gnss.orbits import rotate_to_reception_frame, satellite_state, transmit_state, transmit_time_iteration
from indoorgnss.io.rinex_nav import read_rinex_nav

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
OFFSETS_S = (-5400.0, -600.0, 0.0, 1234.5, 6000.0)


def _compare_with_gnss_lib_py(path: Path) -> tuple[float, float, float]:
    """Largest position (m), velocity (m/s) and clock (m) differences to gnss_lib_py over all records
    and several times within each fit interval (kept inside the record's week: gnss_lib_py's clock
    term does not wrap t - toc across a week end)."""
    pytest.importorskip("gnss_lib_py")
    from gnss_lib_py.parsers.rinex_nav import RinexNav
    from gnss_lib_py.utils.sv_models import find_sv_states
    from gnss_lib_py.utils.time_conversions import tow_to_gps_millis

    reference = RinexNav(str(path))
    ours = {(e.prn, e.toe_s): e for e in read_rinex_nav(path).ephemerides}
    worst = np.zeros(3)
    for k in range(reference.shape[1]):
        column = reference.copy(cols=[k])
        prn, toe = int(np.ravel(column["sv_id"])[0]), float(np.ravel(column["t_oe"])[0])
        week = int(np.ravel(column["gps_week"])[0])
        for offset in OFFSETS_S:
            tow = toe + offset
            if not 0 <= tow < 604800:
                continue
            state = find_sv_states(tow_to_gps_millis(week, tow), column)
            position = np.array([np.ravel(state[f"{a}_sv_m"])[0] for a in "xyz"])
            velocity = np.array([np.ravel(state[f"v{a}_sv_mps"])[0] for a in "xyz"])
            mine = satellite_state(ours[(prn, toe)], week, tow)
            worst = np.maximum(
                worst,
                [
                    np.linalg.norm(mine.position_m - position),
                    np.linalg.norm(mine.velocity_mps - velocity),
                    abs(SPEED_OF_LIGHT_MPS * mine.clock_bias_s - np.ravel(state["b_sv_m"])[0]),
                ],
            )
    return tuple(worst)


def test_against_gnss_lib_py_synthetic():
    """Below 1 cm: gnss_lib_py iterates the argument-of-latitude correction (a variant of Table 20-IV),
    which moves positions by a few mm; velocities agree to 1 mm/s, clocks to 1 mm."""
    position, velocity, clock = _compare_with_gnss_lib_py(FIXTURES / "synthetic_gps.19n")
    assert position < 0.01 and velocity < 1e-3 and clock < 1e-3


@pytest.mark.real
def test_against_gnss_lib_py_broadcast(shared_data):
    position, velocity, clock = _compare_with_gnss_lib_py(shared_file(shared_data, "nav/brdc0010.22n"))
    assert position < 0.01 and velocity < 1e-3 and clock < 1e-3


def _ephemeris():
    return read_rinex_nav(FIXTURES / "synthetic_gps.19n").ephemerides[4]


def test_velocity_and_drift_are_derivatives():
    """Analytic velocity and clock drift equal central differences of position and clock (O(h^2))."""
    eph, h = _ephemeris(), 0.5
    for tow in (eph.toe_s - 3000, eph.toe_s + 100, eph.toe_s + 7000):
        before, now, after = (satellite_state(eph, 2051, tow + d) for d in (-h, 0.0, h))
        np.testing.assert_allclose(now.velocity_mps, (after.position_m - before.position_m) / (2 * h), atol=2e-5)
        assert now.clock_drift_sps == pytest.approx((after.clock_bias_s - before.clock_bias_s) / (2 * h), abs=1e-16)


def test_relativistic_term_equals_position_velocity_form():
    """IS-GPS-200 20.3.3.3.3.1: F e sqrt(A) sin E = -2 r.v / c^2 (v in the inertial frame)."""
    eph = _ephemeris()
    state = satellite_state(eph, 2051, eph.toe_s + 2000)
    inertial_velocity = state.velocity_mps + np.cross([0, 0, EARTH_ROTATION_RATE_RADPS], state.position_m)
    expected = -2.0 * state.position_m @ inertial_velocity / SPEED_OF_LIGHT_MPS**2
    assert state.relativistic_s == pytest.approx(expected, abs=2e-11)  # the harmonic terms make a small difference


def test_transmit_time_iteration_and_sagnac():
    eph = _ephemeris()
    receiver = geodetic_to_ecef(np.radians(22.3), np.radians(114.18), 10.0)
    state, tau = transmit_time_iteration(eph, 2051, eph.toe_s + 500.0, receiver)
    assert np.linalg.norm(state.position_m - receiver) == pytest.approx(SPEED_OF_LIGHT_MPS * tau, abs=1e-6)
    unrotated = satellite_state(eph, 2051, eph.toe_s + 500.0 - tau)
    shift = np.linalg.norm(state.position_m - unrotated.position_m)
    assert shift == pytest.approx(EARTH_ROTATION_RATE_RADPS * tau * np.hypot(*unrotated.position_m[:2]), rel=1e-6)
    # the pseudorange route gives the same transmit time: P = c (tau + dt_rx - dt_sv)
    dt_rx = 1e-4
    pseudorange = SPEED_OF_LIGHT_MPS * (tau + dt_rx - unrotated.clock_bias_s)
    from_range, t = transmit_state(eph, 2051, eph.toe_s + 500.0 + dt_rx, pseudorange)
    assert t == pytest.approx(eph.toe_s + 500.0 - tau, abs=1e-12)
    np.testing.assert_allclose(rotate_to_reception_frame(from_range, tau).position_m, state.position_m, atol=1e-5)
