"""A plain numpy implementation of the acquisition search, for tests and as the benchmark baseline.

This is the reference implementation of exactly the search that the Rust core runs behind
`indoorgnss.receiver.acquisition.acquire` (crates/core/src/acquisition/mod.rs, docs/acquisition.md),
written to be read and checked, not to be fast: use `acquisition.acquire` in production. The two are
tested against each other (tests/receiver/test_acquisition_reference.py) and timed against each other
(benchmarks/acquisition_speed.py). It computes in float64 where the core computes in float32, and it
uses its own C/A code generator, so that it shares no code with the core.

The search, for each PRN (or assisted window):

1. The samples are cut into 1-ms blocks (one code period of n samples) beginning at the samples
   round(m·fs·1 ms), m = 0 .. coherent_ms·noncoherent − 1.
2. For each Doppler bin f the blocks are wiped off with the carrier at IF + f, exp(−j2π(IF + f)·i/fs)
   where i is the absolute sample index (so the phase is continuous across blocks), and the
   `coherent_ms` blocks of each coherent window are summed sample by sample (folded).
3. Each folded window is correlated with the PRN's replica at every code delay at once: FFT,
   multiplication by the conjugate FFT of one sampled code period (chip at sample i is
   floor(i·1.023 MHz/fs)), inverse FFT (unnormalized, as rustfft's), |·|².
4. Window k's row is rolled by the code-Doppler drift round(f/f_L1 · t_mid,k · fs) samples (t_mid,k is the
   window's middle, seconds from the first sample) and the `noncoherent` windows are summed.
5. The peak is the largest cell at a code delay inside the window (every delay for a cold search);
   the noise floor is the mean of the cells of the rows outside the peak's Doppler main lobe
   (|Δbin|·step ≤ 1/T_coh), or, where every row is inside it, of every cell farther than
   ceil(1.5 chips) of delay from the peak; the noise law's degrees of freedom are mean²/variance of those cells, at most K
   and at least 0.5; the threshold is the Gamma(K_eff)/K_eff quantile at the per-cell false-alarm
   probability of the search's cells (bins × delays in the window).
6. Refinement on the square root of the surface: a triangle through the peak and its two code
   neighbours gives the code offset, a parabola through the peak and its two Doppler neighbours (when
   both exist) the Doppler offset, each clamped to ±0.5; C/N0 is (peak − floor)/floor over the coherent
   time, corrected for the code and Doppler losses of those offsets. The metric is peak/noise floor.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

from indoorgnss.analysis.detection_theory import metric_threshold
from indoorgnss.errors import ConfigurationError
from indoorgnss.gnss.constants import CA_CHIP_RATE_CPS, CA_CODE_LENGTH_CHIPS, GPS_L1_HZ
from indoorgnss.receiver.acquisition import (
    GPS_PRNS,
    AcquisitionResult,
    AcquisitionSettings,
    AssistWindow,
    cold_windows,
)

# G2 delay in chips of PRN 1..37 (IS-GPS-200 Table 3-I, "Code Delay Chips C/A").
G2_DELAY_CHIPS = (
    5, 6, 7, 8, 17, 18, 139, 140, 141, 251, 252, 254, 255, 256, 257, 258, 469, 470, 471, 472, 473,
    474, 509, 512, 513, 514, 515, 516, 859, 860, 861, 862, 863, 950, 947, 948, 950,
)  # fmt: skip


def _lfsr(taps: Sequence[int]) -> np.ndarray:
    """One period of a 10-stage shift register with feedback `taps` (1-based), all ones initially,
    output from stage 10; logic 0/1."""
    register = [1] * 10
    out = np.empty(CA_CODE_LENGTH_CHIPS, dtype=np.int8)
    for i in range(CA_CODE_LENGTH_CHIPS):
        out[i] = register[9]
        feedback = 0
        for tap in taps:
            feedback ^= register[tap - 1]
        register = [feedback] + register[:9]
    return out


def ca_code(prn: int) -> np.ndarray:
    """The C/A code of `prn` (1 to 37) as ±1 (logic 0 → +1): G1 XOR G2 delayed by the PRN's G2 delay."""
    if not 1 <= prn <= len(G2_DELAY_CHIPS):
        raise ConfigurationError(f"PRN {prn} has no C/A code (1 to 37)")
    g1 = _lfsr((3, 10))
    g2 = _lfsr((2, 3, 6, 8, 9, 10))
    logic = g1 ^ np.roll(g2, G2_DELAY_CHIPS[prn - 1])
    return (1 - 2 * logic).astype(np.int8)


def _round(x):
    """Rounding half away from zero (Rust's f64::round), not numpy's half to even."""
    return np.sign(x) * np.floor(np.abs(x) + 0.5)


def samples_per_code_period(fs_hz: float) -> tuple[int, bool]:
    """Samples in one code period (rounded) and whether it is a whole number of samples."""
    exact = fs_hz * CA_CODE_LENGTH_CHIPS / CA_CHIP_RATE_CPS
    rounded = float(_round(exact))
    return int(rounded), abs(exact - rounded) < 1e-6


