//! Stage 1 of block processing: per-code-period correlations of a stream with a reference-following
//! replica at a comb of code-delay offsets and at two noise delays.

use num_complex::Complex32;

use super::{CodeComb, ReplicaSegment};
use crate::codes::ca_code;
use crate::constants::CA_CODE_LENGTH;
use crate::replica::{dot3, wipe_carrier};

const PAD: usize = 2;
const TABLE: usize = 4096;
const MASK: usize = TABLE - 1;

/// Per-code-period correlations of one stream (row-major: one row per period).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PeriodCorrelations {
    /// Fractional stream index of each period's code epoch (its first chip), samples.
    pub epoch_sample: Vec<f64>,
    /// Number of samples in each period.
    pub samples: Vec<u32>,
    /// `comb.len()` correlations per period, offsets in [`CodeComb::offsets_chips`] order.
    pub values: Vec<Complex32>,
    /// The two noise correlations per period.
    pub noise: Vec<Complex32>,
}

/// Two code delays (whole chips) at which the C/A code of `prn` is uncorrelated with itself: the
/// periodic autocorrelation is −1/1023 at the shift and at both neighbours, so a sampled replica at
/// that delay sees −60 dB of the signal whatever the fractional alignment (a Gold code's other
/// values, ±63/1023 and −65/1023, are only −24 dB down). The shifts nearest 1/3 and 2/3 of the code.
pub fn quiet_shifts(prn: u8) -> Result<[usize; 2], String> {
    static CACHE: [std::sync::OnceLock<Result<[usize; 2], String>>; 38] = [const { std::sync::OnceLock::new() }; 38];
    match CACHE.get(prn as usize) {
        Some(cell) => cell.get_or_init(|| find_quiet_shifts(prn)).clone(),
        None => Err(format!("no C/A code for PRN {prn}")),
    }
}

fn find_quiet_shifts(prn: u8) -> Result<[usize; 2], String> {
    let code = ca_code(prn).ok_or_else(|| format!("no C/A code for PRN {prn}"))?;
    let n = CA_CODE_LENGTH;
    let autocorrelation: Vec<i32> = (0..n).map(|k| (0..n).map(|i| code[i] as i32 * code[(i + k) % n] as i32).sum()).collect();
    let quiet: Vec<usize> = (2..n - 1).filter(|&k| (k - 1..=k + 1).all(|j| autocorrelation[j] == -1)).collect();
    let nearest = |target: usize| quiet.iter().copied().min_by_key(|&k| k.abs_diff(target));
    match (nearest(n / 3), nearest(2 * n / 3)) {
        (Some(a), Some(b)) if a != b => Ok([a, b]),
        _ => Err(format!("PRN {prn}: no two code delays with a quiet autocorrelation")),
    }
}

/// The ±1 code of `prn` repeated over a power-of-two table, index = chip + PAD, so that the chip
/// before, after and at a noise shift (< 1023 chips) are all in range without bounds checks.
fn code_table(prn: u8) -> Result<Box<[f32; TABLE]>, String> {
    let code = ca_code(prn).ok_or_else(|| format!("no C/A code for PRN {prn}"))?;
    let mut table = Box::new([0f32; TABLE]);
    for (i, value) in table.iter_mut().enumerate() {
        *value = code[(i + CA_CODE_LENGTH - PAD) % CA_CODE_LENGTH] as f32;
    }
    Ok(table)
}

