//! Lock indicators and C/N0 estimators.
//!
//! - Phase lock indicator (Van Dierendonck 1996; Kaplan & Hegarty Section 5.11): the normalized
//!   narrowband difference cos 2φ = (I² − Q²)/(I² + Q²), low-pass filtered; 1 in phase lock, about 0
//!   without signal (the channel smooths numerator and denominator separately).
//! - Frequency lock indicator: cos 2Δφ = (dot² − cross²)/(dot² + cross²) of successive prompts,
//!   low-pass filtered (1 when the residual frequency is small; about 0 without signal).
//! - C/N0 by the narrowband-wideband power ratio (Van Dierendonck; FGI-GSRx has an estimator of this
//!   name, `track/power/CN0fromNarrowWide.m`, not consulted): per block of M 1-ms prompts NP = |ΣP|²/Σ|P|², averaged over
//!   K blocks to μ, C/N0 = (μ − 1)/((M − μ)·T). Blocks must not straddle a data-bit edge.
//! - C/N0 by the second and fourth moments (M2M4, Pauluzzi & Beaulieu 2000) of complex prompts:
//!   P_s = √(2·M2² − M4), P_n = M2 − P_s, C/N0 = P_s/(P_n·T): insensitive to phase, frequency and
//!   data bits, used before bit synchronization.

use num_complex::Complex64;
use std::collections::VecDeque;

/// Exponentially smoothed indicator: x ← x + α·(v − x).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Smoothed {
    pub value: f64,
    pub alpha: f64,
}

impl Smoothed {
    pub fn new(alpha: f64) -> Self {
        Smoothed { value: 0.0, alpha }
    }
    pub fn update(&mut self, v: f64) -> f64 {
        self.value += self.alpha * (v - self.value);
        self.value
    }
}

/// cos 2φ of one prompt, in [−1, 1].
pub fn phase_lock_metric(p: Complex64) -> f64 {
    let power = p.norm_sqr();
    if power == 0.0 {
        0.0
    } else {
        (p.re * p.re - p.im * p.im) / power
    }
}

/// cos 2Δφ of successive prompts `p1`, `p2`, in [−1, 1].
pub fn frequency_lock_metric(p1: Complex64, p2: Complex64) -> f64 {
    let cross = p1.re * p2.im - p1.im * p2.re;
    let dot = p1.re * p2.re + p1.im * p2.im;
    let d = dot * dot + cross * cross;
    if d == 0.0 {
        0.0
    } else {
        (dot * dot - cross * cross) / d
    }
}

/// Narrowband-wideband power-ratio C/N0 estimator over 1-ms prompts: blocks of `m` prompts, a
/// sliding mean over the last `k` blocks.
#[derive(Clone, Debug)]
pub struct NwprEstimator {
    m: usize,
    k: usize,
    t_s: f64,
    sum: Complex64,
    wide: f64,
    count: usize,
    ratios: VecDeque<f64>,
    ratio_sum: f64,
}

impl NwprEstimator {
    pub fn new(m: usize, k: usize, t_s: f64) -> Self {
        NwprEstimator {
            m,
            k,
            t_s,
            sum: Complex64::new(0.0, 0.0),
            wide: 0.0,
            count: 0,
            ratios: VecDeque::new(),
            ratio_sum: 0.0,
        }
    }

    /// Restart the current block (to align blocks with bit edges); keeps finished blocks.
    pub fn restart_block(&mut self) {
        self.sum = Complex64::new(0.0, 0.0);
        self.wide = 0.0;
        self.count = 0;
    }

    /// Forget everything.
    pub fn reset(&mut self) {
        self.restart_block();
        self.ratios.clear();
        self.ratio_sum = 0.0;
    }

    pub fn push(&mut self, p: Complex64) {
        self.sum += p;
        self.wide += p.norm_sqr();
        self.count += 1;
        if self.count == self.m {
            let np = if self.wide > 0.0 {
                self.sum.norm_sqr() / self.wide
            } else {
                1.0
            };
            self.ratios.push_back(np);
            self.ratio_sum += np;
            if self.ratios.len() > self.k {
                self.ratio_sum -= self.ratios.pop_front().unwrap();
            }
            self.restart_block();
        }
    }

    /// Number of finished blocks in the window.
    pub fn blocks(&self) -> usize {
        self.ratios.len()
    }

    /// The estimate, dB-Hz (NaN before the first block; −∞ ... the floor when μ ≤ 1).
    pub fn cn0_dbhz(&self) -> f64 {
        if self.ratios.is_empty() {
            return f64::NAN;
        }
        let mu = self.ratio_sum / self.ratios.len() as f64;
        let m = self.m as f64;
        let snr = (mu - 1.0) / (m - mu).max(1e-9);
        if snr <= 0.0 {
            return 0.0;
        }
        10.0 * (snr / self.t_s).log10()
    }
}

