//! Acquisition of GPS L1 C/A signals: parallel code-phase search with FFTs.
//!
//! The samples are cut into 1-ms blocks (one code period). For each Doppler bin the blocks are
//! wiped off with the carrier at IF + Doppler (phase continuous across blocks); the `coherent_ms`
//! blocks of a coherent window are summed sample by sample (folding, which equals summing their
//! correlations) and correlated with the PRN's replica at every code delay at once by FFT; then
//! `noncoherent` windows are added in power, each first realigned by the code Doppler of its bin so
//! that long searches do not smear the peak. Bins whose Doppler differs by whole FFT bins (1 kHz when a
//! code period is a whole number of samples) share one set of window spectra, rotated. PRNs are
//! searched in parallel. Data-bit transitions are not removed: a coherent window of at most 10 ms
//! holds at most one 20-ms bit edge, which costs energy in the windows that straddle one (on average
//! 5 % of the power at 10 ms); the non-coherent sum averages it, and the assisted receivers wipe the
//! bits with known data.
//!
//! Detection compares the peak-to-noise-floor metric against a threshold set from the search's
//! false-alarm probability ([`detection`]). The noise law is Gamma(K) for white noise; its shape is
//! taken from the noise cells' mean and variance where real noise (spurs, coloured noise) makes its
//! tail heavier, so that the stated false-alarm probability holds on real front ends too. See
//! docs/acquisition.md.

pub mod detection;

use std::collections::BTreeMap;
use std::sync::Arc;

use num_complex::{Complex32, Complex64};
use rayon::prelude::*;
use rustfft::{Fft, FftPlanner};

use crate::codes::ca_code;
use crate::constants::{CA_CHIP_RATE_CPS, L1_FREQUENCY_HZ};
use crate::replica::{sample_code, samples_per_code_period};

/// The region of Doppler and code delay searched for one PRN.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchSpace {
    pub prn: u8,
    /// Centre of the Doppler window, Hz.
    pub doppler_center_hz: f64,
    /// Half-width of the Doppler window, Hz (bins at centre + k·step with |k·step| ≤ half-width).
    pub doppler_halfwidth_hz: f64,
    /// Centre of the code-delay window in chips; `None` searches all 1023 chips.
    pub code_center_chips: Option<f64>,
    /// Half-width of the code-delay window, chips (ignored without a centre; never less than half a
    /// sample, so the window holds at least the delay nearest its centre).
    pub code_halfwidth_chips: f64,
}

impl SearchSpace {
    /// A cold search of `prn`: Doppler within ±`doppler_halfwidth_hz` of zero, every code delay.
    pub fn cold(prn: u8, doppler_halfwidth_hz: f64) -> Self {
        SearchSpace {
            prn,
            doppler_center_hz: 0.0,
            doppler_halfwidth_hz,
            code_center_chips: None,
            code_halfwidth_chips: 0.0,
        }
    }
}

/// Parameters of the search shared by all PRNs.
#[derive(Clone, Debug, PartialEq)]
pub struct AcquisitionConfig {
    /// Coherent integration time in code periods (ms), 1 to 10.
    pub coherent_ms: usize,
    /// Number of coherent sums added non-coherently, at least 1.
    pub noncoherent: usize,
    /// Doppler bin spacing, Hz; `None` matches it to the coherent time: 1/(2·T_coh).
    pub doppler_step_hz: Option<f64>,
    /// Probability that a search of one PRN without signal declares a detection.
    pub false_alarm_probability: f64,
    /// Return each PRN's correlation surface (Doppler bins × code delays).
    pub keep_surface: bool,
    /// Worker threads searching PRNs in parallel; 0 uses every core.
    pub threads: usize,
}

impl Default for AcquisitionConfig {
    fn default() -> Self {
        AcquisitionConfig {
            coherent_ms: 1,
            noncoherent: 10,
            doppler_step_hz: None,
            false_alarm_probability: 1e-3,
            keep_surface: false,
            threads: 0,
        }
    }
}

