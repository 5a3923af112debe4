//! Carrier-phase, carrier-frequency and code discriminators (Kaplan & Hegarty, Tables 5.2 to 5.4).
//!
//! Conventions: a prompt P = I + jQ = A·exp(j(θ_signal − θ_replica)), so a positive phase error
//! means the signal leads the replica (raise the NCO frequency); the code error δ = signal code phase
//! − replica code phase, chips (positive: advance the replica).

use num_complex::Complex64;

/// Costas phase discriminator atan(Q/I), cycles, in (−¼, ¼]: insensitive to data-bit sign.
pub fn costas_atan(p: Complex64) -> f64 {
    if p.re == 0.0 {
        return if p.im == 0.0 {
            0.0
        } else {
            0.25 * p.im.signum()
        };
    }
    (p.im / p.re).atan() / std::f64::consts::TAU
}

/// Four-quadrant phase discriminator atan2(Q, I), cycles, in (−½, ½] (no data bits, or bits wiped).
pub fn phase_atan2(p: Complex64) -> f64 {
    p.im.atan2(p.re) / std::f64::consts::TAU
}

/// Cross-product frequency discriminator from two successive prompts `p1` then `p2` whose starts
/// are `dt_s` apart: atan2(cross, dot)/(2π·dt), Hz, range ±1/(2·dt) (no bit change between them).
pub fn freq_atan2(p1: Complex64, p2: Complex64, dt_s: f64) -> f64 {
    let cross = p1.re * p2.im - p1.im * p2.re;
    let dot = p1.re * p2.re + p1.im * p2.im;
    cross.atan2(dot) / (std::f64::consts::TAU * dt_s)
}

/// Decision-directed frequency discriminator atan(cross/dot)/(2π·dt), Hz, range ±1/(4·dt):
/// insensitive to a data-bit change between the prompts.
pub fn freq_atan(p1: Complex64, p2: Complex64, dt_s: f64) -> f64 {
    let cross = p1.re * p2.im - p1.im * p2.re;
    let dot = p1.re * p2.re + p1.im * p2.im;
    if dot == 0.0 {
        return 0.25 / dt_s * cross.signum();
    }
    (cross / dot).atan() / (std::f64::consts::TAU * dt_s)
}

/// Normalized early-minus-late envelope discriminator, chips: (1 − d)·(|E| − |L|)/(|E| + |L|) for an
/// early/late offset of `d` chips from the prompt. It equals the code error δ for |δ| ≤ d on the
/// ideal triangle correlation (infinite bandwidth), for any signal amplitude.
pub fn dll_envelope(early: Complex64, late: Complex64, offset_chips: f64) -> f64 {
    let (e, l) = (early.norm(), late.norm());
    if e + l == 0.0 {
        return 0.0;
    }
    (1.0 - offset_chips) * (e - l) / (e + l)
}

/// Normalized early-minus-late power discriminator, chips: ((1 − d)/2)·(|E|² − |L|²)/(|E|² + |L|²)
/// (equal to δ to first order on the triangle; slightly compressive away from zero).
pub fn dll_power(early: Complex64, late: Complex64, offset_chips: f64) -> f64 {
    let (e, l) = (early.norm_sqr(), late.norm_sqr());
    if e + l == 0.0 {
        return 0.0;
    }
    0.5 * (1.0 - offset_chips) * (e - l) / (e + l)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn triangle(x: f64) -> f64 {
        (1.0 - x.abs()).max(0.0)
    }

    #[test]
    fn costas_and_atan2_recover_the_phase() {
        for k in -40..=40 {
            let phi = k as f64 * 0.005; // cycles
            let p = Complex64::from_polar(3.0, phi * std::f64::consts::TAU);
            assert!((phase_atan2(p) - phi).abs() < 1e-12);
            if phi.abs() < 0.25 {
                assert!((costas_atan(p) - phi).abs() < 1e-12);
                // a data-bit flip does not change the Costas output
                assert!((costas_atan(-p) - phi).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn frequency_discriminators_recover_the_frequency() {
        let dt = 1e-3;
        for &f in &[-480.0, -240.0, -10.0, 0.0, 3.3, 120.0, 249.0, 490.0] {
            let p1 = Complex64::from_polar(2.0, 0.7);
            let p2 = p1 * Complex64::from_polar(1.0, std::f64::consts::TAU * f * dt);
            assert!((freq_atan2(p1, p2, dt) - f).abs() < 1e-9, "{f}");
            if f64::abs(f) < 250.0 {
                assert!((freq_atan(p1, p2, dt) - f).abs() < 1e-9, "{f}");
                assert!((freq_atan(p1, -p2, dt) - f).abs() < 1e-9, "bit flip {f}");
            }
        }
    }

    #[test]
    fn dll_discriminators_equal_the_code_error_on_the_triangle() {
        for &d in &[0.5, 0.25, 0.1] {
            for k in -9..=9 {
                let delta = d * k as f64 / 10.0;
                let amp = Complex64::from_polar(5.0, 1.1);
                let e = amp * triangle(delta - d);
                let l = amp * triangle(delta + d);
                assert!(
                    (dll_envelope(e, l, d) - delta).abs() < 1e-12,
                    "d {d} δ {delta}"
                );
                // power form: exact closed form (1−d)/2·(E²−L²)/(E²+L²) with E,L = 1−d ± δ
                let closed = 0.5 * (1.0 - d) * (4.0 * (1.0 - d) * delta)
                    / (2.0 * (1.0 - d).powi(2) + 2.0 * delta * delta);
                assert!((dll_power(e, l, d) - closed).abs() < 1e-12);
                if delta.abs() < 0.05 {
                    assert!((dll_power(e, l, d) - delta).abs() < 0.02 * d.max(delta.abs()) + 1e-3);
                }
            }
        }
    }
}
