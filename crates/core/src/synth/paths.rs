//! The simulator's IF engine: received signal paths described by smooth parameter tracks, summed
//! with complex white Gaussian noise into IF samples, in pieces of any length with identical results.
//!
//! # Signal model
//!
//! Sample n of a stream is at t = n/fs (the stream's sample clock). A [`PathTrack`] (a satellite's
//! direct path or one of its reflections) gives, at track epochs t_k = t0 + k·dt,
//!
//! - `code_chips[k]`: the continuous count of transmitted chips received at t_k (arbitrary origin,
//!   increasing at ≈1.023 Mchip/s). The chip on air is `code[floor(code_chips) mod 1023]`; the data
//!   bit index is `floor((code_chips − bit_origin_chips) / 20460)`, and bit index i has the value
//!   `bits[i − bits_first_index]`.
//! - `carrier_cycles[k]`: the path's carrier phase in cycles relative to the IF carrier;
//! - `amplitude[k]`: linear amplitude (noise has σ = `noise_sigma` per complex sample, so
//!   A² = 10^(C/N0/10)·σ²/fs).
//!
//! and the path contributes `A(t)·c(t)·d(t)·exp(j2π(f_IF·t + carrier_cycles(t)))`. Consequently a
//! C/A code epoch begins where `code_chips` is a multiple of 1023: with `code_chips(0) = c0` at the
//! first sample, the code delay (chips after sample 0 at which an epoch begins, the convention of
//! the acquisition) is `(−c0) mod 1023`, and the Doppler is `d carrier_cycles / dt`.
//!
//! # Interpolation and the phasor scheme
//!
//! `code_chips` and `carrier_cycles` are interpolated by cubic Hermite splines whose tangents are
//! central differences (one-sided second-order differences at the two ends), so that a quadratic
//! track (constant acceleration) is reproduced exactly and the error of a smooth track is O(dt³·x‴);
//! `amplitude` is interpolated linearly. Each track interval is cut into segments of at most 1 ms
//! whose boundaries are the samples b(m) = ceil((t0 + m·h)·fs) (h = dt / ⌈dt / 1 ms⌉). The splines are
//! evaluated exactly (f64) at each boundary; inside a segment phase, chip count and amplitude
//! advance linearly (the chord between the boundary values), so the only approximation is the chord:
//! |error| ≤ x″·h²/8 (6.6e-6 cycles for 10 m/s², h = 1 ms). The carrier phasor of a sample is
//! P_b·T_j with T_j = S^j (j < 64) a per-segment table of powers of the per-sample rotation S and P_b
//! the block phasor, rotated by S^64 from the exact start phase: no sin/cos and no division per
//! sample. The chip count runs in fixed point (40 fractional bits) over a table of the code repeated
//! four times (no modulo), and the one possible data-bit edge of a segment is found once. Every
//! sample's value is a function of its segment alone, so pieces equal the whole.
//!
//! Samples before t0 or at or after the last epoch (outside the span of a path's track) receive
//! nothing from that path. A data bit that is needed but outside `bits` is an error; empty `bits`
//! means no data modulation.
//!
//! # Noise
//!
//! Complex white Gaussian noise of variance σ² (σ²/2 per component), from the crate's xoshiro
//! generator keyed by (seed, stream_id, block of 4096 samples): n = σ·sqrt(−ln u₁)·exp(j2πu₂)
//! (Box–Muller, both outputs as one complex sample), u₁ of 53 bits and u₂ a 20-bit angle whose
//! exp is the product of two 1024-entry tables (4× faster than f64 sin/cos).

use num_complex::{Complex32, Complex64};

use crate::codes::ca_code;
use crate::constants::{CA_CODE_LENGTH, CODE_PERIODS_PER_BIT};
use crate::rng::{hash3, Rng};

/// Chips in one LNAV data bit (20 code periods).
pub const CHIPS_PER_BIT: f64 = (CA_CODE_LENGTH * CODE_PERIODS_PER_BIT) as f64;
/// Longest segment over which phase and chip count advance linearly, s.
pub const MAX_SEGMENT_S: f64 = 1e-3;
/// Length of the table of per-sample rotations (the phasor is restarted from it every block).
const PHASOR_BLOCK: usize = 64;
/// The block offsets 0, 1, ... as f32 (exact), so that the amplitude ramp vectorizes.
const OFFSETS: [f32; PHASOR_BLOCK] = {
    let mut table = [0f32; PHASOR_BLOCK];
    let mut k = 0;
    while k < PHASOR_BLOCK {
        table[k] = k as f32;
        k += 1;
    }
    table
};
/// Length of the repeated code table (4 periods and a few chips), so that a segment's chip index
/// needs no wrap; a power of two, so that the index mask removes the bounds check.
const CODE_TABLE: usize = 4096;
/// Fractional bits of the fixed-point chip count of the fast path.
const FIXED_BITS: u32 = 40;
const FIXED_ONE: u64 = 1 << FIXED_BITS;
/// Noise generators are keyed per block of this many samples.
const NOISE_BLOCK: u64 = 4096;
/// Domain tag of the noise keys.
const NOISE_TAG: u64 = 0x7061_7468_6e6f_6973;

/// One received signal path, described at track epochs t_k = t0_s + k·dt_s (see the module notes).
#[derive(Clone, Debug, PartialEq)]
pub struct PathTrack {
    pub prn: u8,
    /// Time of the first track epoch on the stream's sample clock, s.
    pub t0_s: f64,
    /// Track epoch spacing, s (1 ms by default in the simulator).
    pub dt_s: f64,
    /// Received transmitted-chip count at each epoch, chips.
    pub code_chips: Vec<f64>,
    /// Carrier phase relative to the IF carrier at each epoch, cycles.
    pub carrier_cycles: Vec<f64>,
    /// Linear amplitude at each epoch (noise has σ = noise_sigma per complex sample).
    pub amplitude: Vec<f32>,
    /// Navigation data bits (±1); empty: no data modulation.
    pub bits: Vec<i8>,
    /// Data-bit index of `bits[0]`.
    pub bits_first_index: i64,
    /// Chip count at which data bit 0 begins, chips.
    pub bit_origin_chips: f64,
}

