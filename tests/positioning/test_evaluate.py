"""Availability and RMS errors against truth, on trajectories with known offsets."""

import numpy as np
import pandas as pd
import pytest

from indoorgnss.gnss.frames import ecef_to_enu_matrix, ecef_to_geodetic, geodetic_to_ecef
from indoorgnss.positioning.evaluate import VelocityEvaluation, evaluate, evaluate_velocity, truth_velocity_enu


def _truth(n=100):
    tow = 1000.0 + np.arange(n)
    return pd.DataFrame(
        {"gps_week": 2051, "tow_s": tow, "lat_deg": 22.3 + 1e-5 * np.arange(n), "lon_deg": 114.18, "height_m": 5.0}
    )


def _offset(truth, enu, tow_shift=0.0):
    rows = []
    for row in truth.itertuples():
        lat, lon = np.radians(row.lat_deg), np.radians(row.lon_deg)
        p = geodetic_to_ecef(lat, lon, row.height_m) + ecef_to_enu_matrix(lat, lon).T @ np.asarray(enu)
        la, lo, h = ecef_to_geodetic(p)
        rows.append(
            {
                "gps_week": row.gps_week,
                "tow_s": row.tow_s + tow_shift,
                "lat_deg": np.degrees(la),
                "lon_deg": np.degrees(lo),
                "height_m": float(h),
                "ve_mps": np.nan,
                "vn_mps": np.nan,
                "vu_mps": np.nan,
                "status": "ok",
            }
        )
    return pd.DataFrame(rows)


def test_constant_offset_gives_its_rms():
    truth = _truth()
    solution = _offset(truth, [3.0, 4.0, -12.0])
    result = evaluate(solution, truth)
    assert result.availability == 1.0 and result.compared == 100
    assert (result.rms_horizontal_m, result.rms_vertical_m, result.rms_3d_m) == pytest.approx(
        (5.0, 12.0, 13.0), abs=1e-6
    )


def test_interpolation_and_availability():
    truth = _truth()
    solution = _offset(truth, [0.0, 0.0, 0.0], tow_shift=-0.003)  # receiver time tags 3 ms early
    solution.loc[::4, ["lat_deg", "lon_deg", "height_m"]] = np.nan
    solution.loc[::4, "status"] = "too_few_satellites"
    result = evaluate(solution, truth)
    assert result.availability == pytest.approx(0.75)
    # truth moves north 1.1 m/s: interpolating to the shifted tag leaves 3 ms x 1.1 m/s of error
    assert result.rms_horizontal_m == pytest.approx(1e-5 * np.radians(1) * 6.37e6 * 0.003, rel=0.05)


# --- velocity -------------------------------------------------------------------------------------

LAT0, LON0, H0 = np.radians(22.3), np.radians(114.18), 5.0


def _track(ecef_positions, tow):
    """A truth table of ECEF positions (n x 3) at the given seconds of week."""
    lat, lon, h = ecef_to_geodetic(np.asarray(ecef_positions))
    return pd.DataFrame(
        {"gps_week": 2051, "tow_s": tow, "lat_deg": np.degrees(lat), "lon_deg": np.degrees(lon), "height_m": h}
    )


def _straight_line(tow, v_enu0=(3.0, -4.0, 0.5)):
    """Constant ECEF velocity: R0^T v_enu0 from the origin, with R0 the ENU rotation at the origin."""
    origin = geodetic_to_ecef(LAT0, LON0, H0)
    v_ecef = ecef_to_enu_matrix(LAT0, LON0).T @ np.asarray(v_enu0)
    return _track(origin + np.outer(tow - tow[0], v_ecef), tow), v_ecef


def _expected_enu(truth, v_ecef):
    """ECEF velocities (n x 3 or 3) rotated into ENU at each truth position."""
    v_ecef = np.broadcast_to(v_ecef, (len(truth), 3))
    return np.array(
        [
            ecef_to_enu_matrix(np.radians(r.lat_deg), np.radians(r.lon_deg)) @ v
            for r, v in zip(truth.itertuples(), v_ecef)
        ]
    )


def test_truth_velocity_of_a_straight_line_is_exact_also_at_ends_and_gaps():
    tow = 1000.0 + np.concatenate([np.arange(20), np.arange(30, 50), [60.0]])  # a 10 s gap, an isolated sample
    truth, v_ecef = _straight_line(tow)
    velocity = truth_velocity_enu(truth)
    expected = _expected_enu(truth, v_ecef)
    got = velocity[["ve_mps", "vn_mps", "vu_mps"]].to_numpy()
    np.testing.assert_allclose(got[:-1], expected[:-1], atol=1e-7)  # exact up to the geodetic round trip (~1e-9 m/s)
    assert np.isnan(got[-1]).all()  # no neighbour within max_gap_s
    # the frame rotates along the track: the ENU velocity changes even though the ECEF velocity does not
    assert np.ptp(expected[:, 0]) > 0 or np.ptp(expected[:, 1]) > 0


