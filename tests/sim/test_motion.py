"""Motion models: exact turntable geometry, the pedestrian schedule, bounded accelerations, derivative
consistency (velocity, acceleration, angular rate), trajectory files and interpolation."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import TypeAdapter, ValidationError

from indoorgnss.errors import ConfigurationError, InputFileError
from indoorgnss.sim.motion import (
    MotionModel,
    PedestrianMotion,
    StaticMotion,
    TrajectoryFileMotion,
    TurntableMotion,
    Waypoint,
    simulate_motion,
)

RATE_HZ = 100.0


def numeric_derivative(y, t):
    return np.gradient(y, t, axis=0, edge_order=2)


def body_rate_from_matrices(trajectory):
    """omega_lb^b at mid-samples from the relative rotation R_k^T R_{k+1} (its rotation vector over the
    step), compared with the mean of the trajectory's rates at k and k+1; independent of the Euler-rate
    formula. Returns (estimate, reference), each (n-1, 3)."""
    r = trajectory.rotation_body_to_level()
    rel = np.einsum("nji,njk->nik", r[:-1], r[1:])
    vec = 0.5 * np.stack(
        [rel[:, 2, 1] - rel[:, 1, 2], rel[:, 0, 2] - rel[:, 2, 0], rel[:, 1, 0] - rel[:, 0, 1]], axis=1
    )
    sin = np.linalg.norm(vec, axis=1, keepdims=True)
    angle = np.arcsin(np.clip(sin, 0, 1))
    scale = np.where(sin > 1e-15, angle / np.maximum(sin, 1e-300), 1.0)
    estimate = vec * scale / np.diff(trajectory.t_s)[:, None]
    w = trajectory.angular_rate_body_radps
    return estimate, 0.5 * (w[:-1] + w[1:])


# ---------------------------------------------------------------- static


def test_static_is_static():
    tr = simulate_motion(StaticMotion(offset_enu_m=(3.0, -2.0, 1.5), yaw_deg=30.0), 5.0)
    assert len(tr) == 501
    np.testing.assert_array_equal(tr.position_enu_m, np.tile([3.0, -2.0, 1.5], (501, 1)))
    assert not tr.velocity_enu_mps.any() and not tr.acceleration_enu_mps2.any() and not tr.angular_rate_body_radps.any()
    np.testing.assert_allclose(tr.attitude_rad[:, 2], np.radians(30.0))


# ---------------------------------------------------------------- turntable


@pytest.mark.parametrize(
    "radius, turns_per_min, clockwise", [(0.36, 2.0, False), (0.51, 15.0, True), (0.36, 1.0, True)]
)
def test_turntable_exact(radius, turns_per_min, clockwise):
    centre = (12.0, -4.0, -2.5)
    model = TurntableMotion(
        radius_m=radius,
        rate_turns_per_min=turns_per_min,
        center_enu_m=centre,
        initial_angle_deg=40.0,
        clockwise=clockwise,
    )
    period = 60.0 / turns_per_min
    tr = simulate_motion(model, 2 * period)
    rel = tr.position_enu_m - np.array(centre)
    np.testing.assert_allclose(np.linalg.norm(rel[:, :2], axis=1), radius, rtol=1e-12)
    np.testing.assert_allclose(rel[:, 2], 0.0, atol=1e-15)
    speed = 2 * np.pi * radius * turns_per_min / 60
    np.testing.assert_allclose(tr.speed_mps, speed, rtol=1e-12)  # Table 4.1's linear speed
    np.testing.assert_allclose(np.linalg.norm(tr.acceleration_enu_mps2, axis=1), speed**2 / radius, rtol=1e-12)
    # initial angle: azimuth from the centre
    np.testing.assert_allclose(np.degrees(np.arctan2(rel[0, 0], rel[0, 1])), 40.0, atol=1e-9)
    # periodic: position after one period equals the start
    i_period = int(round(period * RATE_HZ))
    np.testing.assert_allclose(tr.position_enu_m[i_period], tr.position_enu_m[0], atol=1e-12)
    # the yaw changes by exactly one turn per period, in the sense of the rotation
    dyaw = tr.attitude_rad[i_period, 2] - tr.attitude_rad[0, 2]
    assert dyaw == pytest.approx((1 if clockwise else -1) * 2 * np.pi, abs=1e-9)
    # the antenna's forward axis is along the velocity
    forward = tr.rotation_body_to_level()[:, :, 1]
    np.testing.assert_allclose(forward * speed, tr.velocity_enu_mps, atol=1e-12)
    # sense: clockwise seen from above means the azimuth increases
    az = np.unwrap(np.arctan2(rel[:, 0], rel[:, 1]))
    assert np.sign(az[-1] - az[0]) == (1 if clockwise else -1)
    # derivatives consistent
    omega = 2 * np.pi * turns_per_min / 60
    # central differences err by about h^2/6 times the third derivative (speed * omega^2)
    np.testing.assert_allclose(
        numeric_derivative(tr.position_enu_m, tr.t_s)[1:-1],
        tr.velocity_enu_mps[1:-1],
        atol=speed * omega**2 / RATE_HZ**2 / 3,
    )
    np.testing.assert_allclose(*body_rate_from_matrices(tr), atol=1e-9)


def test_turntable_period_from_table_4_1():
    # WH-2: 36 cm, 2 turns/min -> 7.5 cm/s; WH-7: 51 cm, 15 turns/min -> 80.1 cm/s
    for radius, rate, linear_cms in [(0.36, 2, 7.5), (0.51, 15, 80.1), (0.36, 4, 15.1)]:
        tr = simulate_motion(TurntableMotion(radius_m=radius, rate_turns_per_min=rate), 1.0)
        assert tr.speed_mps[0] * 100 == pytest.approx(linear_cms, abs=0.06)


# ---------------------------------------------------------------- pedestrian


def square_walk():
    return PedestrianMotion(
        start_enu_m=(5.0, 5.0, -2.0),
        initial_pause_s=10.0,
        waypoints=[
            Waypoint(east_m=15.0, north_m=5.0, up_m=-2.0, speed_mps=1.4, pause_s=8.0),
            Waypoint(east_m=15.0, north_m=15.0, up_m=-2.0, speed_mps=1.2),
            Waypoint(east_m=5.0, north_m=15.0, up_m=-2.0, speed_mps=1.0, pause_s=6.0),
            Waypoint(east_m=5.0, north_m=5.0, up_m=-2.0, speed_mps=0.8),
        ],
        antenna_height_m=1.2,
    )


def schedule(model):
    """(arrival time, pause, position, incoming speed) of each waypoint, computed independently."""
    out, clock, here = [], model.initial_pause_s, np.array(model.start_enu_m)
    for wp in model.waypoints:
        target = np.array([wp.east_m, wp.north_m, wp.up_m])
        clock += np.linalg.norm(target - here) / wp.speed_mps
        out.append((clock, wp.pause_s, target + [0, 0, model.antenna_height_m], wp.speed_mps))
        clock += wp.pause_s
        here = target
    return out


def test_pedestrian_schedule_pauses_and_speeds():
    model = square_walk()
    plan = schedule(model)
    duration = plan[-1][0] + 10.0
    tr = simulate_motion(model, duration)
    half = model.smoothing_s / 2
    # at rest at the start while t < initial_pause - smoothing/2
    still = tr.t_s < model.initial_pause_s - half
    np.testing.assert_allclose(tr.position_enu_m[still], np.tile([5.0, 5.0, -0.8], (still.sum(), 1)), atol=1e-9)
    for arrival, pause, where, speed in plan:
        i = int(round(arrival * RATE_HZ))
        # passes within speed * smoothing / 8 of the waypoint at the scheduled time
        assert np.linalg.norm(tr.position_enu_m[i] - where) < speed * model.smoothing_s / 8 + 0.01
        if pause > model.smoothing_s:
            hold = (tr.t_s > arrival + half) & (tr.t_s < arrival + pause - half)
            np.testing.assert_allclose(tr.position_enu_m[hold], np.tile(where, (hold.sum(), 1)), atol=1e-9)
            assert np.abs(tr.velocity_enu_mps[hold]).max() < 1e-9
    # cruise speed in the middle of each long leg equals the waypoint's speed
    previous_end = model.initial_pause_s
    for arrival, pause, _where, speed in plan:
        middle = 0.5 * (previous_end + arrival)
        if arrival - previous_end > model.smoothing_s + 0.1:
            assert tr.speed_mps[int(round(middle * RATE_HZ))] == pytest.approx(speed, rel=1e-9)
        previous_end = arrival + pause
    # after the last waypoint the walker stays there
    np.testing.assert_allclose(tr.position_enu_m[-1], plan[-1][2], atol=1e-9)
    assert tr.speed_mps[-int(5 * RATE_HZ) :].max() < 1e-12


def test_pedestrian_accelerations_bounded_and_derivatives_consistent():
    model = square_walk()
    tr = simulate_motion(model, schedule(model)[-1][0] + 5.0)
    # bound: 8 |dv| / (3 smoothing) with |dv| <= 2 * max speed, plus sway-free (no bob)
    assert np.abs(tr.acceleration_enu_mps2).max() <= 8 * 1.4 * np.sqrt(2) / (3 * model.smoothing_s) + 1e-9
    assert np.linalg.norm(tr.acceleration_enu_mps2, axis=1).max() < 2.0  # realistic for walking turns
    t = tr.t_s
    # central differences err by about h^2/6 times the next derivative (jerk < 5 m/s^3, snap < 20 m/s^4)
    np.testing.assert_allclose(numeric_derivative(tr.position_enu_m, t), tr.velocity_enu_mps, atol=1e-4)
    np.testing.assert_allclose(numeric_derivative(tr.velocity_enu_mps, t), tr.acceleration_enu_mps2, atol=5e-4)
    # acceleration continuous: no jumps between samples beyond what a finite jerk allows
    jerk = np.abs(np.diff(tr.acceleration_enu_mps2, axis=0)).max() * RATE_HZ
    assert jerk < 5.0
    # angular rate consistent with the attitude's derivative (independently through R^T dR/dt)
    # at 1 kHz the midpoint-versus-mean discretization error (h^2/8 * d2omega/dt2 ~ 3e-6 rad/s) is negligible
    fast = simulate_motion(model, 30.0, rate_hz=1000.0)
    np.testing.assert_allclose(*body_rate_from_matrices(fast), atol=1e-5)
    assert np.abs(tr.angular_rate_body_radps).max() < 3.0  # rad/s


def test_pedestrian_heading_follows_path_and_sways():
    model = square_walk()
    tr = simulate_motion(model, schedule(model)[-1][0] + 5.0)
    speed_h = np.hypot(tr.velocity_enu_mps[:, 0], tr.velocity_enu_mps[:, 1])
    cruising = speed_h > 0.95 * 0.8
    heading = np.arctan2(tr.velocity_enu_mps[:, 0], tr.velocity_enu_mps[:, 1])
    diff = np.angle(np.exp(1j * (tr.attitude_rad[:, 2] - heading)))
    # away from the turns, the body faces the direction of travel
    straight = cruising & (np.abs(np.diff(heading, prepend=heading[0])) < 1e-9)
    assert np.abs(diff[straight]).max() < np.radians(0.5)
    # legs east (90), north (0), west (-90), south (+-180); the first leg's heading is the initial yaw
    assert np.degrees(tr.attitude_rad[0, 2]) == pytest.approx(90.0)
    # sway: roll amplitude while walking equals sway_roll_deg, zero while standing
    walking = speed_h > 0.999 * 1.4
    assert np.degrees(np.abs(tr.attitude_rad[walking, 0]).max()) == pytest.approx(model.sway_roll_deg, rel=0.02)
    assert np.degrees(np.abs(tr.attitude_rad[walking, 1]).max()) == pytest.approx(model.sway_pitch_deg, rel=0.02)
    standing = speed_h == 0
    assert not tr.attitude_rad[standing, :2].any()
    # roll sways at half the step frequency: spectrum peak
    seg = tr.attitude_rad[walking, 0]
    spectrum = np.abs(np.fft.rfft(seg * np.hanning(len(seg))))
    freq = np.fft.rfftfreq(len(seg), 1 / RATE_HZ)
    assert freq[np.argmax(spectrum)] == pytest.approx(model.step_frequency_hz / 2, abs=0.15)


def test_pedestrian_bob_and_no_waypoints():
    model = PedestrianMotion(
        initial_pause_s=2.0, waypoints=[Waypoint(north_m=20.0, speed_mps=1.5)], bob_amplitude_m=0.02
    )
    tr = simulate_motion(model, 20.0)
    # bob: third derivative b (2 pi f)^3 = 29 m/s^3, fourth 326 m/s^4; finite-difference error h^2/6 of those
    np.testing.assert_allclose(
        numeric_derivative(tr.position_enu_m, tr.t_s)[1:-1], tr.velocity_enu_mps[1:-1], atol=1e-3
    )
    np.testing.assert_allclose(
        numeric_derivative(tr.velocity_enu_mps, tr.t_s)[1:-1], tr.acceleration_enu_mps2[1:-1], atol=1e-2
    )
    assert 0.015 < tr.position_enu_m[:, 2].max() <= 0.02 + 1e-12
    still = simulate_motion(PedestrianMotion(start_enu_m=(1.0, 2.0, 0.0)), 3.0)
    np.testing.assert_allclose(still.position_enu_m, np.tile([1.0, 2.0, 0.0], (301, 1)))


# ---------------------------------------------------------------- discriminated union, file, interpolation


def test_motion_model_union_parses_kinds():
    adapter = TypeAdapter(MotionModel)
    assert isinstance(adapter.validate_python({"kind": "turntable", "radius_m": 0.51}), TurntableMotion)
    assert isinstance(adapter.validate_python({"kind": "pedestrian", "waypoints": [{"east_m": 3}]}), PedestrianMotion)
    assert isinstance(adapter.validate_python({"kind": "static"}), StaticMotion)
    with pytest.raises(ValidationError):
        adapter.validate_python({"kind": "turntable", "radius": 0.51})  # extra field, no unit
    with pytest.raises(ValidationError):
        adapter.validate_python({"kind": "pedestrian", "waypoints": [{"east_m": 3, "speed_mps": 0}]})


def test_trajectory_file(tmp_path):
    from indoorgnss.sim.motion import llh_to_enu

    origin = (51.08, -114.13, 1100.0)
    # a 0.5 m/s walk north built in ENU, converted to lat/lon/height at 10 Hz
    t = np.arange(0, 20.01, 0.1)
    enu = np.column_stack([np.zeros_like(t), 0.5 * t, np.zeros_like(t)])
    lat = origin[0] + np.degrees(enu[:, 1] / 6_365_000.0)  # approximate, compared through llh_to_enu below
    lon = np.full_like(t, origin[1])
    hgt = np.full_like(t, origin[2])
    lines = ["gps_week,tow_s,lat_deg,lon_deg,height_m"] + [
        f"2100,{1000 + a:.3f},{b:.12f},{c:.12f},{d:.4f}" for a, b, c, d in zip(t, lat, lon, hgt)
    ]
    path = tmp_path / "walk.csv"
    path.write_text("\n".join(lines) + "\n")
    tr = simulate_motion(TrajectoryFileMotion(path=path), 15.0, origin_llh=origin)
    truth = llh_to_enu(lat, lon, hgt, origin)
    np.testing.assert_allclose(tr.position_enu_m[::10], truth[:151], atol=1e-6)
    true_velocity = np.gradient(truth, t, axis=0)
    np.testing.assert_allclose(tr.velocity_enu_mps[::10], true_velocity[:151], atol=1e-4)
    assert np.degrees(np.median(tr.attitude_rad[:, 2])) == pytest.approx(0.0, abs=0.5)
    with pytest.raises(ConfigurationError):
        simulate_motion(TrajectoryFileMotion(path=path), 15.0)
    with pytest.raises(ConfigurationError):
        simulate_motion(TrajectoryFileMotion(path=path), 25.0, origin_llh=origin)
    bad = tmp_path / "bad.csv"
    bad.write_text("week,tow\n1,2\n")
    with pytest.raises(InputFileError, match="lacks"):
        simulate_motion(TrajectoryFileMotion(path=bad), 1.0, origin_llh=origin)


def test_interpolation_smooth_and_exact():
    model = square_walk()
    tr = simulate_motion(model, 40.0, rate_hz=10.0)
    fine = simulate_motion(model, 40.0, rate_hz=200.0)
    up = tr.interpolate(fine.t_s)
    # exact at the samples
    np.testing.assert_allclose(tr.interpolate(tr.t_s).position_enu_m, tr.position_enu_m, atol=1e-12)
    # close to the analytic trajectory between samples
    np.testing.assert_allclose(up.position_enu_m, fine.position_enu_m, atol=2e-4)
    np.testing.assert_allclose(up.velocity_enu_mps, fine.velocity_enu_mps, atol=2e-3)
    np.testing.assert_allclose(up.acceleration_enu_mps2, fine.acceleration_enu_mps2, atol=0.05)
    np.testing.assert_allclose(up.attitude_rad, fine.attitude_rad, atol=2e-3)
    # continuity of acceleration across knots: no jumps
    assert np.abs(np.diff(up.acceleration_enu_mps2, axis=0)).max() < 0.02
    with pytest.raises(ValueError):
        tr.interpolate([41.0])


def test_to_table_round_trips_through_a_trajectory_file(tmp_path):
    origin = (22.3, 114.17, 5.0)
    model = TurntableMotion(radius_m=0.51, rate_turns_per_min=8.0, center_enu_m=(3.0, 4.0, -1.0))
    tr = simulate_motion(model, 10.0, rate_hz=20.0)
    table = tr.to_table(origin, gps_week=2200, start_tow_s=604795.0)
    assert list(table.columns[:8]) == [
        "gps_week",
        "tow_s",
        "lat_deg",
        "lon_deg",
        "height_m",
        "ve_mps",
        "vn_mps",
        "vu_mps",
    ]
    assert table["gps_week"].iloc[0] == 2200 and table["gps_week"].iloc[-1] == 2201  # week rollover
    path = tmp_path / "turntable.csv"
    table.to_csv(path, index=False, float_format="%.12f")
    again = simulate_motion(TrajectoryFileMotion(path=path), 9.0, rate_hz=20.0, origin_llh=origin)
    np.testing.assert_allclose(again.position_enu_m, tr.position_enu_m[:181], atol=1e-5)
    np.testing.assert_allclose(again.velocity_enu_mps, tr.velocity_enu_mps[:181], atol=1e-4)
    np.testing.assert_allclose(
        np.angle(np.exp(1j * (again.attitude_rad[:, 2] - tr.attitude_rad[:181, 2]))), 0.0, atol=1e-6
    )
    np.testing.assert_allclose(again.angular_rate_body_radps, tr.angular_rate_body_radps[:181], atol=1e-4)
