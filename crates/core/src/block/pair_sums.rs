//! The mixed-down samples of two streams in the form the correlator bank reads them: running sums by
//! sample parity, the two streams interleaved; and the per-chip phasors of a residual carrier.
//!
//! For streams a and b with mixed-down samples y_a[k], y_b[k] (k = 0..n), the buffer holds
//! R_s[k] = y_s[k] + y_s[k−2] + y_s[k−4] + ... at complex index 2(k + 2) + s, after two rows of zeros
//! (R_s[−2] = R_s[−1] = 0). Then
//!
//! - the prefix sum P_s[b] = Σ_{k<b} y_s[k] is R_s[b−1] + R_s[b−2]: entries 2b..2b+4, one vector load
//!   for both streams;
//! - the sample y_s[k] is R_s[k] − R_s[k−2].
//!
//! Summed by parity, the running sums of a vector of [a_k b_k a_k+1 b_k+1] stay in their own lanes, so
//! that the sums take one addition a vector and no shuffles (a plain prefix sum needs two), and every
//! read of the bank serves both streams at once.

use num_complex::Complex32;

use crate::replica::{initial_phasors, IqSample, Phasors, LANES};

/// Parity running sums of the mixed-down samples of two streams (see the module documentation).
#[derive(Clone, Debug, Default)]
pub(crate) struct PairSums {
    sums: Vec<Complex32>,
    n: usize,
}

impl PairSums {
    /// Mix each of `streams` (equal lengths n; the same samples of two streams on one clock, or one
    /// stream twice) down by its carrier, exp(−j2π(start_cycles[s] + k·cycles_per_sample[s])) at sample
    /// k, and sum them by parity. The phasors are those of `replica::wipe_carrier`; each stream's sums
    /// do not depend on the other stream. AVX2/FMA intrinsics where the processor has them (chosen at
    /// run time), plain code otherwise; the two differ only in the f32 rounding of the products.
    pub(crate) fn fill<T: IqSample>(
        &mut self,
        streams: [&[T]; 2],
        start_cycles: [f64; 2],
        cycles_per_sample: [f64; 2],
    ) {
        let n = streams[0].len();
        assert_eq!(
            streams[1].len(),
            n,
            "PairSums::fill: streams of equal length"
        );
        self.n = n;
        // Every entry past the two rows of zeros is overwritten: resize only.
        self.sums.resize(2 * (n + 2), Complex32::new(0.0, 0.0));
        self.sums[..4].fill(Complex32::new(0.0, 0.0));
        let phasors = [
            initial_phasors(start_cycles[0], cycles_per_sample[0]),
            initial_phasors(start_cycles[1], cycles_per_sample[1]),
        ];
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                // SAFETY: the features were just detected; the buffer holds 2(n + 2) values.
                unsafe { fill_avx2(streams, &phasors, &mut self.sums) };
                return;
            }
        }
        fill_portable(streams, &phasors, &mut self.sums);
    }

    /// The number of samples of each stream.
    pub(crate) fn len(&self) -> usize {
        self.n
    }

    /// The prefix sums P_a[b] and P_b[b] (the sums of the first b wiped samples), b ≤ n.
    #[inline(always)]
    pub(crate) fn prefix(&self, b: usize) -> [Complex32; 2] {
        let r = &self.sums[2 * b..2 * b + 4];
        [r[0] + r[2], r[1] + r[3]]
    }

    /// The wiped samples y_a[k] and y_b[k], k < n.
    ///
    /// # Safety
    /// `k` must be below `len()`.
    #[inline(always)]
    pub(crate) unsafe fn sample_unchecked(&self, k: usize) -> [Complex32; 2] {
        let s = self.sums.as_ptr();
        [
            *s.add(2 * k + 4) - *s.add(2 * k),
            *s.add(2 * k + 5) - *s.add(2 * k + 1),
        ]
    }

    /// Add the samples on either side of sample b, turned by the phasors of their chips, to two bins:
    /// `earlier` += ρ_before·y(b − 1) and `later` += ρ_after·y(b), for both lanes (as two calls of
    /// `ChipPhasor::add_turned`, which give the same values). AVX2 instructions where `AVX2`, the
    /// plain code otherwise.
    ///
    /// # Safety
    /// `b` must be in 1..len(); with `AVX2`, the processor must have AVX2.
    #[inline(always)]
    pub(crate) unsafe fn add_edges<const AVX2: bool>(
        &self,
        b: usize,
        before: &ChipPhasor,
        after: &ChipPhasor,
        earlier: &mut [Complex32; 2],
        later: &mut [Complex32; 2],
    ) {
        #[cfg(target_arch = "x86_64")]
        {
            if AVX2 {
                add_edges_avx2(
                    self.sums.as_ptr() as *const f32,
                    b,
                    before,
                    after,
                    earlier,
                    later,
                );
                return;
            }
        }
        before.add_turned(earlier, self.sample_unchecked(b - 1));
        after.add_turned(later, self.sample_unchecked(b));
    }

    /// Σ_m x[m]·ρ_s[m]·(P_s[bounds[m + 1]] − P_s[bounds[m]]) for each of the three chip tables x and
    /// both streams s: the correlations of the two streams with three piecewise-constant codes whose
    /// chips m start at `bounds[m]`, chip m also turned by the phasor `phasors[m][s]`. `[stream][table]`.
    pub(crate) fn chip_dot3(
        &self,
        bounds: &[u32],
        phasors: &[ChipPhasor],
        x: [&[f32]; 3],
    ) -> [[Complex32; 3]; 2] {
        let chips = bounds.len().saturating_sub(1);
        assert!(
            phasors.len() >= chips && x.iter().all(|x| x.len() >= chips),
            "chip_dot3: a phasor and a code value per chip"
        );
        assert!(
            bounds.iter().copied().max().unwrap_or(0) as usize <= self.n,
            "chip_dot3: bounds inside the samples"
        );
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                // SAFETY: the features were just detected; lengths and bounds were checked above.
                return unsafe { chip_dot3_avx2(&self.sums, bounds, phasors, x) };
            }
        }
        self.chip_dot3_portable(bounds, phasors, x)
    }

    fn chip_dot3_portable(
        &self,
        bounds: &[u32],
        phasors: &[ChipPhasor],
        x: [&[f32]; 3],
    ) -> [[Complex32; 3]; 2] {
        let mut out = [[Complex32::new(0.0, 0.0); 3]; 2];
        for (m, pair) in bounds.windows(2).enumerate() {
            let (start, end) = (self.prefix(pair[0] as usize), self.prefix(pair[1] as usize));
            for s in 0..2 {
                let turned = (end[s] - start[s]) * phasors[m].lane(s);
                for (sum, x) in out[s].iter_mut().zip(x) {
                    *sum += turned * x[m];
                }
            }
        }
        out
    }
}