impl AcquisitionConfig {
    /// The Doppler bin spacing in Hz.
    pub fn doppler_step(&self) -> f64 {
        self.doppler_step_hz
            .unwrap_or(1.0 / (2.0 * self.coherent_ms as f64 * 1e-3))
    }

    /// Number of milliseconds of samples the search reads.
    pub fn total_ms(&self) -> usize {
        self.coherent_ms * self.noncoherent
    }
}

/// The outcome of searching one PRN.
#[derive(Clone, Debug, PartialEq)]
pub struct AcquisitionResult {
    pub prn: u8,
    /// Whether the peak metric exceeds the threshold.
    pub detected: bool,
    /// Refined Doppler of the peak, Hz.
    pub doppler_hz: f64,
    /// Refined code delay of the peak, chips in [0, 1023): the code epoch begins this many chips
    /// after the first sample.
    pub code_phase_chips: f64,
    /// The same code delay in samples.
    pub code_phase_samples: f64,
    /// C/N0 estimated from the peak against the noise floor, dB-Hz (NaN where no power is above it).
    pub cn0_dbhz: f64,
    /// Peak over the mean of the noise cells (the test statistic).
    pub metric: f64,
    /// Threshold on `metric` for the configured false-alarm probability.
    pub threshold: f64,
    /// Mean of the noise cells (arbitrary units of the surface).
    pub noise_floor: f64,
    /// Degrees of freedom of the noise law used for the threshold: mean²/variance of the noise
    /// cells, at most `noncoherent` (equal to it, within estimation noise, for white noise).
    pub effective_noncoherent: f64,
    /// Number of cells searched.
    pub cells: usize,
    /// Doppler of each bin of the surface, Hz.
    pub doppler_bins_hz: Vec<f64>,
    /// Code delays per row of the surface (samples in one code period).
    pub samples_per_code: usize,
    /// Row-major surface: `doppler_bins_hz.len()` rows × `samples_per_code` delays; empty unless
    /// `keep_surface`.
    pub surface: Vec<f32>,
}

/// Why a search could not run.
#[derive(Clone, Debug, PartialEq)]
pub enum AcquisitionError {
    NotEnoughSamples { needed: usize, available: usize },
    InvalidPrn(u8),
    InvalidConfig(String),
}

impl std::fmt::Display for AcquisitionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AcquisitionError::NotEnoughSamples { needed, available } => write!(
                f,
                "the search needs {needed} samples but {available} were given"
            ),
            AcquisitionError::InvalidPrn(prn) => write!(f, "PRN {prn} has no C/A code (1 to 37)"),
            AcquisitionError::InvalidConfig(message) => write!(f, "{message}"),
        }
    }
}

impl std::error::Error for AcquisitionError {}

/// Signal geometry of a search: the sampling, the 1-ms blocks and the FFT plans.
struct BlockPlan {
    fs_hz: f64,
    if_hz: f64,
    samples_per_code: usize,
    /// FFT bin spacing when one block is an exact code period at an integer kHz spacing.
    shift_bin_hz: Option<f64>,
    block_starts: Vec<usize>,
    forward: Arc<dyn Fft<f32>>,
    inverse: Arc<dyn Fft<f32>>,
}

impl BlockPlan {
    fn new(fs_hz: f64, if_hz: f64, total_ms: usize) -> Self {
        let (samples_per_code, exact) = samples_per_code_period(fs_hz);
        let shift_bin_hz = if exact {
            Some(fs_hz / samples_per_code as f64)
        } else {
            None
        };
        let block_starts = (0..total_ms)
            .map(|m| (m as f64 * fs_hz * 1e-3).round() as usize)
            .collect();
        let mut planner = FftPlanner::new();
        BlockPlan {
            fs_hz,
            if_hz,
            samples_per_code,
            shift_bin_hz,
            block_starts,
            forward: planner.plan_fft_forward(samples_per_code),
            inverse: planner.plan_fft_inverse(samples_per_code),
        }
    }

