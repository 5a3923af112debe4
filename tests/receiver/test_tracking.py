"""The tracking channel on simulated signals with truth: pull-in from acquisition-level errors,
lock, code and carrier accuracy, bit synchronization, Doppler jitter against thesis Equation 3-5, C/N0
accuracy, Doppler dynamics, loss of lock and reacquisition.

Sampling at 2.5 MHz (2.44 samples per chip, not commensurate with the chip rate: at exactly 2 samples
per chip the sampled correlation is flat near its peak and the DLL has a dead zone of ±0.25 chip).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from indoorgnss import _core
from indoorgnss.errors import ConfigurationError
from indoorgnss.gnss.constants import CA_CHIPS_PER_BIT
from indoorgnss.io.sources import SampleSource
from indoorgnss.receiver.acquisition import AcquisitionSettings, acquire
from indoorgnss.receiver.tracking import STATE_LOST, STATE_PLL, TrackingConfig, new_channel, records_to_frame, track
from indoorgnss.sim.paths import PathTrack, amplitude_for_cn0, synthesize
from indoorgnss.sim.tone_signal import ToneSatellite, ToneSignalConfig, synthesize_tone_signal

FS = 2.5e6
IF = 0.25e6
PRN = 7
L1 = 1575.42e6


def _run(samples, doppler, delay, config=TrackingConfig(), block=250_000):
    channel = new_channel(PRN, FS, IF, doppler, delay, config)
    columns = [channel.process(samples[a : a + block], a) for a in range(0, samples.size, block)]
    return records_to_frame(PRN, columns, FS), channel


def _path(doppler_hz, code_delay_chips, cn0_dbhz, duration_s, *, rate_hz_per_s=0.0, seed=1, carrier_phase=0.1):
    """A PathTrack with data bits: Doppler f(t) = doppler + rate·t, amplitude from `cn0_dbhz` (a scalar or
    a function of time), code_chips(0) = −code_delay_chips."""
    t = np.arange(int(np.ceil(duration_s / 1e-3)) + 2) * 1e-3
    doppler = doppler_hz + rate_hz_per_s * t
    carrier = carrier_phase + doppler_hz * t + 0.5 * rate_hz_per_s * t**2
    code = -code_delay_chips + 1.023e6 * t + 1.023e6 / L1 * (carrier - carrier_phase)
    cn0 = cn0_dbhz(t) if callable(cn0_dbhz) else np.full(t.size, cn0_dbhz)
    amplitude = np.where(np.isfinite(cn0), amplitude_for_cn0(np.nan_to_num(cn0, nan=0.0), FS), 0.0)
    rng = np.random.default_rng(seed)
    bits = rng.choice(np.array([-1, 1], dtype=np.int8), size=int(duration_s / 0.02) + 10)
    first = int(np.floor(code[0] / CA_CHIPS_PER_BIT))
    track_ = PathTrack(PRN, code, carrier, amplitude.astype(np.float32), bits=bits, bits_first_index=first)
    samples = synthesize([track_], FS, IF, 1.0, seed, count=int(duration_s * FS))
    truth = {
        "code_chips": lambda s: np.interp(s / FS, t, code),
        "carrier_cycles": lambda s: np.interp(s / FS, t, carrier),
        "doppler_hz": lambda s: np.interp(s / FS, t, doppler),
    }
    return samples, truth


def _code_error(frame, truth):
    """Replica minus true code phase at each epoch sample, chips (wrapped to ±511.5)."""
    true = np.mod(truth["code_chips"](frame["epoch_sample"].to_numpy(float)) + 511.5, 1023) - 511.5
    return frame["code_phase_chips"].to_numpy() - true


def _carrier_error(frame, truth):
    """Replica minus true carrier phase at each epoch sample, cycles, modulo half a cycle (Costas)."""
    diff = frame["carrier_cycles"].to_numpy() - truth["carrier_cycles"](frame["epoch_sample"].to_numpy(float))
    return np.mod(diff + 0.25, 0.5) - 0.25


def test_config_defaults_are_table_5_1_and_match_rust():
    c = TrackingConfig()
    assert (c.fll_order, c.fll_bandwidth_hz, c.pll_order, c.pll_bandwidth_hz, c.coherent_ms) == (2, 8.0, 3, 15.0, 20)
    assert c.to_core() == _core.default_config("tracking")
    with pytest.raises(ConfigurationError, match="pll_order must be 1 to 3"):
        new_channel(PRN, FS, IF, 0.0, 0.0, TrackingConfig(pll_order=4))


def test_python_record_has_the_rust_fields_and_defaults():
    """The Python TrackingConfig and the Rust one: the same names in the same order and the same
    defaults, both ways; the binding refuses a key that is not a field."""
    fields = [f.name for f in dataclasses.fields(TrackingConfig)]
    assert fields == _core.config_fields("tracking")
    rust = _core.default_config("tracking")
    python = TrackingConfig().to_core()
    assert list(rust) == list(python)
    for name in fields:
        assert python[name] == rust[name] and type(python[name]) is type(rust[name]), name
    with pytest.raises(ConfigurationError, match="unknown tracking config field 'pll_gain'"):
        _core.TrackingChannel(PRN, FS, IF, 0.0, 0.0, {**python, "pll_gain": 1.0})
    with pytest.raises(ConfigurationError, match="tracking config pll_order"):
        _core.TrackingChannel(PRN, FS, IF, 0.0, 0.0, {"pll_order": "three"})
    with pytest.raises(ConfigurationError, match="dll_discriminator"):
        _core.TrackingChannel(PRN, FS, IF, 0.0, 0.0, {"dll_discriminator": "magic"})


@pytest.mark.parametrize("cn0", [35.0, 42.0, 50.0])
@pytest.mark.parametrize("doppler_error, code_error", [(250.0, 0.5), (-250.0, -0.5)])
def test_pull_in_lock_accuracy_and_bit_sync(cn0, doppler_error, code_error):
    doppler, delay = 1234.0, 300.25 + 7 * 1023  # first code epoch 7 ms before a bit edge
    sat = ToneSatellite(PRN, doppler, delay, cn0, carrier_phase_rad=0.3)
    samples = synthesize_tone_signal([sat], ToneSignalConfig(fs_hz=FS, if_hz=IF, seed=int(cn0)), 4.0)
    frame, channel = _run(samples, doppler + doppler_error, np.mod(delay, 1023) + code_error)
    truth = {
        "code_chips": lambda s: s * 1.023e6 * (1 + doppler / L1) / FS - delay,
        "carrier_cycles": lambda s: doppler * s / FS + 0.3 / (2 * np.pi),
    }
    assert channel.state == STATE_PLL
    late = frame[frame["time_s"] > frame["time_s"].iloc[-1] - 0.5]
    assert (late["state"] == STATE_PLL).all() and (late["integration_ms"] == 20).all()
    assert late["pli"].min() > 0.8
    code_err = _code_error(late, truth)
    assert np.abs(code_err).mean() < 0.05, code_err
    carrier_err = _carrier_error(late, truth)
    assert np.sqrt(np.mean(carrier_err**2)) < 0.06, carrier_err  # cycles (Costas: modulo half a cycle)
    # Bit synchronization: every 20-ms integration ends on a true bit edge (chip count a multiple of 20460).
    chips = truth["code_chips"](late["epoch_sample"].to_numpy(float)) - late["code_phase_chips"].to_numpy()
    offset = np.mod(chips + CA_CHIPS_PER_BIT / 2, CA_CHIPS_PER_BIT) - CA_CHIPS_PER_BIT / 2
    assert np.abs(offset).max() < 0.1
    assert late["bit_sync"].all()
    assert abs(late["doppler_hz"].mean() - doppler) < 1.0


def _step_run(target_cn0, duration_s=7.0, step_s=2.5, seed=3):
    """Lock at 45 dB-Hz, then the C/N0 steps to `target_cn0` at `step_s` (a fade with the loop in lock)."""
    samples, truth = _path(-2100.0, 512.3, lambda t: np.where(t < step_s, 45.0, target_cn0), duration_s, seed=seed)
    frame, _ = _run(samples, -2100.0 + 40.0, 512.3 + 0.1)
    steady = frame[(frame["time_s"] > step_s + 1.2) & (frame["integration_ms"] == 20)]
    return frame, steady, truth


@pytest.mark.parametrize("cn0", [30.0, 40.0, 50.0])
def test_doppler_jitter_against_equation_3_5_and_cn0_estimate(cn0):
    frame, steady, truth = _step_run(cn0)
    assert (steady["state"] == STATE_PLL).all()
    assert len(steady) > 150
    error = steady["doppler_hz"].to_numpy() - truth["doppler_hz"](steady["epoch_sample"].to_numpy(float))
    bd = _core.pll_doppler_bandwidth(3, 15.0, 0.02)
    predicted = _core.doppler_std_eq_3_5_hz(bd, 0.02, cn0)
    ratio = np.std(error) / predicted
    print(
        f"C/N0 {cn0}: Doppler std {np.std(error):.3f} Hz, Eq 3-5 {predicted:.3f} Hz (B_d {bd:.1f} Hz), ratio {ratio:.3f}; "
        f"C/N0 estimate {steady['cn0_dbhz'].mean():.2f} dB-Hz"
    )
    assert 0.8 < ratio < 1.2
    assert abs(steady["cn0_dbhz"].mean() - cn0) < 1.0


def test_doppler_ramp_is_tracked_by_the_third_order_pll():
    # 60 Hz/s (about 11 m/s² along the line of sight): the 3rd-order PLL follows a ramp without bias.
    samples, truth = _path(800.0, 100.0, 45.0, 4.0, rate_hz_per_s=60.0)
    frame, channel = _run(samples, 800.0 - 100.0, 100.0 - 0.3)
    late = frame[frame["time_s"] > 2.5]
    assert (late["state"] == STATE_PLL).all()
    # doppler_hz is the NCO frequency of the next integration: compare with the truth at its middle.
    middle = late["epoch_sample"].to_numpy(float) + late["integration_ms"].to_numpy() * 1e-3 * FS / 2
    error = late["doppler_hz"].to_numpy() - truth["doppler_hz"](middle)
    assert abs(error.mean()) < 0.5 and error.std() < 2.0
    assert np.sqrt(np.mean(_carrier_error(late, truth) ** 2)) < 0.05
    assert np.abs(_code_error(late, truth)).mean() < 0.05


def test_loss_of_lock_is_detected_when_the_signal_disappears():
    off_s = 2.5
    samples, _ = _path(300.0, 700.0, lambda t: np.where(t < off_s, 45.0, np.nan), 5.0)
    frame, channel = _run(samples, 300.0, 700.0)
    assert (frame[(frame["time_s"] > 2.0) & (frame["time_s"] < off_s)]["state"] == STATE_PLL).all()
    lost = frame[frame["state"] == STATE_LOST]
    assert len(lost) and channel.state == STATE_LOST
    delay = lost["time_s"].iloc[0] - off_s
    print(f"loss of lock detected {delay * 1e3:.0f} ms after the signal vanished")
    assert 0 < delay < 1.5


def test_track_front_with_acquisition_and_reacquisition_after_a_gap():
    # 45 dB-Hz, the signal gone from 2.0 to 3.0 s: the channel declares loss of lock, an assisted search
    # finds the signal again and the channel returns to PLL.
    samples, truth = _path(-1500.0, 250.5, lambda t: np.where((t > 2.0) & (t < 3.0), np.nan, 45.0), 6.0)
    results = acquire(
        samples[: int(0.01 * FS)], FS, IF, prns=[PRN, 12], settings=AcquisitionSettings(doppler_halfwidth_hz=5000)
    )
    detected = [r for r in results if r.detected]
    assert [r.prn for r in detected] == [PRN]
    frames = track(samples, FS, IF, results, None, TrackingConfig())
    frame = frames[PRN]
    assert set(frames) == {PRN}
    states = frame["state"].to_numpy()
    t = frame["time_s"].to_numpy()
    assert (states[(t > 1.5) & (t < 2.0)] == STATE_PLL).all()
    assert (states[(t > 2.0) & (t < 3.5)] == STATE_LOST).any()
    end = frame[t > 5.5]
    assert (end["state"] == STATE_PLL).all(), end["state"].unique()
    assert np.abs(_code_error(end, truth)).mean() < 0.05
    assert abs(end["cn0_dbhz"].mean() - 45.0) < 1.5


class _GapSource(SampleSource):
    """An IfSource-like test signal made on demand (a long recording would not fit in memory): PRN 7 at
    45 dB-Hz with Doppler `before` until `gap[0]` s, noise alone until `gap[1]` s, then the satellite at
    Doppler `after`, its code having drifted at that Doppler through the gap (as after a step of the
    receiver clock's frequency while the signal was blocked)."""

    def __init__(self, before, after, delay, gap, duration_s):
        self.fs_hz, self.if_hz = FS, IF
        self.sample_count = int(duration_s * FS)
        self.edges = [int(gap[0] * FS), int(gap[1] * FS)]
        # The same code phase at gap[0] with either Doppler: code_chips(t) = −delay + 1.023e6·(1 + f/L1)·t.
        self.satellites = [
            [ToneSatellite(PRN, before, delay, 45.0, 0.4)],
            [],
            [ToneSatellite(PRN, after, delay + (after - before) / L1 * 1.023e6 * gap[0], 45.0, 1.1)],
        ]
        self.truth = lambda s: np.where(
            s < self.edges[0],
            -delay + 1.023e6 * (1 + before / L1) * s / FS,
            -self.satellites[2][0].code_phase_chips + 1.023e6 * (1 + after / L1) * s / FS,
        )

    def read_samples(self, first, count):
        count = min(count, self.sample_count - first)
        bounds = [first, *[min(max(e, first), first + count) for e in self.edges], first + count]
        pieces = [
            synthesize_tone_signal(sats, ToneSignalConfig(fs_hz=FS, if_hz=IF, seed=5), (b - a) / FS, first_sample=a)
            for sats, a, b in zip(self.satellites, bounds, bounds[1:])
            if b > a
        ]
        return np.concatenate(pieces).astype(np.complex64)


def test_reacquisition_after_a_long_gap_widens_the_search_with_the_outage():
    # 25 s of noise during which the Doppler moved by 400 Hz: when the signal returns its code delay is
    # 400·25/1540 = 6.5 chips from the locked-rate extrapolation, outside the base ±5-chip window. The
    # window grows with the outage (±(500 + 2·25) Hz, ±(5 + 550·25/1540) = ±13.9 chips), so the search
    # finds the signal and the channel locks again (a search held at ±5 chips around the prediction from
    # the NCOs at the loss never did).
    source = _GapSource(-1500.0, -1100.0, 250.5, (3.0, 28.0), 33.0)
    results = acquire(
        source.read_samples(0, int(0.01 * FS)),
        FS,
        IF,
        prns=[PRN],
        settings=AcquisitionSettings(doppler_halfwidth_hz=5000),
    )
    assert results[0].detected
    frame = track(source, None, None, results)[PRN]
    t = frame["time_s"].to_numpy()
    states = frame["state"].to_numpy()
    assert (states[(t > 2.5) & (t < 3.0)] == STATE_PLL).all()
    assert (states[(t > 4.0) & (t < 28.0)] == STATE_LOST).all()
    end = frame[t > 31.5]
    assert (end["state"] == STATE_PLL).all(), end["state"].unique()
    true = np.mod(source.truth(end["epoch_sample"].to_numpy(float)) + 511.5, 1023) - 511.5
    assert np.abs(np.mod(end["code_phase_chips"].to_numpy() - true + 511.5, 1023) - 511.5).mean() < 0.05
    assert abs(end["doppler_hz"].mean() - -1100.0) < 2.0


def test_block_sizes_do_not_change_the_output():
    sat = ToneSatellite(PRN, 500.0, 33.3, 45.0)
    samples = synthesize_tone_signal([sat], ToneSignalConfig(fs_hz=FS, if_hz=IF, seed=9), 0.6)
    a, _ = _run(samples, 520.0, 33.5, block=samples.size)
    b, _ = _run(samples, 520.0, 33.5, block=12_345)
    assert a.equals(b)
