//! Sampled C/A code replicas at any sampling rate, code phase and code rate.

use num_complex::Complex32;

use crate::constants::{CA_CHIP_RATE_CPS, CA_CODE_LENGTH, L1_FREQUENCY_HZ};

/// Code rate (chips/s) of an L1 C/A signal received with carrier Doppler `doppler_hz`:
/// the code Doppler is the carrier Doppler scaled by chip rate over carrier frequency.
pub fn code_rate_for_doppler(doppler_hz: f64) -> f64 {
    CA_CHIP_RATE_CPS * (1.0 + doppler_hz / L1_FREQUENCY_HZ)
}

/// `count` samples of the ±1 `code`, sampled at `fs_hz`, where sample n holds the chip at code phase
/// `code_phase_chips + n * code_rate_cps / fs_hz` (modulo the code length).
pub fn sample_code(
    code: &[i8],
    fs_hz: f64,
    code_phase_chips: f64,
    code_rate_cps: f64,
    count: usize,
) -> Vec<f32> {
    let length = code.len() as f64;
    let step = code_rate_cps / fs_hz;
    let start = code_phase_chips.rem_euclid(length);
    (0..count)
        .map(|n| {
            let phase = (start + n as f64 * step).rem_euclid(length);
            code[(phase as usize).min(code.len() - 1)] as f32
        })
        .collect()
}

/// `count` samples of one C/A code period received with code delay `delay_chips` (the code epoch
/// begins `delay_chips` chips after sample 0) at the nominal chip rate.
pub fn sample_code_delayed(code: &[i8], fs_hz: f64, delay_chips: f64, count: usize) -> Vec<f32> {
    sample_code(code, fs_hz, -delay_chips, CA_CHIP_RATE_CPS, count)
}

/// Number of samples in one C/A code period at `fs_hz` (rounded), and whether it is exact.
pub fn samples_per_code_period(fs_hz: f64) -> (usize, bool) {
    let exact = fs_hz * CA_CODE_LENGTH as f64 / CA_CHIP_RATE_CPS;
    let rounded = exact.round();
    (rounded as usize, (exact - rounded).abs() < 1e-6)
}

/// Mix `samples` down by a carrier replica: `out[n] = samples[n]·exp(−j2π(start_cycles +
/// n·cycles_per_sample))`. Eight interleaved unit phasors, restarted from the exact phase at each call,
/// keep the rotations independent so that they vectorize (AVX2 and FMA intrinsics where the processor
/// has them, chosen at run time; plain code otherwise); a call covers one code period, over which the
/// f32 rotation error stays below 1e-4 rad.
pub fn wipe_carrier(
    samples: &[Complex32],
    start_cycles: f64,
    cycles_per_sample: f64,
    out: &mut Vec<Complex32>,
) {
    // Every element is overwritten: resize only (a scratch buffer keeps its length from call to call).
    out.resize(samples.len(), Complex32::new(0.0, 0.0));
    let phasors = initial_phasors(start_cycles, cycles_per_sample);
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the features the function is compiled for were just detected.
            unsafe { simd::wipe_carrier_avx2(samples, phasors, out) };
            return;
        }
    }
    wipe_carrier_portable(samples, phasors, out);
}

/// A sample type the carrier wipe-off reads: complex f32, or interleaved 16-bit I/Q as recorded (read
/// straight from the file, without a conversion pass).
pub trait IqSample: Copy + Send + Sync + 'static {
    /// The sample as a complex f32.
    fn to_complex(self) -> Complex32;
    /// Four samples of each of two streams, interleaved as f32 (re, im) pairs: [a0 b0 a1 b1] and
    /// [a2 b2 a3 b3].
    ///
    /// # Safety
    /// `a` and `b` must point to four readable samples, and the processor must have AVX2.
    #[cfg(target_arch = "x86_64")]
    unsafe fn load_pairs(a: *const Self, b: *const Self) -> [std::arch::x86_64::__m256; 2];
}