/// Sampling and noise of one antenna's front end.
#[derive(Clone, Debug, PartialEq)]
pub struct FrontEndConfig {
    pub fs_hz: f64,
    pub if_hz: f64,
    /// Noise standard deviation per complex sample (σ²/2 per component); 0: no noise.
    pub noise_sigma: f64,
    pub seed: u64,
    /// Keys the noise: streams of the same seed with different ids have independent noise.
    pub stream_id: u64,
}

/// Cubic Hermite interpolation of `y` (uniform epochs) at fractional epoch `u` (0 at the first
/// epoch); tangents are central differences, second-order one-sided at the ends; two epochs give
/// linear interpolation. Outside [0, len−1] the end intervals are extrapolated.
pub fn hermite(y: &[f64], u: f64) -> f64 {
    let n = y.len();
    debug_assert!(n >= 2);
    let k = (u.floor().max(0.0) as usize).min(n - 2);
    let s = u - k as f64;
    let d = y[k + 1] - y[k];
    if n == 2 {
        return y[k] + s * d;
    }
    let tangent = |i: usize| -> f64 {
        if i == 0 {
            (-3.0 * y[0] + 4.0 * y[1] - y[2]) * 0.5
        } else if i == n - 1 {
            (3.0 * y[n - 1] - 4.0 * y[n - 2] + y[n - 3]) * 0.5
        } else {
            (y[i + 1] - y[i - 1]) * 0.5
        }
    };
    let (m0, m1) = (tangent(k), tangent(k + 1));
    let s2 = s * s;
    let s3 = s2 * s;
    // y_k·h00 + y_k+1·h01 written as y_k + d·h01 to keep the precision of large chip counts.
    y[k] + d * (3.0 * s2 - 2.0 * s3) + m0 * (s3 - 2.0 * s2 + s) + m1 * (s3 - s2)
}

/// Linear interpolation of `y` at fractional epoch `u` (extrapolating the end intervals).
fn linear(y: &[f32], u: f64) -> f64 {
    let k = (u.floor().max(0.0) as usize).min(y.len() - 2);
    let s = u - k as f64;
    y[k] as f64 + s * (y[k + 1] as f64 - y[k] as f64)
}

impl PathTrack {
    /// Number of track epochs.
    pub fn len(&self) -> usize {
        self.code_chips.len()
    }

    /// Whether the track has no epochs.
    pub fn is_empty(&self) -> bool {
        self.code_chips.is_empty()
    }

    /// Time of the last track epoch, s.
    pub fn t_end_s(&self) -> f64 {
        self.t0_s + (self.len().saturating_sub(1)) as f64 * self.dt_s
    }

    /// The interpolated chip count at time `t` (s), chips.
    pub fn code_chips_at(&self, t: f64) -> f64 {
        hermite(&self.code_chips, (t - self.t0_s) / self.dt_s)
    }

    /// The interpolated carrier phase at time `t` (s), cycles.
    pub fn carrier_cycles_at(&self, t: f64) -> f64 {
        hermite(&self.carrier_cycles, (t - self.t0_s) / self.dt_s)
    }

    /// The interpolated amplitude at time `t` (s).
    pub fn amplitude_at(&self, t: f64) -> f64 {
        linear(&self.amplitude, (t - self.t0_s) / self.dt_s)
    }

    fn validate(&self, index: usize) -> Result<(), String> {
        let n = self.len();
        if self.carrier_cycles.len() != n || self.amplitude.len() != n {
            return Err(format!(
                "path {index} (PRN {}): code_chips, carrier_cycles and amplitude differ in length ({}, {}, {})",
                self.prn,
                n,
                self.carrier_cycles.len(),
                self.amplitude.len()
            ));
        }
        if n < 2 {
            return Err(format!(
                "path {index} (PRN {}): a track needs at least 2 epochs, not {n}",
                self.prn
            ));
        }
        if !(self.dt_s > 0.0 && self.dt_s.is_finite() && self.t0_s.is_finite()) {
            return Err(format!(
                "path {index} (PRN {}): t0_s must be finite and dt_s positive (t0_s {}, dt_s {})",
                self.prn, self.t0_s, self.dt_s
            ));
        }
        let finite = self
            .code_chips
            .iter()
            .chain(self.carrier_cycles.iter())
            .all(|v| v.is_finite())
            && self.amplitude.iter().all(|v| v.is_finite())
            && self.bit_origin_chips.is_finite();
        if !finite {
            return Err(format!(
                "path {index} (PRN {}): the track holds a NaN or infinite value",
                self.prn
            ));
        }
        if let Some(bad) = self.bits.iter().position(|&b| b != 1 && b != -1) {
            return Err(format!(
                "path {index} (PRN {}): bits must be ±1, bits[{bad}] is {}",
                self.prn, self.bits[bad]
            ));
        }
        Ok(())
    }
}

/// The state of the path at a segment boundary.
#[derive(Clone, Copy)]
struct Node {
    sample: i64,
    code_chips: f64,
    carrier_cycles: f64,
    amplitude: f64,
}

/// A path prepared for synthesis: the segment grid and the extended code.
struct Prepared<'a> {
    index: usize,
    track: &'a PathTrack,
    code: Vec<f32>,
    /// Segment length, s, and the number of segments.
    h: f64,
    segments: i64,
    fs_hz: f64,
}

