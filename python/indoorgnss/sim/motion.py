"""Motion models of the simulator's rover antenna and the truth trajectory they produce.

Frames and attitude (DESIGN.md; thesis Section 2.2.1): positions, velocities and accelerations are
local-level ENU (m, m/s, m/s^2) relative to the site origin, which is the reference antenna; the body
frame, R_b^l and roll, pitch, yaw are those of ``indoorgnss.gnss.attitude`` (thesis Equations 2-11 to
2-14: yaw the azimuth of the forward axis, pitch positive nose up, roll positive right side down).
Yaw in a ``Trajectory`` is continuous (not wrapped to +-pi), so that its change counts the turns an
antenna made (phase wind-up, ``indoorgnss.sim.channel.wind_up_cycles``). ``angular_rate_body_radps``
is omega_lb^b, the body's rate relative to the l-frame in body axes; an IMU synthesizer adds the Earth
and transport rates.

Every trajectory here is smooth: the pedestrian path is the schedule's piecewise-constant velocity
convolved with a cubic B-spline kernel, so velocity and acceleration are continuous, the acceleration of
a start, stop or turn is bounded by ``8 |dv| / (3 smoothing_s)``, and jerk is finite.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from indoorgnss.errors import ConfigurationError, InputFileError
from indoorgnss.gnss.attitude import body_rate_from_euler_rates, body_to_level_matrix, euler_rates_from_body_rate

Vector3 = tuple[float, float, float]


# --------------------------------------------------------------------------------------------------
# Truth trajectory
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Trajectory:
    """Truth of the rover antenna, sampled at ``t_s``.

    t_s (n,) seconds from the start of the run; position_enu_m (n, 3) relative to the site origin (the
    reference antenna), m; velocity_enu_mps (n, 3); acceleration_enu_mps2 (n, 3); attitude_rad (n, 3)
    roll, pitch, yaw in the convention of this module's docstring (yaw = azimuth of the forward axis,
    clockwise from north, continuous); angular_rate_body_radps (n, 3) omega_lb^b in body axes.
    """

    t_s: np.ndarray
    position_enu_m: np.ndarray
    velocity_enu_mps: np.ndarray
    acceleration_enu_mps2: np.ndarray
    attitude_rad: np.ndarray
    angular_rate_body_radps: np.ndarray

    def __len__(self) -> int:
        return len(self.t_s)

    @property
    def speed_mps(self) -> np.ndarray:
        """Norm of the velocity, m/s."""
        return np.linalg.norm(self.velocity_enu_mps, axis=1)

    def rotation_body_to_level(self) -> np.ndarray:
        """R_b^l (n, 3, 3) at every sample."""
        return body_to_level_matrix(self.attitude_rad)

    def to_table(self, origin_llh: tuple[float, float, float], gps_week: int, start_tow_s: float):
        """The trajectory as DESIGN.md's trajectory table (pandas DataFrame): gps_week, tow_s, lat_deg,
        lon_deg, height_m, ve_mps, vn_mps, vu_mps, roll_deg, pitch_deg, yaw_deg (wrapped to [0, 360)),
        with the ENU positions placed about origin_llh = (lat_deg, lon_deg, height_m). Week rollover of
        tow_s is applied."""
        import pandas as pd

        lat, lon, hgt = enu_to_llh(self.position_enu_m, origin_llh)
        tow = start_tow_s + self.t_s
        week = gps_week + np.floor_divide(tow, 604800.0).astype("int64")
        att = np.degrees(self.attitude_rad)
        return pd.DataFrame(
            {
                "gps_week": week,
                "tow_s": np.mod(tow, 604800.0),
                "lat_deg": lat,
                "lon_deg": lon,
                "height_m": hgt,
                "ve_mps": self.velocity_enu_mps[:, 0],
                "vn_mps": self.velocity_enu_mps[:, 1],
                "vu_mps": self.velocity_enu_mps[:, 2],
                "roll_deg": att[:, 0],
                "pitch_deg": att[:, 1],
                "yaw_deg": np.mod(att[:, 2], 360.0),
            }
        )

    def interpolate(self, t_s) -> Trajectory:
        """The trajectory at other times inside [t_s[0], t_s[-1]].

        Position by quintic Hermite interpolation of position, velocity and acceleration at the two
        bracketing samples (so position, velocity and acceleration are continuous and exact at the
        samples); attitude by cubic Hermite interpolation of the Euler angles and their rates (derived
        from the angular rate), the angular rate then recomputed from the interpolated Euler rates.
        """
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        t0, t1 = self.t_s[0], self.t_s[-1]
        span = max(t1 - t0, 1.0)
        if np.any(t < t0 - 1e-9 * span) or np.any(t > t1 + 1e-9 * span):
            raise ValueError(f"interpolation times must lie in [{t0}, {t1}] s")
        if len(self.t_s) == 1:
            n = len(t)
            rep = lambda a: np.repeat(a[:1], n, axis=0)  # noqa: E731
            return Trajectory(
                t,
                rep(self.position_enu_m),
                rep(self.velocity_enu_mps),
                rep(self.acceleration_enu_mps2),
                rep(self.attitude_rad),
                rep(self.angular_rate_body_radps),
            )
        k = np.clip(np.searchsorted(self.t_s, t, side="right") - 1, 0, len(self.t_s) - 2)
        h = (self.t_s[k + 1] - self.t_s[k])[:, None]
        s = ((t - self.t_s[k])[:, None]) / h
        p0, p1 = self.position_enu_m[k], self.position_enu_m[k + 1]
        v0, v1 = self.velocity_enu_mps[k] * h, self.velocity_enu_mps[k + 1] * h
        a0, a1 = self.acceleration_enu_mps2[k] * h**2, self.acceleration_enu_mps2[k + 1] * h**2
        pos, vel, acc = _quintic_hermite(s, p0, v0, a0, p1, v1, a1)
        euler_rates = euler_rates_from_body_rate(self.attitude_rad, self.angular_rate_body_radps)
        att, datt = _cubic_hermite(
            s, self.attitude_rad[k], euler_rates[k] * h, self.attitude_rad[k + 1], euler_rates[k + 1] * h
        )
        return Trajectory(t, pos, vel / h, acc / h**2, att, body_rate_from_euler_rates(att, datt / h))


def _quintic_hermite(s, p0, v0, a0, p1, v1, a1):
    """Value, first and second derivative (per unit s) of the quintic Hermite segment on s in [0, 1]."""
    s2, s3, s4, s5 = s**2, s**3, s**4, s**5
    h0 = 1 - 10 * s3 + 15 * s4 - 6 * s5
    h1 = s - 6 * s3 + 8 * s4 - 3 * s5
    h2 = 0.5 * (s2 - 3 * s3 + 3 * s4 - s5)
    h3 = 0.5 * (s3 - 2 * s4 + s5)
    h4 = -4 * s3 + 7 * s4 - 3 * s5
    h5 = 10 * s3 - 15 * s4 + 6 * s5
    d0 = -30 * s2 + 60 * s3 - 30 * s4
    d1 = 1 - 18 * s2 + 32 * s3 - 15 * s4
    d2 = 0.5 * (2 * s - 9 * s2 + 12 * s3 - 5 * s4)
    d3 = 0.5 * (3 * s2 - 8 * s3 + 5 * s4)
    d4 = -12 * s2 + 28 * s3 - 15 * s4
    d5 = 30 * s2 - 60 * s3 + 30 * s4
    e0 = -60 * s + 180 * s2 - 120 * s3
    e1 = -36 * s + 96 * s2 - 60 * s3
    e2 = 0.5 * (2 - 18 * s + 36 * s2 - 20 * s3)
    e3 = 0.5 * (6 * s - 24 * s2 + 20 * s3)
    e4 = -24 * s + 84 * s2 - 60 * s3
    e5 = 60 * s - 180 * s2 + 120 * s3
    value = h0 * p0 + h1 * v0 + h2 * a0 + h3 * a1 + h4 * v1 + h5 * p1
    first = d0 * p0 + d1 * v0 + d2 * a0 + d3 * a1 + d4 * v1 + d5 * p1
    second = e0 * p0 + e1 * v0 + e2 * a0 + e3 * a1 + e4 * v1 + e5 * p1
    return value, first, second


def _cubic_hermite(s, p0, m0, p1, m1):
    s2, s3 = s**2, s**3
    value = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1
    first = (6 * s2 - 6 * s) * p0 + (3 * s2 - 4 * s + 1) * m0 + (-6 * s2 + 6 * s) * p1 + (3 * s2 - 2 * s) * m1
    return value, first


# --------------------------------------------------------------------------------------------------
# Motion models (scenario file sections)
# --------------------------------------------------------------------------------------------------


class StaticMotion(BaseModel):
    """An antenna that does not move: at ``offset_enu_m`` from the reference antenna, facing ``yaw_deg``."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    kind: Literal["static"] = "static"
    offset_enu_m: Vector3 = Field(
        (0.0, 0.0, 0.0), description="position east, north, up of the antenna from the reference antenna, m"
    )
    yaw_deg: float = Field(0.0, description="azimuth of the body's forward axis, degrees clockwise from north")