/// Correlate each of `streams` (sample slices of equal length, stream indices `first_sample`..; the
/// reference and the rover on one clock) with the replica of `prn` described by `segments` (ascending
/// starts; the last one ends at `end_sample`), one code period at a time: for every whole code period
/// inside both the samples and its segment, the carrier-wiped samples are correlated with the code
/// delayed by each offset of `comb` and by its two noise shifts. One output per stream.
///
/// A period is the span between two successive code epochs of the replica; periods are counted as
/// the tracking channel counts them (`ceil((1023 − phase)/step)` samples from each epoch), so that a
/// tracking integration is a whole number of periods. The code geometry of a period (the replicas per
/// sample, the comb's bins) is computed once and applied to every stream.
pub fn correlate_periods(
    streams: &[&[Complex32]],
    first_sample: u64,
    fs_hz: f64,
    prn: u8,
    segments: &[ReplicaSegment],
    end_sample: u64,
    comb: &CodeComb,
) -> Result<Vec<PeriodCorrelations>, String> {
    if !(fs_hz > 0.0) {
        return Err(format!("the sampling rate must be positive, not {fs_hz} Hz"));
    }
    let Some(count) = streams.first().map(|s| s.len()) else {
        return Ok(Vec::new());
    };
    if streams.iter().any(|s| s.len() != count) {
        return Err("the streams must hold the same samples (equal lengths)".into());
    }
    let table = code_table(prn)?;
    let stream_end = first_sample + count as u64;
    let mut outs = vec![PeriodCorrelations::default(); streams.len()];
    let chips = ChipTables::new(&table, comb);
    let mut work = PeriodWork::default();
    let length = CA_CODE_LENGTH as f64;
    for (i, segment) in segments.iter().enumerate() {
        let segment_end = segments.get(i + 1).map_or(end_sample, |next| next.start_sample);
        if segment_end < segment.start_sample {
            return Err(format!("replica segments must be in ascending order (segment {i})"));
        }
        if !(segment.code_rate_cps > 0.0 && segment.code_phase_chips.is_finite() && segment.carrier_freq_hz.is_finite()) {
            return Err(format!("replica segment {i} has an invalid code rate or phase"));
        }
        let step = segment.code_rate_cps / fs_hz;
        let carrier_step = segment.carrier_freq_hz / fs_hz;
        // Walk to the first code epoch at or after the segment start.
        let mut phase = segment.code_phase_chips.rem_euclid(length);
        let mut pos = segment.start_sample;
        if phase >= step {
            let n = ((length - phase) / step).ceil() as u64;
            pos += n;
            phase += n as f64 * step - length;
        }
        loop {
            let n = ((length - phase) / step).ceil().max(1.0) as u64;
            if pos + n > segment_end || pos + n > stream_end {
                break;
            }
            if pos >= first_sample {
                let o = (pos - first_sample) as usize;
                let elapsed = (pos - segment.start_sample) as f64;
                let start_cycles = (segment.carrier_cycles + elapsed * carrier_step).rem_euclid(1.0);
                process_period(&mut work, streams, o..o + n as usize, phase, step, start_cycles, carrier_step, comb, &chips, &mut outs);
                for out in outs.iter_mut() {
                    out.epoch_sample.push(pos as f64 - phase / step);
                    out.samples.push(n as u32);
                }
            }
            pos += n;
            phase += n as f64 * step - length;
        }
    }
    Ok(outs)
}

/// The ±1 chip values of a PRN's prompt and noise replicas, and its chip transitions.
struct ChipTables {
    prompt: Vec<f32>,
    noise_a: Vec<f32>,
    noise_b: Vec<f32>,
    /// c[m−1] − c[m] and c[m+1] − c[m] (cyclic): 0 or ±2.
    before: Vec<f32>,
    after: Vec<f32>,
}

impl ChipTables {
    fn new(table: &[f32; TABLE], comb: &CodeComb) -> Self {
        let [shift_a, shift_b] = comb.noise_shifts;
        let at = |m: usize| table[(m + PAD) & MASK];
        let chips = 0..CA_CODE_LENGTH;
        ChipTables {
            prompt: chips.clone().map(at).collect(),
            noise_a: chips.clone().map(|m| at(m + shift_a)).collect(),
            noise_b: chips.clone().map(|m| at(m + shift_b)).collect(),
            before: chips.clone().map(|m| table[m + PAD - 1] - at(m)).collect(),
            after: chips.map(|m| table[m + PAD + 1] - at(m)).collect(),
        }
    }
}