    fn samples_needed(&self) -> usize {
        self.block_starts
            .last()
            .map_or(0, |s| s + self.samples_per_code)
    }

    /// Split a Doppler into a residual wiped in the time domain and an FFT-bin shift.
    fn split_doppler(&self, doppler_hz: f64) -> (f64, i64) {
        match self.shift_bin_hz {
            Some(bin_hz) => {
                let shift = (doppler_hz / bin_hz).round();
                (doppler_hz - shift * bin_hz, shift as i64)
            }
            None => (doppler_hz, 0),
        }
    }

    /// Spectra of the coherent windows after wiping off the carrier at IF + `residual_hz`: the
    /// `coherent_ms` wiped 1-ms blocks of each window are summed sample by sample (folded), which
    /// equals summing their correlations, then transformed once.
    fn folded_spectra(
        &self,
        samples: &[Complex32],
        residual_hz: f64,
        coherent_ms: usize,
    ) -> Vec<Vec<Complex32>> {
        let n = self.samples_per_code;
        let cycles_per_sample = (self.if_hz + residual_hz) / self.fs_hz;
        let mut scratch = vec![Complex32::new(0.0, 0.0); self.forward.get_inplace_scratch_len()];
        self.block_starts
            .chunks(coherent_ms)
            .map(|window| {
                let mut folded = vec![Complex32::new(0.0, 0.0); n];
                for &start in window {
                    // A phasor rotated sample by sample (f64), started exactly at each block.
                    let cycles = (cycles_per_sample * start as f64).rem_euclid(1.0);
                    let mut phasor =
                        Complex64::from_polar(1.0, -2.0 * std::f64::consts::PI * cycles);
                    let step =
                        Complex64::from_polar(1.0, -2.0 * std::f64::consts::PI * cycles_per_sample);
                    for (value, sample) in folded.iter_mut().zip(&samples[start..start + n]) {
                        *value += sample * Complex32::new(phasor.re as f32, phasor.im as f32);
                        phasor *= step;
                    }
                }
                self.forward.process_with_scratch(&mut folded, &mut scratch);
                folded
            })
            .collect()
    }
}

/// The Doppler bins of a search space.
fn doppler_bins(space: &SearchSpace, step_hz: f64) -> Vec<f64> {
    let half = (space.doppler_halfwidth_hz / step_hz + 1e-9).floor() as i64;
    (-half..=half)
        .map(|k| space.doppler_center_hz + k as f64 * step_hz)
        .collect()
}

/// Conjugate spectrum of one code period of the PRN's replica.
fn replica_spectrum(prn: u8, plan: &BlockPlan) -> Result<Vec<Complex32>, AcquisitionError> {
    let code = ca_code(prn).ok_or(AcquisitionError::InvalidPrn(prn))?;
    let sampled = sample_code(
        &code,
        plan.fs_hz,
        0.0,
        CA_CHIP_RATE_CPS,
        plan.samples_per_code,
    );
    let mut spectrum: Vec<Complex32> = sampled.iter().map(|&c| Complex32::new(c, 0.0)).collect();
    plan.forward.process(&mut spectrum);
    Ok(spectrum.iter().map(|c| c.conj()).collect())
}