/// The residual carrier's phasors ρ_a, ρ_b of one chip for the two streams of a pair, in the layout
/// the kernels read: the real parts [ρa.re ρa.re ρb.re ρb.re] and the imaginary parts likewise.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub(crate) struct ChipPhasor {
    re: [f32; 4],
    im: [f32; 4],
}

impl ChipPhasor {
    /// The phasor of lane s (0 or 1).
    pub(crate) fn lane(&self, s: usize) -> Complex32 {
        Complex32::new(self.re[2 * s], self.im[2 * s])
    }

    /// bin[s] += ρ_s·y[s] for both lanes.
    #[inline(always)]
    pub(crate) fn add_turned(&self, bin: &mut [Complex32; 2], y: [Complex32; 2]) {
        // Written lane by lane in the layout of the sums, so that it compiles to a few vector
        // instructions (a multiply, a multiply and an add-subtract).
        let y = [y[0].re, y[0].im, y[1].re, y[1].im];
        let swapped = [y[1], y[0], y[3], y[2]];
        let p: [f32; 4] = std::array::from_fn(|i| self.re[i] * y[i]);
        let q: [f32; 4] = std::array::from_fn(|i| self.im[i] * swapped[i]);
        bin[0] += Complex32::new(p[0] - q[0], p[1] + q[1]);
        bin[1] += Complex32::new(p[2] - q[2], p[3] + q[3]);
    }
}