/// Samples per overlapping store when the per-sample replicas are filled chip by chip.
const FILL: usize = 8;

/// The code geometry of one period, shared by the streams, and the per-stream work buffers.
///
/// The prompt and the two noise replicas are laid out per sample, each value twice (to line up with
/// the real and imaginary parts of a complex sample), so that their correlations are plain dot
/// products with the carrier-wiped samples (`replica::dot3`). A replica delayed by i·s chips differs
/// from the prompt only on the first samples of a chip m that follows a transition, those with
/// fraction u < i·s, by (c[m−1] − c[m])·y; so bin j of `later` collects (c[m−1] − c[m])·y for u in
/// [j·s, (j+1)·s), and the delayed correlations are the prompt plus prefix sums of the bins. Likewise
/// `earlier` collects (c[m+1] − c[m])·y for 1 − u in [j·s, (j+1)·s) from the last samples of a chip
/// before a transition.
#[derive(Default)]
struct PeriodWork {
    /// First sample of each chip, and the period's length (1024 entries).
    bounds: Vec<u32>,
    code: Vec<f32>,
    noise_a: Vec<f32>,
    noise_b: Vec<f32>,
    /// (sample, bin, weight) of the samples that enter the later and the earlier bins.
    later: Vec<(u32, u32, f32)>,
    earlier: Vec<(u32, u32, f32)>,
    /// Carrier-wiped samples of the stream being correlated.
    wiped: Vec<Complex32>,
}

impl PeriodWork {
    #[inline(always)]
    fn build(&mut self, n: usize, phase: f64, step: f64, comb: &CodeComb, chips: &ChipTables) {
        let sides = comb.steps_per_side;
        let s = comb.step_chips;
        let inv_s = 1.0 / s;
        let span = sides as f64 * s;
        let inv_step = 1.0 / step;
        let last_bin = sides.saturating_sub(1) as u32;
        for buffer in [&mut self.code, &mut self.noise_a, &mut self.noise_b] {
            buffer.resize(2 * (n + FILL), 0.0);
        }
        // Chip m covers samples bounds[m]..bounds[m + 1]: the first sample whose code phase reaches m
        // (phase is in [0, step), so chip 0 starts at sample 0). Increasing in m by construction.
        self.bounds.resize(CA_CODE_LENGTH + 1, 0);
        self.bounds[0] = 0;
        for m in 1..CA_CODE_LENGTH {
            self.bounds[m] = ((((m as f64) - phase) * inv_step).ceil() as u32).min(n as u32);
        }
        self.bounds[CA_CODE_LENGTH] = n as u32;
        let (code, noise_a, noise_b) = (self.code.as_mut_ptr(), self.noise_a.as_mut_ptr(), self.noise_b.as_mut_ptr());
        self.later.clear();
        self.earlier.clear();
        for m in 0..CA_CODE_LENGTH {
            let (a, b) = (self.bounds[m] as usize, self.bounds[m + 1] as usize);
            // Fill chip m's samples FILL at a time; the next chip overwrites the overhang.
            let (c, na, nb) = (chips.prompt[m], chips.noise_a[m], chips.noise_b[m]);
            let mut k = a;
            while k < b {
                // SAFETY: k < b ≤ n and the buffers hold 2·(n + FILL) values, so 2k + 2·FILL fits.
                unsafe {
                    std::ptr::write_unaligned(code.add(2 * k) as *mut [f32; 2 * FILL], [c; 2 * FILL]);
                    std::ptr::write_unaligned(noise_a.add(2 * k) as *mut [f32; 2 * FILL], [na; 2 * FILL]);
                    std::ptr::write_unaligned(noise_b.add(2 * k) as *mut [f32; 2 * FILL], [nb; 2 * FILL]);
                }
                k += FILL;
            }
            if sides == 0 || b == a {
                continue;
            }
            let w = chips.before[m];
            if w != 0.0 {
                let mut u = phase + a as f64 * step - m as f64;
                let mut k = a;
                while k < b && u < span {
                    self.later.push((k as u32, ((u * inv_s) as u32).min(last_bin), w));
                    k += 1;
                    u += step;
                }
            }
            let w = chips.after[m];
            if w != 0.0 {
                let mut v = (m + 1) as f64 - (phase + (b - 1) as f64 * step);
                let mut k = b;
                while k > a && v < span {
                    self.earlier.push(((k - 1) as u32, ((v * inv_s) as u32).min(last_bin), w));
                    k -= 1;
                    v += step;
                }
            }
        }
    }

