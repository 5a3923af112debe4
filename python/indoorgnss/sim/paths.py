"""The simulator's IF engine (Rust `synth::paths`): received signal paths described by smooth parameter
tracks, summed with complex white Gaussian noise into IF samples, then quantized.

A `PathTrack` is one received path (a satellite's direct path or a reflection) sampled at track epochs
t_k = t0_s + k·dt_s on the stream's sample clock (sample n is at t = n/fs):

- `code_chips`: the continuous count of transmitted chips received at t_k (arbitrary origin; keep it
  within ~1e9 chips of zero for sub-micro-chip f64 resolution). The chip on air is
  `code[floor(code_chips) mod 1023]` and the data-bit index `floor((code_chips − bit_origin_chips) / 20460)`;
  bit index i has the value `bits[i − bits_first_index]` (empty `bits`: no data modulation).
- `carrier_cycles`: the path's carrier phase relative to the IF carrier, cycles; the sample is
  `amplitude·code·bit·exp(j2π(if_hz·t + carrier_cycles(t)))`, so the Doppler is d(carrier_cycles)/dt
  (positive when the range shrinks) and the code rate is d(code_chips)/dt ≈ 1.023e6·(1 + f_D/f_L1).
- `amplitude`: linear amplitude A with A² = 10^(C/N0/10)·σ²/fs (`amplitude_for_cn0`), σ = the noise sigma.

Sign convention of the code delay: a C/A code epoch begins where `code_chips` is a multiple of 1023, so
with c0 = code_chips at the first synthesized sample the acquisition's code delay (chips after the first
sample at which an epoch begins) is `(−c0) mod 1023` (`code_delay_chips`).

Between epochs code_chips and carrier_cycles follow cubic Hermite splines (central-difference
tangents: a constant acceleration is reproduced exactly; a jerk x‴ errs by at most |x‴|·dt³/62), the
amplitude is linear. A path contributes to samples with t0_s ≤ t < t_last only. Any split of a stream
into calls (`first_sample`, `count`) gives the same samples bit for bit; `stream_id` keys the noise so that
antennas with one seed get independent noise. See docs/simulator-synthesis.md.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from indoorgnss.errors import ConfigurationError
from indoorgnss.gnss.constants import CA_CODE_LENGTH_CHIPS, ca_code_rate_cps

DEFAULT_TARGET_RMS = {16: 1000.0, 8: 8.0}
"""Default RMS of the quantized complex samples, sqrt(mean(I² + Q²)), in LSB."""


@dataclass
class PathTrack:
    """One received signal path at track epochs t0_s + k·dt_s (see the module notes for units)."""

    prn: int
    code_chips: np.ndarray
    carrier_cycles: np.ndarray
    amplitude: np.ndarray
    t0_s: float = 0.0
    dt_s: float = 1e-3
    bits: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int8))
    bits_first_index: int = 0
    bit_origin_chips: float = 0.0

    def __post_init__(self) -> None:
        self.code_chips = np.ascontiguousarray(self.code_chips, dtype=np.float64)
        self.carrier_cycles = np.ascontiguousarray(self.carrier_cycles, dtype=np.float64)
        amplitude = np.asarray(self.amplitude, dtype=np.float32)
        if amplitude.ndim == 0:
            amplitude = np.full(self.code_chips.shape, amplitude, dtype=np.float32)
        self.amplitude = np.ascontiguousarray(amplitude)
        self.bits = np.ascontiguousarray(self.bits, dtype=np.int8)
        n = self.code_chips.size
        if self.code_chips.ndim != 1 or self.carrier_cycles.shape != (n,) or self.amplitude.shape != (n,):
            raise ConfigurationError(
                f"PRN {self.prn}: code_chips, carrier_cycles and amplitude must be 1-D of one length "
                f"(shapes {self.code_chips.shape}, {self.carrier_cycles.shape}, {self.amplitude.shape})"
            )
        if n < 2:
            raise ConfigurationError(f"PRN {self.prn}: a track needs at least 2 epochs, not {n}")
        if not 1 <= self.prn <= 37:
            raise ConfigurationError(f"PRN {self.prn} has no C/A code (1 to 37)")
        if not self.dt_s > 0:
            raise ConfigurationError(f"PRN {self.prn}: dt_s must be positive, not {self.dt_s}")

    @property
    def t_end_s(self) -> float:
        """Time of the last track epoch, s (the path contributes up to, not including, it)."""
        return self.t0_s + (self.code_chips.size - 1) * self.dt_s


def constant_doppler_track(
    prn: int,
    doppler_hz: float,
    code_delay_chips: float,
    amplitude: float,
    duration_s: float,
    *,
    t0_s: float = 0.0,
    dt_s: float = 1e-3,
    carrier_phase_cycles: float = 0.0,
) -> PathTrack:
    """A path of constant Doppler with code delay `code_delay_chips` at t0_s (code_chips(t0) = −delay),
    covering [t0_s, t0_s + duration_s] (no data bits)."""
    epochs = int(np.ceil(duration_s / dt_s - 1e-9)) + 1
    t = np.arange(epochs) * dt_s
    return PathTrack(
        prn=prn,
        code_chips=ca_code_rate_cps(doppler_hz) * t - code_delay_chips,
        carrier_cycles=doppler_hz * t + carrier_phase_cycles,
        amplitude=np.full(epochs, amplitude, dtype=np.float32),
        t0_s=t0_s,
        dt_s=dt_s,
    )


def amplitude_for_cn0(cn0_dbhz, fs_hz: float, noise_sigma: float = 1.0):
    """Linear amplitude of a path of C/N0 `cn0_dbhz` in noise of σ per complex sample: A² = C/N0·σ²/fs."""
    return np.sqrt(10.0 ** (np.asarray(cn0_dbhz, dtype=np.float64) / 10.0) * noise_sigma**2 / fs_hz)


def code_delay_chips(code_chips_at_first_sample: float) -> float:
    """The acquisition's code delay (chips after the first sample at which a code epoch begins)."""
    return float(np.mod(-code_chips_at_first_sample, CA_CODE_LENGTH_CHIPS))


