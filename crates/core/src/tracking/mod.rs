//! The tracking channel: an FLL-assisted PLL and a carrier-aided DLL on early/prompt/late
//! correlators, with a table-driven state machine (pull-in → FLL → FLL+PLL → PLL → lost), bit
//! synchronization, lock indicators and C/N0 estimation. See docs/tracking.md.
//!
//! - [`loop_filter`]: loop filters from order and noise bandwidth; discrete noise and Doppler
//!   bandwidths (thesis Equations 3-5 and 3-6).
//! - [`discriminators`]: Costas/atan2 phase, cross-product frequency, normalized early-minus-late.
//! - [`lock`]: phase and frequency lock indicators, NWPR and M2M4 C/N0 estimators.
//! - [`state_machine`]: the state table and its evaluation.
//! - [`channel`]: [`TrackingChannel`], which consumes blocks of samples and emits one
//!   [`EpochOutput`] per integration.

pub mod channel;
pub mod discriminators;
pub mod lock;
pub mod loop_filter;
pub mod state_machine;

pub use channel::{EpochOutput, TrackingChannel};
pub use state_machine::TrackState;

/// Code discriminator of the DLL.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DllDiscriminator {
    /// (1 − d)·(|E| − |L|)/(|E| + |L|).
    Envelope,
    /// (1 − d)/2·(|E|² − |L|²)/(|E|² + |L|²).
    Power,
}

/// Parameters of a tracking channel. Defaults: thesis Table 5.1 (FLL order 2 at 8 Hz, PLL order 3
/// at 15 Hz, coherent integration up to 20 ms) and a 2 Hz carrier-aided DLL.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackingConfig {
    pub fll_order: u8,
    pub fll_bandwidth_hz: f64,
    pub pll_order: u8,
    pub pll_bandwidth_hz: f64,
    pub dll_order: u8,
    pub dll_bandwidth_hz: f64,
    /// FLL bandwidth in the FLL+PLL state (the assist once the PLL is closed), Hz. At 1 ms the
    /// cross-product discriminator is noisy (≈90 Hz rms per ms at 35 dB-Hz), and an 8-Hz assist adds
    /// ≈10 Hz rms to the NCO frequency, enough to keep the PLL from locking below ≈40 dB-Hz.
    pub fll_assist_bandwidth_hz: f64,
    /// FLL bandwidth of the pull-in state, Hz.
    pub pullin_fll_bandwidth_hz: f64,
    /// DLL bandwidth of the pull-in state, Hz.
    pub pullin_dll_bandwidth_hz: f64,
    /// Duration of the pull-in state, ms.
    pub pullin_ms: u32,
    /// Minimum time in the FLL state, ms.
    pub fll_min_ms: u32,
    /// Hold of the FLL's frequency-lock condition, ms.
    pub fll_lock_hold_ms: u32,
    /// Time in the FLL or FLL+PLL state without reaching the next state after which lock is lost, ms.
    pub fll_timeout_ms: u32,
    /// Smoothed FLI at or above which the FLL is in lock (FLL → FLL+PLL).
    pub fli_lock_threshold: f64,
    /// Smoothed FLI below which (for `loss_hold_ms`) the FLL+PLL falls back to the FLL.
    pub fli_loss_threshold: f64,
    /// Smoothed PLI at or above which (for `pll_lock_hold_ms`) the PLL is in lock (→ PLL).
    pub pli_lock_threshold: f64,
    /// Smoothed PLI below which (for `loss_hold_ms`) the PLL falls back to FLL+PLL.
    pub pli_loss_threshold: f64,
    pub pll_lock_hold_ms: u32,
    pub loss_hold_ms: u32,
    /// C/N0 estimate below which (for `lost_hold_ms`) lock is lost, dB-Hz.
    pub cn0_lost_dbhz: f64,
    pub lost_hold_ms: u32,
    /// Offset of the early and late correlators from the prompt, chips (0.5: 1-chip E−L spacing).
    pub correlator_offset_chips: f64,
    /// Coherent integration after bit synchronization, ms (a divisor of 20).
    pub coherent_ms: u32,
    /// Data bits of 1-ms sign-change histogram before the bit-sync decision.
    pub bit_sync_bits: u32,
    /// Costas atan(Q/I) phase discriminator (data bits); false: atan2 (pilot or wiped bits).
    pub costas: bool,
    pub dll_discriminator: DllDiscriminator,
    /// Time constant of the lock-indicator smoothing, ms.
    pub indicator_time_ms: f64,
    /// Window of the C/N0 estimators, ms (M2M4 over 1-ms prompts before bit sync; NWPR blocks of 20 ms
    /// aligned to bits after).
    pub cn0_window_ms: u32,
}