class TurntableMotion(BaseModel):
    """An antenna on a horizontal turntable (thesis Section 4.3.2, Table 4.1).

    The antenna moves on the exact circle of ``radius_m`` about ``center_enu_m`` at a constant rate (it
    has been turning before the run starts, so velocity and acceleration are steady from t = 0), and it is
    fixed to the table, so it also rotates about its own vertical axis once per turn: the body's forward
    axis is the direction of motion (tangent) and yaw changes at the table's rate.
    Defaults are test WH-2: radius 36 cm, 2 turns/min.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)
    kind: Literal["turntable"] = "turntable"
    radius_m: float = Field(0.36, ge=0.0, description="radius of the antenna's circle, m (Table 4.1: 0.36 or 0.51)")
    rate_turns_per_min: float = Field(2.0, ge=0.0, description="rotation rate, turns per minute (Table 4.1: 1 to 15)")
    center_enu_m: Vector3 = Field(
        (0.0, 0.0, 0.0), description="turntable centre east, north, up from the reference antenna, m"
    )
    initial_angle_deg: float = Field(
        0.0, description="azimuth of the antenna seen from the centre at t = 0, degrees clockwise from north"
    )
    clockwise: bool = Field(
        False, description="True: turns clockwise seen from above (azimuth and yaw increase); False: counterclockwise"
    )


class Waypoint(BaseModel):
    """A point of a pedestrian path (ENU from the reference antenna, m) with the speed of the leg that
    reaches it and the time spent standing there."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    east_m: float = Field(0.0, description="east of the reference antenna, m")
    north_m: float = Field(0.0, description="north of the reference antenna, m")
    up_m: float = Field(0.0, description="up from the reference antenna, m (before antenna_height_m is added)")
    speed_mps: float = Field(1.0, gt=0.0, description="walking speed on the leg that reaches this waypoint, m/s")
    pause_s: float = Field(0.0, ge=0.0, description="time standing at this waypoint, s")


