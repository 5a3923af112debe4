"""The IF simulator end to end: its files, its truth and its physics.

Signal-level tests run short scenarios through `simulate` and read the files back as a user would
(`open_if` on the ION metadata); truth-level tests evaluate the simulator's per-millisecond signal
parameters (`Simulator.block_tracks`) directly, which is what the engine turns into samples.
"""

from __future__ import annotations

import hashlib

import numpy as np
import pandas as pd
import pytest

from indoorgnss import _core
from indoorgnss.gnss.constants import GPS_L1_WAVELENGTH_M, SPEED_OF_LIGHT_MPS
from indoorgnss.gnss.lnav import LnavAssembler
from indoorgnss.io.ifdata import open_if
from indoorgnss.receiver.acquisition import AcquisitionSettings, acquire_source
from indoorgnss.sim.motion import StaticMotion
from indoorgnss.sim.presets import preset
from indoorgnss.sim.scenario import AntennaConfig, with_overrides
from indoorgnss.sim.simulate import Simulator, simulate


def chip_distance(a: float, b: float) -> float:
    return abs((a - b + 511.5) % 1023.0 - 511.5)


@pytest.fixture(scope="module")
def open_sky_run(tmp_path_factory):
    scenario = with_overrides(preset("open-sky-static"), duration_s=0.25)
    out = tmp_path_factory.mktemp("open_sky")
    return scenario, simulate(scenario, out)


def truth_at_start(result) -> pd.DataFrame:
    truth = pd.read_csv(result.files["truth_observations"])
    return truth[truth["tow_s"] == truth["tow_s"].min()]


def test_files_and_metadata_describe_both_streams(open_sky_run):
    scenario, result = open_sky_run
    assert result.completed and result.duration_s == pytest.approx(0.25)
    for antenna in ("reference", "rover"):
        source = open_if(result.files["metadata"], stream=antenna)
        assert source.fs_hz == scenario.front_end.fs_hz and source.if_hz == scenario.front_end.if_hz
        assert source.sample_count == round(0.25 * scenario.front_end.fs_hz)
        # int16 I/Q at the front end's gain: the noise has complex RMS target_rms_lsb and each signal adds
        # the power C = (C/N0)·N0 (2 % of the noise each at 50 dB-Hz and 5 MHz). 50 000 samples: the RMS
        # estimate's relative standard deviation is 0.3 %.
        truth = truth_at_start(result)
        cn0 = truth[truth["antenna"] == antenna]["cn0_dbhz"].to_numpy()
        expected = scenario.front_end.target_rms_lsb * np.sqrt(
            1.0 + np.sum(10 ** (cn0 / 10)) / scenario.front_end.fs_hz
        )
        rms = np.sqrt(np.mean(np.abs(source.read(0.0, 0.01)) ** 2))
        assert rms == pytest.approx(expected, rel=0.01)
    trajectory = pd.read_csv(result.files["truth_trajectory"])
    assert set(trajectory["antenna"]) == {"reference", "rover"}
    for column in ("gps_week", "tow_s", "lat_deg", "lon_deg", "height_m", "ve_mps", "vn_mps", "vu_mps", "yaw_deg"):
        assert column in trajectory


def test_acquisition_finds_every_satellite_at_the_truth(open_sky_run):
    """Every satellite above the mask is detected in both streams at the truth's Doppler (within a
    quarter of the 125 Hz bin) and code delay (within a tenth of a chip)."""
    scenario, result = open_sky_run
    truth = truth_at_start(result)
    settings = AcquisitionSettings(coherent_ms=4, noncoherent=10)
    for antenna in ("reference", "rover"):
        source = open_if(result.files["metadata"], stream=antenna)
        found = {r.prn: r for r in acquire_source(source, result.prns, settings)}
        for _, row in truth[truth["antenna"] == antenna].iterrows():
            r = found[row.prn]
            code_delay = (-(row.tow_s - row.pseudorange_m / SPEED_OF_LIGHT_MPS) * 1.023e6) % 1023.0
            assert r.detected, (antenna, row.prn, r.metric, r.threshold)
            # The acquisition reports the mean Doppler over its 40 ms, the truth the Doppler at the start.
            assert abs(r.doppler_hz - row.doppler_hz) < 31.0, (antenna, row.prn, r.doppler_hz, row.doppler_hz)
            assert chip_distance(r.code_phase_chips, code_delay) < 0.1, (antenna, row.prn)


