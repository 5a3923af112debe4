//! A minimal GPS L1 C/A test-signal generator: complex baseband-at-IF samples of satellites with
//! constant Doppler, code delay, carrier phase and C/N0 in white Gaussian noise.
//!
//! This is the generator of the acquisition tests; the full simulator (two antennas, motion, the
//! indoor channel) builds on the same conventions. Signal model for satellite i at time t = n/fs:
//!
//!   s_i(t) = A_i · d_i(t) · c_i(t·r_i − τ_i) · exp(j(2π(f_IF + f_D,i)t + φ_i)),
//!
//! with code rate r_i = 1.023 MHz·(1 + f_D,i/f_L1), code delay τ_i in chips, data bits d_i of 20
//! code periods (±1, from a hash of the seed, or +1 without data), and A_i² = C/N0 · N0. The noise is
//! complex white Gaussian of variance σ² per sample (σ²/2 per component), so N0 = σ²/fs.

use num_complex::{Complex32, Complex64};

/// Samples between exact restarts of the carrier phasor.
const PHASOR_RESTART: u64 = 4096;

use crate::codes::ca_code;
use crate::constants::{CA_CODE_LENGTH, CODE_PERIODS_PER_BIT};
use crate::replica::code_rate_for_doppler;
use crate::rng::{hash3, Rng};

/// One satellite of a test signal.
#[derive(Clone, Debug, PartialEq)]
pub struct ToneSatellite {
    pub prn: u8,
    /// Carrier Doppler, Hz.
    pub doppler_hz: f64,
    /// Code delay at the first sample, chips: the code epoch begins this many chips later.
    pub code_phase_chips: f64,
    /// Carrier-to-noise density, dB-Hz.
    pub cn0_dbhz: f64,
    /// Carrier phase at the first sample, rad.
    pub carrier_phase_rad: f64,
    /// Modulate random ±1 data bits of 20 ms.
    pub with_data: bool,
}

/// Sampling and noise of a test signal.
#[derive(Clone, Debug, PartialEq)]
pub struct ToneSignalConfig {
    pub fs_hz: f64,
    pub if_hz: f64,
    /// Noise standard deviation per complex sample (σ, so σ²/2 per component); 0 for no noise
    /// (C/N0 then refers to σ = 1).
    pub noise_sigma: f64,
    pub seed: u64,
}

/// Data bit `index` (±1) of `prn`, fixed by the seed.
pub fn data_bit(seed: u64, prn: u8, index: i64) -> f32 {
    if hash3(seed, prn as u64, index as u64) & 1 == 0 {
        1.0
    } else {
        -1.0
    }
}