class PedestrianMotion(BaseModel):
    """A walker carrying the antenna along straight legs between waypoints.

    Schedule: the walker stands at ``start_enu_m`` for ``initial_pause_s``, then walks each leg at its
    waypoint's speed, reaching waypoint k at T_k = initial pause + sum of (leg length / speed + pause)
    of the earlier legs, stands there ``pause_s``, and after the last waypoint stays there. The
    schedule's piecewise-constant velocity is convolved with a cubic B-spline kernel ``smoothing_s``
    wide, centred, so starts, stops and turns are smooth (peak acceleration 8 |dv| / (3 smoothing_s);
    a 90 deg turn at 1.4 m/s with 3 s gives 1.8 m/s^2), the walker is exactly at rest at a waypoint
    from T_k + smoothing_s/2 to T_k + pause_s - smoothing_s/2, and passes within about
    speed * smoothing_s / 8 of it at T_k. Motion starts smoothing_s/2 before the scheduled start, so
    keep ``initial_pause_s >= smoothing_s / 2`` for a walker at rest at t = 0.
    Yaw follows the leg directions, turning smoothly (same kernel) at the waypoint, or in the middle of
    its pause; roll sways at half the step frequency (left-right), pitch and the optional vertical bob
    at the step frequency, all scaled by how much the walker is walking (0 when standing).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)
    kind: Literal["pedestrian"] = "pedestrian"
    start_enu_m: Vector3 = Field(
        (0.0, 0.0, 0.0), description="start east, north, up from the reference antenna, m (before antenna_height_m)"
    )
    initial_pause_s: float = Field(10.0, ge=0.0, description="standing time at the start, s")
    waypoints: list[Waypoint] = Field(
        default_factory=list, description="the path; empty: the walker stands at the start"
    )
    step_frequency_hz: float = Field(1.8, gt=0.0, description="steps per second while walking, Hz")
    sway_roll_deg: float = Field(2.0, ge=0.0, description="amplitude of the left-right roll sway, deg")
    sway_pitch_deg: float = Field(1.0, ge=0.0, description="amplitude of the pitch nodding, deg")
    bob_amplitude_m: float = Field(
        0.0, ge=0.0, description="amplitude of the vertical bob at the step frequency, m (0.01-0.03 is realistic)"
    )
    antenna_height_m: float = Field(
        0.0, description="height of the antenna above the path points (start and waypoints), m"
    )
    smoothing_s: float = Field(3.0, gt=0.0, description="duration over which starts, stops and turns are smoothed, s")


class TrajectoryFileMotion(BaseModel):
    """A trajectory from a CSV with DESIGN.md's columns gps_week, tow_s, lat_deg, lon_deg, height_m and
    optionally roll_deg, pitch_deg, yaw_deg (other columns are ignored). Time 0 of the run is the first
    row; positions are made relative to the site origin given to ``simulate_motion``."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    kind: Literal["file"] = "file"
    path: Path = Field(
        Path("trajectory.csv"), description="CSV file of the trajectory (positions in degrees and metres)"
    )