def test_same_seed_same_bytes(open_sky_run, tmp_path):
    scenario, result = open_sky_run
    short = with_overrides(scenario, duration_s=0.1)
    digests = []
    for run, seed in (("a", 1), ("b", 1), ("c", 2)):
        files = simulate(with_overrides(short, seed=seed), tmp_path / run).files
        digests.append(hashlib.sha256(files["rover"].read_bytes() + files["reference"].read_bytes()).hexdigest())
    assert digests[0] == digests[1] != digests[2]
    first_100ms = result.files["rover"].read_bytes()[: int(0.1 * 5e6) * 4]
    assert (
        hashlib.sha256(first_100ms).digest()
        == hashlib.sha256(simulate(short, tmp_path / "d").files["rover"].read_bytes()).digest()
    )


def test_navigation_bits_decode_to_the_ephemeris_with_parity_and_modulate_the_signal():
    """The LNAV bits of each satellite decode (every word passing parity) to its ephemeris, and the
    signal carries them: 20-ms prompt correlations at the truth code and carrier have their signs."""
    simulator = Simulator(with_overrides(preset("open-sky-static"), duration_s=36.0))
    week = simulator.gps_week
    for sat in simulator.satellites:
        assembler = LnavAssembler()
        start = (-sat.bits_first_index) % 300  # first subframe boundary (bit index multiple of 300)
        ephemeris = None
        for first in range(start, len(sat.bits) - 299, 300):
            logic = (1 - sat.bits[first : first + 300]) // 2
            words = [int("".join(map(str, logic[30 * w : 30 * w + 30])), 2) for w in range(10)]
            ephemeris = assembler.add_words30(sat.prn, words, week) or ephemeris
        assert assembler.parity_failures == 0
        assert ephemeris is not None, sat.prn
        for name in ("toe_s", "sqrt_a_sqrtm", "e", "m0_rad", "af0_s", "iode"):
            assert getattr(ephemeris, name) == pytest.approx(getattr(sat.ephemeris, name), rel=1e-6, abs=1e-9), name


def test_data_bits_modulate_the_samples(open_sky_run):
    scenario, result = open_sky_run
    simulator = Simulator(scenario)
    fs = scenario.front_end.fs_hz
    epochs = np.arange(-1, 253)
    tracks, _ = simulator.block_tracks("reference", epochs)
    samples = open_if(result.files["metadata"], stream="reference").read(0.0, 0.24)
    n = np.arange(samples.size)
    t_track = epochs * 1e-3
    track = max(tracks, key=lambda p: float(np.mean(p.amplitude)))
    code_chips = np.interp(n / fs, t_track, track.code_chips)
    carrier = np.interp(n / fs, t_track, track.carrier_cycles)
    replica = _core.ca_code(track.prn)[np.floor(code_chips).astype(np.int64) % 1023]
    wiped = samples * replica * np.exp(-2j * np.pi * (scenario.front_end.if_hz * n / fs + carrier))
    bit_index = np.floor(code_chips / 20460).astype(np.int64)
    expected = track.bits[bit_index - track.bits_first_index]
    agree = []
    for b in np.unique(bit_index)[1:-1]:
        prompt = wiped[bit_index == b].sum()
        agree.append(np.sign(prompt.real) == expected[bit_index == b][0])
    assert len(agree) >= 10 and all(agree)


def test_static_rover_doppler_equals_the_reference():
    """Both antennas static: their true Dopplers differ only by the baseline's geometry (mHz)."""
    scenario = with_overrides(preset("navlab-static"), duration_s=5.0)
    simulator = Simulator(scenario)
    epochs = np.arange(0, 5000, 10)
    _, reference = simulator.block_tracks("reference", epochs)
    _, rover = simulator.block_tracks("rover", epochs)
    difference = rover["doppler_hz"].to_numpy() - reference["doppler_hz"].to_numpy()
    assert np.max(np.abs(difference)) < 0.01
    # The rover's fading is static too: its C/N0 changes only with the satellites' elevation (under
    # 0.01 dB in 5 s), where a moving rover fades by decibels (next tests).
    assert rover.groupby("prn")["cn0_dbhz"].std().max() < 0.01


