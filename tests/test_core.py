"""The boundary of the Rust extension `indoorgnss._core`: the Python records carry the Rust records' fields
(and defaults where Rust has them), and bad inputs to every binding raise the project's own errors
(`ConfigurationError`, `InputFileError`), never a bare ValueError, a TypeError or a Rust panic."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from indoorgnss import _core
from indoorgnss.errors import ConfigurationError
from indoorgnss.receiver.acquisition import AcquisitionSettings
from indoorgnss.sim.tone_signal import ToneSignalConfig

FS = 2.5e6
IF = 0.25e6
NAN, INF = float("nan"), float("inf")

BINDINGS = {
    "acquire",
    "block_correlate_jobs",
    "block_find_peaks",
    "block_quiet_shifts",
    "block_search",
    "ca_code",
    "config_fields",
    "decode_samples",
    "default_config",
    "doppler_std_eq_3_5_hz",
    "metric_threshold",
    "pll_doppler_bandwidth",
    "quantize",
    "sample_code",
    "synthesize_paths",
    "synthesize_tone",
    "TrackingChannel",
}


def test_the_extension_exports_the_documented_bindings():
    assert {name for name in dir(_core) if not name.startswith("_")} == BINDINGS


def test_every_record_lists_its_fields_and_unknown_records_are_refused():
    for name in ("tracking", "acquisition", "sample_layout", "tone_signal", "front_end"):
        assert _core.config_fields(name)
    with pytest.raises(ConfigurationError, match="no configuration record"):
        _core.config_fields("filter")
    with pytest.raises(ConfigurationError, match="no configuration record"):
        _core.default_config("front_end")


def test_acquisition_settings_match_the_rust_acquisition_config():
    """The Rust AcquisitionConfig's fields are the Python settings' search fields plus the two per-call
    arguments of `acquire` (keep_surface, threads), with the same defaults."""
    rust = _core.default_config("acquisition")
    python = AcquisitionSettings()
    per_call = {"keep_surface": False, "threads": 0}
    for name, default in rust.items():
        assert (per_call[name] if name in per_call else getattr(python, name)) == default, name


def test_test_signal_config_has_the_rust_tone_signal_fields():
    assert [f.name for f in dataclasses.fields(ToneSignalConfig)] == _core.config_fields("tone_signal")


def _spaces(**override):
    spaces = {
        "prn": np.array([1], np.uint8),
        "doppler_center_hz": np.zeros(1),
        "doppler_halfwidth_hz": np.full(1, 1000.0),
        "code_center_chips": np.full(1, np.nan),
        "code_halfwidth_chips": np.zeros(1),
    }
    return {**spaces, **override}


def test_acquire_refuses_bad_inputs():
    samples = np.zeros(25_000, np.complex64)
    for fs in (NAN, INF, -FS, 1e12):
        with pytest.raises(ConfigurationError):
            _core.acquire(samples, fs, IF, _spaces())
    bad_spaces = [
        _spaces(prn=np.array([0], np.uint8)),
        _spaces(doppler_halfwidth_hz=np.full(1, NAN)),
        _spaces(doppler_center_hz=np.full(1, INF)),
        _spaces(code_center_chips=np.full(1, INF)),
        _spaces(doppler_halfwidth_hz=np.full(1, 1e12)),
        _spaces(prn=np.array([1, 2], np.uint8)),
        _spaces(prn=np.array([1.0])),
        {"prn": np.array([1], np.uint8)},
        {**_spaces(), "extra": np.zeros(1)},
    ]
    for spaces in bad_spaces:
        with pytest.raises(ConfigurationError):
            _core.acquire(samples, FS, IF, spaces)
    for config in [
        {"coherent_ms": 0},
        {"noncoherent": 0},
        {"doppler_step_hz": 0.0},
        {"doppler_step_hz": NAN},
        {"false_alarm_probability": 1.0},
        {"threads": -1},
        {"unknown": 1},
    ]:
        with pytest.raises(ConfigurationError):
            _core.acquire(samples, FS, IF, _spaces(), config)
    with pytest.raises(ConfigurationError, match="needs"):
        _core.acquire(samples[:100], FS, IF, _spaces())
    for args in [(0.0, 10, 1.0), (NAN, 10, 1.0), (1e-3, 0, 1.0), (1e-3, 10, 0.0), (1e-3, 10, INF)]:
        with pytest.raises(ConfigurationError):
            _core.metric_threshold(*args)


def test_tracking_bindings_refuse_bad_inputs():
    for args in [(7, NAN, IF, 0.0, 0.0), (7, -FS, IF, 0.0, 0.0), (7, FS, IF, INF, 0.0), (99, FS, IF, 0.0, 0.0)]:
        with pytest.raises(ConfigurationError):
            _core.TrackingChannel(*args)
    for config in [{"pll_bandwidth_hz": NAN}, {"coherent_ms": 0}, {"cn0_window_ms": 0}, {"costas": "yes"}]:
        with pytest.raises(ConfigurationError):
            _core.TrackingChannel(7, FS, IF, 0.0, 0.0, config)
    channel = _core.TrackingChannel(7, FS, IF, 0.0, 0.0)
    channel.process(np.zeros(100, np.complex64), 0)
    with pytest.raises(ConfigurationError, match="contiguous"):
        channel.process(np.zeros(100, np.complex64), 50)
    with pytest.raises(ConfigurationError, match="finite"):
        channel.reacquire(NAN, 0.0, 0)
    for args in [(0, 15.0, 0.02), (3, NAN, 0.02), (3, 15.0, 0.0), (3, 15.0, INF)]:
        with pytest.raises(ConfigurationError):
            _core.pll_doppler_bandwidth(*args)
    with pytest.raises(ConfigurationError):
        _core.doppler_std_eq_3_5_hz(NAN, 0.02, 40.0)


def test_code_and_replica_bindings_refuse_bad_inputs():
    with pytest.raises(ConfigurationError, match="no C/A code"):
        _core.ca_code(0)
    for args in [
        (0, FS, 0.0, 1.023e6, 10),
        (1, NAN, 0.0, 1.023e6, 10),
        (1, FS, INF, 1.023e6, 10),
        (1, FS, 0.0, NAN, 10),
    ]:
        with pytest.raises(ConfigurationError):
            _core.sample_code(*args)
    with pytest.raises(ConfigurationError, match="allocate"):
        _core.sample_code(1, FS, 0.0, 1.023e6, 1 << 40)


def _satellites(**override):
    satellites = {
        "prn": np.array([3], np.uint8),
        "doppler_hz": np.zeros(1),
        "code_phase_chips": np.zeros(1),
        "cn0_dbhz": np.full(1, 45.0),
        "carrier_phase_rad": np.zeros(1),
        "with_data": np.array([True]),
    }
    return {**satellites, **override}


def test_synthesis_bindings_refuse_bad_inputs():
    config = {"fs_hz": FS, "if_hz": IF, "noise_sigma": 1.0, "seed": 1}
    assert _core.synthesize_tone(_satellites(), config, 0, 10).shape == (10,)
    for satellites in [_satellites(prn=np.array([0], np.uint8)), _satellites(cn0_dbhz=np.full(1, NAN)), {}]:
        with pytest.raises(ConfigurationError):
            _core.synthesize_tone(satellites, config, 0, 10)
    for bad in [{"fs_hz": NAN}, {"fs_hz": 0.0}, {"noise_sigma": -1.0}, {"if_hz": INF}, {"gain": 1.0}]:
        with pytest.raises(ConfigurationError):
            _core.synthesize_tone(_satellites(), {**config, **bad}, 0, 10)
    with pytest.raises(ConfigurationError, match="missing"):
        _core.synthesize_tone(_satellites(), {"fs_hz": FS}, 0, 10)
    with pytest.raises(ConfigurationError, match="allocate"):
        _core.synthesize_tone(_satellites(), config, 0, 1 << 40)
    paths = {
        "prn": np.array([3], np.uint8),
        "t0_s": np.zeros(1),
        "dt_s": np.full(1, 1e-3),
        "track_lengths": np.array([2], np.int64),
        "code_chips": np.array([0.0, 1023.0]),
        "carrier_cycles": np.zeros(2),
        "amplitude": np.ones(2, np.float32),
        "bits_lengths": np.zeros(1, np.int64),
        "bits": np.zeros(0, np.int8),
        "bits_first_index": np.zeros(1, np.int64),
        "bit_origin_chips": np.zeros(1),
    }
    front_end = {**config, "stream_id": 0}
    assert _core.synthesize_paths(paths, front_end, 0, 10).shape == (10,)
    for bad_paths in [
        {**paths, "dt_s": np.full(1, NAN)},
        {**paths, "track_lengths": np.array([3], np.int64)},
        {**paths, "code_chips": np.array([0.0, NAN])},
        {**paths, "prn": np.array([0], np.uint8)},
    ]:
        with pytest.raises(ConfigurationError):
            _core.synthesize_paths(bad_paths, front_end, 0, 10)
    for bad in [{"fs_hz": INF}, {"noise_sigma": NAN}, {"stream_id": -1}]:
        with pytest.raises(ConfigurationError):
            _core.synthesize_paths(paths, {**front_end, **bad}, 0, 10)
    samples = np.ones(4, np.complex64)
    assert set(_core.quantize(samples, 1.0, 16)) == {"samples", "clipped_fraction"}
    with pytest.raises(ConfigurationError, match="only 8 and 16"):
        _core.quantize(samples, 1.0, 12)
    with pytest.raises(ConfigurationError, match="finite"):
        _core.quantize(samples, NAN, 16)


def _job(**override):
    job = {
        "prn": 7,
        "start_sample": np.zeros(1, np.uint64),
        "code_phase_chips": np.zeros(1),
        "code_rate_cps": np.full(1, 1.023e6),
        "carrier_cycles": np.zeros(1),
        "carrier_freq_hz": np.full(1, IF),
        "end_sample": 5000,
        "streams": [0],
        "if_hz": IF,
    }
    return {**job, **override}


def test_block_bindings_refuse_bad_inputs():
    stream = np.zeros(5000, np.complex64)
    out = _core.block_correlate_jobs([stream], 0, FS, [_job()], 0.24, 0.02)
    assert set(out[0][0]) == {"epoch_sample", "samples", "values", "noise", "offsets_chips"}
    for job in [
        _job(code_rate_cps=np.full(1, NAN)),
        _job(carrier_freq_hz=np.full(1, INF)),
        _job(streams=[1]),
        _job(prn=0),
        _job(start_sample=np.zeros(2, np.uint64)),
        {"prn": 7},
    ]:
        with pytest.raises(ConfigurationError):
            _core.block_correlate_jobs([stream], 0, FS, [job], 0.24, 0.02)
    for fs, span, step in [(NAN, 0.24, 0.02), (FS, 1.5, 0.02), (FS, 0.24, 0.0), (FS, 0.24, NAN)]:
        with pytest.raises(ConfigurationError):
            _core.block_correlate_jobs([stream], 0, fs, [_job()], span, step)
    with pytest.raises(ConfigurationError):
        _core.block_correlate_jobs([stream.real], 0, FS, [_job()], 0.24, 0.02)
    values = np.zeros((10, 3), np.complex64)
    wipe, times = np.ones(10, np.complex64), np.arange(10) * 1e-3
    blocks = {"first_period": np.zeros(1, np.uint64), "periods": np.full(1, 10, np.uint64)}
    assert _core.block_search(values, wipe, times, blocks, np.zeros(3), 5).shape == (1, 3, 3)
    for bad_blocks in [
        {"first_period": np.zeros(1, np.uint64), "periods": np.full(1, 11, np.uint64)},
        {"first_period": np.full(1, 2**63, np.uint64), "periods": np.full(1, 2**63, np.uint64)},
        {"first_period": np.zeros(1, np.uint64)},
    ]:
        with pytest.raises(ConfigurationError):
            _core.block_search(values, wipe, times, bad_blocks, np.zeros(3), 5)
    with pytest.raises(ConfigurationError):
        _core.block_search(values, wipe, times, blocks, np.zeros(3), 0)
    with pytest.raises(ConfigurationError):
        _core.block_search(values, wipe[:5], times, blocks, np.zeros(3), 5)
    peaks = _core.block_find_peaks(np.ones((2, 3, 3), np.float32))
    assert set(peaks) == {"doppler_index", "code_index", "energy", "doppler_fraction", "code_fraction", "on_edge"}
    with pytest.raises(ConfigurationError):
        _core.block_find_peaks(np.ones((2, 0, 3), np.float32))
    with pytest.raises(ConfigurationError):
        _core.block_quiet_shifts(0)