/// Accumulate one Doppler row of the surface from the folded window spectra.
fn accumulate_row(
    plan: &BlockPlan,
    config: &AcquisitionConfig,
    windows: &[Vec<Complex32>],
    replica: &[Complex32],
    doppler_hz: f64,
    shift: i64,
    row: &mut [f32],
) {
    let n = plan.samples_per_code;
    let mut product = vec![Complex32::new(0.0, 0.0); n];
    let mut scratch = vec![Complex32::new(0.0, 0.0); plan.inverse.get_inplace_scratch_len()];
    let shift = shift.rem_euclid(n as i64) as usize;
    let code_drift_samples_per_s = doppler_hz / L1_FREQUENCY_HZ * plan.fs_hz;
    let window_s = config.coherent_ms as f64 * 1e-3;
    for (k, spectrum) in windows.iter().enumerate() {
        let (head, tail) = spectrum.split_at(shift);
        for (out, (value, code)) in product
            .iter_mut()
            .zip(tail.iter().chain(head.iter()).zip(replica))
        {
            *out = value * code;
        }
        plan.inverse
            .process_with_scratch(&mut product, &mut scratch);
        // Realign to the code delay at the first sample: the code Doppler moves the delay by
        // −f_D/f_L1 per second (evaluated at the window's middle).
        let t_mid = plan.block_starts[k * config.coherent_ms] as f64 / plan.fs_hz + 0.5 * window_s;
        let drift =
            ((code_drift_samples_per_s * t_mid).round() as i64).rem_euclid(n as i64) as usize;
        let (first, second) = row.split_at_mut(drift);
        for (cell, value) in second
            .iter_mut()
            .chain(first.iter_mut())
            .zip(product.iter())
        {
            *cell += value.norm_sqr();
        }
    }
}

/// Whether code delay `lag` (samples) lies in the search space's code window.
fn lag_in_window(space: &SearchSpace, lag: usize, n: usize, samples_per_chip: f64) -> bool {
    match space.code_center_chips {
        None => true,
        Some(center) => {
            let center_samples = center * samples_per_chip;
            let mut distance = (lag as f64 - center_samples).rem_euclid(n as f64);
            if distance > n as f64 / 2.0 {
                distance = n as f64 - distance;
            }
            // Never narrower than half a sample: a window always holds its nearest delay.
            distance <= (space.code_halfwidth_chips * samples_per_chip).max(0.5) + 1e-9
        }
    }
}

/// Peak offset of three samples of a triangle correlation (on √S): exact for a noise-free triangle
/// wider than 1.5 samples (more than 1.5 samples per chip), clamped to ±0.5.
fn triangle_peak_offset(left: f64, centre: f64, right: f64) -> f64 {
    let denominator = 2.0 * (centre - left.min(right));
    if denominator <= 0.0 {
        return 0.0;
    }
    ((right - left) / denominator).clamp(-0.5, 0.5)
}

/// Peak offset of a parabola through three equally spaced samples, clamped to ±0.5.
fn parabola_peak_offset(left: f64, centre: f64, right: f64) -> f64 {
    let denominator = left - 2.0 * centre + right;
    if denominator >= 0.0 {
        return 0.0;
    }
    (0.5 * (left - right) / denominator).clamp(-0.5, 0.5)
}

/// The highest cell of a surface (rows of `n` code delays) among the delays in `window`: (Doppler
/// bin, delay, value).
fn surface_peak(surface: &[f32], n: usize, window: &[bool]) -> (usize, usize, f32) {
    let mut peak = (0usize, 0usize, f32::NEG_INFINITY);
    for (bin, row) in surface.chunks(n).enumerate() {
        for (lag, &value) in row.iter().enumerate() {
            if window[lag] && value > peak.2 {
                peak = (bin, lag, value);
            }
        }
    }
    peak
}

