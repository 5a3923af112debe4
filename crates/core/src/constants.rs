//! Physical and signal constants of GPS L1 C/A (IS-GPS-200).

/// L1 carrier frequency, Hz.
pub const L1_FREQUENCY_HZ: f64 = 1_575.42e6;
/// C/A code chipping rate, chips per second.
pub const CA_CHIP_RATE_CPS: f64 = 1.023e6;
/// C/A code length, chips.
pub const CA_CODE_LENGTH: usize = 1023;
/// C/A code period, s.
pub const CA_CODE_PERIOD_S: f64 = 1e-3;
/// Number of C/A code periods in one LNAV data bit.
pub const CODE_PERIODS_PER_BIT: usize = 20;
/// Speed of light in vacuum, m/s (IS-GPS-200).
pub const SPEED_OF_LIGHT_MPS: f64 = 299_792_458.0;