MotionModel = Annotated[
    StaticMotion | TurntableMotion | PedestrianMotion | TrajectoryFileMotion, Field(discriminator="kind")
]


# --------------------------------------------------------------------------------------------------
# Simulation
# --------------------------------------------------------------------------------------------------


def sample_times(duration_s: float, rate_hz: float) -> np.ndarray:
    """t = k / rate_hz for k = 0, 1, ... while t <= duration_s (within 1e-9 s)."""
    if not duration_s >= 0 or not rate_hz > 0:
        raise ConfigurationError(f"duration_s must be >= 0 and rate_hz > 0 (got {duration_s}, {rate_hz})")
    n = int(np.floor(duration_s * rate_hz + 1e-9)) + 1
    return np.arange(n) / rate_hz


def simulate_motion(
    model, duration_s: float, rate_hz: float = 100.0, origin_llh: tuple[float, float, float] | None = None
) -> Trajectory:
    """The truth trajectory of ``model`` from 0 to ``duration_s`` at ``rate_hz`` (n = floor(duration*rate)+1
    samples). ``origin_llh`` = (lat_deg, lon_deg, height_m) of the reference antenna, needed only by
    ``TrajectoryFileMotion``."""
    t = sample_times(duration_s, rate_hz)
    if isinstance(model, StaticMotion):
        return _static(model, t)
    if isinstance(model, TurntableMotion):
        return _turntable(model, t)
    if isinstance(model, PedestrianMotion):
        return _pedestrian(model, t)
    if isinstance(model, TrajectoryFileMotion):
        return _from_file(model, t, origin_llh)
    raise ConfigurationError(f"unknown motion model {type(model).__name__}")