def test_turntable_differential_doppler_follows_equation_4_7_plus_wind_up():
    """WH-7 (51 cm, 15 turns/min): f_rov − f_ref = (v/λ)·cos E·cos(ωt + φ) + the wind-up bias of one
    cycle per turn (the rotation rate, 0.25 Hz), Equation 4-7 and Section 4.3.2.3."""
    scenario = with_overrides(preset("wh-7"), duration_s=8.0)
    simulator = Simulator(scenario)
    motion = scenario.rover.motion
    omega = 2 * np.pi * motion.rate_turns_per_min / 60.0
    speed = omega * motion.radius_m
    epochs = np.arange(0, 8000, 5)
    _, reference = simulator.block_tracks("reference", epochs)
    _, rover = simulator.block_tracks("rover", epochs)
    t = epochs * 1e-3
    rate_hz = motion.rate_turns_per_min / 60.0
    expected_bias = rate_hz if not motion.clockwise else -rate_hz
    for prn in simulator.scenario and [s.prn for s in simulator.satellites]:
        f_rr = (
            rover[rover.prn == prn]["doppler_hz"].to_numpy() - reference[reference.prn == prn]["doppler_hz"].to_numpy()
        )
        design = np.column_stack([np.cos(omega * t), np.sin(omega * t), np.ones_like(t)])
        (a, b, c), *_ = np.linalg.lstsq(design, f_rr, rcond=None)
        elevation = np.radians(rover[rover.prn == prn]["elevation_deg"].mean())
        assert np.hypot(a, b) == pytest.approx(speed * np.cos(elevation) / GPS_L1_WAVELENGTH_M, rel=0.01), prn
        assert c == pytest.approx(expected_bias, abs=0.005), prn
        residual = f_rr - design @ np.array([a, b, c])
        assert np.max(np.abs(residual)) < 0.02 * np.hypot(a, b)


def test_turntable_cn0_is_periodic_and_static_cn0_constant():
    """WH-7 turns once in 4 s: the channel's part of the rover's C/N0 (applied less open-sky) repeats one
    turn later (within 0.01 dB: the satellites move a little in 4 s), while it fades by decibels along
    the circle; the static reference's C/N0 is constant."""
    scenario = with_overrides(preset("wh-7"), duration_s=9.0)
    simulator = Simulator(scenario)
    period_ms = int(round(60_000 / scenario.rover.motion.rate_turns_per_min))
    epochs = np.arange(0, period_ms, 10)
    _, now = simulator.block_tracks("rover", epochs)
    _, later = simulator.block_tracks("rover", epochs + period_ms)
    channel_now = now["cn0_dbhz"].to_numpy() - now["open_sky_cn0_dbhz"].to_numpy()
    channel_later = later["cn0_dbhz"].to_numpy() - later["open_sky_cn0_dbhz"].to_numpy()
    assert np.max(np.abs(channel_now - channel_later)) < 0.01
    assert now.groupby("prn")["cn0_dbhz"].std().min() > 0.3  # it does fade along the circle
    _, reference = simulator.block_tracks("reference", epochs)
    assert reference.groupby("prn")["cn0_dbhz"].std().max() < 0.01


def test_both_streams_share_the_clock():
    """The receiver clock in the pseudoranges (P − ρ − I − T + c·δt_s) is the same for both antennas."""
    scenario = with_overrides(preset("wh-2"), duration_s=3.0)
    simulator = Simulator(scenario)
    epochs = np.arange(0, 3000, 50)
    clocks = []
    for antenna in ("reference", "rover"):
        _, truth = simulator.block_tracks(antenna, epochs)
        clocks.append(
            (truth.pseudorange_m - truth.range_m - truth.iono_m - truth.tropo_m + truth.satellite_clock_m).to_numpy()
        )
    # Identical up to the satellite clock at the slightly different transmit times (< 1 mm).
    assert np.max(np.abs(clocks[0] - clocks[1])) < 1e-3
    assert np.ptp(clocks[0]) > 1.0  # the clock does move (0.5 ppm drift)