def block_starts(fs_hz: float, total_ms: int) -> np.ndarray:
    """First sample of each 1-ms block."""
    return _round(np.arange(total_ms) * fs_hz * 1e-3).astype(np.int64)


def sampled_replica(prn: int, fs_hz: float, count: int) -> np.ndarray:
    """`count` samples of the PRN's code from a code epoch at sample 0: chip floor(i·1.023 MHz/fs)."""
    chips = np.floor(np.arange(count) * (CA_CHIP_RATE_CPS / fs_hz)) % CA_CODE_LENGTH_CHIPS
    return ca_code(prn)[chips.astype(np.int64)].astype(np.float64)


def doppler_bins(window: AssistWindow, step_hz: float) -> np.ndarray:
    """Doppler bins centre + k·step with |k·step| ≤ the half-width."""
    half = math.floor(window.doppler_halfwidth_hz / step_hz + 1e-9)
    return window.doppler_hz + np.arange(-half, half + 1) * step_hz


def folded_spectra(
    samples: np.ndarray, fs_hz: float, if_hz: float, doppler_hz: float, starts: np.ndarray, n: int, coherent_ms: int
) -> np.ndarray:
    """FFTs (noncoherent × n) of the coherent windows wiped off at IF + `doppler_hz` and folded."""
    index = starts[:, None] + np.arange(n)  # absolute sample index of every sample of every block
    cycles = np.mod((if_hz + doppler_hz) / fs_hz * index, 1.0)
    wiped = samples[index] * np.exp(-2j * np.pi * cycles)
    folded = wiped.reshape(-1, coherent_ms, n).sum(axis=1)
    return np.fft.fft(folded, axis=-1)


def correlation_surface(
    spectra: np.ndarray,
    replica_conj_fft: np.ndarray,
    bins_hz: np.ndarray,
    fs_hz: float,
    starts: np.ndarray,
    coherent_ms: int,
) -> np.ndarray:
    """The surface (bins × n delays) from the folded window spectra of each bin (bins × K × n)."""
    n = spectra.shape[-1]
    correlation = np.fft.ifft(spectra * replica_conj_fft, axis=-1, norm="forward")
    power = correlation.real**2 + correlation.imag**2
    # Realign each window to the code delay at the first sample: the code Doppler moves the delay by
    # −f/f_L1 per second; rolling a row by d puts its cell i at (i + d) mod n.
    t_mid = starts[::coherent_ms] / fs_hz + 0.5 * coherent_ms * 1e-3  # (K,)
    drift = _round(bins_hz[:, None] / GPS_L1_HZ * fs_hz * t_mid[None, :]).astype(np.int64)  # (bins, K)
    source = np.mod(np.arange(n)[None, None, :] - drift[:, :, None], n)
    return np.take_along_axis(power, source, axis=-1).sum(axis=1)


def _delays_in_window(window: AssistWindow, n: int, samples_per_chip: float) -> np.ndarray:
    """Boolean mask of the code delays (samples) that the window searches (at least the nearest one: the
    half-width is never less than half a sample)."""
    if window.code_phase_chips is None:
        return np.ones(n, dtype=bool)
    distance = np.mod(np.arange(n) - window.code_phase_chips * samples_per_chip, n)
    distance = np.where(distance > n / 2, n - distance, distance)
    return distance <= max(window.code_halfwidth_chips * samples_per_chip, 0.5) + 1e-9


def _triangle_offset(left: float, centre: float, right: float) -> float:
    denominator = 2.0 * (centre - min(left, right))
    return 0.0 if denominator <= 0 else float(np.clip((right - left) / denominator, -0.5, 0.5))


def _parabola_offset(left: float, centre: float, right: float) -> float:
    denominator = left - 2.0 * centre + right
    return 0.0 if denominator >= 0 else float(np.clip(0.5 * (left - right) / denominator, -0.5, 0.5))