impl<'a> Prepared<'a> {
    fn new(index: usize, track: &'a PathTrack, fs_hz: f64) -> Result<Self, String> {
        track.validate(index)?;
        let one = ca_code(track.prn)
            .ok_or_else(|| format!("path {index}: PRN {} has no C/A code", track.prn))?;
        let code: Vec<f32> = (0..CODE_TABLE)
            .map(|i| one[i % CA_CODE_LENGTH] as f32)
            .collect();
        let per_interval = ((track.dt_s / MAX_SEGMENT_S) - 1e-9).ceil().max(1.0);
        let h = track.dt_s / per_interval;
        let segments = (track.len() as i64 - 1) * per_interval as i64;
        Ok(Prepared {
            index,
            track,
            code,
            h,
            segments,
            fs_hz,
        })
    }

    /// First sample of segment m: ceil((t0 + m·h)·fs).
    fn boundary(&self, m: i64) -> i64 {
        ((self.track.t0_s + m as f64 * self.h) * self.fs_hz).ceil() as i64
    }

    fn node(&self, m: i64) -> Node {
        let sample = self.boundary(m);
        let t = sample as f64 / self.fs_hz;
        Node {
            sample,
            code_chips: self.track.code_chips_at(t),
            carrier_cycles: self.track.carrier_cycles_at(t),
            amplitude: self.track.amplitude_at(t),
        }
    }

    /// The segment containing sample n (clamped to the track's segments).
    fn segment_of(&self, n: i64) -> i64 {
        let estimate = ((n as f64 / self.fs_hz - self.track.t0_s) / self.h).floor();
        let mut m = estimate.clamp(0.0, (self.segments - 1) as f64) as i64;
        while m > 0 && self.boundary(m) > n {
            m -= 1;
        }
        while m < self.segments - 1 && self.boundary(m + 1) <= n {
            m += 1;
        }
        m
    }

    fn bit(&self, index: i64, sample: i64) -> Result<f32, String> {
        let t = self.track;
        let offset = index - t.bits_first_index;
        if offset < 0 || offset >= t.bits.len() as i64 {
            return Err(format!(
                "path {} (PRN {}): sample {sample} needs data bit {index}, but the bits cover {} to {}",
                self.index,
                t.prn,
                t.bits_first_index,
                t.bits_first_index + t.bits.len() as i64 - 1
            ));
        }
        Ok(t.bits[offset as usize] as f32)
    }

    /// Add the path to `out`, which holds samples first..first + out.len().
    fn add_to(
        &self,
        out: &mut [Complex32],
        first: i64,
        phase_per_sample_if: f64,
    ) -> Result<(), String> {
        let end = first + out.len() as i64;
        if self.segments < 1 || end <= self.boundary(0) || first >= self.boundary(self.segments) {
            return Ok(());
        }
        let mut m = self.segment_of(first.max(self.boundary(0)));
        let mut start = self.node(m);
        let mut table_re = [0f32; PHASOR_BLOCK];
        let mut table_im = [0f32; PHASOR_BLOCK];
        while m < self.segments && start.sample < end {
            let stop = self.node(m + 1);
            let length = stop.sample - start.sample;
            if length > 0 && (start.amplitude != 0.0 || stop.amplitude != 0.0) {
                let lo = first.max(start.sample);
                let hi = end.min(stop.sample);
                if lo < hi {
                    self.segment(
                        &start,
                        &stop,
                        length,
                        lo,
                        hi,
                        first,
                        out,
                        phase_per_sample_if,
                        &mut table_re,
                        &mut table_im,
                    )?;
                }
            }
            start = stop;
            m += 1;
        }
        Ok(())
    }

    /// One segment [start.sample, stop.sample), written for samples lo..hi: the carrier and code
    /// chords of the segment, then the samples by the fast path (fixed-point chip count, at most one
    /// bit edge) where it covers the segment, else by the general path.
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn segment(
        &self,
        start: &Node,
        stop: &Node,
        length: i64,
        lo: i64,
        hi: i64,
        first: i64,
        out: &mut [Complex32],
        phase_per_sample_if: f64,
        table_re: &mut [f32; PHASOR_BLOCK],
        table_im: &mut [f32; PHASOR_BLOCK],
    ) -> Result<(), String> {
        let inverse = 1.0 / length as f64;
        let (block_phasor, block_step, first_block) = carrier_blocks(
            start,
            stop,
            inverse,
            lo,
            phase_per_sample_if,
            table_re,
            table_im,
        );
        let work = SegmentWork {
            start: start.sample,
            lo,
            hi,
            first,
            block_phasor,
            block_step,
            first_block,
            chip_step: (stop.code_chips - start.code_chips) * inverse,
            start_chips: start.code_chips,
            amp0: start.amplitude,
            amp_step: (stop.amplitude - start.amplitude) * inverse,
            table_re,
            table_im,
        };
        // The choice of path depends on the segment alone (not on lo..hi), so pieces equal the whole.
        match self.fixed_point_code(&work, length) {
            Some(code) => self.add_fast(&work, &code, out),
            None => self.add_general(&work, out),
        }
    }

    /// The fast path's code state: the chip count in fixed point (40 fractional bits) indexes the
    /// repeated code without a wrap, and the bit phase reaches at most one bit edge in the segment;
    /// None where the segment's chord does not allow it (a chip count that decreases, runs past the
    /// table or spans more than one bit edge).
    fn fixed_point_code(&self, work: &SegmentWork, length: i64) -> Option<FixedPointCode> {
        let chip0 = work.start_chips.rem_euclid(CA_CODE_LENGTH as f64);
        let since_origin = work.start_chips - self.track.bit_origin_chips;
        let bit0_index = (since_origin / CHIPS_PER_BIT).floor();
        let bit_phase0 = (since_origin - bit0_index * CHIPS_PER_BIT).clamp(0.0, CHIPS_PER_BIT);
        let last_offset = (length - 1) as u64;
        let to_fixed = |x: f64| (x * FIXED_ONE as f64) as u64;
        let chip_fx = to_fixed(chip0);
        let step_fx = if (0.0..1024.0).contains(&work.chip_step) {
            to_fixed(work.chip_step)
        } else {
            u64::MAX
        };
        let bit_fx = to_fixed(bit_phase0);
        let bit_limit = CHIPS_PER_BIT as u64 * FIXED_ONE;
        let span = step_fx.checked_mul(last_offset)?;
        let fits = chip_fx
            .checked_add(span)
            .is_some_and(|v| v < (self.code.len() as u64 - 5) * FIXED_ONE)
            && bit_fx.checked_add(span).is_some_and(|v| v < 2 * bit_limit);
        // First offset in the segment of the next data bit.
        let edge = if bit_fx >= bit_limit {
            0
        } else if step_fx == 0 {
            u64::MAX
        } else {
            (bit_limit - bit_fx).div_ceil(step_fx)
        };
        fits.then_some(FixedPointCode {
            chip_fx,
            step_fx,
            edge,
            bit0_index: bit0_index as i64,
        })
    }