/// The phasors exp(−j2π(start_cycles[s] + m·cycles_per_chip[s])) of chips m = 0..count for the two
/// lanes s of a pair.
pub(crate) fn chip_phasors(
    start_cycles: [f64; 2],
    cycles_per_chip: [f64; 2],
    count: usize,
    out: &mut Vec<ChipPhasor>,
) {
    // The first LANES phasors and the rotation by LANES chips, in f64 from two sines and cosines (once
    // where the lanes are alike, as for two streams of one IF).
    let unit = |cycles: f64| {
        num_complex::Complex64::from_polar(1.0, -std::f64::consts::TAU * cycles.fract())
    };
    let lane = |s: usize| -> ([Complex32; LANES], Complex32) {
        let (mut p, w) = (unit(start_cycles[s]), unit(cycles_per_chip[s]));
        let phasors = std::array::from_fn(|_| {
            let v = Complex32::new(p.re as f32, p.im as f32);
            p *= w;
            v
        });
        let rotation = w.powi(LANES as i32);
        (
            phasors,
            Complex32::new(rotation.re as f32, rotation.im as f32),
        )
    };
    let a = lane(0);
    let b = if start_cycles[1] == start_cycles[0] && cycles_per_chip[1] == cycles_per_chip[0] {
        a
    } else {
        lane(1)
    };
    let (lanes, rotation) = ([a.0, b.0], [a.1, b.1]);
    out.resize(count, ChipPhasor::default());
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the features were just detected.
            unsafe { chip_phasors_avx2(&lanes, rotation, out) };
            return;
        }
    }
    chip_phasors_portable(&lanes, rotation, out);
}