def synthesize(
    paths: Sequence[PathTrack],
    fs_hz: float,
    if_hz: float,
    noise_sigma: float,
    seed: int,
    stream_id: int = 0,
    first_sample: int = 0,
    count: int | None = None,
) -> np.ndarray:
    """`count` complex64 IF samples from sample `first_sample` on: the paths plus complex white Gaussian
    noise of variance noise_sigma² (noise_sigma²/2 per component). Stream long signals in pieces."""
    from indoorgnss import _core

    if not fs_hz > 0:
        raise ConfigurationError(f"the sampling rate must be positive, not {fs_hz} Hz")
    if not noise_sigma >= 0:
        raise ConfigurationError(f"the noise sigma must not be negative, not {noise_sigma}")
    if count is None:
        raise ConfigurationError("synthesize needs the number of samples, count")
    if first_sample < 0 or count < 0:
        raise ConfigurationError(f"first_sample and count must not be negative ({first_sample}, {count})")
    paths = list(paths)

    def column(values, dtype):
        return np.ascontiguousarray(np.array(values, dtype=dtype))

    def concat(arrays, dtype):
        return np.ascontiguousarray(np.concatenate(arrays).astype(dtype, copy=False)) if arrays else np.zeros(0, dtype)

    try:
        return _core.synthesize_paths(
            {
                "prn": column([p.prn for p in paths], np.uint8),
                "t0_s": column([p.t0_s for p in paths], np.float64),
                "dt_s": column([p.dt_s for p in paths], np.float64),
                "track_lengths": column([p.code_chips.size for p in paths], np.int64),
                "code_chips": concat([p.code_chips for p in paths], np.float64),
                "carrier_cycles": concat([p.carrier_cycles for p in paths], np.float64),
                "amplitude": concat([p.amplitude for p in paths], np.float32),
                "bits_lengths": column([p.bits.size for p in paths], np.int64),
                "bits": concat([p.bits for p in paths], np.int8),
                "bits_first_index": column([p.bits_first_index for p in paths], np.int64),
                "bit_origin_chips": column([p.bit_origin_chips for p in paths], np.float64),
            },
            {
                "fs_hz": float(fs_hz),
                "if_hz": float(if_hz),
                "noise_sigma": float(noise_sigma),
                "seed": int(seed),
                "stream_id": int(stream_id),
            },
            int(first_sample),
            int(count),
        )
    except ValueError as error:
        raise ConfigurationError(str(error)) from None


def gain_for_rms(input_rms: float, target_rms: float) -> float:
    """The gain that maps samples of complex RMS `input_rms` to `target_rms` LSB."""
    if not input_rms > 0:
        raise ConfigurationError(f"the input RMS must be positive to set a gain, not {input_rms}")
    return float(target_rms) / float(input_rms)


def quantize(
    samples: np.ndarray,
    bits: int = 16,
    target_rms: float | None = None,
    *,
    input_rms: float | None = None,
    gain: float | None = None,
) -> tuple[np.ndarray, float]:
    """Quantize complex samples to interleaved I, Q int16 (bits 16) or int8 (bits 8).

    The gain is `gain` if given, else target_rms / input_rms, where `target_rms` is the complex RMS in LSB
    (default 1000 for int16, 8 for int8) and `input_rms` defaults to the samples' own RMS. To stream a
    recording in pieces with one gain, pass `input_rms` (e.g. the noise sigma) or `gain`. Values are
    rounded half away from zero and saturated; returns (array of 2·len values, clipped fraction).
    """
    from indoorgnss import _core

    if bits not in DEFAULT_TARGET_RMS:
        raise ConfigurationError(f"quantization to {bits} bits: only 8 and 16 are supported")
    samples = np.ascontiguousarray(samples, dtype=np.complex64)
    if gain is None:
        target = DEFAULT_TARGET_RMS[bits] if target_rms is None else target_rms
        rms = float(np.sqrt(np.mean(np.abs(samples) ** 2))) if input_rms is None else input_rms
        gain = gain_for_rms(rms, target)
    quantized = _core.quantize(samples, float(gain), int(bits))
    return quantized["samples"], float(quantized["clipped_fraction"])