    /// The fast path: per block of PHASOR_BLOCK samples, the code chips by table look-up, then ×
    /// data bit × amplitude × the carrier phasor P_b·T_j, accumulated; the block is split at the bit
    /// edge so that each part has one sign.
    fn add_fast(
        &self,
        work: &SegmentWork,
        fixed: &FixedPointCode,
        out: &mut [Complex32],
    ) -> Result<(), String> {
        let (start, lo, hi) = (work.start, work.lo, work.hi);
        let t = self.track;
        let (sign0, sign1) = if t.bits.is_empty() {
            (1.0f32, 1.0f32)
        } else {
            let s0 = self.bit(fixed.bit0_index, lo)?;
            let s1 = if fixed.edge <= (hi - 1 - start) as u64 {
                self.bit(fixed.bit0_index + 1, hi - 1)?
            } else {
                s0
            };
            (s0, s1)
        };
        let code = &self.code[..CODE_TABLE];
        let (amp0, amp_step) = (work.amp0 as f32, work.amp_step as f32);
        let mut gains = [0f32; PHASOR_BLOCK];
        let mut block_phasor = work.block_phasor;
        let mut i = (lo - start) as usize; // offset within the segment
        let mut block = work.first_block;
        while start + (i as i64) < hi {
            let j0 = i - block * PHASOR_BLOCK;
            let j1 = PHASOR_BLOCK.min((hi - start) as usize - block * PHASOR_BLOCK);
            let n = j1 - j0;
            // Pass 1: the code chip of each sample (a table look-up).
            let mut fx = fixed.chip_fx + i as u64 * fixed.step_fx;
            for g in gains[..n].iter_mut() {
                *g = code[(fx >> FIXED_BITS) as usize & (CODE_TABLE - 1)];
                fx += fixed.step_fx;
            }
            // Pass 2: × data bit × amplitude × the carrier phasor, accumulated.
            let (pr, pi) = (block_phasor.re as f32, block_phasor.im as f32);
            let base = (start + i as i64 - work.first) as usize;
            let split = (fixed.edge.saturating_sub(i as u64)).min(n as u64) as usize;
            let offset0 = i as f32;
            for (range, sign) in [(0..split, sign0), (split..n, sign1)] {
                let dst = &mut out[base + range.start..base + range.end];
                let (tr, ti) = (
                    &work.table_re[j0 + range.start..j0 + range.end],
                    &work.table_im[j0 + range.start..j0 + range.end],
                );
                let (g, kf) = (&gains[range.clone()], &OFFSETS[range.clone()]);
                let (amp0, amp_step) = (amp0 * sign, amp_step * sign);
                for k in 0..dst.len() {
                    let gain = g[k] * (amp0 + (offset0 + kf[k]) * amp_step);
                    let re = pr * tr[k] - pi * ti[k];
                    let im = pr * ti[k] + pi * tr[k];
                    dst[k].re += re * gain;
                    dst[k].im += im * gain;
                }
            }
            i += n;
            block += 1;
            block_phasor *= work.block_step;
        }
        Ok(())
    }

    /// The general path (a chip count that decreases or spans a bit in a way the fast path does not
    /// cover): per-sample modulo and bit look-up.
    fn add_general(&self, work: &SegmentWork, out: &mut [Complex32]) -> Result<(), String> {
        let (start, hi) = (work.start, work.hi);
        let t = self.track;
        let mut block_phasor = work.block_phasor;
        let mut i = work.lo - start;
        let mut block = work.first_block;
        while start + i < hi {
            let j0 = (i as usize) - block * PHASOR_BLOCK;
            let j1 = PHASOR_BLOCK.min((hi - start) as usize - block * PHASOR_BLOCK);
            for j in j0..j1 {
                let offset = (block * PHASOR_BLOCK + j) as f64;
                let n = start + offset as i64;
                let chips = work.start_chips + offset * work.chip_step;
                let chip =
                    (chips.rem_euclid(CA_CODE_LENGTH as f64) as usize).min(CA_CODE_LENGTH - 1);
                let sign = if t.bits.is_empty() {
                    1.0
                } else {
                    self.bit(
                        ((chips - t.bit_origin_chips) / CHIPS_PER_BIT).floor() as i64,
                        n,
                    )?
                };
                let level = self.code[chip] * sign * (work.amp0 + offset * work.amp_step) as f32;
                let p =
                    block_phasor * Complex64::new(work.table_re[j] as f64, work.table_im[j] as f64);
                out[(n - work.first) as usize] +=
                    Complex32::new(p.re as f32 * level, p.im as f32 * level);
            }
            i += (j1 - j0) as i64;
            block += 1;
            block_phasor *= work.block_step;
        }
        Ok(())
    }
}

/// What the two paths of `Prepared::segment` share: the segment's first sample `start`, the samples
/// lo..hi written into the output that begins at sample `first`, the carrier (the phasor P_b of block
/// `first_block`, the block step S^PHASOR_BLOCK and the per-sample tables T_j), and the chords of the
/// chip count and the amplitude.
struct SegmentWork<'a> {
    start: i64,
    lo: i64,
    hi: i64,
    first: i64,
    block_phasor: Complex64,
    block_step: Complex64,
    first_block: usize,
    chip_step: f64,
    start_chips: f64,
    amp0: f64,
    amp_step: f64,
    table_re: &'a [f32; PHASOR_BLOCK],
    table_im: &'a [f32; PHASOR_BLOCK],
}