def _static(model: StaticMotion, t: np.ndarray) -> Trajectory:
    n = len(t)
    zeros = np.zeros((n, 3))
    att = np.zeros((n, 3))
    att[:, 2] = np.radians(model.yaw_deg)
    return Trajectory(t, np.tile(np.asarray(model.offset_enu_m, float), (n, 1)), zeros, zeros.copy(), att, zeros.copy())


def _turntable(model: TurntableMotion, t: np.ndarray) -> Trajectory:
    sense = 1.0 if model.clockwise else -1.0
    rate = sense * 2 * np.pi * model.rate_turns_per_min / 60.0  # d(azimuth)/dt, rad/s
    az = np.radians(model.initial_angle_deg) + rate * t
    r = model.radius_m
    centre = np.asarray(model.center_enu_m, float)
    n = len(t)
    pos = centre + r * np.stack([np.sin(az), np.cos(az), np.zeros(n)], axis=1)
    vel = r * rate * np.stack([np.cos(az), -np.sin(az), np.zeros(n)], axis=1)
    acc = -r * rate**2 * np.stack([np.sin(az), np.cos(az), np.zeros(n)], axis=1)
    att = np.zeros((n, 3))
    att[:, 2] = az + sense * np.pi / 2  # forward axis along the direction of motion
    w = np.zeros((n, 3))
    w[:, 2] = -rate  # yaw increasing (clockwise from above) is a negative rotation about z up
    return Trajectory(t, pos, vel, acc, att, w)


# Cubic B-spline kernel (Irwin-Hall, 4 uniforms) on x in [0, 4]: density f, its integral F, the integral
# of F (F1) and the derivative of f. Truncated-power sums, evaluated only inside the support.
_BINOMIAL4 = np.array([1.0, -4.0, 6.0, -4.0, 1.0])


def _kernel_terms(x: np.ndarray):
    """(F1, F, f, f') of the unit-width-step (h = 1) cubic B-spline at x, with F1(x) = x - 2 for x >= 4."""
    xc = np.clip(x, 0.0, 4.0)
    d = np.maximum(xc[..., None] - np.arange(5.0), 0.0)
    f1 = (d**5 @ _BINOMIAL4) / 120.0
    cdf = (d**4 @ _BINOMIAL4) / 24.0
    pdf = (d**3 @ _BINOMIAL4) / 6.0
    dpdf = (d**2 @ _BINOMIAL4) / 2.0
    beyond = x >= 4.0
    f1 = np.where(beyond, x - 2.0, f1)
    cdf = np.where(beyond, 1.0, cdf)
    inside = (x > 0.0) & (x < 4.0)
    pdf = np.where(inside, pdf, 0.0)
    dpdf = np.where(inside, dpdf, 0.0)
    return f1, cdf, pdf, dpdf


def _smoothed_step(t: np.ndarray, tau: float, width_s: float):
    """A unit step at tau convolved with the centred cubic B-spline kernel of total width width_s:
    (integral, value, derivative, second derivative) at t."""
    h = width_s / 4.0
    f1, cdf, pdf, dpdf = _kernel_terms((t - tau) / h + 2.0)
    return h * f1, cdf, pdf / h, dpdf / h**2


