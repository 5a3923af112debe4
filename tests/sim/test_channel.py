"""Channel: the open-sky C/N0 fit to thesis Tables 5.5/5.9, environment statistics, Rician moments of the
scatterer field, static/moving/turntable behaviour of the fading, NLOS paths, wind-up, determinism."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import least_squares

from indoorgnss.gnss.constants import GPS_L1_WAVELENGTH_M
from indoorgnss.sim.channel import (
    ENVIRONMENTS,
    Environment,
    OpenSkyCn0Model,
    doppler_spread_hz,
    make_channel,
    open_sky_cn0_dbhz,
    wind_up_cycles,
)
from indoorgnss.sim.motion import StaticMotion, TurntableMotion, simulate_motion

# Reference-antenna columns: (elevation deg, C/N0 dB-Hz)
TABLE_5_5 = [(51, 50.2), (16, 41.5), (46, 48.6), (42, 47.8), (39, 47.7), (59, 52.3), (47, 49.5), (29, 45.9), (16, 41.0)]
TABLE_5_9 = [(16, 41.9), (56, 50.3), (16, 39.5), (14, 39.2), (36, 47.1), (27, 44.7), (83, 52.7), (42, 48.6)]


# ---------------------------------------------------------------- open sky


def test_open_sky_default_is_the_least_squares_fit_to_tables_5_5_and_5_9():
    data = np.array(TABLE_5_5 + TABLE_5_9, dtype=float)
    el, cn0 = np.radians(data[:, 0]), data[:, 1]

    def residual(p):
        return p[0] - p[1] * (1 - np.sin(el)) ** p[2] - cn0

    fit = least_squares(residual, [50.0, 10.0, 1.0])
    default = OpenSkyCn0Model()
    assert fit.x[0] == pytest.approx(default.zenith_cn0_dbhz, abs=0.05)
    assert fit.x[1] == pytest.approx(default.horizon_drop_db, abs=0.1)
    assert fit.x[2] == pytest.approx(default.drop_exponent, abs=0.02)
    rms_default = np.sqrt(np.mean((open_sky_cn0_dbhz(data[:, 0]) - cn0) ** 2))
    rms_fit = np.sqrt(np.mean(fit.fun**2))
    assert rms_default < 1.5
    assert rms_default == pytest.approx(rms_fit, abs=0.01)
    # each table on its own is also matched (no bias per test day beyond 1 dB)
    for table in (TABLE_5_5, TABLE_5_9):
        t = np.array(table, dtype=float)
        assert abs(np.mean(open_sky_cn0_dbhz(t[:, 0]) - t[:, 1])) < 1.0


def test_open_sky_shape():
    el = np.linspace(0, 90, 91)
    cn0 = open_sky_cn0_dbhz(el)
    assert np.all(np.diff(cn0) > 0)
    assert cn0[-1] == pytest.approx(OpenSkyCn0Model().zenith_cn0_dbhz)
    assert open_sky_cn0_dbhz(-5.0) == open_sky_cn0_dbhz(0.0)
    assert isinstance(open_sky_cn0_dbhz(30.0), float)


# ---------------------------------------------------------------- environments


@pytest.mark.parametrize(
    "name, mean_db", [("outdoor", 0.0), ("residential", 7.0), ("basement", 16.0), ("concrete", 25.0)]
)
def test_insertion_loss_mean_and_spread(name, mean_db):
    env = ENVIRONMENTS[name]
    assert env.insertion_loss_db == pytest.approx(mean_db)
    n = 2000
    losses = np.array(
        [make_channel(name, 1 + i % 32, 120.0, 40.0, seed=i // 32, antenna_id=1).insertion_loss_db for i in range(n)]
    )
    spread = env.insertion_loss_spread_db
    if spread == 0:
        assert np.all(losses == mean_db)
        return
    # sample mean within 4 sigma/sqrt(n); sample std within 4 sigma/sqrt(2n) (clipping at 0 dB is > 5 sigma away)
    assert abs(losses.mean() - mean_db) < 4 * spread / np.sqrt(n)
    assert abs(losses.std(ddof=1) - spread) < 4 * spread / np.sqrt(2 * n)


def test_deeper_inside_is_worse():
    order = ["outdoor", "residential", "basement", "concrete"]
    envs = [ENVIRONMENTS[k] for k in order]
    assert [e.insertion_loss_db for e in envs] == sorted(e.insertion_loss_db for e in envs)
    assert [e.blocked_probability for e in envs] == sorted(e.blocked_probability for e in envs)
    assert [e.rician_k_db for e in envs] == sorted((e.rician_k_db for e in envs), reverse=True)
    assert envs[0].nlos_probability == 0 and envs[0].blocked_probability == 0


# ---------------------------------------------------------------- Rician statistics of the scatterer field


def rician_k_from_moments(power):
    """Method of moments: gamma = Var(P)/E(P)^2 = (2K+1)/(K+1)^2, K = sqrt(1-gamma)/(1-sqrt(1-gamma))."""
    gamma = power.var() / power.mean() ** 2
    root = np.sqrt(1 - gamma)
    return root / (1 - root)


@pytest.mark.parametrize("name", ["residential", "basement", "concrete"])
def test_rician_moments_over_positions(name):
    env = ENVIRONMENTS[name].model_copy(update={"blocked_probability": 0.0})
    rng = np.random.default_rng(7)
    powers = []
    for seed in range(20):
        channel = make_channel(env, 12, rng.uniform(0, 360), rng.uniform(15, 80), seed=seed)
        positions = rng.uniform(-20, 20, (5000, 3))  # many wavelengths: the path phases are uniform
        powers.append(np.abs(channel.direct_gain(positions)) ** 2)
    power = np.concatenate(powers)
    k = 10 ** (env.rician_k_db / 10)
    gamma = (2 * k + 1) / (k + 1) ** 2
    # E|g|^2 = 1: standard error sqrt(gamma / M)
    assert abs(power.mean() - 1.0) < 4 * np.sqrt(gamma / power.size)
    # K within 0.5 dB (sampling error of gamma ~ 1/sqrt(M) plus the finite-scatterer term sum a^4/(K+1)^2)
    assert 10 * np.log10(rician_k_from_moments(power)) == pytest.approx(env.rician_k_db, abs=0.5)


def test_scatterer_field_geometry():
    channel = make_channel("residential", 5, 200.0, 35.0, seed=3)
    np.testing.assert_allclose(np.sum(channel.scatterer_amplitudes**2), 1.0)
    np.testing.assert_allclose(np.linalg.norm(channel.scatterer_directions_enu, axis=1), 1.0)
    # mostly near the horizon or the satellite: 70 % of the waves from N(0, 15 deg) elevations, 30 % near the satellite
    near_horizon, near_satellite = [], []
    for seed in range(50):
        c = make_channel("residential", 5, 200.0, 35.0, seed=seed)
        el = np.degrees(np.arcsin(c.scatterer_directions_enu[:, 2]))
        near_horizon.append(np.mean(np.abs(el) < 30))
        near_satellite.append(np.mean(c.scatterer_directions_enu @ c.satellite_direction_enu > np.cos(np.radians(45))))
    assert np.mean(near_horizon) > 0.65
    assert np.mean(near_satellite) > 0.3
    sat = channel.satellite_direction_enu
    np.testing.assert_allclose(
        sat,
        [
            np.cos(np.radians(35)) * np.sin(np.radians(200)),
            np.cos(np.radians(35)) * np.cos(np.radians(200)),
            np.sin(np.radians(35)),
        ],
    )


# ---------------------------------------------------------------- static, moving, turntable


def test_static_antenna_sees_constant_gain():
    channel = make_channel("basement", 21, 80.0, 36.0, seed=1)
    tr = simulate_motion(StaticMotion(offset_enu_m=(4.0, 2.0, -2.5)), 10.0)
    gain = channel.direct_gain(tr.position_enu_m)
    assert np.ptp(gain.real) == 0 and np.ptp(gain.imag) == 0


def line_gain(channel, speed_mps, duration_s=20.0, rate_hz=1000.0, direction=(0.6, 0.8, 0.0)):
    t = np.arange(0, duration_s, 1 / rate_hz)
    positions = np.outer(speed_mps * t, direction) + np.array([3.0, -1.0, 0.0])
    return t, channel.direct_gain(positions)


def test_fading_rate_scales_with_speed():
    slow, fast = 0.25, 1.0
    crossings = {slow: 0, fast: 0}
    widths = {slow: [], fast: []}
    for seed in range(10):
        channel = make_channel("concrete", 3, 150.0, 50.0, seed=seed)
        for speed in (slow, fast):
            t, g = line_gain(channel, speed)
            amplitude = np.abs(g)
            level = np.median(amplitude)
            crossings[speed] += np.count_nonzero(np.diff(np.sign(amplitude - level)) > 0)
            # spectrum of the fading around its mean: all of it inside |f| <= 2 v / lambda
            spectrum = np.abs(np.fft.fft((g - g.mean()) * np.hanning(len(g)))) ** 2
            freq = np.fft.fftfreq(len(g), t[1] - t[0])
            limit = 2 * speed / GPS_L1_WAVELENGTH_M + 0.5  # + a few bins of the 0.05 Hz resolution window
            assert spectrum[np.abs(freq) > limit].sum() < 1e-3 * spectrum.sum()
            widths[speed].append(np.sqrt(np.sum(freq**2 * spectrum) / np.sum(spectrum)))
    # level-crossing rate (along the same path) and RMS Doppler width scale with speed (4x here)
    assert crossings[fast] / crossings[slow] == pytest.approx(fast / slow, rel=0.15)
    assert np.mean(widths[fast]) / np.mean(widths[slow]) == pytest.approx(fast / slow, rel=0.05)
    assert doppler_spread_hz(1.0) == pytest.approx(1 / GPS_L1_WAVELENGTH_M)


def test_turntable_gain_is_periodic():
    channel = make_channel("residential", 29, 300.0, 47.0, seed=2)
    model = TurntableMotion(radius_m=0.36, rate_turns_per_min=4.0, center_enu_m=(10.0, 3.0, -0.5))
    tr = simulate_motion(model, 45.0)  # period 15 s
    gain = channel.direct_gain(tr.position_enu_m)
    period = int(15.0 * 100)
    np.testing.assert_allclose(gain[period : 2 * period], gain[:period], atol=1e-9)
    np.testing.assert_allclose(gain[2 * period : 3 * period], gain[:period], atol=1e-9)
    assert np.ptp(np.abs(gain)) > 0.1  # it does fade along the circle


# ---------------------------------------------------------------- blocked direct paths and NLOS


def test_blocked_and_nlos_statistics():
    env = ENVIRONMENTS["concrete"]
    channels = [make_channel(env, 1 + i % 32, 45.0, 30.0, seed=i // 32) for i in range(1500)]
    blocked = np.array([c.blocked for c in channels])
    has_nlos = np.array([c.has_nlos for c in channels])
    n = len(channels)
    p = env.blocked_probability
    assert abs(blocked.mean() - p) < 4 * np.sqrt(p * (1 - p) / n)
    assert has_nlos[blocked].all()
    q = env.nlos_probability
    assert abs(has_nlos[~blocked].mean() - q) < 4 * np.sqrt(q * (1 - q) / (~blocked).sum())
    delays = np.array([c.nlos_excess_delay_m for c in channels if c.has_nlos])
    lo, hi = env.nlos_excess_delay_m
    assert delays.min() >= lo and delays.max() <= hi and delays.mean() == pytest.approx((lo + hi) / 2, abs=3.0)
    blocked_channel = next(c for c in channels if c.blocked)
    rng = np.random.default_rng(0)
    positions = rng.uniform(-20, 20, (20000, 3))
    direct_power = np.mean(np.abs(blocked_channel.direct_gain(positions)) ** 2)
    assert 10 * np.log10(direct_power) == pytest.approx(-env.blocked_extra_loss_db, abs=0.3)
    nlos_power = np.mean(np.abs(blocked_channel.nlos_gain(positions)) ** 2)
    assert 10 * np.log10(nlos_power) == pytest.approx(env.nlos_relative_power_db, abs=0.5)
    # with the direct path blocked the secondary path dominates: the pseudorange follows its excess delay
    assert nlos_power > 10 * direct_power
    clear = next(c for c in channels if not c.has_nlos)
    assert clear.nlos_gain(positions[:3]) is None


def test_outdoor_has_no_loss_no_nlos_and_little_fading():
    for prn in range(1, 33):
        c = make_channel("outdoor", prn, 10.0 * prn, 20.0 + prn, seed=5, antenna_id=0)
        assert c.insertion_loss_db == 0 and not c.blocked and not c.has_nlos
        gain_db = 20 * np.log10(np.abs(c.direct_gain(np.random.default_rng(prn).uniform(-5, 5, (500, 3)))))
        assert np.abs(gain_db).max() < 1.5  # K = 25 dB


# ---------------------------------------------------------------- wind-up


@pytest.mark.parametrize("clockwise", [False, True])
def test_wind_up_one_turn_is_one_cycle(clockwise):
    turns_per_min = 15.0
    tr = simulate_motion(TurntableMotion(radius_m=0.51, rate_turns_per_min=turns_per_min, clockwise=clockwise), 8.0)
    cycles = wind_up_cycles(tr.attitude_rad[:, 2])
    # 15 turns/min: one turn in 4 s; clockwise (yaw increasing) retards the phase: -1 cycle per turn
    one_turn = int(4.0 * 100)
    expected = -1.0 if clockwise else 1.0
    assert cycles[one_turn] - cycles[0] == pytest.approx(expected, abs=1e-9)
    # Doppler bias = rotation rate in turns/s (Section 4.3.2.3), sign as documented
    doppler_bias = np.gradient(cycles, tr.t_s)
    np.testing.assert_allclose(doppler_bias, expected * turns_per_min / 60.0, rtol=1e-9)
    # works on wrapped yaw too
    wrapped = np.angle(np.exp(1j * tr.attitude_rad[:, 2]))
    np.testing.assert_allclose(wind_up_cycles(wrapped) - wind_up_cycles(wrapped)[0], cycles - cycles[0], atol=1e-9)


# ---------------------------------------------------------------- determinism


def test_channel_is_deterministic_for_its_arguments():
    positions = np.random.default_rng(1).uniform(-3, 3, (100, 3))
    a = make_channel("basement", 7, 100.0, 30.0, seed=11, antenna_id=1)
    b = make_channel("basement", 7, 100.0, 30.0, seed=11, antenna_id=1)
    np.testing.assert_array_equal(a.direct_gain(positions), b.direct_gain(positions))
    assert a.insertion_loss_db == b.insertion_loss_db and a.nlos_excess_delay_m == b.nlos_excess_delay_m
    for other in (
        make_channel("basement", 7, 100.0, 30.0, seed=12, antenna_id=1),
        make_channel("basement", 8, 100.0, 30.0, seed=11, antenna_id=1),
        make_channel("basement", 7, 100.0, 30.0, seed=11, antenna_id=0),
    ):
        assert not np.allclose(other.direct_gain(positions), a.direct_gain(positions))
    custom = Environment(
        name="basement",
        insertion_loss_db=16.0,
        insertion_loss_spread_db=1.5,
        rician_k_db=3.0,
        scatterer_count=32,
        blocked_probability=0.15,
        nlos_probability=0.5,
        nlos_excess_delay_m=(3.0, 25.0),
        nlos_relative_power_db=-4.0,
    )
    assert custom == ENVIRONMENTS["basement"]
    np.testing.assert_array_equal(
        make_channel(custom, 7, 100.0, 30.0, seed=11).direct_gain(positions), a.direct_gain(positions)
    )
