//! Detection statistics of a non-coherent correlation detector.
//!
//! A search cell holds S = Σ_{k=1..K} |C_k|², the sum of K non-coherent blocks of a coherent
//! correlation C_k. Under noise alone each |C_k|²/σ² is exponential (χ² with 2 degrees of freedom,
//! halved), so S/σ² is Gamma(K, 1), i.e. 2S/σ² ~ χ²(2K). The acquisition metric is S divided by the
//! noise floor E[S] = Kσ², so metric·K ~ Gamma(K, 1) without signal. With signal amplitude A,
//! 2S/σ² is non-central χ²(2K, λ = 2K|A|²/σ²); the non-central case is evaluated in Python
//! (`indoorgnss.analysis.detection_theory`) for the theoretical curves.

/// ln Γ(x) for x > 0 (Lanczos approximation, g = 7, 9 terms; relative error below 1e-13).
pub fn ln_gamma(x: f64) -> f64 {
    const COEFFICIENTS: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let t = x + 7.5;
    let sum = COEFFICIENTS[1..]
        .iter()
        .enumerate()
        .fold(COEFFICIENTS[0], |acc, (i, c)| {
            acc + c / (x + i as f64 + 1.0)
        });
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + sum.ln()
}

/// ln of the survival function of Gamma(shape, 1) at `x`: ln Q(shape, x), the regularized upper
/// incomplete gamma function (series below shape + 1, continued fraction above).
pub fn ln_gamma_survival(shape: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let ln_prefactor = -x + shape * x.ln() - ln_gamma(shape);
    if x < shape + 1.0 {
        // P(a, x) = prefactor · Σ x^n / (a (a+1) ... (a+n)).
        let (mut term, mut sum, mut a) = (1.0 / shape, 1.0 / shape, shape);
        for _ in 0..10_000 {
            a += 1.0;
            term *= x / a;
            sum += term;
            if term < sum * 1e-17 {
                break;
            }
        }
        let lower = (ln_prefactor + sum.ln()).exp();
        (-lower).ln_1p()
    } else {
        // Modified Lentz evaluation of the continued fraction of Q(a, x).
        let tiny = 1e-300;
        let mut b = x + 1.0 - shape;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - shape);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        ln_prefactor + h.ln()
    }
}

/// The x at which Gamma(shape, 1) has survival probability `probability` (0 < p < 1).
pub fn gamma_inverse_survival(shape: f64, probability: f64) -> f64 {
    let target = probability.ln();
    let (mut low, mut high) = (0.0_f64, 1.0_f64);
    while ln_gamma_survival(shape, high) > target {
        high *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (low + high);
        if ln_gamma_survival(shape, mid) > target {
            low = mid;
        } else {
            high = mid;
        }
    }
    0.5 * (low + high)
}

/// Per-cell false-alarm probability that gives `total_probability` for a search over `cells`
/// independent cells: 1 − (1 − P_fa)^(1/cells). For correlated cells (oversampled code phase,
/// overlapping Doppler bins) the search's real false-alarm probability is lower: this is a bound.
pub fn per_cell_false_alarm(total_probability: f64, cells: usize) -> f64 {
    -((-total_probability).ln_1p() / cells.max(1) as f64).exp_m1()
}

/// Threshold on the peak-to-noise-floor metric for `noncoherent` degrees of freedom (the number of
/// independent non-coherent blocks, possibly fractional), `cells` searched cells and a search
/// false-alarm probability `total_probability`.
pub fn metric_threshold(total_probability: f64, cells: usize, noncoherent: f64) -> f64 {
    let per_cell = per_cell_false_alarm(total_probability, cells);
    gamma_inverse_survival(noncoherent, per_cell) / noncoherent
}

/// The shape of the Gamma law that has the mean and variance of the noise cells: mean²/variance.
/// For white Gaussian noise it equals the number of non-coherent blocks K; narrowband spurs or
/// noise correlated from block to block make it smaller.
pub fn effective_shape(mean: f64, variance: f64) -> f64 {
    if variance > 0.0 {
        mean * mean / variance
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponential_case_is_closed_form() {
        // K = 1: P(X > x) = e^-x.
        for &x in &[0.1, 1.0, 5.0, 30.0] {
            assert!((ln_gamma_survival(1.0, x) + x).abs() < 1e-10);
        }
        assert!((gamma_inverse_survival(1.0, 1e-6) - 1e6_f64.ln()).abs() < 1e-8);
    }

    #[test]
    fn matches_chi_square_tables() {
        // χ²(20) upper 1% point is 37.566 (Abramowitz & Stegun Table 26.8): Gamma(10,1) at 18.783.
        assert!((gamma_inverse_survival(10.0, 0.01) - 37.5662 / 2.0).abs() < 1e-3);
        // χ²(4) upper 0.1% point 18.467.
        assert!((gamma_inverse_survival(2.0, 0.001) - 18.4668 / 2.0).abs() < 1e-3);
        // χ²(7) upper 5% point 14.067 (a half-integer shape).
        assert!((gamma_inverse_survival(3.5, 0.05) - 14.0671 / 2.0).abs() < 1e-3);
    }

    #[test]
    fn integer_shape_matches_the_finite_sum() {
        // Q(k, x) = e^-x Σ_{i<k} x^i/i! for integer k, in both the series and fraction regions.
        for k in 1..=20usize {
            for &x in &[0.3, 2.0, 9.5, 25.0, 60.0] {
                let mut term = 1.0;
                let mut sum = 1.0;
                for i in 1..k {
                    term *= x / i as f64;
                    sum += term;
                }
                let exact = -x + sum.ln();
                assert!(
                    (ln_gamma_survival(k as f64, x) - exact).abs() < 1e-9,
                    "k {k} x {x}"
                );
            }
        }
        assert!((ln_gamma(10.0) - 362_880f64.ln()).abs() < 1e-12);
    }

    #[test]
    fn per_cell_probability_bounds() {
        let p = per_cell_false_alarm(1e-3, 1000);
        assert!((p - 1.0005e-6).abs() < 1e-9);
        assert!(metric_threshold(1e-3, 1000, 10.0) > metric_threshold(1e-2, 1000, 10.0));
    }
}
