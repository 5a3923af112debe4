"""Acquisition against synthetic signals with known Doppler, code delay and C/N0."""

from __future__ import annotations

import numpy as np
import pytest

from indoorgnss.errors import ConfigurationError
from indoorgnss.receiver.acquisition import AcquisitionSettings, AssistWindow, acquire
from indoorgnss.sim.tone_signal import ToneSatellite, ToneSignalConfig, random_satellites, synthesize_tone_signal

FS_HZ = 5e6
IF_HZ = 0.42e6


def chip_error(measured: float, truth: float) -> float:
    return (measured - truth + 511.5) % 1023.0 - 511.5


@pytest.mark.parametrize("coherent_ms, noncoherent", [(1, 10), (10, 2)])
def test_every_satellite_found_at_45_dbhz(coherent_ms, noncoherent):
    """At 45 dB-Hz every satellite is detected with Doppler error under half a bin and code error under
    one sample, and no absent PRN is detected (Pfa 1e-3 per PRN: 24 absent PRNs false-alarm together
    with probability below 2.4 %; the seed is fixed)."""
    satellites = random_satellites(8, 45.0, seed=11, doppler_halfwidth_hz=9000.0)
    settings = AcquisitionSettings(coherent_ms=coherent_ms, noncoherent=noncoherent)
    config = ToneSignalConfig(fs_hz=FS_HZ, if_hz=IF_HZ, seed=5)
    samples = synthesize_tone_signal(satellites, config, settings.duration_s + 1e-3)
    results = {r.prn: r for r in acquire(samples, FS_HZ, IF_HZ, range(1, 33), settings)}
    for sat in satellites:
        r = results[sat.prn]
        assert r.detected, r
        assert abs(r.doppler_hz - sat.doppler_hz) < settings.step_hz / 2, (r.doppler_hz, sat.doppler_hz)
        assert abs(chip_error(r.code_phase_chips, sat.code_phase_chips)) * FS_HZ / 1.023e6 < 1.0
    truth = {s.prn for s in satellites}
    assert not [p for p, r in results.items() if r.detected and p not in truth]


def test_refinement_beats_the_grid():
    """Between grid points the refined estimates are closer to truth than the cell spacing allows:
    over 12 satellites at 48 dB-Hz the RMS code error is under 0.1 chip (a sample is 0.2 chip) and the
    RMS Doppler error under 60 Hz (a bin is 500 Hz; a uniform grid error would be 144 Hz RMS)."""
    satellites = random_satellites(12, 48.0, seed=3)
    config = ToneSignalConfig(fs_hz=FS_HZ, if_hz=IF_HZ, seed=8)
    samples = synthesize_tone_signal(satellites, config, 0.011)
    results = {r.prn: r for r in acquire(samples, FS_HZ, IF_HZ, [s.prn for s in satellites])}
    code = np.array([chip_error(results[s.prn].code_phase_chips, s.code_phase_chips) for s in satellites])
    doppler = np.array([results[s.prn].doppler_hz - s.doppler_hz for s in satellites])
    assert np.sqrt(np.mean(code**2)) < 0.1, code
    assert np.sqrt(np.mean(doppler**2)) < 60.0, doppler


def test_cn0_estimate_tracks_the_applied_cn0():
    """For one satellite in noise the acquisition C/N0 estimate is within 1 dB of the applied C/N0
    from 35 to 50 dB-Hz, averaged over 6 signals (single-estimate spread about 0.6 dB at 40 dB-Hz,
    1 ms x 10; the signal's own correlation sidelobes raise the floor by 0.4 dB at 50 dB-Hz)."""
    for cn0 in (35.0, 40.0, 45.0, 50.0):
        estimates = []
        for sat in random_satellites(6, cn0, seed=int(cn0)):
            samples = synthesize_tone_signal([sat], ToneSignalConfig(seed=sat.prn), 0.011)
            estimates.append(acquire(samples, FS_HZ, IF_HZ, [sat.prn])[0].cn0_dbhz)
        assert abs(np.mean(estimates) - cn0) < 1.0, (cn0, np.round(estimates, 1))


def test_strong_signals_raise_each_others_floor():
    """Multiple-access interference: with five other satellites at 50 dB-Hz in the band, a satellite's
    acquisition C/N0 reads lower than alone (documented bias; tracking measures C/N0 properly)."""
    satellites = random_satellites(6, 50.0, seed=50)
    together = synthesize_tone_signal(satellites, ToneSignalConfig(seed=1), 0.011)
    alone = synthesize_tone_signal(satellites[:1], ToneSignalConfig(seed=1), 0.011)
    prn = satellites[0].prn
    assert acquire(together, FS_HZ, IF_HZ, [prn])[0].cn0_dbhz < acquire(alone, FS_HZ, IF_HZ, [prn])[0].cn0_dbhz - 0.5