def _pedestrian(model: PedestrianMotion, t: np.ndarray) -> Trajectory:
    n = len(t)
    lift = np.array([0.0, 0.0, model.antenna_height_m])
    here = np.asarray(model.start_enu_m, float) + lift
    start = here.copy()
    width = model.smoothing_s
    clock = model.initial_pause_s
    legs = []  # (t_begin, t_end, velocity)
    heading_changes = []  # (time, delta yaw)
    heading = None
    initial_heading = 0.0
    pause_before = model.initial_pause_s
    for wp in model.waypoints:
        target = np.array([wp.east_m, wp.north_m, wp.up_m]) + lift
        delta = target - here
        length = float(np.linalg.norm(delta))
        duration = length / wp.speed_mps
        if duration > 0:
            legs.append((clock, clock + duration, delta / duration))
            if np.hypot(delta[0], delta[1]) > 1e-9:
                leg_heading = float(np.arctan2(delta[0], delta[1]))
                if heading is None:
                    initial_heading = leg_heading
                else:
                    change = (leg_heading - heading + np.pi) % (2 * np.pi) - np.pi
                    if change == -np.pi:
                        change = np.pi
                    when = clock - pause_before / 2.0  # mid-pause at the previous waypoint, or its arrival
                    heading_changes.append((when, change))
                heading = leg_heading
        clock += duration
        clock += wp.pause_s
        pause_before = wp.pause_s
        here = target

    pos = np.tile(start, (n, 1))
    vel = np.zeros((n, 3))
    acc = np.zeros((n, 3))
    walking = np.zeros(n)
    walking_rate = np.zeros(n)
    walking_accel = np.zeros(n)
    walked_time = np.zeros(n)
    for begin, end, v in legs:
        i0, s0, d0, dd0 = _smoothed_step(t, begin, width)
        i1, s1, d1, dd1 = _smoothed_step(t, end, width)
        pos += np.outer(i0 - i1, v)
        vel += np.outer(s0 - s1, v)
        acc += np.outer(d0 - d1, v)
        walked_time += i0 - i1
        walking += s0 - s1
        walking_rate += d0 - d1
        walking_accel += dd0 - dd1

    yaw = np.full(n, initial_heading)
    yaw_rate = np.zeros(n)
    for when, change in heading_changes:
        _, s, d, _ = _smoothed_step(t, when, width)
        yaw += change * s
        yaw_rate += change * d

    two_pi_f = 2 * np.pi * model.step_frequency_hz
    phase = two_pi_f * walked_time  # step phase advances only while walking
    phase_rate = two_pi_f * walking
    phase_accel = two_pi_f * walking_rate
    a_roll, a_pitch = np.radians(model.sway_roll_deg), np.radians(model.sway_pitch_deg)
    roll = a_roll * walking * np.sin(phase / 2)
    roll_rate = a_roll * (walking_rate * np.sin(phase / 2) + walking * np.cos(phase / 2) * phase_rate / 2)
    pitch = a_pitch * walking * np.sin(phase)
    pitch_rate = a_pitch * (walking_rate * np.sin(phase) + walking * np.cos(phase) * phase_rate)
    if model.bob_amplitude_m > 0:
        b = model.bob_amplitude_m
        sin, cos = np.sin(phase), np.cos(phase)
        pos[:, 2] += b * walking * sin
        vel[:, 2] += b * (walking_rate * sin + walking * cos * phase_rate)
        acc[:, 2] += b * (
            walking_accel * sin
            + 2 * walking_rate * cos * phase_rate
            + walking * (-sin * phase_rate**2 + cos * phase_accel)
        )
    att = np.stack([roll, pitch, yaw], axis=1)
    rates = np.stack([roll_rate, pitch_rate, yaw_rate], axis=1)
    return Trajectory(t, pos, vel, acc, att, body_rate_from_euler_rates(att, rates))


def llh_to_enu(lat_deg, lon_deg, height_m, origin_llh: tuple[float, float, float]) -> np.ndarray:
    """ENU (n, 3), m, of WGS-84 points relative to origin_llh = (lat_deg, lon_deg, height_m)."""
    from indoorgnss.gnss.frames import ecef_to_enu_matrix, geodetic_to_ecef

    lat0, lon0, h0 = np.radians(origin_llh[0]), np.radians(origin_llh[1]), float(origin_llh[2])
    ecef = geodetic_to_ecef(
        np.radians(np.asarray(lat_deg, float)), np.radians(np.asarray(lon_deg, float)), np.asarray(height_m, float)
    )
    origin = geodetic_to_ecef(lat0, lon0, h0)
    return (np.atleast_2d(ecef) - origin) @ ecef_to_enu_matrix(lat0, lon0).T