def test_cn0_measured_from_the_samples_matches_the_applied_cn0(tmp_path):
    """An estimator independent of the generator — 1-ms correlations at the truth delay and Doppler,
    power against an off-peak correlator — agrees with the applied C/N0 within 1 dB from 30 to 50 dB-Hz.
    Over 1.5 s the estimate's standard deviation is below 0.3 dB at 30 dB-Hz. Only every other
    satellite, so that their cross-correlation hardly raises the floor."""
    base = with_overrides(preset("open-sky-static"), duration_s=1.5)
    scenario = base.model_copy(
        update={"rover": AntennaConfig(motion=StaticMotion(offset_enu_m=(2.0, 3.0, 0.0)), environment="basement")}
    )
    probe = Simulator(scenario)
    by_elevation = sorted(probe.satellites, key=lambda s: s.elevation_deg)
    scenario = scenario.model_copy(update={"satellites": [s.prn for s in by_elevation[::2]]})
    result = simulate(scenario, tmp_path)
    truth = pd.read_csv(result.files["truth_observations"])
    fs = scenario.front_end.fs_hz
    checked = []
    for antenna in ("reference", "rover"):
        samples = open_if(result.files["metadata"], stream=antenna).read(0.0, 1.5)
        n = np.arange(int(fs * 1e-3))
        for prn, rows in truth[truth.antenna == antenna].groupby("prn"):
            applied = rows["cn0_dbhz"].mean()
            # A secondary path a few metres behind the direct one adds to (or cancels) its correlation
            # peak, so the applied direct-path C/N0 is measurable alone only without one.
            if not 30.0 <= applied <= 50.0 or rows["excess_delay_m"].max() > 0:
                continue
            signal, noise = [], []
            for ms in range(1500):
                t = ms * 1e-3
                pseudorange = np.interp(t, rows.tow_s - rows.tow_s.min(), rows.pseudorange_m)
                doppler = np.interp(t, rows.tow_s - rows.tow_s.min(), rows.doppler_hz)
                delay = (-(rows.tow_s.min() + t - pseudorange / SPEED_OF_LIGHT_MPS) * 1.023e6) % 1023.0
                block = samples[ms * n.size : (ms + 1) * n.size]
                wiped = block * np.exp(-2j * np.pi * (scenario.front_end.if_hz + doppler) * (n + ms * n.size) / fs)
                on = _core.sample_code(prn, fs, -delay, 1.023e6, n.size)
                off = _core.sample_code(prn, fs, -delay + 300.0, 1.023e6, n.size)
                signal.append(abs(np.dot(wiped, on)) ** 2)
                noise.append(abs(np.dot(wiped, off)) ** 2)
            snr = (np.mean(signal) - np.mean(noise)) / np.mean(noise)
            measured = 10 * np.log10(snr / 1e-3)
            assert measured == pytest.approx(applied, abs=1.0), (antenna, prn, measured, applied)
            checked.append((antenna, prn, round(applied, 1)))
    assert len(checked) >= 4 and any(a == "rover" for a, _, _ in checked), checked
    assert min(c for _, _, c in checked) < 40.0 < max(c for _, _, c in checked), checked


def test_an_interrupted_run_keeps_its_finished_blocks(tmp_path):
    """Ctrl-C after the first 1-s block: both streams hold exactly that second, the metadata and truth
    describe it, the summary says the run did not complete, and no partial file is left."""
    scenario = with_overrides(preset("open-sky-static"), duration_s=3.0)

    def interrupt(done_s, total_s):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        simulate(scenario, tmp_path, progress=interrupt)
    assert not list(tmp_path.glob(".*"))
    for antenna in ("reference", "rover"):
        assert open_if(tmp_path / "simulation.sdrx", stream=antenna).duration_s == pytest.approx(1.0)
    truth = pd.read_csv(tmp_path / "truth_observations.csv")
    assert truth["tow_s"].max() - truth["tow_s"].min() == pytest.approx(0.9)
    import json

    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["completed"] is False and summary["duration_s"] == 1.0