/// The noise floor (mean) and variance of the surface's noise cells: the cells of the rows outside
/// the peak's Doppler main lobe (|Δf| ≤ 1/T_coh), whose own code sidelobes would otherwise raise the
/// floor and the variance of a strong signal's search; where every row lies inside the main lobe (a
/// narrow assisted search), every cell farther than 1.5 chips from the peak delay.
fn noise_statistics(
    surface: &[f32],
    n: usize,
    rows: usize,
    (peak_bin, peak_lag): (usize, usize),
    config: &AcquisitionConfig,
    samples_per_chip: f64,
) -> (f64, f64) {
    let main_lobe_bins =
        (1.0 / (config.coherent_ms as f64 * 1e-3 * config.doppler_step()) + 1e-9).floor() as usize;
    let far_rows = (0..rows)
        .filter(|bin| bin.abs_diff(peak_bin) > main_lobe_bins)
        .count();
    let exclusion = (1.5 * samples_per_chip).ceil() as usize;
    let (mut noise_sum, mut noise_square_sum, mut noise_count) = (0.0f64, 0.0f64, 0usize);
    for (bin, row) in surface.chunks(n).enumerate() {
        let in_main_lobe = bin.abs_diff(peak_bin) <= main_lobe_bins;
        if far_rows > 0 && in_main_lobe {
            continue;
        }
        for (lag, &value) in row.iter().enumerate() {
            let lag_distance = lag.abs_diff(peak_lag).min(n - lag.abs_diff(peak_lag));
            if far_rows > 0 || lag_distance > exclusion {
                noise_sum += value as f64;
                noise_square_sum += (value as f64).powi(2);
                noise_count += 1;
            }
        }
    }
    let noise_floor = noise_sum / noise_count.max(1) as f64;
    let noise_variance =
        (noise_square_sum / noise_count.max(1) as f64 - noise_floor.powi(2)).max(0.0);
    (noise_floor, noise_variance)
}

/// The peak's offsets between grid points: code delay (samples, from the triangle on √S of the peak
/// and its neighbouring delays) and Doppler (bins, from the parabola through the neighbouring rows;
/// 0 at the edge rows).
fn peak_offsets(
    surface: &[f32],
    n: usize,
    rows: usize,
    (peak_bin, peak_lag): (usize, usize),
) -> (f64, f64) {
    let at = |bin: usize, lag: usize| surface[bin * n + lag] as f64;
    let centre = at(peak_bin, peak_lag).sqrt();
    let code_offset = triangle_peak_offset(
        at(peak_bin, (peak_lag + n - 1) % n).sqrt(),
        centre,
        at(peak_bin, (peak_lag + 1) % n).sqrt(),
    );
    let doppler_offset = if peak_bin > 0 && peak_bin + 1 < rows {
        parabola_peak_offset(
            at(peak_bin - 1, peak_lag).sqrt(),
            centre,
            at(peak_bin + 1, peak_lag).sqrt(),
        )
    } else {
        0.0
    };
    (code_offset, doppler_offset)
}

/// C/N0, dB-Hz, from the coherent SNR at the peak over the noise floor, corrected for the residual
/// code offset (samples; triangle loss) and Doppler offset (bins of `step_hz`; sinc² loss); NaN
/// where the peak is not above the floor.
fn peak_cn0_dbhz(
    peak_value: f64,
    noise_floor: f64,
    code_offset_samples: f64,
    doppler_offset_bins: f64,
    step_hz: f64,
    coherent_s: f64,
    samples_per_chip: f64,
) -> f64 {
    let snr = (peak_value - noise_floor) / noise_floor;
    let code_loss = (1.0 - code_offset_samples.abs() / samples_per_chip)
        .max(0.05)
        .powi(2);
    let x = std::f64::consts::PI * doppler_offset_bins * step_hz * coherent_s;
    let doppler_loss = if x.abs() < 1e-9 {
        1.0
    } else {
        (x.sin() / x).powi(2)
    };
    if snr > 0.0 {
        10.0 * (snr / (coherent_s * code_loss * doppler_loss)).log10()
    } else {
        f64::NAN
    }
}