def test_assisted_window_finds_a_weak_signal_that_a_cold_search_misses():
    """At 30 dB-Hz a 10 ms x 10 cold search over ±10 kHz has more cells to beat; an assisted search of
    ±100 Hz and ±2 chips around the truth has a lower threshold and detects the signal."""
    sat = ToneSatellite(prn=17, doppler_hz=2345.0, code_phase_chips=612.4, cn0_dbhz=30.0, with_data=False)
    settings = AcquisitionSettings(coherent_ms=10, noncoherent=10)
    samples = synthesize_tone_signal([sat], ToneSignalConfig(seed=2), settings.duration_s + 1e-3)
    window = AssistWindow(
        17, doppler_hz=2300.0, doppler_halfwidth_hz=100.0, code_phase_chips=611.0, code_halfwidth_chips=2.0
    )
    assisted = acquire(samples, FS_HZ, IF_HZ, settings=settings, windows=[window])[0]
    cold = acquire(samples, FS_HZ, IF_HZ, [17], settings)[0]
    assert assisted.cells < cold.cells / 1000
    assert assisted.threshold < cold.threshold
    assert assisted.detected
    assert abs(assisted.doppler_hz - 2345.0) < 25.0
    assert abs(chip_error(assisted.code_phase_chips, 612.4)) < 0.2


def test_surface_is_kept_on_request():
    sat = ToneSatellite(prn=4, doppler_hz=-1000.0, code_phase_chips=10.0, cn0_dbhz=45.0)
    samples = synthesize_tone_signal([sat], ToneSignalConfig(), 0.011)
    r = acquire(samples, FS_HZ, IF_HZ, [4], keep_surface=True)[0]
    assert r.surface.shape == (41, 5000)
    bin_index, lag = np.unravel_index(np.argmax(r.surface), r.surface.shape)
    assert r.doppler_bins_hz[bin_index] == -1000.0
    assert abs(lag - 10.0 * FS_HZ / 1.023e6) <= 1


def test_user_errors_are_specific():
    samples = np.zeros(1000, dtype=np.complex64)
    with pytest.raises(ConfigurationError, match="needs 10 ms"):
        acquire(samples, FS_HZ, IF_HZ, [1])
    with pytest.raises(ConfigurationError, match="1 to 10 ms"):
        AcquisitionSettings(coherent_ms=20)
    with pytest.raises(ConfigurationError, match="PRN 40"):
        acquire(np.zeros(60_000, dtype=np.complex64), FS_HZ, IF_HZ, [40])
    with pytest.raises(ConfigurationError, match="false-alarm"):
        AcquisitionSettings(false_alarm_probability=0.0)


def test_cross_correlation_of_a_strong_satellite_is_rejected():
    """A 52 dB-Hz satellite searched for 10 ms x 2 raises false peaks for other PRNs at whole-kHz Doppler
    offsets; the check rejects those peaks and names the strong PRN, and keeps a true weak satellite."""
    strong = ToneSatellite(prn=23, doppler_hz=205.0, code_phase_chips=678.1, cn0_dbhz=52.0, with_data=False)
    weak = ToneSatellite(prn=9, doppler_hz=-3456.0, code_phase_chips=100.0, cn0_dbhz=38.0, with_data=False)
    settings = AcquisitionSettings(coherent_ms=10, noncoherent=2)
    samples = synthesize_tone_signal([strong, weak], ToneSignalConfig(seed=4), settings.duration_s + 1e-3)
    results = {r.prn: r for r in acquire(samples, FS_HZ, IF_HZ, range(1, 33), settings)}
    rejected = [r for r in results.values() if r.cross_correlation_of is not None]
    assert rejected, "expected at least one cross-correlation peak at 52 dB-Hz and 10 ms"
    assert all(r.cross_correlation_of == 23 and not r.detected for r in rejected)
    assert results[23].detected and results[9].detected
    assert not [p for p, r in results.items() if r.detected and p not in (9, 23)]
    unchecked = AcquisitionSettings(coherent_ms=10, noncoherent=2, cross_correlation_gap_db=None)
    raw = {r.prn: r for r in acquire(samples, FS_HZ, IF_HZ, [r.prn for r in rejected], unchecked)}
    assert all(raw[r.prn].detected for r in rejected)