def enu_to_llh(enu_m, origin_llh: tuple[float, float, float]):
    """WGS-84 (lat_deg, lon_deg, height_m) arrays of ENU points (n, 3), m, about origin_llh."""
    from indoorgnss.gnss.frames import ecef_to_enu_matrix, ecef_to_geodetic, geodetic_to_ecef

    lat0, lon0 = np.radians(origin_llh[0]), np.radians(origin_llh[1])
    origin = geodetic_to_ecef(lat0, lon0, float(origin_llh[2]))
    ecef = origin + np.atleast_2d(np.asarray(enu_m, float)) @ ecef_to_enu_matrix(lat0, lon0)
    lat, lon, hgt = ecef_to_geodetic(ecef)
    return np.degrees(lat), np.degrees(lon), hgt


def _from_file(model: TrajectoryFileMotion, t: np.ndarray, origin_llh) -> Trajectory:
    import pandas as pd
    from scipy.interpolate import make_interp_spline

    path = Path(model.path)
    if origin_llh is None:
        raise ConfigurationError(
            f"{path}: a trajectory file needs the site origin (origin_llh = lat_deg, lon_deg, height_m)"
        )
    try:
        table = pd.read_csv(path, comment="#")
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as error:
        raise InputFileError(f"{path}: cannot read the trajectory CSV ({error})") from None
    required = ["gps_week", "tow_s", "lat_deg", "lon_deg", "height_m"]
    missing = [c for c in required if c not in table.columns]
    if missing:
        raise InputFileError(
            f"{path}: lacks the trajectory column(s) {', '.join(missing)} (expected {', '.join(required)})"
        )
    try:
        time = table["gps_week"].to_numpy(float) * 604800.0 + table["tow_s"].to_numpy(float)
        lat, lon, hgt = (table[c].to_numpy(float) for c in ("lat_deg", "lon_deg", "height_m"))
    except (ValueError, TypeError):
        raise InputFileError(f"{path}: the trajectory columns must be numbers") from None
    if len(time) < 2 or np.any(~np.isfinite(time)) or np.any(np.diff(time) <= 0):
        raise InputFileError(f"{path}: needs at least 2 rows with strictly increasing gps_week/tow_s")
    rel = time - time[0]
    if t[-1] > rel[-1] + 1e-6:
        raise ConfigurationError(f"{path}: covers {rel[-1]:.3f} s, shorter than the run's {t[-1]:.3f} s")
    enu = llh_to_enu(lat, lon, hgt, origin_llh)
    k = 5 if len(rel) >= 6 else min(3, len(rel) - 1)
    spline = make_interp_spline(rel, enu, k=k)
    pos, vel = spline(t), spline.derivative(1)(t)
    acc = spline.derivative(2)(t) if k >= 2 else np.zeros_like(pos)
    if all(c in table.columns for c in ("roll_deg", "pitch_deg", "yaw_deg")):
        angles = np.radians(table[["roll_deg", "pitch_deg", "yaw_deg"]].to_numpy(float))
        angles = np.unwrap(angles, axis=0)
        ka = min(3, len(rel) - 1)
        att_spline = make_interp_spline(rel, angles, k=ka)
        att, datt = att_spline(t), att_spline.derivative(1)(t)
    else:
        # No attitude in the file: face the horizontal direction of motion, hold it while (nearly) still.
        speed_h = np.hypot(vel[:, 0], vel[:, 1])
        yaw = np.arctan2(vel[:, 0], vel[:, 1])
        moving = speed_h > 0.05
        if np.any(moving):
            index = np.where(moving, np.arange(len(t)), 0)
            np.maximum.accumulate(index, out=index)
            first = int(np.argmax(moving))
            index[:first] = first
            yaw = np.unwrap(yaw[index])
        else:
            yaw = np.zeros(len(t))
        att = np.stack([np.zeros(len(t)), np.zeros(len(t)), yaw], axis=1)
        datt = np.gradient(att, t, axis=0) if len(t) > 1 else np.zeros_like(att)
    return Trajectory(t, pos, vel, acc, att, body_rate_from_euler_rates(att, datt))