/// Evaluate one PRN's finished surface: peak, noise floor, refinement, C/N0 and detection.
fn evaluate_surface(
    space: &SearchSpace,
    config: &AcquisitionConfig,
    plan: &BlockPlan,
    bins: Vec<f64>,
    surface: Vec<f32>,
) -> AcquisitionResult {
    let n = plan.samples_per_code;
    let samples_per_chip = plan.fs_hz / CA_CHIP_RATE_CPS;
    let window: Vec<bool> = (0..n)
        .map(|lag| lag_in_window(space, lag, n, samples_per_chip))
        .collect();
    let lags_in_window = window.iter().filter(|&&w| w).count();
    let (peak_bin, peak_lag, peak_value) = surface_peak(&surface, n, &window);
    let peak = (peak_bin, peak_lag);
    let (noise_floor, noise_variance) =
        noise_statistics(&surface, n, bins.len(), peak, config, samples_per_chip);
    // The noise law: Gamma(K) for white noise; fewer degrees of freedom where the real noise has
    // spurs or block-to-block correlation (never more than K, so never more optimistic).
    let effective_noncoherent = detection::effective_shape(noise_floor, noise_variance)
        .min(config.noncoherent as f64)
        .max(0.5);
    let (code_offset, doppler_offset) = peak_offsets(&surface, n, bins.len(), peak);
    let step = config.doppler_step();
    let doppler_hz = bins[peak_bin] + doppler_offset * step;
    let code_phase_samples = (peak_lag as f64 + code_offset).rem_euclid(n as f64);
    let cn0_dbhz = peak_cn0_dbhz(
        peak_value as f64,
        noise_floor,
        code_offset,
        doppler_offset,
        step,
        config.coherent_ms as f64 * 1e-3,
        samples_per_chip,
    );
    let cells = bins.len() * lags_in_window;
    let threshold =
        detection::metric_threshold(config.false_alarm_probability, cells, effective_noncoherent);
    let metric = peak_value as f64 / noise_floor;
    AcquisitionResult {
        prn: space.prn,
        detected: metric > threshold,
        doppler_hz,
        code_phase_chips: code_phase_samples / samples_per_chip,
        code_phase_samples,
        cn0_dbhz,
        metric,
        threshold,
        noise_floor,
        effective_noncoherent,
        cells,
        doppler_bins_hz: bins,
        samples_per_code: n,
        surface: if config.keep_surface {
            surface
        } else {
            Vec::new()
        },
    }
}

/// The most Doppler bins × code delays one PRN's surface may hold (a 1-GiB surface of f32).
const MAX_SURFACE_CELLS: usize = 1 << 28;

/// The highest sampling rate searched, Hz (a 1-ms block is then 10⁶ samples).
const MAX_FS_HZ: f64 = 1e9;

/// Whether `x` is a number above zero and finite (false for NaN).
fn positive_finite(x: f64) -> bool {
    x > 0.0 && x.is_finite()
}

/// Whether `x` is zero or a finite number above it (false for NaN).
fn non_negative_finite(x: f64) -> bool {
    x >= 0.0 && x.is_finite()
}

fn validate(
    config: &AcquisitionConfig,
    fs_hz: f64,
    if_hz: f64,
    spaces: &[SearchSpace],
) -> Result<(), AcquisitionError> {
    let invalid = |message: String| Err(AcquisitionError::InvalidConfig(message));
    if !(1..=10).contains(&config.coherent_ms) {
        return invalid(format!(
            "coherent integration must be 1 to 10 ms, not {}",
            config.coherent_ms
        ));
    }
    if config.noncoherent == 0 || config.noncoherent > 100_000 {
        return invalid(format!(
            "the non-coherent sums must be 1 to 100000, not {}",
            config.noncoherent
        ));
    }
    if !positive_finite(config.doppler_step()) {
        return invalid(format!(
            "the Doppler step must be positive, not {}",
            config.doppler_step()
        ));
    }
    if !(config.false_alarm_probability > 0.0 && config.false_alarm_probability < 1.0) {
        return invalid(format!(
            "the false-alarm probability must be between 0 and 1, not {}",
            config.false_alarm_probability
        ));
    }
    if !(fs_hz > 2.0 * CA_CHIP_RATE_CPS && fs_hz <= MAX_FS_HZ) {
        return invalid(format!(
            "the sampling rate {fs_hz} Hz is outside what C/A code acquisition takes (more than 2.046 MHz, at most {MAX_FS_HZ} Hz)"
        ));
    }
    if !if_hz.is_finite() {
        return invalid(format!("the IF must be finite, not {if_hz} Hz"));
    }
    let samples_per_code = samples_per_code_period(fs_hz).0;
    for space in spaces {
        if ca_code(space.prn).is_none() {
            return Err(AcquisitionError::InvalidPrn(space.prn));
        }
        if !non_negative_finite(space.doppler_halfwidth_hz)
            || !non_negative_finite(space.code_halfwidth_chips)
        {
            return invalid(format!(
                "PRN {}: search half-widths must be finite and not negative",
                space.prn
            ));
        }
        if !space.doppler_center_hz.is_finite()
            || space.code_center_chips.is_some_and(|c| !c.is_finite())
        {
            return invalid(format!(
                "PRN {}: the window centres must be finite",
                space.prn
            ));
        }
        let bins = 2.0 * (space.doppler_halfwidth_hz / config.doppler_step()).floor() + 1.0;
        if bins * samples_per_code as f64 > MAX_SURFACE_CELLS as f64 {
            return invalid(format!(
                "PRN {}: {bins} Doppler bins × {samples_per_code} code delays is more than the {MAX_SURFACE_CELLS} cells a search may hold",
                space.prn
            ));
        }
    }
    Ok(())
}