/// `count` samples of the satellites in noise, starting at sample index `first_sample` (so that a
/// long signal can be made in pieces with identical results).
pub fn synthesize(
    satellites: &[ToneSatellite],
    config: &ToneSignalConfig,
    first_sample: u64,
    count: usize,
) -> Result<Vec<Complex32>, String> {
    if !(config.fs_hz > 0.0 && config.fs_hz.is_finite()) {
        return Err(format!(
            "the sampling rate must be positive, not {} Hz",
            config.fs_hz
        ));
    }
    let noise_sigma_valid = config.noise_sigma >= 0.0 && config.noise_sigma.is_finite();
    if !config.if_hz.is_finite() || !noise_sigma_valid {
        return Err(format!(
            "the IF must be finite and the noise sigma not negative (if_hz {}, noise_sigma {})",
            config.if_hz, config.noise_sigma
        ));
    }
    for sat in satellites {
        let values = [
            sat.doppler_hz,
            sat.code_phase_chips,
            sat.cn0_dbhz,
            sat.carrier_phase_rad,
        ];
        if values.iter().any(|v| !v.is_finite()) {
            return Err(format!(
                "PRN {}: the Doppler, code phase, C/N0 and carrier phase must be finite, not {values:?}",
                sat.prn
            ));
        }
    }
    // Without noise, C/N0 refers to the noise density of σ = 1.
    let reference_sigma = if config.noise_sigma > 0.0 {
        config.noise_sigma
    } else {
        1.0
    };
    let noise_n0 = reference_sigma.powi(2) / config.fs_hz;
    let mut out = vec![Complex32::new(0.0, 0.0); count];
    for sat in satellites {
        let code = ca_code(sat.prn).ok_or_else(|| format!("PRN {} has no C/A code", sat.prn))?;
        let amplitude = (10f64.powf(sat.cn0_dbhz / 10.0) * noise_n0).sqrt();
        let chips_per_sample = code_rate_for_doppler(sat.doppler_hz) / config.fs_hz;
        let cycles_per_sample = (config.if_hz + sat.doppler_hz) / config.fs_hz;
        let chips_per_bit = (CA_CODE_LENGTH * CODE_PERIODS_PER_BIT) as f64;
        let step = Complex64::from_polar(1.0, 2.0 * std::f64::consts::PI * cycles_per_sample);
        let mut phasor = Complex64::new(0.0, 0.0);
        for (i, value) in out.iter_mut().enumerate() {
            let n = (first_sample + i as u64) as f64;
            let absolute = first_sample + i as u64;
            if i == 0 || absolute.is_multiple_of(PHASOR_RESTART) {
                // Restart the rotated phasor exactly at every multiple of PHASOR_RESTART samples
                // (f64 drift stays below 1e-12 rad) and rotate to this sample, so that a signal made
                // in pieces equals the signal made at once, bit for bit.
                let restart = absolute - absolute % PHASOR_RESTART;
                let phase = 2.0
                    * std::f64::consts::PI
                    * (restart as f64 * cycles_per_sample).rem_euclid(1.0)
                    + sat.carrier_phase_rad;
                phasor = Complex64::from_polar(amplitude, phase);
                for _ in restart..absolute {
                    phasor *= step;
                }
            }
            let chip_count = n * chips_per_sample - sat.code_phase_chips;
            let chip = chip_count.rem_euclid(CA_CODE_LENGTH as f64) as usize;
            let mut level = code[chip.min(CA_CODE_LENGTH - 1)] as f32;
            if sat.with_data {
                level *= data_bit(
                    config.seed,
                    sat.prn,
                    (chip_count / chips_per_bit).floor() as i64,
                );
            }
            *value += Complex32::new(phasor.re as f32, phasor.im as f32) * level;
            phasor *= step;
        }
    }
    if config.noise_sigma > 0.0 {
        // A generator per block of 2^16 samples keyed by the block index keeps pieces identical.
        let per_component = (config.noise_sigma / std::f64::consts::SQRT_2) as f32;
        const BLOCK: u64 = 1 << 16;
        let mut index = first_sample;
        let end = first_sample + count as u64;
        while index < end {
            let block = index / BLOCK;
            let mut rng = Rng::new(hash3(config.seed, 0x6e6f697365, block));
            for _ in 0..(index - block * BLOCK) * 2 {
                rng.gaussian();
            }
            let block_end = ((block + 1) * BLOCK).min(end);
            for k in index..block_end {
                let noise =
                    Complex32::new(rng.gaussian() as f32, rng.gaussian() as f32) * per_component;
                out[(k - first_sample) as usize] += noise;
            }
            index = block_end;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> ToneSignalConfig {
        ToneSignalConfig {
            fs_hz: 5e6,
            if_hz: 0.42e6,
            noise_sigma: 1.0,
            seed: 3,
        }
    }

    #[test]
    fn pieces_equal_the_whole() {
        let sats = vec![ToneSatellite {
            prn: 5,
            doppler_hz: 1234.0,
            code_phase_chips: 100.5,
            cn0_dbhz: 45.0,
            carrier_phase_rad: 0.3,
            with_data: true,
        }];
        let whole = synthesize(&sats, &config(), 0, 150_000).unwrap();
        let first = synthesize(&sats, &config(), 0, 70_001).unwrap();
        let second = synthesize(&sats, &config(), 70_001, 79_999).unwrap();
        let joined: Vec<Complex32> = first.into_iter().chain(second).collect();
        assert_eq!(whole, joined);
    }

    #[test]
    fn signal_power_matches_cn0() {
        // Without noise the power per sample is C = C/N0 · σ²/fs.
        let sats = vec![ToneSatellite {
            prn: 1,
            doppler_hz: 0.0,
            code_phase_chips: 0.0,
            cn0_dbhz: 50.0,
            carrier_phase_rad: 0.0,
            with_data: false,
        }];
        let cfg = ToneSignalConfig {
            noise_sigma: 0.0,
            ..config()
        };
        let clean = synthesize(&sats, &cfg, 0, 5000).unwrap();
        let power: f64 = clean.iter().map(|c| c.norm_sqr() as f64).sum::<f64>() / 5000.0;
        let expected = 1e5 / 5e6;
        assert!(
            (power / expected - 1.0).abs() < 1e-3,
            "{power} vs {expected}"
        );
    }

    #[test]
    fn noise_variance_is_sigma_squared() {
        let samples = synthesize(&[], &config(), 0, 200_000).unwrap();
        let power: f64 = samples.iter().map(|c| c.norm_sqr() as f64).sum::<f64>() / 200_000.0;
        // Standard error of the power of 200 000 complex Gaussian samples: 1/sqrt(200 000) = 0.0022.
        assert!((power - 1.0).abs() < 0.011, "{power}");
    }
}