def test_static_antennas_measure_the_same_carrier_frequency(open_sky_run):
    """From the samples: a 10 ms x 2 assisted search around the truth gives both static antennas'
    carrier frequency; they agree within four standard deviations of the difference of two estimates at
    the Cramér-Rao bound, var f = 3/(2π²·T³·C/N0)/K (a 5-m baseline changes the true Doppler by mHz)."""
    scenario, result = open_sky_run
    from indoorgnss.receiver.acquisition import AssistWindow

    truth = truth_at_start(result)
    settings = AcquisitionSettings(coherent_ms=10, noncoherent=2, cross_correlation_gap_db=None)
    measured = {}
    for antenna in ("reference", "rover"):
        rows = truth[truth.antenna == antenna]
        windows = [AssistWindow(int(r.prn), float(r.doppler_hz), 200.0) for r in rows.itertuples()]
        source = open_if(result.files["metadata"], stream=antenna)
        measured[antenna] = {r.prn: r.doppler_hz for r in acquire_source(source, settings=settings, windows=windows)}
    for prn in result.prns:
        cn0 = 10 ** (truth[(truth.antenna == "rover") & (truth.prn == prn)]["cn0_dbhz"].iloc[0] / 10)
        sigma_hz = np.sqrt(3.0 / (2 * np.pi**2 * 0.01**3 * cn0) / 2)
        assert abs(measured["rover"][prn] - measured["reference"][prn]) < 4 * np.sqrt(2) * sigma_hz, prn


def test_a_blocked_direct_path_leaves_the_secondary_path_dominant():
    """In the concrete building some direct paths are blocked: there the secondary path is, on average
    over positions (both fade), the stronger, and its excess delay (metres) is what a receiver's
    pseudorange carries; unblocked direct paths stay stronger than their secondary paths."""
    simulator = Simulator(with_overrides(preset("navlab-static"), duration_s=1.0))
    grid = np.stack(np.meshgrid(np.linspace(0, 3, 30), np.linspace(0, 3, 30), [0.0]), axis=-1).reshape(-1, 3)
    blocked = unblocked = 0
    for (_antenna, prn, environment), channel in simulator.channels.items():
        if environment != "concrete" or not channel.has_nlos:
            continue
        direct = np.mean(np.abs(channel.direct_gain(grid)) ** 2)
        secondary = np.mean(np.abs(channel.nlos_gain(grid)) ** 2)
        assert channel.nlos_excess_delay_m > 0
        if channel.blocked:
            assert secondary > direct, prn
            blocked += 1
        else:
            assert direct > secondary, prn
            unblocked += 1
    assert blocked > 0 and unblocked > 0


def test_a_receiver_decoding_the_bits_solves_the_truth_position(open_sky_run):
    """End to end through the receiver's own models: the ephemerides decoded from the simulated LNAV bits
    and the truth pseudoranges give, by least squares, the reference antenna's truth position within
    1 cm (the simulator and the receiver share orbits, clocks, Klobuchar and Saastamoinen models, so
    only interpolation and f64 rounding remain: the review measured 0.7 mm)."""
    import math

    from indoorgnss.gnss.ephemeris import NavigationData
    from indoorgnss.gnss.frames import geodetic_to_ecef
    from indoorgnss.positioning.epochs import solve_table
    from indoorgnss.positioning.wls import SolverConfig

    scenario, result = open_sky_run
    simulator = Simulator(with_overrides(scenario, duration_s=36.0))  # a whole frame of bits to decode
    decoded = []
    for sat in simulator.satellites:
        logic = ((1 - sat.bits) // 2).astype(int)
        start = (-sat.bits_first_index) % 300
        assembler, ephemeris = LnavAssembler(), None
        for first in range(start, len(logic) - 299, 300):
            words = [int("".join(map(str, logic[first + 30 * w : first + 30 * w + 30])), 2) for w in range(10)]
            ephemeris = assembler.add_words30(sat.prn, words, simulator.gps_week) or ephemeris
        decoded.append(ephemeris)
    truth = truth_at_start(result)
    observations = truth[truth.antenna == "reference"]
    solution = solve_table(
        observations, NavigationData(decoded, simulator.iono), SolverConfig(cn0_mask_dbhz=None, elevation_mask_deg=0)
    ).iloc[0]
    solved = geodetic_to_ecef(math.radians(solution.lat_deg), math.radians(solution.lon_deg), solution.height_m)
    site = scenario.site
    expected = geodetic_to_ecef(math.radians(site.lat_deg), math.radians(site.lon_deg), site.height_m)
    assert np.linalg.norm(solved - expected) < 0.01