/// The fast path's code state (see `Prepared::fixed_point_code`): the chip count at the segment's
/// start and its step, 40-bit fixed point; the first offset of the next data bit; the data bit at the
/// start.
struct FixedPointCode {
    chip_fx: u64,
    step_fx: u64,
    edge: u64,
    bit0_index: i64,
}

/// The carrier of a segment: the exact phase at its first sample and the per-sample step of the
/// chord, as the tables T_j = S^j (j < PHASOR_BLOCK) of the step phasor S, the block step
/// S^PHASOR_BLOCK, and the phasor P_b of the block that holds sample `lo`, its index b.
#[allow(clippy::too_many_arguments)]
fn carrier_blocks(
    start: &Node,
    stop: &Node,
    inverse: f64,
    lo: i64,
    phase_per_sample_if: f64,
    table_re: &mut [f32; PHASOR_BLOCK],
    table_im: &mut [f32; PHASOR_BLOCK],
) -> (Complex64, Complex64, usize) {
    let tau = std::f64::consts::TAU;
    let phase0 = (start.sample as f64 * phase_per_sample_if).rem_euclid(1.0)
        + start.carrier_cycles.rem_euclid(1.0);
    let phase_step = phase_per_sample_if + (stop.carrier_cycles - start.carrier_cycles) * inverse;
    let step = Complex64::from_polar(1.0, tau * phase_step);
    let mut power = Complex64::new(1.0, 0.0);
    for j in 0..PHASOR_BLOCK {
        table_re[j] = power.re as f32;
        table_im[j] = power.im as f32;
        power *= step;
    }
    let block_step = power; // S^PHASOR_BLOCK
    let mut block_phasor = Complex64::from_polar(1.0, tau * phase0);
    let first_block = ((lo - start.sample) as usize) / PHASOR_BLOCK;
    for _ in 0..first_block {
        block_phasor *= block_step;
    }
    (block_phasor, block_step, first_block)
}

/// Half the bits of the noise's uniform angle (the angle has 2^20 values).
const ANGLE_HALF_BITS: u32 = 10;

/// exp(j2πk/2^10) and exp(j2πk/2^20) for k < 2^10.
fn angle_tables() -> &'static (Vec<Complex32>, Vec<Complex32>) {
    static TABLES: std::sync::OnceLock<(Vec<Complex32>, Vec<Complex32>)> =
        std::sync::OnceLock::new();
    TABLES.get_or_init(|| {
        let n = 1usize << ANGLE_HALF_BITS;
        let table = |scale: f64| -> Vec<Complex32> {
            (0..n)
                .map(|k| {
                    let (s, c) = (std::f64::consts::TAU * k as f64 * scale).sin_cos();
                    Complex32::new(c as f32, s as f32)
                })
                .collect()
        };
        (table(1.0 / n as f64), table(1.0 / (n * n) as f64))
    })
}