impl Default for TrackingConfig {
    fn default() -> Self {
        TrackingConfig {
            fll_order: 2,
            fll_bandwidth_hz: 8.0,
            pll_order: 3,
            pll_bandwidth_hz: 15.0,
            dll_order: 1,
            dll_bandwidth_hz: 2.0,
            fll_assist_bandwidth_hz: 0.5,
            pullin_fll_bandwidth_hz: 10.0,
            pullin_dll_bandwidth_hz: 5.0,
            pullin_ms: 200,
            fll_min_ms: 500,
            fll_lock_hold_ms: 100,
            fll_timeout_ms: 5000,
            fli_lock_threshold: 0.9,
            fli_loss_threshold: 0.7,
            pli_lock_threshold: 0.7,
            pli_loss_threshold: 0.3,
            pll_lock_hold_ms: 100,
            loss_hold_ms: 200,
            cn0_lost_dbhz: 20.0,
            lost_hold_ms: 100,
            correlator_offset_chips: 0.5,
            coherent_ms: 20,
            bit_sync_bits: 50,
            costas: true,
            dll_discriminator: DllDiscriminator::Envelope,
            indicator_time_ms: 100.0,
            cn0_window_ms: 1000,
        }
    }
}

impl TrackingConfig {
    /// Check the parameters; an error names the field and what was expected.
    pub fn validate(&self) -> Result<(), String> {
        if !(1..=3).contains(&self.pll_order) {
            return Err(format!("pll_order must be 1 to 3, not {}", self.pll_order));
        }
        if !(1..=2).contains(&self.fll_order) {
            return Err(format!("fll_order must be 1 or 2, not {}", self.fll_order));
        }
        if !(1..=2).contains(&self.dll_order) {
            return Err(format!("dll_order must be 1 or 2, not {}", self.dll_order));
        }
        for (name, v) in [
            ("fll_bandwidth_hz", self.fll_bandwidth_hz),
            ("pll_bandwidth_hz", self.pll_bandwidth_hz),
            ("dll_bandwidth_hz", self.dll_bandwidth_hz),
            ("pullin_fll_bandwidth_hz", self.pullin_fll_bandwidth_hz),
            ("fll_assist_bandwidth_hz", self.fll_assist_bandwidth_hz),
            ("pullin_dll_bandwidth_hz", self.pullin_dll_bandwidth_hz),
            ("indicator_time_ms", self.indicator_time_ms),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(format!("{name} must be positive, not {v}"));
            }
        }
        if !(self.correlator_offset_chips > 0.0 && self.correlator_offset_chips < 1.0) {
            return Err(format!(
                "correlator_offset_chips must be between 0 and 1 chip, not {}",
                self.correlator_offset_chips
            ));
        }
        if self.coherent_ms == 0 || 20 % self.coherent_ms != 0 {
            return Err(format!(
                "coherent_ms must divide 20 (1, 2, 4, 5, 10 or 20), not {}",
                self.coherent_ms
            ));
        }
        if self.bit_sync_bits < 5 {
            return Err(format!(
                "bit_sync_bits must be at least 5, not {}",
                self.bit_sync_bits
            ));
        }
        if self.cn0_window_ms < 20 {
            return Err(format!(
                "cn0_window_ms must be at least 20, not {}",
                self.cn0_window_ms
            ));
        }
        Ok(())
    }
}