def test_velocity_error_of_a_constant_bias_gives_its_rms_exactly():
    tow = 1000.0 + np.arange(60.0)
    truth, v_ecef = _straight_line(tow)
    solution = _offset(truth, [0.0, 0.0, 0.0])
    bias = np.array([0.3, 0.4, -1.2])
    velocity = _expected_enu(truth, v_ecef) + bias
    solution[["ve_mps", "vn_mps", "vu_mps"]] = velocity
    solution["velocity_status"] = "ok"
    result = evaluate_velocity(solution, truth)
    assert isinstance(result, VelocityEvaluation)
    assert result.availability == 1.0 and result.truth_epochs == 60 and result.compared == 60
    assert (result.rms_horizontal_mps, result.rms_vertical_mps, result.rms_3d_mps) == pytest.approx(
        (0.5, 1.2, 1.3), abs=1e-7
    )
    # epochs without a velocity count against availability and are not compared
    solution.loc[::3, "velocity_status"] = "too_few_satellites"
    solution.loc[::3, ["ve_mps", "vn_mps", "vu_mps"]] = np.nan
    result = evaluate_velocity(solution, truth)
    assert result.compared == 40 and result.availability == pytest.approx(40 / 60)
    assert result.rms_3d_mps == pytest.approx(1.3, abs=1e-7)


def test_velocity_error_interpolates_between_truth_samples():
    """Solution tags half-way between truth samples: on a constant-velocity track the error is the bias."""
    track, v_ecef = _straight_line(1000.0 + 0.5 * np.arange(59))
    truth, solution = track.iloc[::2].reset_index(drop=True), track.iloc[1::2].reset_index(drop=True)
    solution[["ve_mps", "vn_mps", "vu_mps"]] = _expected_enu(solution, v_ecef) + [0.0, 0.0, 0.25]
    solution["status"] = "ok"
    result = evaluate_velocity(solution, truth)
    assert result.compared == 29
    assert (result.rms_horizontal_mps, result.rms_vertical_mps) == pytest.approx((0.0, 0.25), abs=1e-7)


def test_central_difference_on_a_circle_matches_its_closed_form():
    """Circle of radius r at angular rate w, sampled every h: the central difference is the tangential
    velocity times sin(w h) / (w h) (the chord over twice the step), an error of v (1 - sinc) ~ v (w h)^2 / 6."""
    r, w, h = 50.0, 0.2, 1.0
    tow = 1000.0 + h * np.arange(80)
    phase = w * (tow - tow[0])
    rotation = ecef_to_enu_matrix(LAT0, LON0).T  # ENU at the centre -> ECEF
    local = np.stack([r * np.cos(phase), r * np.sin(phase), np.zeros_like(phase)], axis=1)
    centre = geodetic_to_ecef(LAT0, LON0, H0)
    truth = _track(centre + local @ rotation.T, tow)
    v_local = np.stack([-r * w * np.sin(phase), r * w * np.cos(phase), np.zeros_like(phase)], axis=1)
    exact = _expected_enu(truth, v_local @ rotation.T)
    scale = np.sin(w * h) / (w * h)
    got = truth_velocity_enu(truth)[["ve_mps", "vn_mps", "vu_mps"]].to_numpy()
    inner = slice(1, -1)
    np.testing.assert_allclose(got[inner], scale * exact[inner], atol=1e-7)
    error = np.linalg.norm(got[inner] - exact[inner], axis=1)
    closed_form = r * w * (1.0 - scale)
    assert closed_form == pytest.approx(r * w * (w * h) ** 2 / 6, rel=0.01)  # 0.067 m/s here
    np.testing.assert_allclose(error, closed_form, atol=1e-7)
    # the one-sided ends are first order: off by about the centripetal a h / 2 = r w^2 h / 2
    end_error = np.linalg.norm(got[0] - exact[0])
    assert end_error == pytest.approx(r * w**2 * h / 2, rel=0.05)
    # an exact solution scores the closed-form RMS against the differenced truth (ends excluded)
    solution = truth.iloc[inner].copy()
    solution[["ve_mps", "vn_mps", "vu_mps"]] = exact[inner]
    solution["status"] = "ok"
    result = evaluate_velocity(solution, truth)
    assert result.rms_horizontal_mps == pytest.approx(closed_form, abs=1e-7) and result.rms_vertical_mps < 1e-7
