"""The simulator's IF engine (synth::paths) through its Python wrapper: round trip against the tone
generator, pieces, acquisition of a path at its Doppler and code delay, power versus C/N0, quantization."""

from __future__ import annotations

import math

import numpy as np
import pytest

from indoorgnss import _core
from indoorgnss.errors import ConfigurationError
from indoorgnss.gnss.constants import CA_CHIPS_PER_BIT
from indoorgnss.receiver.acquisition import AcquisitionSettings, acquire
from indoorgnss.sim.paths import (
    PathTrack,
    amplitude_for_cn0,
    code_delay_chips,
    constant_doppler_track,
    quantize,
    synthesize,
)

FS_HZ = 5e6
IF_HZ = 0.42e6


def test_constant_doppler_path_equals_the_tone_generator():
    doppler, delay, phase_cycles, cn0 = -1725.0, 611.25, 0.15, 47.0
    amplitude = float(amplitude_for_cn0(cn0, FS_HZ))
    path = constant_doppler_track(7, doppler, delay, amplitude, 0.02, carrier_phase_cycles=phase_cycles)
    ours = synthesize([path], FS_HZ, IF_HZ, 0.0, 1, count=90_000)
    tone = _core.synthesize_tone(
        {
            "prn": np.array([7], np.uint8),
            "doppler_hz": np.array([doppler]),
            "code_phase_chips": np.array([delay]),
            "cn0_dbhz": np.array([cn0]),
            "carrier_phase_rad": np.array([2 * np.pi * phase_cycles]),
            "with_data": np.array([False]),
        },
        {"fs_hz": FS_HZ, "if_hz": IF_HZ, "noise_sigma": 0.0, "seed": 1},
        0,
        90_000,
    )
    assert ours.dtype == np.complex64 and ours.shape == (90_000,)
    assert np.max(np.abs(ours - tone)) < 1e-5 * amplitude