/// Search each space in `spaces` over the complex samples `samples` (sampling rate `fs_hz`,
/// intermediate frequency `if_hz`), starting at the first sample.
pub fn acquire(
    samples: &[Complex32],
    fs_hz: f64,
    if_hz: f64,
    spaces: &[SearchSpace],
    config: &AcquisitionConfig,
) -> Result<Vec<AcquisitionResult>, AcquisitionError> {
    validate(config, fs_hz, if_hz, spaces)?;
    let plan = BlockPlan::new(fs_hz, if_hz, config.total_ms());
    let needed = plan.samples_needed();
    if samples.len() < needed {
        return Err(AcquisitionError::NotEnoughSamples {
            needed,
            available: samples.len(),
        });
    }
    let n = plan.samples_per_code;
    let step = config.doppler_step();

    // Group the Doppler bins of all spaces by the residual Doppler wiped in the time domain, so that
    // one set of folded window spectra serves all PRNs and all whole-FFT-bin shifts.
    let bins: Vec<Vec<f64>> = spaces.iter().map(|s| doppler_bins(s, step)).collect();
    let mut groups: BTreeMap<i64, f64> = BTreeMap::new();
    for &doppler in bins.iter().flatten() {
        let (residual, _) = plan.split_doppler(doppler);
        groups.entry(residual_key(residual)).or_insert(residual);
    }

    let folded: BTreeMap<i64, Vec<Vec<Complex32>>> = groups
        .iter()
        .map(|(&key, &residual)| {
            (
                key,
                plan.folded_spectra(samples, residual, config.coherent_ms),
            )
        })
        .collect();

    let search_one = |(space, space_bins): (&SearchSpace, Vec<f64>)| -> Result<AcquisitionResult, AcquisitionError> {
        let replica = replica_spectrum(space.prn, &plan)?;
        let mut surface = vec![0.0f32; space_bins.len() * n];
        for (row, &doppler) in surface.chunks_mut(n).zip(space_bins.iter()) {
            let (residual, shift) = plan.split_doppler(doppler);
            let windows = &folded[&residual_key(residual)];
            accumulate_row(&plan, config, windows, &replica, doppler, shift, row);
        }
        Ok(evaluate_surface(space, config, &plan, space_bins, surface))
    };
    let work: Vec<(&SearchSpace, Vec<f64>)> = spaces.iter().zip(bins).collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.threads)
        .build()
        .map_err(|e| {
            AcquisitionError::InvalidConfig(format!("cannot start worker threads: {e}"))
        })?;
    pool.install(|| work.into_par_iter().map(search_one).collect())
}

/// The key that groups Doppler bins by their residual (time-domain) Doppler, µHz.
fn residual_key(residual_hz: f64) -> i64 {
    (residual_hz * 1e6).round() as i64
}

#[cfg(test)]
mod tests;