impl IqSample for Complex32 {
    #[inline(always)]
    fn to_complex(self) -> Complex32 {
        self
    }
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn load_pairs(a: *const Self, b: *const Self) -> [std::arch::x86_64::__m256; 2] {
        use std::arch::x86_64::*;
        let (a, b) = (
            _mm256_loadu_pd(a as *const f64),
            _mm256_loadu_pd(b as *const f64),
        );
        let (low, high) = (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b));
        [
            _mm256_castpd_ps(_mm256_permute2f128_pd(low, high, 0x20)),
            _mm256_castpd_ps(_mm256_permute2f128_pd(low, high, 0x31)),
        ]
    }
}

impl IqSample for [i16; 2] {
    #[inline(always)]
    fn to_complex(self) -> Complex32 {
        Complex32::new(self[0] as f32, self[1] as f32)
    }
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn load_pairs(a: *const Self, b: *const Self) -> [std::arch::x86_64::__m256; 2] {
        use std::arch::x86_64::*;
        let (a, b) = (
            _mm_loadu_si128(a as *const __m128i),
            _mm_loadu_si128(b as *const __m128i),
        );
        let widen = |v: __m128i| _mm256_cvtepi32_ps(_mm256_cvtepi16_epi32(v));
        [
            widen(_mm_unpacklo_epi32(a, b)),
            widen(_mm_unpackhi_epi32(a, b)),
        ]
    }
}

/// The number of interleaved phasors of a carrier replica.
pub(crate) const LANES: usize = 8;

/// The phasors of samples 0..LANES and the rotation by LANES samples.
pub(crate) struct Phasors {
    pub(crate) lanes: [Complex32; LANES],
    pub(crate) rotation: Complex32,
}

pub(crate) fn initial_phasors(start_cycles: f64, cycles_per_sample: f64) -> Phasors {
    let tau = std::f64::consts::TAU;
    let w = -tau * cycles_per_sample;
    let theta0 = -tau * start_cycles;
    let mut lanes = [Complex32::new(0.0, 0.0); LANES];
    for (k, lane) in lanes.iter_mut().enumerate() {
        let a = theta0 + w * k as f64;
        *lane = Complex32::new(a.cos() as f32, a.sin() as f32);
    }
    let r = LANES as f64 * w;
    Phasors {
        lanes,
        rotation: Complex32::new(r.cos() as f32, r.sin() as f32),
    }
}

fn wipe_carrier_portable(samples: &[Complex32], phasors: Phasors, out: &mut [Complex32]) {
    let Phasors {
        mut lanes,
        rotation,
    } = phasors;
    let mut out_chunks = out.chunks_exact_mut(LANES);
    let mut in_chunks = samples.chunks_exact(LANES);
    for (o, x) in (&mut out_chunks).zip(&mut in_chunks) {
        for k in 0..LANES {
            o[k] = x[k] * lanes[k];
            lanes[k] *= rotation;
        }
    }
    for (k, (o, x)) in out_chunks
        .into_remainder()
        .iter_mut()
        .zip(in_chunks.remainder())
        .enumerate()
    {
        *o = *x * lanes[k];
    }
}

/// Σ x[n]·a[2n], Σ x[n]·b[2n], Σ x[n]·c[2n]: three correlations of complex samples with real replicas laid
/// out per sample twice over (a[2n] = a[2n+1], lined up with the real and imaginary parts).
pub fn dot3(x: &[Complex32], a: &[f32], b: &[f32], c: &[f32]) -> [Complex32; 3] {
    assert!(
        a.len() == 2 * x.len() && b.len() == a.len() && c.len() == a.len(),
        "dot3: replicas of 2·len(x) values"
    );
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the features were just detected; the lengths were checked above.
            return unsafe { simd::dot3_avx2(x, a, b, c) };
        }
    }
    dot3_portable(x, a, b, c)
}

fn dot3_portable(x: &[Complex32], a: &[f32], b: &[f32], c: &[f32]) -> [Complex32; 3] {
    let mut sums = [Complex32::new(0.0, 0.0); 3];
    for (n, y) in x.iter().enumerate() {
        sums[0] += y * a[2 * n];
        sums[1] += y * b[2 * n];
        sums[2] += y * c[2 * n];
    }
    sums
}