    /// Append the comb's correlations and the noise correlations of `self.wiped` to `out`.
    #[inline(always)]
    fn correlate(&self, comb: &CodeComb, out: &mut PeriodCorrelations) {
        let n = self.wiped.len();
        let [prompt, noise_a, noise_b] = dot3(&self.wiped, &self.code[..2 * n], &self.noise_a[..2 * n], &self.noise_b[..2 * n]);
        let sides = comb.steps_per_side;
        let zero = Complex32::new(0.0, 0.0);
        let mut later = vec![zero; sides.max(1)];
        let mut earlier = vec![zero; sides.max(1)];
        for &(k, j, w) in &self.later {
            later[j as usize] += self.wiped[k as usize] * w;
        }
        for &(k, j, w) in &self.earlier {
            earlier[j as usize] += self.wiped[k as usize] * w;
        }
        // Offsets −sides·s .. −s (earlier replicas), 0, s .. sides·s (later replicas).
        let start = out.values.len();
        out.values.resize(start + comb.len(), zero);
        let row = &mut out.values[start..];
        row[sides] = prompt;
        let (mut up, mut down) = (prompt, prompt);
        for i in 1..=sides {
            up += later[i - 1];
            down += earlier[i - 1];
            row[sides + i] = up;
            row[sides - i] = down;
        }
        out.noise.push(noise_a);
        out.noise.push(noise_b);
    }
}

/// One period of every stream: the geometry once, then wipe and correlate each stream (compiled for
/// AVX2 and FMA where the processor has them, chosen at run time).
#[allow(clippy::too_many_arguments)]
fn process_period(work: &mut PeriodWork, streams: &[&[Complex32]], range: std::ops::Range<usize>, phase: f64, step: f64,
                  start_cycles: f64, carrier_step: f64, comb: &CodeComb, chips: &ChipTables, outs: &mut [PeriodCorrelations]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the features the function is compiled for were just detected.
            unsafe { process_period_avx2(work, streams, range, phase, step, start_cycles, carrier_step, comb, chips, outs) };
            return;
        }
    }
    process_period_portable(work, streams, range, phase, step, start_cycles, carrier_step, comb, chips, outs);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
unsafe fn process_period_avx2(work: &mut PeriodWork, streams: &[&[Complex32]], range: std::ops::Range<usize>, phase: f64, step: f64,
                              start_cycles: f64, carrier_step: f64, comb: &CodeComb, chips: &ChipTables, outs: &mut [PeriodCorrelations]) {
    process_period_portable(work, streams, range, phase, step, start_cycles, carrier_step, comb, chips, outs);
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn process_period_portable(work: &mut PeriodWork, streams: &[&[Complex32]], range: std::ops::Range<usize>, phase: f64, step: f64,
                  start_cycles: f64, carrier_step: f64, comb: &CodeComb, chips: &ChipTables, outs: &mut [PeriodCorrelations]) {
    work.build(range.len(), phase, step, comb, chips);
    let mut wiped = std::mem::take(&mut work.wiped);
    for (samples, out) in streams.iter().zip(outs.iter_mut()) {
        wipe_carrier(&samples[range.clone()], start_cycles, carrier_step, &mut wiped);
        work.wiped = wiped;
        work.correlate(comb, out);
        wiped = std::mem::take(&mut work.wiped);
    }
    work.wiped = wiped;
}