def evaluate_surface(
    window: AssistWindow,
    settings: AcquisitionSettings,
    fs_hz: float,
    bins_hz: np.ndarray,
    surface: np.ndarray,
    keep_surface: bool,
) -> AcquisitionResult:
    """Peak, noise floor, refinement, C/N0 and detection of one finished surface."""
    rows, n = surface.shape
    samples_per_chip = fs_hz / CA_CHIP_RATE_CPS
    in_window = _delays_in_window(window, n, samples_per_chip)
    peak_bin, peak_lag = np.unravel_index(np.argmax(np.where(in_window, surface, -np.inf)), surface.shape)
    peak = np.float64(surface[peak_bin, peak_lag])  # numpy floats: a zero floor gives inf/NaN, as in the core

    main_lobe_bins = math.floor(1.0 / (settings.coherent_ms * 1e-3 * settings.step_hz) + 1e-9)
    in_main_lobe = np.abs(np.arange(rows) - peak_bin) <= main_lobe_bins
    if not in_main_lobe.all():
        noise = surface[~in_main_lobe]
    else:
        exclusion = math.ceil(1.5 * samples_per_chip)
        lag_distance = np.abs(np.arange(n) - peak_lag)
        lag_distance = np.minimum(lag_distance, n - lag_distance)
        noise = surface[:, lag_distance > exclusion]
    noise_floor = np.float64(noise.mean() if noise.size else 0.0)
    noise_variance = max(float(np.mean(noise**2)) - noise_floor**2, 0.0) if noise.size else 0.0
    shape = float(noise_floor**2 / noise_variance) if noise_variance > 0 else math.inf
    effective_noncoherent = max(min(shape, float(settings.noncoherent)), 0.5)

    amplitude = np.sqrt(surface)
    centre = amplitude[peak_bin, peak_lag]
    code_offset = _triangle_offset(
        amplitude[peak_bin, (peak_lag - 1) % n], centre, amplitude[peak_bin, (peak_lag + 1) % n]
    )
    doppler_offset = (
        _parabola_offset(amplitude[peak_bin - 1, peak_lag], centre, amplitude[peak_bin + 1, peak_lag])
        if 0 < peak_bin < rows - 1
        else 0.0
    )
    step = settings.step_hz
    code_phase_samples = float(np.mod(peak_lag + code_offset, n))

    coherent_s = settings.coherent_ms * 1e-3
    with np.errstate(divide="ignore", invalid="ignore"):
        snr = float((peak - noise_floor) / noise_floor)
        metric = float(peak / noise_floor)
    code_loss = max(1.0 - abs(code_offset) / samples_per_chip, 0.05) ** 2
    doppler_loss = float(np.sinc(doppler_offset * step * coherent_s)) ** 2
    cn0_dbhz = 10.0 * math.log10(snr / (coherent_s * code_loss * doppler_loss)) if snr > 0 else math.nan

    cells = rows * int(in_window.sum())
    threshold = metric_threshold(settings.false_alarm_probability, cells, effective_noncoherent)
    return AcquisitionResult(
        prn=window.prn,
        detected=bool(metric > threshold),
        doppler_hz=float(bins_hz[peak_bin] + doppler_offset * step),
        code_phase_chips=code_phase_samples / samples_per_chip,
        code_phase_samples=code_phase_samples,
        cn0_dbhz=cn0_dbhz,
        metric=metric,
        threshold=threshold,
        cells=cells,
        effective_noncoherent=effective_noncoherent,
        doppler_bins_hz=bins_hz,
        surface=surface if keep_surface else None,
    )


def acquire(
    samples: np.ndarray,
    fs_hz: float,
    if_hz: float,
    prns: Iterable[int] = GPS_PRNS,
    settings: AcquisitionSettings = AcquisitionSettings(),
    *,
    windows: Sequence[AssistWindow] | None = None,
    keep_surface: bool = False,
) -> list[AcquisitionResult]:
    """The search of `acquisition.acquire` (same arguments, same results) in plain numpy.

    The folded window spectra of a Doppler value are computed once and shared by every PRN that
    searches it; everything else is done PRN by PRN.
    """
    windows = list(windows) if windows is not None else cold_windows(prns, settings)
    if not fs_hz > 2 * CA_CHIP_RATE_CPS:
        raise ConfigurationError(
            f"the sampling rate {fs_hz} Hz is too low for C/A code (more than 2.046 MHz is needed)"
        )
    n, _ = samples_per_code_period(fs_hz)
    starts = block_starts(fs_hz, settings.coherent_ms * settings.noncoherent)
    needed = int(starts[-1]) + n
    samples = np.asarray(samples).astype(np.complex128)
    if samples.size < needed:
        raise ConfigurationError(
            f"acquisition of {settings.coherent_ms} ms x {settings.noncoherent} needs {needed} samples, "
            f"only {samples.size} given"
        )

    by_doppler: dict[int, np.ndarray] = {}  # folded window spectra of each Doppler value (µHz)
    by_bins: dict[tuple[int, ...], np.ndarray] = {}  # and stacked for each set of bins

    def spectra_of(bins_hz: np.ndarray) -> np.ndarray:
        keys = tuple(round(f * 1e6) for f in bins_hz)
        if keys not in by_bins:
            for key, f in zip(keys, bins_hz):
                if key not in by_doppler:
                    by_doppler[key] = folded_spectra(samples, fs_hz, if_hz, f, starts, n, settings.coherent_ms)
            by_bins[keys] = np.stack([by_doppler[key] for key in keys])
        return by_bins[keys]

    results = []
    for window in windows:
        bins_hz = doppler_bins(window, settings.step_hz)
        replica_conj_fft = np.conj(np.fft.fft(sampled_replica(window.prn, fs_hz, n)))
        spectra = spectra_of(bins_hz)
        surface = correlation_surface(spectra, replica_conj_fft, bins_hz, fs_hz, starts, settings.coherent_ms)
        results.append(evaluate_surface(window, settings, fs_hz, bins_hz, surface, keep_surface))
    return results