fn chip_phasors_portable(
    lanes: &[[Complex32; LANES]; 2],
    rotation: [Complex32; 2],
    out: &mut [ChipPhasor],
) {
    let mut lanes = *lanes;
    for (m, phasor) in out.iter_mut().enumerate() {
        let k = m % LANES;
        let (a, b) = (lanes[0][k], lanes[1][k]);
        *phasor = ChipPhasor {
            re: [a.re, a.re, b.re, b.re],
            im: [a.im, a.im, b.im, b.im],
        };
        lanes[0][k] *= rotation[0];
        lanes[1][k] *= rotation[1];
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn chip_phasors_avx2(
    lanes: &[[Complex32; LANES]; 2],
    rotation: [Complex32; 2],
    out: &mut [ChipPhasor],
) {
    use crate::replica::simd::complex_multiply;
    use std::arch::x86_64::*;
    let (pa, pb) = (&lanes[0], &lanes[1]);
    // g[j] = [ρa_m ρb_m ρa_m+1 ρb_m+1] for chips m = i + 2j, i + 2j + 1.
    let mut g: [__m256; 4] = std::array::from_fn(|j| {
        _mm256_setr_ps(
            pa[2 * j].re,
            pa[2 * j].im,
            pb[2 * j].re,
            pb[2 * j].im,
            pa[2 * j + 1].re,
            pa[2 * j + 1].im,
            pb[2 * j + 1].re,
            pb[2 * j + 1].im,
        )
    });
    let [ra, rb] = rotation;
    let rotation = _mm256_setr_ps(ra.re, ra.im, rb.re, rb.im, ra.re, ra.im, rb.re, rb.im);
    let n = out.len();
    let o = out.as_mut_ptr() as *mut f32;
    let mut i = 0;
    while i + LANES <= n {
        for (j, v) in g.iter_mut().enumerate() {
            let (re, im) = (_mm256_moveldup_ps(*v), _mm256_movehdup_ps(*v));
            _mm256_storeu_ps(o.add(8 * (i + 2 * j)), _mm256_permute2f128_ps(re, im, 0x20));
            _mm256_storeu_ps(
                o.add(8 * (i + 2 * j + 1)),
                _mm256_permute2f128_ps(re, im, 0x31),
            );
            *v = complex_multiply(*v, rotation);
        }
        i += LANES;
    }
    let mut tail = [[0f32; 8]; 4];
    for (t, v) in tail.iter_mut().zip(g) {
        _mm256_storeu_ps(t.as_mut_ptr(), v);
    }
    for (k, phasor) in out[i..].iter_mut().enumerate() {
        let t = &tail[k / 2][4 * (k % 2)..4 * (k % 2) + 4];
        *phasor = ChipPhasor {
            re: [t[0], t[0], t[2], t[2]],
            im: [t[1], t[1], t[3], t[3]],
        };
    }
}

fn fill_portable<T: IqSample>(streams: [&[T]; 2], phasors: &[Phasors; 2], sums: &mut [Complex32]) {
    let mut lanes = [phasors[0].lanes, phasors[1].lanes];
    for k in 0..streams[0].len() {
        for s in 0..2 {
            sums[2 * k + 4 + s] =
                sums[2 * k + s] + streams[s][k].to_complex() * lanes[s][k % LANES];
            lanes[s][k % LANES] *= phasors[s].rotation;
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn fill_avx2<T: IqSample>(
    streams: [&[T]; 2],
    phasors: &[Phasors; 2],
    sums: &mut [Complex32],
) {
    use crate::replica::simd::complex_multiply;
    use std::arch::x86_64::*;
    let n = streams[0].len();
    // The phasors in the layout of the samples: q[j] = [pa_2j pb_2j pa_2j+1 pb_2j+1] for samples
    // i + 2j, i + 2j + 1 of the iteration at i.
    let (pa, pb) = (&phasors[0].lanes, &phasors[1].lanes);
    let mut q: [__m256; 4] = std::array::from_fn(|j| {
        _mm256_setr_ps(
            pa[2 * j].re,
            pa[2 * j].im,
            pb[2 * j].re,
            pb[2 * j].im,
            pa[2 * j + 1].re,
            pa[2 * j + 1].im,
            pb[2 * j + 1].re,
            pb[2 * j + 1].im,
        )
    });
    let (ra, rb) = (phasors[0].rotation, phasors[1].rotation);
    let rotation = _mm256_setr_ps(ra.re, ra.im, rb.re, rb.im, ra.re, ra.im, rb.re, rb.im);
    let (a, b) = (streams[0].as_ptr(), streams[1].as_ptr());
    // Row k (both streams) starts at complex index 2(k + 2), f32 index 4k + 8.
    let out = (sums.as_mut_ptr() as *mut f32).add(8);
    // The running sums of the last two rows: [R_a[k−2] R_b[k−2] R_a[k−1] R_b[k−1]].
    let mut acc = _mm256_setzero_ps();
    let mut i = 0;
    while i + LANES <= n {
        let [x0, x1] = T::load_pairs(a.add(i), b.add(i));
        let [x2, x3] = T::load_pairs(a.add(i + 4), b.add(i + 4));
        let y0 = complex_multiply(x0, q[0]);
        let y1 = complex_multiply(x1, q[1]);
        let y2 = complex_multiply(x2, q[2]);
        let y3 = complex_multiply(x3, q[3]);
        // One addition on the chain from one iteration to the next.
        let (s01, s23) = (_mm256_add_ps(y0, y1), _mm256_add_ps(y2, y3));
        let r1 = _mm256_add_ps(acc, s01);
        _mm256_storeu_ps(out.add(4 * i), _mm256_add_ps(acc, y0));
        _mm256_storeu_ps(out.add(4 * i + 8), r1);
        _mm256_storeu_ps(out.add(4 * i + 16), _mm256_add_ps(r1, y2));
        acc = _mm256_add_ps(acc, _mm256_add_ps(s01, s23));
        _mm256_storeu_ps(out.add(4 * i + 24), acc);
        for v in q.iter_mut() {
            *v = complex_multiply(*v, rotation);
        }
        i += LANES;
    }
    let mut tail = [[Complex32::new(0.0, 0.0); 4]; 4];
    for (t, v) in tail.iter_mut().zip(q) {
        _mm256_storeu_ps(t.as_mut_ptr() as *mut f32, v);
    }
    for k in i..n {
        let (j, half) = ((k - i) / 2, (k - i) % 2);
        for s in 0..2 {
            sums[2 * k + 4 + s] =
                sums[2 * k + s] + streams[s][k].to_complex() * tail[j][2 * half + s];
        }
    }
}

/// `PairSums::add_edges` in one vector: [y(b − 1) | y(b)] = rows b − 1, b of R less rows b − 3, b − 2,
/// turned by [ρ_before | ρ_after] with the multiplications and the add-subtract of `add_turned`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn add_edges_avx2(
    sums: *const f32,
    b: usize,
    before: &ChipPhasor,
    after: &ChipPhasor,
    earlier: &mut [Complex32; 2],
    later: &mut [Complex32; 2],
) {
    use std::arch::x86_64::*;
    let y = _mm256_sub_ps(
        _mm256_loadu_ps(sums.add(4 * (b + 1))),
        _mm256_loadu_ps(sums.add(4 * (b - 1))),
    );
    let (e0, e1) = (
        _mm256_loadu_ps(before as *const ChipPhasor as *const f32),
        _mm256_loadu_ps(after as *const ChipPhasor as *const f32),
    );
    let (re, im) = (
        _mm256_permute2f128_ps::<0x20>(e0, e1),
        _mm256_permute2f128_ps::<0x31>(e0, e1),
    );
    let z = _mm256_addsub_ps(
        _mm256_mul_ps(re, y),
        _mm256_mul_ps(im, _mm256_permute_ps::<0b10_11_00_01>(y)),
    );
    let (e, l) = (
        earlier.as_mut_ptr() as *mut f32,
        later.as_mut_ptr() as *mut f32,
    );
    _mm_storeu_ps(e, _mm_add_ps(_mm_loadu_ps(e), _mm256_castps256_ps128(z)));
    _mm_storeu_ps(
        l,
        _mm_add_ps(_mm_loadu_ps(l), _mm256_extractf128_ps::<1>(z)),
    );
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::needless_range_loop)] // j indexes the bounds, the phasors, the codes and the accumulators
unsafe fn chip_dot3_avx2(
    sums: &[Complex32],
    bounds: &[u32],
    phasors: &[ChipPhasor],
    x: [&[f32]; 3],
) -> [[Complex32; 3]; 2] {
    use std::arch::x86_64::*;
    const SETS: usize = 3;
    let base = sums.as_ptr() as *const f32;
    let chips = bounds.len().saturating_sub(1);
    // The vector at bound b is [R_a[b−2] R_b[b−2] R_a[b−1] R_b[b−1]], whose halves sum to P_a[b], P_b[b]:
    // a chip's sums are the difference of two such vectors, in halves, turned by [ρ_a ρ_b ρ_a ρ_b].
    let at = |b: u32| _mm256_loadu_ps(base.add(4 * b as usize));
    let mut acc = [[_mm256_setzero_ps(); SETS]; 3];
    let mut m = 0;
    if chips > 0 {
        let mut start = at(*bounds.get_unchecked(0));
        while m + SETS <= chips {
            for j in 0..SETS {
                let end = at(*bounds.get_unchecked(m + j + 1));
                let rho = &*phasors.as_ptr().add(m + j);
                // The 32-byte alignment of ChipPhasor aligns both halves to 16 bytes.
                let (re, im) = (
                    _mm256_broadcast_ps(&*(rho.re.as_ptr() as *const __m128)),
                    _mm256_broadcast_ps(&*(rho.im.as_ptr() as *const __m128)),
                );
                let chip = _mm256_sub_ps(end, start);
                let turned = _mm256_fmaddsub_ps(
                    chip,
                    re,
                    _mm256_mul_ps(_mm256_permute_ps(chip, 0b10_11_00_01), im),
                );
                start = end;
                for t in 0..3 {
                    acc[t][j] = _mm256_fmadd_ps(
                        turned,
                        _mm256_broadcast_ss(x[t].get_unchecked(m + j)),
                        acc[t][j],
                    );
                }
            }
            m += SETS;
        }
    }
    let mut out = [[Complex32::new(0.0, 0.0); 3]; 2];
    for t in 0..3 {
        let total = acc[t]
            .iter()
            .fold(_mm256_setzero_ps(), |sum, &a| _mm256_add_ps(sum, a));
        let mut v = [0f32; 8];
        _mm256_storeu_ps(v.as_mut_ptr(), total);
        out[0][t] = Complex32::new(v[0] + v[4], v[1] + v[5]);
        out[1][t] = Complex32::new(v[2] + v[6], v[3] + v[7]);
    }
    let prefix = |b: u32| {
        let r = &sums[2 * b as usize..2 * b as usize + 4];
        [r[0] + r[2], r[1] + r[3]]
    };
    for k in m..chips {
        let (start, end) = (prefix(bounds[k]), prefix(bounds[k + 1]));
        for s in 0..2 {
            let turned = (end[s] - start[s]) * phasors[k].lane(s);
            for t in 0..3 {
                out[s][t] += turned * x[t][k];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    fn test_streams(len: usize) -> [Vec<Complex32>; 2] {
        let a: Vec<Complex32> = (0..len)
            .map(|n| {
                Complex32::new(
                    ((n * 7919) % 101) as f32 - 50.0,
                    ((n * 104729) % 97) as f32 - 48.0,
                )
            })
            .collect();
        let b = a.iter().rev().map(|z| z * 0.5).collect();
        [a, b]
    }

    /// The exact (f64) prefix sums of a stream mixed down by a carrier.
    fn exact_prefix(x: &[Complex32], start: f64, step: f64) -> Vec<Complex64> {
        let mut sum = Complex64::new(0.0, 0.0);
        let mut sums = vec![sum];
        for (k, z) in x.iter().enumerate() {
            sum += c64(*z)
                * Complex64::from_polar(1.0, -std::f64::consts::TAU * (start + step * k as f64));
            sums.push(sum);
        }
        sums
    }

    fn c64(z: Complex32) -> Complex64 {
        Complex64::new(z.re as f64, z.im as f64)
    }

    #[test]
    fn prefixes_and_samples_are_those_of_the_mixed_streams_on_every_path() {
        let (start, step) = ([0.3, 0.71], [0.0843, -0.0213]);
        for len in [0, 3, 8, 17, 5003] {
            let [a, b] = test_streams(len);
            let mut pair = PairSums::default();
            pair.fill([&a[..], &b[..]], start, step);
            let mut portable = PairSums {
                sums: vec![Complex32::new(0.0, 0.0); 2 * (len + 2)],
                n: len,
            };
            let phasors = [
                initial_phasors(start[0], step[0]),
                initial_phasors(start[1], step[1]),
            ];
            fill_portable([&a[..], &b[..]], &phasors, &mut portable.sums);
            let mut alone = PairSums::default();
            alone.fill([&b[..], &b[..]], [start[1]; 2], [step[1]; 2]);
            // The a stream holds whole numbers: as 16-bit I/Q it gives the same sums, bit for bit.
            let recorded: Vec<[i16; 2]> = a.iter().map(|z| [z.re as i16, z.im as i16]).collect();
            let mut from_int16 = PairSums::default();
            from_int16.fill([&recorded[..], &recorded[..]], [start[0]; 2], [step[0]; 2]);
            let exact = [
                exact_prefix(&a, start[0], step[0]),
                exact_prefix(&b, start[1], step[1]),
            ];
            for k in 0..=len {
                let (fast, slow) = (pair.prefix(k), portable.prefix(k));
                assert_eq!(
                    alone.prefix(k)[0],
                    fast[1],
                    "{len} samples, entry {k}: a stream's sums do not depend on the other"
                );
                assert_eq!(
                    from_int16.prefix(k)[0],
                    fast[0],
                    "{len} samples, entry {k}: 16-bit I/Q samples"
                );
                for s in 0..2 {
                    // f32 rotation (< 1e-4 rad) and summation errors over up to 5003 samples of size 70.
                    assert!(
                        (c64(fast[s]) - exact[s][k]).norm() < 0.5
                            && (c64(slow[s]) - exact[s][k]).norm() < 0.5,
                        "{len} samples, stream {s}, entry {k}: {} {} {}",
                        fast[s],
                        slow[s],
                        exact[s][k]
                    );
                }
                if k < len {
                    // SAFETY: k < len.
                    let y = unsafe { pair.sample_unchecked(k) };
                    for s in 0..2 {
                        assert!(
                            (c64(y[s]) - (exact[s][k + 1] - exact[s][k])).norm() < 0.05,
                            "{len} samples, stream {s}, sample {k}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn chip_phasors_are_the_carriers_at_the_chips_on_every_path() {
        for count in [0, 5, 1023] {
            let mut out = Vec::new();
            chip_phasors([0.1, -0.4], [0.013, 1234.0071], count, &mut out);
            assert_eq!(out.len(), count);
            let unit = |c: f64| Complex64::from_polar(1.0, -std::f64::consts::TAU * c);
            let lanes: [[Complex32; LANES]; 2] = std::array::from_fn(|s| {
                std::array::from_fn(|k| {
                    let z = unit([0.1, -0.4][s] + [0.013, 0.0071][s] * k as f64);
                    Complex32::new(z.re as f32, z.im as f32)
                })
            });
            let rotation = [0.013 * 8.0, 0.0071 * 8.0].map(|c| {
                let z = unit(c);
                Complex32::new(z.re as f32, z.im as f32)
            });
            let mut portable = vec![ChipPhasor::default(); count];
            chip_phasors_portable(&lanes, rotation, &mut portable);
            for (m, (fast, slow)) in out.iter().zip(&portable).enumerate() {
                for (s, (start, step)) in [(0.1, 0.013), (-0.4, 0.0071)].into_iter().enumerate() {
                    let exact = unit(start + step * m as f64);
                    // f32 rotations over 1023 / 8 steps.
                    assert!(
                        (c64(fast.lane(s)) - exact).norm() < 1e-5
                            && (c64(slow.lane(s)) - exact).norm() < 1e-5,
                        "{m} {s}"
                    );
                    assert_eq!(
                        (fast.re[2 * s], fast.im[2 * s]),
                        (fast.re[2 * s + 1], fast.im[2 * s + 1])
                    );
                }
            }
        }
    }

    #[test]
    fn a_turned_sample_is_the_complex_product() {
        let mut out = Vec::new();
        chip_phasors([0.1, 0.3], [0.0, 0.0], 1, &mut out);
        let mut bin = [Complex32::new(1.0, 2.0), Complex32::new(-3.0, 0.5)];
        let y = [Complex32::new(0.7, -1.1), Complex32::new(2.0, 0.25)];
        let expected = [
            bin[0] + out[0].lane(0) * y[0],
            bin[1] + out[0].lane(1) * y[1],
        ];
        out[0].add_turned(&mut bin, y);
        assert!((bin[0] - expected[0]).norm() < 1e-6 && (bin[1] - expected[1]).norm() < 1e-6);
    }

    #[test]
    fn chip_correlations_equal_the_sum_over_the_chips() {
        let [a, b] = test_streams(5000);
        let mut pair = PairSums::default();
        pair.fill([&a[..], &b[..]], [0.1, 0.2], [0.0213, 0.0213]);
        let mut phasors = Vec::new();
        chip_phasors([0.05, 0.3], [0.001, -0.002], 1030, &mut phasors);
        for chips in [0usize, 3, 1023, 1026] {
            // Chips of 4 or 5 samples, rising to the end of the samples.
            let bounds: Vec<u32> = (0..=chips)
                .map(|m| (m * 4889 / 1000).min(5000) as u32)
                .collect();
            let codes: [Vec<f32>; 3] = std::array::from_fn(|t| {
                (0..chips)
                    .map(|m| [1.0, 0.0, -1.0][(m * 7 + t) % 3])
                    .collect()
            });
            let x = [&codes[0][..], &codes[1][..], &codes[2][..]];
            let (fast, slow) = (
                pair.chip_dot3(&bounds, &phasors, x),
                pair.chip_dot3_portable(&bounds, &phasors, x),
            );
            for s in 0..2 {
                for t in 0..3 {
                    let direct: Complex64 = (0..chips)
                        .map(|m| {
                            (c64(pair.prefix(bounds[m + 1] as usize)[s])
                                - c64(pair.prefix(bounds[m] as usize)[s]))
                                * c64(phasors[m].lane(s))
                                * x[t][m] as f64
                        })
                        .sum();
                    let scale = 1.0 + direct.norm();
                    assert!(
                        (c64(fast[s][t]) - direct).norm() < 1e-4 * scale
                            && (c64(slow[s][t]) - direct).norm() < 1e-4 * scale,
                        "{chips} chips, stream {s}, table {t}: {} {} {direct}",
                        fast[s][t],
                        slow[s][t]
                    );
                }
            }
        }
    }
}
