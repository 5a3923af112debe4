//! Sampled C/A code replicas at any sampling rate, code phase and code rate.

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codes::ca_code;

    #[test]
    fn one_sample_per_chip_reproduces_the_code() {
        let code = ca_code(7).unwrap();
        let sampled = sample_code(&code, CA_CHIP_RATE_CPS, 0.0, CA_CHIP_RATE_CPS, 1023);
        assert!(sampled.iter().zip(code.iter()).all(|(s, c)| *s == *c as f32));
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
        assert_eq!(samples_per_code_period(16.3676e6).1, false);
    }
}