/// Add complex white Gaussian noise of variance σ² (σ²/2 per component) to `out`, which holds
/// samples first..first + out.len() of the stream keyed by (seed, stream_id).
pub fn add_noise(
    out: &mut [Complex32],
    noise_sigma: f64,
    seed: u64,
    stream_id: u64,
    first_sample: u64,
) {
    if noise_sigma <= 0.0 {
        return;
    }
    let key = hash3(seed, NOISE_TAG, stream_id);
    let sigma = noise_sigma;
    let end = first_sample + out.len() as u64;
    let mut index = first_sample;
    while index < end {
        let block = index / NOISE_BLOCK;
        let mut rng = Rng::new(hash3(key, block, 0));
        for _ in 0..(index - block * NOISE_BLOCK) * 2 {
            rng.next_u64();
        }
        let block_end = ((block + 1) * NOISE_BLOCK).min(end);
        let dst = &mut out[(index - first_sample) as usize..(block_end - first_sample) as usize];
        let (coarse, fine) = angle_tables();
        for value in dst.iter_mut() {
            let u1 = ((rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64);
            let radius = (sigma * (-u1.ln()).sqrt()) as f32;
            // exp(j2πu₂) for a 20-bit uniform angle u₂, as the product of two table entries.
            let angle = (rng.next_u64() >> 44) as usize;
            let unit =
                coarse[angle >> ANGLE_HALF_BITS] * fine[angle & ((1 << ANGLE_HALF_BITS) - 1)];
            *value += unit * radius;
        }
        index = block_end;
    }
}

/// `count` IF samples from sample index `first_sample` on: the sum of the paths plus complex white
/// Gaussian noise of variance σ² per sample. Any split of a stream into calls gives the same samples
/// bit for bit. Samples outside a path's track span [t0, t_last) get nothing from it.
pub fn synthesize_paths(
    paths: &[PathTrack],
    config: &FrontEndConfig,
    first_sample: u64,
    count: usize,
) -> Result<Vec<Complex32>, String> {
    if !(config.fs_hz > 0.0 && config.fs_hz.is_finite()) {
        return Err(format!(
            "the sampling rate must be positive, not {} Hz",
            config.fs_hz
        ));
    }
    if !config.if_hz.is_finite() || config.noise_sigma.is_nan() || config.noise_sigma < 0.0 {
        return Err(format!(
            "the IF must be finite and the noise sigma not negative (if_hz {}, noise_sigma {})",
            config.if_hz, config.noise_sigma
        ));
    }
    if first_sample > (1u64 << 52) {
        return Err(format!(
            "first_sample {first_sample} is beyond the exact range of the sample clock (2^52)"
        ));
    }
    let prepared = paths
        .iter()
        .enumerate()
        .map(|(i, p)| Prepared::new(i, p, config.fs_hz))
        .collect::<Result<Vec<_>, String>>()?;
    let mut out = vec![Complex32::new(0.0, 0.0); count];
    let phase_per_sample_if = config.if_hz / config.fs_hz;
    for path in &prepared {
        path.add_to(&mut out, first_sample as i64, phase_per_sample_if)?;
    }
    add_noise(
        &mut out,
        config.noise_sigma,
        config.seed,
        config.stream_id,
        first_sample,
    );
    Ok(out)
}

/// The gain that maps samples of RMS `input_rms` (sqrt of the mean |x|², σ for noise alone) to
/// `target_rms` quantization steps (e.g. 1000 for int16, 8 for int8).
pub fn gain_for_rms(input_rms: f64, target_rms: f64) -> f64 {
    if input_rms > 0.0 {
        target_rms / input_rms
    } else {
        1.0
    }
}

fn quantize<T: Copy + Default>(
    samples: &[Complex32],
    gain: f32,
    out: &mut Vec<T>,
    min: i64,
    max: i64,
    cast: impl Fn(i64) -> T,
) -> usize {
    out.clear();
    out.resize(samples.len() * 2, T::default());
    let mut clipped = 0usize;
    for (s, pair) in samples.iter().zip(out.chunks_exact_mut(2)) {
        for (v, o) in [s.re, s.im].into_iter().zip(pair.iter_mut()) {
            // Round half away from zero: the f32 product plus ±0.5 is exact in f64, and the
            // truncating cast saturates (NaN becomes 0).
            let x = (v * gain) as f64;
            let r = (x + 0.5f64.copysign(x)) as i64;
            clipped += (r > max || r < min) as usize;
            *o = cast(r.clamp(min, max));
        }
    }
    clipped
}

/// Quantize to interleaved I, Q int16: round(x·gain) (half away from zero), saturated to
/// [−32768, 32767]. `out` is cleared and filled with 2·len values; returns the number of clipped
/// components (the clipped fraction is that over 2·len). NaN becomes 0.
pub fn quantize_i16(samples: &[Complex32], gain: f32, out: &mut Vec<i16>) -> usize {
    quantize(samples, gain, out, i16::MIN as i64, i16::MAX as i64, |c| {
        c as i16
    })
}

/// As [`quantize_i16`], to int8 saturated to [−128, 127].
pub fn quantize_i8(samples: &[Complex32], gain: f32, out: &mut Vec<i8>) -> usize {
    quantize(samples, gain, out, i8::MIN as i64, i8::MAX as i64, |c| {
        c as i8
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::constants::{CA_CHIP_RATE_CPS, L1_FREQUENCY_HZ};
    use crate::synth::tone::{synthesize, ToneSatellite, ToneSignalConfig};

    const FS: f64 = 5e6;
    const IF: f64 = 0.42e6;

    fn config(noise_sigma: f64) -> FrontEndConfig {
        FrontEndConfig {
            fs_hz: FS,
            if_hz: IF,
            noise_sigma,
            seed: 11,
            stream_id: 0,
        }
    }

    /// A track of `epochs` epochs at 1 ms from functions of time.
    fn track(
        prn: u8,
        epochs: usize,
        code: impl Fn(f64) -> f64,
        carrier: impl Fn(f64) -> f64,
        amplitude: f32,
    ) -> PathTrack {
        let dt = 1e-3;
        let t: Vec<f64> = (0..epochs).map(|k| k as f64 * dt).collect();
        PathTrack {
            prn,
            t0_s: 0.0,
            dt_s: dt,
            code_chips: t.iter().map(|&t| code(t)).collect(),
            carrier_cycles: t.iter().map(|&t| carrier(t)).collect(),
            amplitude: vec![amplitude; epochs],
            bits: vec![],
            bits_first_index: 0,
            bit_origin_chips: 0.0,
        }
    }

    fn code_rate(doppler: f64) -> f64 {
        CA_CHIP_RATE_CPS * (1.0 + doppler / L1_FREQUENCY_HZ)
    }

    fn with_bits(mut p: PathTrack, seed: u64) -> PathTrack {
        let first = (p.code_chips[0] / CHIPS_PER_BIT).floor() as i64 - 1;
        let last = (p.code_chips[p.len() - 1] / CHIPS_PER_BIT).floor() as i64 + 1;
        p.bits = (first..=last)
            .map(|i| {
                if hash3(seed, 1, i as u64) & 1 == 0 {
                    1
                } else {
                    -1
                }
            })
            .collect();
        p.bits_first_index = first;
        p
    }

    fn scene() -> Vec<PathTrack> {
        let a = with_bits(
            track(
                5,
                120,
                |t| code_rate(1234.0) * t + 300.25,
                |t| 1234.0 * t + 0.1 + 3.0 * t * t,
                0.08,
            ),
            1,
        );
        // A reflection starting late with a decreasing amplitude and its own Doppler.
        let mut b = with_bits(
            track(
                5,
                60,
                |t| code_rate(1240.0) * t + 280.0,
                |t| 1240.0 * t - 0.3,
                0.03,
            ),
            1,
        );
        b.t0_s = 0.0123;
        for (k, a) in b.amplitude.iter_mut().enumerate() {
            *a *= 1.0 - k as f32 / 80.0;
        }
        let c = with_bits(
            track(
                12,
                120,
                |t| code_rate(-3100.0) * t + 7.0,
                |t| -3100.0 * t + 0.7,
                0.05,
            ),
            2,
        );
        vec![a, b, c]
    }

    #[test]
    fn pieces_equal_the_whole() {
        let paths = scene();
        let cfg = config(1.0);
        let whole = synthesize_paths(&paths, &cfg, 0, 500_000).unwrap();
        let mut joined = Vec::new();
        let mut first = 0u64;
        for piece in [1usize, 4999, 5000, 70_001, 3, 123_456, 296_540] {
            joined.extend(synthesize_paths(&paths, &cfg, first, piece).unwrap());
            first += piece as u64;
        }
        assert_eq!(first, 500_000);
        assert_eq!(whole, joined);
        // Other streams have other noise.
        let other = synthesize_paths(
            &paths,
            &FrontEndConfig {
                stream_id: 1,
                ..cfg.clone()
            },
            0,
            1000,
        )
        .unwrap();
        assert_ne!(&whole[..1000], &other[..]);
    }

    #[test]
    fn constant_doppler_equals_the_tone_generator() {
        let doppler = 2345.5;
        let delay = 123.375;
        let phase_rad = 0.7;
        let cn0 = 45.0;
        let amplitude = (10f64.powf(cn0 / 10.0) / FS).sqrt();
        let p = track(
            7,
            60,
            |t| code_rate(doppler) * t - delay,
            |t| doppler * t + phase_rad / std::f64::consts::TAU,
            amplitude as f32,
        );
        let ours = synthesize_paths(&[p], &config(0.0), 0, 250_000).unwrap();
        let sat = ToneSatellite {
            prn: 7,
            doppler_hz: doppler,
            code_phase_chips: delay,
            cn0_dbhz: cn0,
            carrier_phase_rad: phase_rad,
            with_data: false,
        };
        let tone = synthesize(
            &[sat],
            &ToneSignalConfig {
                fs_hz: FS,
                if_hz: IF,
                noise_sigma: 0.0,
                seed: 1,
            },
            0,
            250_000,
        )
        .unwrap();
        let worst = ours
            .iter()
            .zip(&tone)
            .map(|(a, b)| (a - b).norm())
            .fold(0f32, f32::max);
        eprintln!("tone comparison: worst |difference| {worst:e}, amplitude {amplitude:e}");
        assert!(
            worst < 1e-5 * amplitude as f32,
            "worst difference {worst} of amplitude {amplitude}"
        );
    }

    #[test]
    fn hermite_reproduces_quadratics_and_bounds_cubics() {
        // Pedestrian/turntable motion: acceleration up to 10 m/s² is 52.6 Hz/s of carrier phase
        // rate; a quadratic track is reproduced to rounding.
        let alpha = 10.0 / (crate::constants::SPEED_OF_LIGHT_MPS / L1_FREQUENCY_HZ);
        let quadratic = |t: f64| 1500.0 * t + 0.5 * alpha * t * t + 0.2;
        let p = track(1, 200, |t| t * 1.023e6, quadratic, 1.0);
        let mut worst: f64 = 0.0;
        for i in 0..20_000 {
            let t = i as f64 * 0.199 / 20_000.0 + 1e-7;
            worst = worst.max((p.carrier_cycles_at(t) - quadratic(t)).abs());
        }
        eprintln!("quadratic track: worst interpolation error {worst:e} cycles");
        assert!(worst < 1e-9, "quadratic interpolation error {worst} cycles");
        // A jerk of 10 m/s³ (cubic term): the central-difference tangents err by x‴·dt²/6, so the
        // error is x‴·dt³·s(2s−1)(s−1)/6, at most |x‴|·dt³/(36√3) = |x‴|·dt³/62.35 (interior).
        let jerk = 10.0 / 0.1903;
        let cubic = |t: f64| 1500.0 * t + jerk * t * t * t / 6.0;
        let p = track(1, 200, |t| t * 1.023e6, cubic, 1.0);
        let mut worst: f64 = 0.0;
        for i in 0..20_000 {
            let t = 0.002 + i as f64 * 0.195 / 20_000.0;
            worst = worst.max((p.carrier_cycles_at(t) - cubic(t)).abs());
        }
        eprintln!(
            "cubic track (10 m/s³): worst interpolation error {worst:e} cycles, bound {:e}",
            jerk * 1e-9 / (36.0 * 3f64.sqrt())
        );
        assert!(
            worst <= jerk * 1e-9 / (36.0 * 3f64.sqrt()) * 1.01,
            "cubic interpolation error {worst} cycles"
        );
    }

    #[test]
    fn quadratic_phase_samples_match_exact_samples() {
        // Samples against the exact model evaluated per sample (f64 sin/cos): the chord error is
        // 2π·x″·h²/8 = 4.1e-5 rad at 10 m/s² with h = 1 ms; bound 1e-4·A.
        let lambda = crate::constants::SPEED_OF_LIGHT_MPS / L1_FREQUENCY_HZ;
        let alpha = 10.0 / lambda;
        let carrier = move |t: f64| -2000.0 * t - 0.5 * alpha * t * t;
        let code = move |t: f64| {
            code_rate(-2000.0) * t - 0.5 * alpha * t * t * CA_CHIP_RATE_CPS / L1_FREQUENCY_HZ + 50.5
        };
        let a = 0.1f32;
        let p = track(9, 100, code, carrier, a);
        let out = synthesize_paths(&[p], &config(0.0), 0, 400_000).unwrap();
        let prn_code = ca_code(9).unwrap();
        let mut worst: f64 = 0.0;
        let mut checked = 0;
        for (n, value) in out.iter().enumerate() {
            let t = n as f64 / FS;
            let chips = code(t);
            if (chips - chips.round()).abs() < 1e-6 {
                continue; // a chip edge within rounding: either chip is right
            }
            let level = prn_code[chips.rem_euclid(1023.0) as usize] as f64 * a as f64;
            let exact = Complex64::from_polar(level, std::f64::consts::TAU * (IF * t + carrier(t)));
            worst = worst.max((Complex64::new(value.re as f64, value.im as f64) - exact).norm());
            checked += 1;
        }
        eprintln!(
            "quadratic phase (10 m/s²): worst sample error {:e} of amplitude",
            worst / a as f64
        );
        assert!(checked > 399_000);
        assert!(worst < 1e-4 * a as f64, "worst {worst}");
    }

    #[test]
    fn general_path_and_long_epochs_match_exact_samples() {
        // A decreasing chip count takes the general per-sample path; dt = 4 ms is cut into 1-ms
        // segments. Both against per-sample exact evaluation of the (linear) model.
        let a = 0.5f32;
        let code = |t: f64| -1.023e6 * t + 100.25;
        let carrier = |t: f64| 700.0 * t + 0.3;
        let t: Vec<f64> = (0..8).map(|k| 0.0007 + k as f64 * 4e-3).collect();
        let mut p = track(2, 8, code, carrier, a);
        p.t0_s = t[0];
        p.dt_s = 4e-3;
        p.code_chips = t.iter().map(|&t| code(t)).collect();
        p.carrier_cycles = t.iter().map(|&t| carrier(t)).collect();
        p.bits = vec![1, -1, 1, -1];
        p.bits_first_index = -2;
        let whole = synthesize_paths(std::slice::from_ref(&p), &config(0.0), 0, 160_000).unwrap();
        let first = synthesize_paths(std::slice::from_ref(&p), &config(0.0), 0, 12_345).unwrap();
        assert_eq!(&whole[..12_345], &first[..]);
        let prn_code = ca_code(2).unwrap();
        let mut worst: f64 = 0.0;
        for (n, value) in whole.iter().enumerate() {
            let t = n as f64 / FS;
            if t < p.t0_s || t >= p.t_end_s() {
                assert_eq!(value.norm(), 0.0);
                continue;
            }
            let chips = code(t);
            if (chips - chips.round()).abs() < 1e-6 {
                continue;
            }
            let bit = p.bits[((chips / CHIPS_PER_BIT).floor() as i64 + 2) as usize] as f64;
            let level = prn_code[chips.rem_euclid(1023.0) as usize] as f64 * bit * a as f64;
            let exact = Complex64::from_polar(level, std::f64::consts::TAU * (IF * t + carrier(t)));
            worst = worst.max((Complex64::new(value.re as f64, value.im as f64) - exact).norm());
        }
        assert!(worst < 1e-5 * a as f64, "worst {worst}");
    }

    #[test]
    fn bits_modulate_and_missing_bits_are_an_error() {
        let base = track(3, 50, |t| code_rate(0.0) * t, |_| 0.0, 1.0);
        let plain =
            synthesize_paths(std::slice::from_ref(&base), &config(0.0), 0, 200_000).unwrap();
        let mut flipped = base.clone();
        flipped.bits = vec![1, -1, 1];
        flipped.bits_first_index = 0;
        let data = synthesize_paths(&[flipped.clone()], &config(0.0), 0, 200_000).unwrap();
        // Bit 1 covers chips 20460..40920, i.e. samples 100 000..200 000.
        assert_eq!(&plain[..99_990], &data[..99_990]);
        for n in 100_010..199_990 {
            assert_eq!(data[n], -plain[n]);
        }
        flipped.bits = vec![1];
        let err = synthesize_paths(&[flipped], &config(0.0), 0, 200_000).unwrap_err();
        assert!(err.contains("data bit 1"), "{err}");
    }

    #[test]
    fn outside_the_track_span_nothing_is_added() {
        let mut p = track(4, 11, |t| code_rate(0.0) * t, |_| 0.0, 1.0);
        p.t0_s = 0.002; // span 2 ms .. 12 ms: samples 10 000 .. 60 000
        let out = synthesize_paths(&[p], &config(0.0), 0, 70_000).unwrap();
        assert!(out[..10_000].iter().all(|c| c.norm() == 0.0));
        assert!(out[60_000..].iter().all(|c| c.norm() == 0.0));
        assert!(out[10_000..60_000]
            .iter()
            .all(|c| (c.norm() - 1.0).abs() < 1e-5));
    }

    #[test]
    fn noise_variance_is_sigma_squared() {
        let sigma = 2.0;
        let n = 400_000;
        let samples = synthesize_paths(&[], &config(sigma), 0, n).unwrap();
        let (mut re2, mut im2, mut cross) = (0f64, 0f64, 0f64);
        for s in &samples {
            re2 += (s.re as f64).powi(2);
            im2 += (s.im as f64).powi(2);
            cross += s.re as f64 * s.im as f64;
        }
        let nf = n as f64;
        // Standard error of a component's variance estimate: sqrt(2/n)·σ²/2 = 0.0045 (relative
        // 0.22 %); bounds are five standard errors.
        let half = sigma * sigma / 2.0;
        assert!(
            ((re2 / nf) / half - 1.0).abs() < 0.012,
            "I variance {}",
            re2 / nf
        );
        assert!(
            ((im2 / nf) / half - 1.0).abs() < 0.012,
            "Q variance {}",
            im2 / nf
        );
        assert!(
            (cross / nf / half).abs() < 0.008,
            "I-Q correlation {}",
            cross / nf / half
        );
        // Whiteness: lag-1 correlation.
        let lag: f64 = samples
            .windows(2)
            .map(|w| (w[0] * w[1].conj()).re as f64)
            .sum::<f64>()
            / nf;
        assert!(
            (lag / (sigma * sigma)).abs() < 0.008,
            "lag-1 correlation {lag}"
        );
    }

    #[test]
    fn quantization_rounds_and_clips() {
        let samples = vec![
            Complex32::new(0.49, -0.49),
            Complex32::new(0.5, -0.5),
            Complex32::new(1.5, -2.5),
            Complex32::new(40_000.0, -40_000.0),
            Complex32::new(32_767.4, -32_768.4),
            Complex32::new(f32::NAN, 3.0),
        ];
        let mut out = Vec::new();
        let clipped = quantize_i16(&samples, 1.0, &mut out);
        assert_eq!(
            out,
            vec![0, 0, 1, -1, 2, -3, 32767, -32768, 32767, -32768, 0, 3]
        );
        assert_eq!(clipped, 2);
        let mut out8 = Vec::new();
        let clipped = quantize_i8(&samples[..3], 100.0, &mut out8);
        assert_eq!(out8, vec![49, -49, 50, -50, 127, -128]);
        assert_eq!(clipped, 2);
        assert_eq!(gain_for_rms(2.0, 1000.0), 500.0);
    }
}