#[cfg(target_arch = "x86_64")]
pub(crate) mod simd {
    //! AVX2/FMA versions of the carrier wipe-off and the replica dot products, on interleaved complex
    //! f32 (re, im, re, im, ...): a complex product x·p is fmaddsub(x, dup_re(p), swap(x)·dup_im(p)).
    use super::{Phasors, LANES};
    use num_complex::Complex32;
    use std::arch::x86_64::*;

    /// The complex products x·p of the four complex values of `x` and `p`.
    #[inline(always)]
    pub(crate) unsafe fn complex_multiply(x: __m256, p: __m256) -> __m256 {
        let swapped = _mm256_permute_ps(x, 0b10_11_00_01);
        _mm256_fmaddsub_ps(
            x,
            _mm256_moveldup_ps(p),
            _mm256_mul_ps(swapped, _mm256_movehdup_ps(p)),
        )
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn wipe_carrier_avx2(
        samples: &[Complex32],
        phasors: Phasors,
        out: &mut [Complex32],
    ) {
        let n = samples.len().min(out.len());
        let lanes = phasors.lanes.as_ptr() as *const f32;
        let mut p0 = _mm256_loadu_ps(lanes);
        let mut p1 = _mm256_loadu_ps(lanes.add(8));
        let r = phasors.rotation;
        let rotation = _mm256_setr_ps(r.re, r.im, r.re, r.im, r.re, r.im, r.re, r.im);
        let x = samples.as_ptr() as *const f32;
        let o = out.as_mut_ptr() as *mut f32;
        let mut i = 0;
        while i + LANES <= n {
            _mm256_storeu_ps(
                o.add(2 * i),
                complex_multiply(_mm256_loadu_ps(x.add(2 * i)), p0),
            );
            _mm256_storeu_ps(
                o.add(2 * i + 8),
                complex_multiply(_mm256_loadu_ps(x.add(2 * i + 8)), p1),
            );
            p0 = complex_multiply(p0, rotation);
            p1 = complex_multiply(p1, rotation);
            i += LANES;
        }
        let mut tail = [Complex32::new(0.0, 0.0); LANES];
        _mm256_storeu_ps(tail.as_mut_ptr() as *mut f32, p0);
        _mm256_storeu_ps((tail.as_mut_ptr() as *mut f32).add(8), p1);
        for k in 0..n - i {
            out[i + k] = samples[i + k] * tail[k];
        }
    }

    #[inline(always)]
    unsafe fn complex_sum(v: __m256) -> Complex32 {
        let mut lanes = [0f32; 8];
        _mm256_storeu_ps(lanes.as_mut_ptr(), v);
        Complex32::new(
            lanes[0] + lanes[2] + lanes[4] + lanes[6],
            lanes[1] + lanes[3] + lanes[5] + lanes[7],
        )
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn dot3_avx2(
        x: &[Complex32],
        a: &[f32],
        b: &[f32],
        c: &[f32],
    ) -> [Complex32; 3] {
        let n = x.len();
        let xp = x.as_ptr() as *const f32;
        let (ap, bp, cp) = (a.as_ptr(), b.as_ptr(), c.as_ptr());
        let mut acc = [_mm256_setzero_ps(); 6];
        let mut i = 0;
        // Eight samples an iteration in two independent accumulator sets (FMA latency).
        while i + 8 <= n {
            let x0 = _mm256_loadu_ps(xp.add(2 * i));
            let x1 = _mm256_loadu_ps(xp.add(2 * i + 8));
            acc[0] = _mm256_fmadd_ps(x0, _mm256_loadu_ps(ap.add(2 * i)), acc[0]);
            acc[1] = _mm256_fmadd_ps(x0, _mm256_loadu_ps(bp.add(2 * i)), acc[1]);
            acc[2] = _mm256_fmadd_ps(x0, _mm256_loadu_ps(cp.add(2 * i)), acc[2]);
            acc[3] = _mm256_fmadd_ps(x1, _mm256_loadu_ps(ap.add(2 * i + 8)), acc[3]);
            acc[4] = _mm256_fmadd_ps(x1, _mm256_loadu_ps(bp.add(2 * i + 8)), acc[4]);
            acc[5] = _mm256_fmadd_ps(x1, _mm256_loadu_ps(cp.add(2 * i + 8)), acc[5]);
            i += 8;
        }
        let mut sums = [
            complex_sum(_mm256_add_ps(acc[0], acc[3])),
            complex_sum(_mm256_add_ps(acc[1], acc[4])),
            complex_sum(_mm256_add_ps(acc[2], acc[5])),
        ];
        for k in i..n {
            sums[0] += x[k] * a[2 * k];
            sums[1] += x[k] * b[2 * k];
            sums[2] += x[k] * c[2 * k];
        }
        sums
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codes::ca_code;

    #[test]
    fn one_sample_per_chip_reproduces_the_code() {
        let code = ca_code(7).unwrap();
        let sampled = sample_code(&code, CA_CHIP_RATE_CPS, 0.0, CA_CHIP_RATE_CPS, 1023);
        assert!(sampled
            .iter()
            .zip(code.iter())
            .all(|(s, c)| *s == *c as f32));
    }

    #[test]
    fn code_phase_shifts_the_code() {
        let code = ca_code(3).unwrap();
        let sampled = sample_code(&code, CA_CHIP_RATE_CPS, 100.0, CA_CHIP_RATE_CPS, 1023);
        for n in 0..1023 {
            assert_eq!(sampled[n], code[(n + 100) % 1023] as f32);
        }
        let delayed = sample_code_delayed(&code, CA_CHIP_RATE_CPS, 100.0, 1023);
        for n in 0..1023 {
            assert_eq!(delayed[(n + 100) % 1023], code[n] as f32);
        }
    }

    #[test]
    fn oversampled_chips_have_the_right_lengths() {
        // At 4 samples per chip every chip spans exactly 4 samples.
        let code = ca_code(1).unwrap();
        let sampled = sample_code(&code, 4.0 * CA_CHIP_RATE_CPS, 0.0, CA_CHIP_RATE_CPS, 4092);
        for (n, s) in sampled.iter().enumerate() {
            assert_eq!(*s, code[n / 4] as f32);
        }
    }

    #[test]
    fn code_doppler_scales_the_rate() {
        let rate = code_rate_for_doppler(1575.42);
        assert!((rate - CA_CHIP_RATE_CPS * (1.0 + 1e-6)).abs() < 1e-9);
        assert_eq!(samples_per_code_period(5e6), (5000, true));
        assert!(!samples_per_code_period(16.3676e6).1);
    }

    #[test]
    fn vectorized_and_portable_wipe_and_dot_products_agree() {
        let x: Vec<Complex32> = (0..5003)
            .map(|n| {
                Complex32::new(
                    ((n * 7919) % 101) as f32 - 50.0,
                    ((n * 104729) % 97) as f32 - 48.0,
                )
            })
            .collect();
        let mut fast = Vec::new();
        wipe_carrier(&x, 0.3, 0.0843, &mut fast);
        let mut slow = vec![Complex32::new(0.0, 0.0); x.len()];
        wipe_carrier_portable(&x, initial_phasors(0.3, 0.0843), &mut slow);
        for (n, (a, b)) in fast.iter().zip(&slow).enumerate() {
            let exact = x[n]
                * Complex32::from_polar(
                    1.0,
                    (-std::f64::consts::TAU * (0.3 + 0.0843 * n as f64)) as f32,
                );
            assert!(
                (a - b).norm() < 1e-3 * (1.0 + b.norm()) && (a - exact).norm() < 1e-2,
                "sample {n}: {a} {b} {exact}"
            );
        }
        let code: Vec<f32> = (0..x.len())
            .flat_map(|n| {
                let v = if (n / 5) % 3 == 0 { 1.0 } else { -1.0 };
                [v, v]
            })
            .collect();
        let other: Vec<f32> = code.iter().rev().copied().collect();
        let [p, q, r] = dot3(&fast, &code, &other, &code);
        let [ps, qs, _] = dot3_portable(&fast, &code, &other, &code);
        assert!(
            (p - ps).norm() < 1e-2 && (q - qs).norm() < 1e-2 && p == r,
            "{p} {ps} {q} {qs}"
        );
    }
}