/// M2M4 C/N0 estimator over a sliding window of `window` complex prompts of `t_s` seconds each.
#[derive(Clone, Debug)]
pub struct M2m4Estimator {
    window: usize,
    t_s: f64,
    powers: VecDeque<f64>,
    m2: f64,
    m4: f64,
}

impl M2m4Estimator {
    pub fn new(window: usize, t_s: f64) -> Self {
        M2m4Estimator {
            window: window.max(2),
            t_s,
            powers: VecDeque::new(),
            m2: 0.0,
            m4: 0.0,
        }
    }

    pub fn reset(&mut self) {
        self.powers.clear();
        self.m2 = 0.0;
        self.m4 = 0.0;
    }

    pub fn len(&self) -> usize {
        self.powers.len()
    }

    pub fn is_empty(&self) -> bool {
        self.powers.is_empty()
    }

    pub fn push(&mut self, p: Complex64) {
        let power = p.norm_sqr();
        self.powers.push_back(power);
        self.m2 += power;
        self.m4 += power * power;
        if self.powers.len() > self.window {
            let old = self.powers.pop_front().unwrap();
            self.m2 -= old;
            self.m4 -= old * old;
        }
    }

    /// The estimate, dB-Hz (NaN when empty; 0 when no signal power is seen).
    pub fn cn0_dbhz(&self) -> f64 {
        let n = self.powers.len();
        if n < 2 {
            return f64::NAN;
        }
        let m2 = (self.m2 / n as f64).max(0.0);
        let m4 = (self.m4 / n as f64).max(0.0);
        let ps = (2.0 * m2 * m2 - m4).max(0.0).sqrt();
        let pn = m2 - ps;
        if ps <= 0.0 || pn <= 0.0 {
            return if ps > 0.0 { 99.0 } else { 0.0 };
        }
        10.0 * (ps / pn / self.t_s).log10()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// 1-ms prompts of C/N0 `cn0_dbhz` (unit noise variance per prompt), with a random phase walk and
    /// data bits every 20 prompts.
    fn prompts(cn0_dbhz: f64, count: usize, seed: u64) -> Vec<Complex64> {
        let snr = 10f64.powf(cn0_dbhz / 10.0) * 1e-3;
        let amp = snr.sqrt();
        let mut rng = Rng::new(seed);
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let mut bit = 1.0;
        (0..count)
            .map(|k| {
                if k % 20 == 0 && rng.gaussian() > 0.0 {
                    bit = -bit;
                }
                let phase = 0.3 + 0.001 * k as f64;
                Complex64::from_polar(amp * bit, phase)
                    + Complex64::new(rng.gaussian() * s, rng.gaussian() * s)
            })
            .collect()
    }

    #[test]
    fn nwpr_and_m2m4_estimate_cn0_within_half_a_db() {
        for &cn0 in &[25.0, 27.5, 30.0, 35.0, 40.0, 45.0, 50.0] {
            let p = prompts(cn0, 20_000, cn0 as u64);
            let mut nwpr = NwprEstimator::new(20, 1000, 1e-3);
            let mut m2m4 = M2m4Estimator::new(20_000, 1e-3);
            for &x in &p {
                nwpr.push(x);
                m2m4.push(x);
            }
            assert!(
                (nwpr.cn0_dbhz() - cn0).abs() < 0.5,
                "NWPR {cn0}: {}",
                nwpr.cn0_dbhz()
            );
            // M2M4 on 1-ms prompts (the estimate before bit synchronization) is biased low below a
            // prompt SNR of about 0 dB (1.5 dB at 25 dB-Hz): checked from 30 dB-Hz; NWPR, the estimate
            // in the PLL state, from 25.
            if cn0 >= 30.0 {
                assert!(
                    (m2m4.cn0_dbhz() - cn0).abs() < 0.5,
                    "M2M4 {cn0}: {}",
                    m2m4.cn0_dbhz()
                );
            }
        }
    }

    #[test]
    fn lock_metrics_closed_forms() {
        let p = Complex64::from_polar(2.0, 0.1);
        assert!((phase_lock_metric(p) - (0.2f64).cos()).abs() < 1e-12);
        assert!((phase_lock_metric(-p) - (0.2f64).cos()).abs() < 1e-12);
        let q = p * Complex64::from_polar(1.0, 0.3);
        assert!((frequency_lock_metric(p, q) - (0.6f64).cos()).abs() < 1e-12);
        let mut s = Smoothed::new(0.5);
        s.update(1.0);
        assert_eq!(s.update(1.0), 0.75);
    }
}