def test_pieces_equal_the_whole_and_streams_differ():
    rng = np.random.default_rng(3)
    t = np.arange(60) * 1e-3
    carrier = 900.0 * t + 20.0 * t**2
    path = PathTrack(
        prn=11,
        code_chips=1.023e6 * t + carrier / 1540.0 + 5000.0,
        carrier_cycles=carrier,
        amplitude=np.full(60, 0.08, np.float32),
        bits=np.where(rng.random(6) < 0.5, 1, -1),
        bits_first_index=int(5000.0 // CA_CHIPS_PER_BIT),
        t0_s=0.0005,
    )
    whole = synthesize([path], FS_HZ, IF_HZ, 1.0, 5, 2, 0, 250_000)
    pieces = np.concatenate(
        [synthesize([path], FS_HZ, IF_HZ, 1.0, 5, 2, a, b - a) for a, b in [(0, 3), (3, 77_777), (77_777, 250_000)]]
    )
    assert np.array_equal(whole, pieces)
    other = synthesize([path], FS_HZ, IF_HZ, 1.0, 5, 3, 0, 250_000)
    noise_a, noise_b = (
        whole - synthesize([path], FS_HZ, IF_HZ, 0.0, 5, 2, 0, 250_000),
        other - synthesize([path], FS_HZ, IF_HZ, 0.0, 5, 3, 0, 250_000),
    )
    # Independent streams: |correlation| of 250 000 samples has a standard deviation of 0.002.
    assert (
        abs(np.vdot(noise_a, noise_b)) / np.sqrt(np.vdot(noise_a, noise_a).real * np.vdot(noise_b, noise_b).real) < 0.01
    )


def test_bad_tracks_are_configuration_errors():
    with pytest.raises(ConfigurationError, match="at least 2 epochs"):
        PathTrack(prn=1, code_chips=[0.0], carrier_cycles=[0.0], amplitude=[1.0])
    with pytest.raises(ConfigurationError, match="PRN 40"):
        PathTrack(prn=40, code_chips=[0.0, 1.0], carrier_cycles=[0.0, 0.0], amplitude=[1.0, 1.0])
    path = constant_doppler_track(3, 0.0, 0.0, 1.0, 0.03)
    path.bits = np.array([1], np.int8)
    with pytest.raises(ConfigurationError, match="data bit 1"):
        synthesize([path], FS_HZ, IF_HZ, 0.0, 1, count=150_000)


@pytest.mark.parametrize("first_sample", [0, 123_457])
def test_acquisition_finds_the_path_at_its_doppler_and_code_delay(first_sample):
    """Code delay convention: an epoch begins where code_chips is a multiple of 1023, so the delay after
    the first sample is (−code_chips(first sample)) mod 1023."""
    doppler = 2250.0
    settings = AcquisitionSettings(coherent_ms=1, noncoherent=10, doppler_halfwidth_hz=5000.0)
    path = constant_doppler_track(13, doppler, 0.0, float(amplitude_for_cn0(45.0, FS_HZ)), 0.05)
    path.code_chips = path.code_chips + 100.375  # code_chips(0) = 100.375: delay 922.625 at sample 0
    t_first = first_sample / FS_HZ
    c_first = float(np.interp(t_first, path.t0_s + np.arange(path.code_chips.size) * path.dt_s, path.code_chips))
    expected_delay = code_delay_chips(c_first)
    samples = synthesize([path], FS_HZ, IF_HZ, 1.0, 17, 0, first_sample, int(settings.duration_s * FS_HZ) + 10)
    results = {r.prn: r for r in acquire(samples, FS_HZ, IF_HZ, [13, 14], settings, threads=1)}
    assert results[13].detected and not results[14].detected
    assert abs(results[13].doppler_hz - doppler) < settings.step_hz / 2
    error = (results[13].code_phase_chips - expected_delay + 511.5) % 1023 - 511.5
    assert abs(error) < 0.25, (results[13].code_phase_chips, expected_delay)


def test_noise_free_power_equals_amplitude_squared_for_45_dbhz():
    sigma = 2.0
    amplitude = float(amplitude_for_cn0(45.0, FS_HZ, sigma))
    assert amplitude**2 == pytest.approx(10**4.5 * sigma**2 / FS_HZ)
    path = constant_doppler_track(21, 3100.0, 12.0, amplitude, 0.02)
    clean = synthesize([path], FS_HZ, IF_HZ, 0.0, 1, count=100_000)
    assert np.mean(np.abs(clean.astype(np.complex128)) ** 2) == pytest.approx(amplitude**2, rel=1e-5)


def test_quantization_gain_rounding_and_clipping():
    noise = synthesize([], FS_HZ, IF_HZ, 1.0, 9, count=200_000)
    iq16, clipped16 = quantize(noise, 16, input_rms=1.0)
    assert iq16.dtype == np.int16 and iq16.size == 400_000 and clipped16 == 0.0
    rms = np.sqrt(np.mean(iq16.astype(np.float64) ** 2) * 2)  # complex RMS = sqrt(mean I² + mean Q²)
    assert rms == pytest.approx(1000.0, rel=0.01)
    np.testing.assert_array_equal(iq16[:2], np.round(np.array([noise[0].real, noise[0].imag]) * 1000.0))
    iq8, clipped8 = quantize(noise, 8)  # target 8 LSB from the samples' own RMS
    assert iq8.dtype == np.int8 and clipped8 == 0.0
    # Per-component σ = 8/√2 LSB: |x| > 127.5 LSB is 22σ, never; a gain 20 times larger clips
    # (rounding puts the edges at +127.5 and −128.5; the tolerance covers the asymmetry).
    _, clipped = quantize(noise, 8, gain=160.0)
    expected = 1 - math.erf(127.5 / 160.0)  # P(|x| > 127.5) per component, x ~ N(0, (160/√2)²)
    assert clipped == pytest.approx(expected, rel=0.05)
    values, fraction = quantize(np.array([0.5 - 0.5j, 1e6 + 2.4j], np.complex64), 16, gain=1.0)
    np.testing.assert_array_equal(values, [1, -1, 32767, 2])
    assert fraction == 0.25
    with pytest.raises(ConfigurationError):
        quantize(noise, 12)
