"""The Rust acquisition (receiver.acquisition) against the plain numpy reference (tests/oracles/acquisition_reference.py).

Both run the same search on the same synthesized signals: several satellites, strong and weak ones near
the detection threshold, PRNs that are absent; 1 ms × 10 and 5 ms × 4; cold and assisted windows, one
whose code window wraps around the code epoch; a sampling rate that is not a whole number of samples
per code period; a Doppler step that does not divide 1 kHz. They must give the same surfaces, peak
cells, refined Doppler and code delay, metric, threshold and detection decisions.

Tolerances. The core computes the surface in float32 (unit roundoff 6e-8), the reference in float64.
The float32 error of a cell comes from the carrier wipe-off, the fold of up to 10 blocks and the
5000-point FFT/IFFT pair (about log2 n ≈ 13 butterfly stages), so it is of order 1e-6 of the peak
(3e-7 is typical); we allow 1e-4 of the peak. The metric and noise-floor statistics are ratios of such
values (rtol 1e-5). The refined offsets are ratios of differences of neighbouring cells: their error is
the surface error over the peak's curvature, which we allow down to 1e-3 of the peak (1e-3 of a Doppler
bin, 1e-3 sample of delay). The threshold is the Gamma quantile by bisection in Rust and by scipy in
the reference (rtol 1e-6).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from indoorgnss import _core
from indoorgnss.gnss.constants import CA_CHIP_RATE_CPS, GPS_L1_HZ
from indoorgnss.receiver.acquisition import AcquisitionSettings, AssistWindow, acquire
from indoorgnss.sim.tone_signal import ToneSatellite, ToneSignalConfig, synthesize_tone_signal
from oracles import acquisition_reference as reference

SURFACE_RTOL = 1e-4  # of the peak
RATIO_RTOL = 1e-5
OFFSET_TOL = 1e-3  # of a Doppler bin; samples of delay
THRESHOLD_RTOL = 1e-6


def _case_1ms_x10():
    config = ToneSignalConfig(seed=2)
    satellites = [
        ToneSatellite(3, 2345.0, 100.3, 45.0, 1.0),
        ToneSatellite(7, -4100.0, 800.7, 37.0, 2.0),  # just above the threshold
        ToneSatellite(12, 700.0, 400.1, 35.0, 3.0),  # just below
        ToneSatellite(19, -1300.0, 3.2, 34.0, 4.0),
        ToneSatellite(25, 3800.0, 1020.5, 33.0, 5.0),
    ]
    samples = synthesize_tone_signal(satellites, config, 0.010)
    settings = AcquisitionSettings(coherent_ms=1, noncoherent=10, doppler_halfwidth_hz=5000.0)
    return samples, config, settings, dict(prns=[3, 7, 12, 19, 25, 30])


def _case_5ms_x4():
    config = ToneSignalConfig(seed=3)
    satellites = [
        ToneSatellite(3, 9300.0, 100.3, 42.0, 1.0),  # large Doppler: the code-Doppler realignment acts
        ToneSatellite(7, -1250.0, 800.7, 33.0, 2.0),
        ToneSatellite(12, 700.0, 1022.6, 30.0, 3.0),  # near the threshold, at the end of the code epoch
    ]
    samples = synthesize_tone_signal(satellites, config, 0.020)
    settings = AcquisitionSettings(coherent_ms=5, noncoherent=4, doppler_halfwidth_hz=2000.0)
    windows = [
        AssistWindow(3, 9300.0, 500.0),
        AssistWindow(7, 0.0, 2000.0),
        AssistWindow(12, 0.0, 2000.0),
        AssistWindow(20, 0.0, 2000.0),
    ]
    return samples, config, settings, dict(prns=[], windows=windows)


def _case_assisted():
    config = ToneSignalConfig(seed=4)
    satellites = [
        ToneSatellite(5, 1500.0, 1021.8, 36.0, 0.5),
        ToneSatellite(9, -2600.0, 512.25, 34.0, 1.5),
        ToneSatellite(14, 400.0, 200.0, 45.0, 2.5),
    ]
    samples = synthesize_tone_signal(satellites, config, 0.010)
    settings = AcquisitionSettings(coherent_ms=1, noncoherent=10)
    windows = [
        AssistWindow(5, 1400.0, 1000.0, code_phase_chips=1.0, code_halfwidth_chips=4.0),  # wraps past 0
        AssistWindow(9, -2500.0, 1000.0, code_phase_chips=511.0, code_halfwidth_chips=3.0),
        AssistWindow(14, 500.0, 1500.0, code_phase_chips=700.0, code_halfwidth_chips=5.0),  # wrong delay
        AssistWindow(22, 0.0, 1000.0, code_phase_chips=300.0, code_halfwidth_chips=10.0),  # absent
    ]
    return samples, config, settings, dict(prns=[], windows=windows)


def _case_inexact_rate():
    # 4092.1 samples per code period: no FFT-bin shifts in the core, block starts rounded.
    config = ToneSignalConfig(fs_hz=4.0921e6, if_hz=1.25e6, seed=5)
    satellites = [ToneSatellite(11, -3333.0, 321.4, 44.0, 0.3), ToneSatellite(17, 1111.0, 77.7, 38.0, 0.9)]
    samples = synthesize_tone_signal(satellites, config, 0.011)
    settings = AcquisitionSettings(coherent_ms=2, noncoherent=5, doppler_halfwidth_hz=4000.0)
    return samples, config, settings, dict(prns=[11, 17, 29])


def _case_odd_step():
    # A 300-Hz step (bins at many residuals of the 1-kHz FFT bin), 3 ms x 3, a negative IF, 6.5 MHz.
    config = ToneSignalConfig(fs_hz=6.5e6, if_hz=-0.3e6, seed=6)
    satellites = [ToneSatellite(2, 1234.0, 600.6, 43.0, 1.1), ToneSatellite(31, -777.0, 5.5, 36.0, 2.2)]
    samples = synthesize_tone_signal(satellites, config, 0.009)
    settings = AcquisitionSettings(coherent_ms=3, noncoherent=3, doppler_halfwidth_hz=1500.0, doppler_step_hz=300.0)
    return samples, config, settings, dict(prns=[2, 31, 8])


CASES = {
    "1ms_x10_cold": _case_1ms_x10,
    "5ms_x4": _case_5ms_x4,
    "assisted": _case_assisted,
    "inexact_rate": _case_inexact_rate,
    "odd_step": _case_odd_step,
}


@functools.cache
def _run(name: str):
    """Both searches of one case (computed once per session)."""
    samples, config, settings, search = CASES[name]()
    windows = search.get("windows")
    args = (samples, config.fs_hz, config.if_hz, search["prns"], settings)
    rust = acquire(*args, windows=windows, keep_surface=True)
    numpy = reference.acquire(*args, windows=windows, keep_surface=True)
    return name, config, settings, windows, rust, numpy


@pytest.fixture(params=list(CASES))
def pair(request):
    return _run(request.param)


def _peak_cell(result, fs_hz, window):
    surface = result.surface
    mask = reference._delays_in_window(window, surface.shape[1], fs_hz / CA_CHIP_RATE_CPS)
    return np.unravel_index(np.argmax(np.where(mask, surface, -np.inf)), surface.shape)


def test_reference_codes_equal_core_codes():
    for prn in range(1, 38):
        np.testing.assert_array_equal(reference.ca_code(prn), _core.ca_code(prn), err_msg=f"PRN {prn}")


def test_same_surfaces(pair):
    _, _, _, _, rust, numpy = pair
    assert [r.prn for r in rust] == [r.prn for r in numpy]
    for r, p in zip(rust, numpy):
        np.testing.assert_allclose(r.doppler_bins_hz, p.doppler_bins_hz, rtol=0, atol=1e-9)
        assert r.surface.shape == p.surface.shape
        error = np.max(np.abs(r.surface.astype(np.float64) - p.surface)) / p.surface.max()
        assert error < SURFACE_RTOL, f"PRN {r.prn}: surfaces differ by {error:.2e} of the peak"


def test_same_peaks_and_estimates(pair):
    name, config, settings, windows, rust, numpy = pair
    step = settings.step_hz
    windows = windows or [AssistWindow(r.prn, 0.0, settings.doppler_halfwidth_hz) for r in numpy]
    for r, p, window in zip(rust, numpy, windows):
        assert _peak_cell(r, config.fs_hz, window) == _peak_cell(p, config.fs_hz, window), f"{name} PRN {r.prn}"
        assert r.cells == p.cells
        assert abs(r.doppler_hz - p.doppler_hz) < OFFSET_TOL * step, f"{name} PRN {r.prn}"
        assert abs(r.code_phase_samples - p.code_phase_samples) < OFFSET_TOL, f"{name} PRN {r.prn}"
        assert r.code_phase_chips == pytest.approx(p.code_phase_chips, abs=OFFSET_TOL)
        assert r.metric == pytest.approx(p.metric, rel=RATIO_RTOL)
        assert r.effective_noncoherent == pytest.approx(p.effective_noncoherent, rel=RATIO_RTOL)
        assert r.threshold == pytest.approx(p.threshold, rel=THRESHOLD_RTOL)
        if np.isfinite(p.cn0_dbhz):
            assert r.cn0_dbhz == pytest.approx(p.cn0_dbhz, abs=1e-3)
        else:
            assert not np.isfinite(r.cn0_dbhz)


def test_same_detections(pair):
    name, _, _, _, rust, numpy = pair
    for r, p in zip(rust, numpy):
        margin = abs(p.metric / p.threshold - 1.0)
        assert margin > 10 * RATIO_RTOL, f"{name} PRN {r.prn} sits on the threshold: pick another seed"
        assert r.detected == p.detected, f"{name} PRN {r.prn}: metric {r.metric} vs {p.metric}, threshold {r.threshold}"


def test_cases_cover_what_they_claim():
    """The cases hold detections and misses near the threshold, and a realignment by code Doppler."""
    _, config, _, _, _, numpy = _run("1ms_x10_cold")
    results = {r.prn: r for r in numpy}
    assert results[3].detected and results[7].detected and not results[12].detected and not results[30].detected
    assert 1.0 < results[7].metric / results[7].threshold < 1.5
    assert 0.7 < results[12].metric / results[12].threshold < 1.0
    # 5 ms x 4 at 9.3 kHz: the last window is realigned by one sample.
    _, config, settings, _, _, _ = _run("5ms_x4")
    t_mid = reference.block_starts(config.fs_hz, 20)[::5] / config.fs_hz + 2.5e-3
    drift = reference._round(9300.0 / GPS_L1_HZ * config.fs_hz * t_mid)
    assert drift.max() == 1 and settings.step_hz == 100.0


def test_a_zero_width_code_window_holds_the_nearest_delay():
    """123.4 chips is 603.2 samples at 5 MHz: a zero half-width still searches the nearest delay (603),
    in the core and in the reference alike, and finds a 50 dB-Hz signal there."""
    sat = ToneSatellite(4, 1000.0, 123.4, 50.0)
    samples = synthesize_tone_signal([sat], ToneSignalConfig(), 0.011)
    window = AssistWindow(4, 1000.0, 500.0, code_phase_chips=123.4, code_halfwidth_chips=0.0)
    for implementation in (acquire, reference.acquire):
        result = implementation(samples, 5e6, 0.42e6, settings=AcquisitionSettings(), windows=[window])[0]
        assert result.cells == 3
        assert result.detected
        assert abs(result.code_phase_chips - 123.4) < 0.2
