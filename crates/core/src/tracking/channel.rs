//! One tracking channel: correlators, loops, bit synchronization, lock detection, C/N0.
//!
//! The correlators run once per C/A code period: a code NCO (f64 code phase at each code epoch,
//! 32.32 fixed point within the period) indexes a padded code table for the early, prompt and late
//! replicas, and a carrier NCO rotates a unit phasor per sample (restarted from the exact f64 phase
//! at each period), mixing the samples down from IF + Doppler. Integrations are sums of whole code
//! periods: 1 ms until bit synchronization, then up to `coherent_ms` aligned to bit edges (in the
//! states whose table row allows it). The loops update at the end of each integration and their
//! new rates apply from the next one. The structure (per-period correlation, FLL in pull-in then
//! PLL, carrier-aided DLL on non-coherent E/L, histogram bit sync) follows PocketSDR's `sdr_ch.py`
//! and FGI-GSRx `track/`; the code is independent.

use num_complex::{Complex32, Complex64};

use super::discriminators::{
    costas_atan, dll_envelope, dll_power, freq_atan, freq_atan2, phase_atan2,
};
use super::lock::{M2m4Estimator, NwprEstimator, Smoothed};
use super::loop_filter::{CarrierLoopDesign, CarrierLoopFilter, CodeLoopFilter};
use super::state_machine::{
    default_table, FreqDiscriminator, Indicators, StateMachine, StateRow, TrackState,
};
use super::{DllDiscriminator, TrackingConfig};
use crate::codes::ca_code;
use crate::constants::{CA_CHIP_RATE_CPS, CA_CODE_LENGTH, CODE_PERIODS_PER_BIT, L1_FREQUENCY_HZ};
use crate::replica::wipe_carrier;

const PAD: usize = 3;
const FRAC: f64 = 4294967296.0; // 2^32
const CODE_TABLE: usize = 2048;

/// One record per integration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpochOutput {
    /// Stream index of the first sample after the code epoch that ended the integration (the
    /// receiver time of the epoch; the epoch itself lies `code_phase_chips·fs/code_rate_cps` samples
    /// earlier).
    pub epoch_sample: u64,
    /// Replica code phase at `epoch_sample`, chips (in [0, chips per sample)).
    pub code_phase_chips: f64,
    /// Code NCO rate for the next integration, chips/s.
    pub code_rate_cps: f64,
    /// Accumulated carrier phase of the replica relative to the IF carrier at `epoch_sample`, cycles.
    pub carrier_cycles: f64,
    /// Carrier Doppler estimate (the carrier NCO frequency minus IF for the next integration), Hz.
    pub doppler_hz: f64,
    pub prompt_i: f64,
    pub prompt_q: f64,
    pub early_power: f64,
    pub late_power: f64,
    /// Phase lock indicator: smoothed (I² − Q²) over smoothed (I² + Q²) of the prompts (Van
    /// Dierendonck's NBD/NBP): cos 2φ·s/(1+s) at prompt SNR s; about 0 without signal.
    pub pli: f64,
    /// Frequency lock indicator: smoothed (dot² − cross²)/(dot² + cross²) of successive prompts.
    pub fli: f64,
    /// The indicators divided by their SNR factors (from the C/N0 estimate), as the state machine
    /// uses them.
    pub pli_compensated: f64,
    pub fli_compensated: f64,
    pub cn0_dbhz: f64,
    /// The state during the integration.
    pub state: TrackState,
    pub bit_sync: bool,
    pub integration_ms: u32,
    /// Index of the first code period of the integration since the channel started.
    pub ms_index: u64,
    /// Discriminator outputs: phase (cycles), frequency (Hz), code (chips).
    pub phase_error_cycles: f64,
    pub freq_error_hz: f64,
    pub code_error_chips: f64,
}

fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 {
        a / b
    } else {
        0.0
    }
}

/// The correlations of one code period.
struct Correlation {
    early: Complex64,
    first_half: Complex64,
    second_half: Complex64,
    late: Complex64,
}

/// Early, prompt and late correlations of the carrier-wiped `samples` with the code table `code`
/// (the code padded by PAD chips), from the 32.32 fixed-point code phase `phase` (PAD included)
/// advancing `step_fx` a sample, the early and late replicas `offset_fx` either side; returns the
/// three sums and the phase after the last sample.
///
/// The six accumulators are separate f32 locals, so that the loop keeps them in registers whatever
/// the surrounding code (an accumulator array indexed in the loop may be spilled to the stack, which
/// halves the speed); each is summed in sample order, as a plain `+=` loop would.
#[inline(always)]
fn early_prompt_late(
    samples: &[Complex32],
    code: &[f32; CODE_TABLE],
    mut phase: u64,
    step_fx: u64,
    offset_fx: u64,
) -> ([Complex32; 3], u64) {
    const MASK: usize = CODE_TABLE - 1;
    let (mut early_re, mut early_im) = (0f32, 0f32);
    let (mut prompt_re, mut prompt_im) = (0f32, 0f32);
    let (mut late_re, mut late_im) = (0f32, 0f32);
    for &x in samples {
        // Indices stay below 1023 + 2·PAD + 1 < CODE_TABLE; the mask only removes the checks.
        let prompt = code[(phase >> 32) as usize & MASK];
        let early = code[((phase + offset_fx) >> 32) as usize & MASK];
        let late = code[((phase - offset_fx) >> 32) as usize & MASK];
        prompt_re += x.re * prompt;
        prompt_im += x.im * prompt;
        early_re += x.re * early;
        early_im += x.im * early;
        late_re += x.re * late;
        late_im += x.im * late;
        phase += step_fx;
    }
    (
        [
            Complex32::new(early_re, early_im),
            Complex32::new(prompt_re, prompt_im),
            Complex32::new(late_re, late_im),
        ],
        phase,
    )
}

/// The discriminator outputs of one integration.
struct Discriminators {
    phase_cycles: f64,
    freq_hz: f64,
    code_chips: f64,
}

/// The lock indicators of one integration, as smoothed and divided by their SNR factors.
struct LockIndicators {
    pli: f64,
    fli: f64,
    pli_compensated: f64,
    fli_compensated: f64,
}

/// A tracking channel for one PRN.
pub struct TrackingChannel {
    prn: u8,
    fs_hz: f64,
    if_hz: f64,
    config: TrackingConfig,
    /// The ±1 code padded by PAD chips on both sides (index = chip + PAD), in a power-of-two table
    /// so that masked indices need no bounds checks.
    code: Box<[f32; CODE_TABLE]>,
    machine: StateMachine,
    carrier_filter: CarrierLoopFilter,
    code_filter: CodeLoopFilter,
    doppler_hz: f64,
    code_rate_cps: f64,
    dll_correction_cps: f64,
    /// A start to apply: (code delay chips, reference sample or None for the first sample seen).
    pending: Option<(f64, Option<u64>)>,
    /// Stream index of the next code period's first sample, and the NCO states there.
    pos: u64,
    code_phase: f64,
    carrier_cycles: f64,
    started: bool,
    buf: Vec<Complex32>,
    /// Carrier-wiped samples of the current code period (reused).
    scratch: Vec<Complex32>,
    buf_start: u64,
    expected_next: Option<u64>,
    // Integration in progress.
    acc_e: Complex64,
    acc_p: Complex64,
    acc_l: Complex64,
    acc_first: Complex64,
    acc_second: Complex64,
    acc_ms: u32,
    acc_samples: u64,
    acc_target: u32,
    acc_first_ms: u64,
    prev_prompt: Option<(Complex64, u32)>,
    prev_ms_prompt: Option<Complex64>,
    ms_count: u64,
    histogram: [u32; CODE_PERIODS_PER_BIT],
    histogram_ms: u32,
    bit_synced: bool,
    bit_edge: u64,
    /// Smoothed narrowband difference and power, I² − Q² and I² + Q² (phase lock indicator).
    nbd: Smoothed,
    nbp: Smoothed,
    /// Smoothed dot² − cross² and dot² + cross² of successive prompts (frequency lock indicator).
    fld: Smoothed,
    flp: Smoothed,
    /// Restart the FLI smoothing at its next update (after an integration-length change).
    fli_restart: bool,
    nwpr: NwprEstimator,
    m2m4: M2m4Estimator,
    cn0_dbhz: f64,
}

impl TrackingChannel {
    /// A channel for `prn` at sampling rate `fs_hz` and IF `if_hz`, starting from the acquisition's
    /// Doppler and code delay (chips after the first sample fed at which a code epoch begins).
    pub fn new(
        prn: u8,
        fs_hz: f64,
        if_hz: f64,
        initial_doppler_hz: f64,
        initial_code_phase_chips: f64,
        config: TrackingConfig,
    ) -> Result<Self, String> {
        config.validate()?;
        if !(fs_hz > 0.0 && fs_hz.is_finite()) {
            return Err(format!("fs_hz must be positive, not {fs_hz}"));
        }
        if !initial_doppler_hz.is_finite() || !initial_code_phase_chips.is_finite() {
            return Err("the initial Doppler and code phase must be finite".into());
        }
        let raw = ca_code(prn).ok_or_else(|| format!("PRN {prn} has no C/A code (1 to 37)"))?;
        let n = CA_CODE_LENGTH as i64;
        let mut code = Box::new([0f32; CODE_TABLE]);
        for (j, c) in code.iter_mut().enumerate() {
            *c = raw[((j as i64 - PAD as i64).rem_euclid(n)) as usize] as f32;
        }
        let machine = StateMachine::new(default_table(&config), TrackState::PullIn);
        let alpha = (1.0 / config.indicator_time_ms).min(1.0);
        let cn0_blocks = (config.cn0_window_ms / 20).max(1) as usize;
        let mut ch = TrackingChannel {
            prn,
            fs_hz,
            if_hz,
            code,
            machine,
            carrier_filter: CarrierLoopFilter::new(initial_doppler_hz),
            code_filter: CodeLoopFilter::default(),
            doppler_hz: initial_doppler_hz,
            code_rate_cps: CA_CHIP_RATE_CPS * (1.0 + initial_doppler_hz / L1_FREQUENCY_HZ),
            dll_correction_cps: 0.0,
            pending: Some((initial_code_phase_chips, None)),
            pos: 0,
            code_phase: 0.0,
            carrier_cycles: 0.0,
            started: false,
            buf: Vec::new(),
            scratch: Vec::new(),
            buf_start: 0,
            expected_next: None,
            acc_e: Complex64::default(),
            acc_p: Complex64::default(),
            acc_l: Complex64::default(),
            acc_first: Complex64::default(),
            acc_second: Complex64::default(),
            acc_ms: 0,
            acc_samples: 0,
            acc_target: 1,
            acc_first_ms: 0,
            prev_prompt: None,
            prev_ms_prompt: None,
            ms_count: 0,
            histogram: [0; CODE_PERIODS_PER_BIT],
            histogram_ms: 0,
            bit_synced: false,
            bit_edge: 0,
            nbd: Smoothed::new(alpha),
            nbp: Smoothed::new(alpha),
            fld: Smoothed::new(alpha),
            flp: Smoothed::new(alpha),
            fli_restart: false,
            nwpr: NwprEstimator::new(CODE_PERIODS_PER_BIT, cn0_blocks, 1e-3),
            m2m4: M2m4Estimator::new(config.cn0_window_ms as usize, 1e-3),
            cn0_dbhz: f64::NAN,
            config,
        };
        ch.nbp.value = 0.0;
        Ok(ch)
    }

    pub fn prn(&self) -> u8 {
        self.prn
    }

    pub fn state(&self) -> TrackState {
        self.machine.state()
    }

    pub fn bit_synced(&self) -> bool {
        self.bit_synced
    }

    /// Current Doppler estimate, Hz.
    pub fn doppler_hz(&self) -> f64 {
        self.doppler_hz
    }

    /// Restart from a new (e.g. assisted-acquisition) estimate: Doppler and code delay relative to
    /// stream sample `reference_sample`; the channel returns to pull-in and resynchronizes the bits.
    /// A Doppler or code delay that is not finite is refused (the channel is left as it was).
    pub fn reacquire(
        &mut self,
        doppler_hz: f64,
        code_delay_chips: f64,
        reference_sample: u64,
    ) -> Result<(), String> {
        if !doppler_hz.is_finite() || !code_delay_chips.is_finite() {
            return Err(format!(
                "PRN {}: a reacquisition needs a finite Doppler and code delay, not {doppler_hz} Hz and {code_delay_chips} chips",
                self.prn
            ));
        }
        self.carrier_filter = CarrierLoopFilter::new(doppler_hz);
        self.code_filter = CodeLoopFilter::default();
        self.doppler_hz = doppler_hz;
        self.dll_correction_cps = 0.0;
        self.code_rate_cps = CA_CHIP_RATE_CPS * (1.0 + doppler_hz / L1_FREQUENCY_HZ);
        self.pending = Some((code_delay_chips, Some(reference_sample)));
        self.machine.enter(TrackState::PullIn);
        self.reset_integration();
        self.prev_prompt = None;
        self.prev_ms_prompt = None;
        self.histogram = [0; CODE_PERIODS_PER_BIT];
        self.histogram_ms = 0;
        self.bit_synced = false;
        for s in [&mut self.nbd, &mut self.nbp, &mut self.fld, &mut self.flp] {
            s.value = 0.0;
        }
        self.nwpr.reset();
        self.m2m4.reset();
        self.cn0_dbhz = f64::NAN;
        Ok(())
    }

    fn reset_integration(&mut self) {
        self.acc_e = Complex64::default();
        self.acc_p = Complex64::default();
        self.acc_l = Complex64::default();
        self.acc_first = Complex64::default();
        self.acc_second = Complex64::default();
        self.acc_ms = 0;
        self.acc_samples = 0;
    }

    /// Consume `samples` (stream indices `first_sample_index`..) and return one record per
    /// integration completed. Blocks must be contiguous; any length is fine.
    pub fn process(
        &mut self,
        samples: &[Complex32],
        first_sample_index: u64,
    ) -> Result<Vec<EpochOutput>, String> {
        if let Some(expected) = self.expected_next {
            if first_sample_index != expected {
                return Err(format!(
                    "PRN {}: blocks must be contiguous: expected sample {expected}, got {first_sample_index}",
                    self.prn
                ));
            }
        } else {
            self.buf_start = first_sample_index;
        }
        self.expected_next = Some(first_sample_index + samples.len() as u64);
        // The stream available is the kept tail `buf` (from `buf_start`) followed by `samples` (from
        // `first`); periods are correlated straight from `samples` where they lie inside it.
        let first = first_sample_index;
        let end = first + samples.len() as u64;
        let mut scratch = std::mem::take(&mut self.scratch);
        let mut out = Vec::new();
        loop {
            if let Some((delay, reference)) = self.pending {
                let reference = reference.unwrap_or(self.buf_start);
                let step = self.code_rate_cps / self.fs_hz;
                let delay = delay.rem_euclid(CA_CODE_LENGTH as f64);
                let skip = (delay / step).ceil();
                self.pos = reference + skip as u64;
                self.code_phase = skip * step - delay;
                self.pending = None;
                self.started = true;
                self.reset_integration();
            }
            if !self.started {
                break;
            }
            if self.pos < self.buf_start {
                // The samples of this period were dropped (a reference before the kept samples): skip
                // ahead by whole code periods.
                let step = self.code_rate_cps / self.fs_hz;
                let period = CA_CODE_LENGTH as f64 / step;
                let periods = ((self.buf_start - self.pos) as f64 / period).ceil();
                let n = (periods * period - self.code_phase / step).ceil().max(0.0);
                self.code_phase += n * step - periods * CA_CODE_LENGTH as f64;
                self.carrier_cycles += self.doppler_hz * n / self.fs_hz;
                self.pos += n as u64;
                continue;
            }
            let step = self.code_rate_cps / self.fs_hz;
            let n = ((CA_CODE_LENGTH as f64 - self.code_phase) / step)
                .ceil()
                .max(1.0) as u64;
            if self.pos + n > end {
                break;
            }
            let joined;
            let segment: &[Complex32] = if self.pos >= first {
                let o = (self.pos - first) as usize;
                &samples[o..o + n as usize]
            } else if self.pos + n <= first {
                let o = (self.pos - self.buf_start) as usize;
                &self.buf[o..o + n as usize]
            } else {
                joined = [
                    &self.buf[(self.pos - self.buf_start) as usize..],
                    &samples[..(self.pos + n - first) as usize],
                ]
                .concat();
                &joined
            };
            let corr = self.correlate(segment, &mut scratch, step);
            if let Some(record) = self.code_period(corr, n, step) {
                out.push(record);
            }
        }
        self.scratch = scratch;
        // Keep what future periods need: the stream from the next period on.
        let keep_from = if self.started {
            self.pos.clamp(self.buf_start, end)
        } else {
            self.buf_start
        };
        if keep_from >= first {
            self.buf.clear();
            self.buf
                .extend_from_slice(&samples[(keep_from - first) as usize..]);
        } else {
            self.buf.drain(..(keep_from - self.buf_start) as usize);
            self.buf.extend_from_slice(samples);
        }
        self.buf_start = keep_from;
        Ok(out)
    }

    /// Early, prompt (two halves) and late correlations of one code period, `samples`: first the
    /// carrier wipe-off into a scratch buffer (four interleaved phasors so that the rotations do not
    /// form one long dependency chain), then the code replicas from the 32.32 fixed-point code NCO
    /// ([`early_prompt_late`] on each half).
    fn correlate(
        &self,
        samples: &[Complex32],
        scratch: &mut Vec<Complex32>,
        step: f64,
    ) -> Correlation {
        let n = samples.len();
        let start_cycles = (self.pos as f64 * (self.if_hz / self.fs_hz)).rem_euclid(1.0)
            + self.carrier_cycles.rem_euclid(1.0);
        wipe_carrier(
            samples,
            start_cycles,
            (self.if_hz + self.doppler_hz) / self.fs_hz,
            scratch,
        );
        let phase = ((self.code_phase + PAD as f64) * FRAC) as u64;
        let step_fx = (step * FRAC).round() as u64;
        let offset = (self.config.correlator_offset_chips * FRAC).round() as u64;
        let half = n / 2;
        let ([early_1, prompt_1, late_1], phase) =
            early_prompt_late(&scratch[..half], &self.code, phase, step_fx, offset);
        let ([early_2, prompt_2, late_2], _) =
            early_prompt_late(&scratch[half..n], &self.code, phase, step_fx, offset);
        let c = |z: Complex32| Complex64::new(z.re as f64, z.im as f64);
        Correlation {
            early: c(early_1 + early_2),
            first_half: c(prompt_1),
            second_half: c(prompt_2),
            late: c(late_1 + late_2),
        }
    }

    /// Account for one code period; returns a record when it ends an integration.
    fn code_period(&mut self, corr: Correlation, n: u64, step: f64) -> Option<EpochOutput> {
        let k = self.ms_count;
        self.advance_ncos(n, step);
        let prompt = corr.first_half + corr.second_half;
        let lost = self.machine.state() == TrackState::Lost;
        if self.machine.row().bit_sync && !self.bit_synced {
            self.bit_sync_step(k, prompt);
        }
        self.prev_ms_prompt = Some(prompt);
        self.feed_cn0_estimators(k, prompt);
        if self.integrate(&corr, prompt, k, n) {
            Some(self.end_integration(lost))
        } else {
            None
        }
    }

    /// Advance the NCOs over the `n` samples of a code period to the next one.
    fn advance_ncos(&mut self, n: u64, step: f64) {
        self.carrier_cycles += self.doppler_hz * n as f64 / self.fs_hz;
        self.code_phase += n as f64 * step - CA_CODE_LENGTH as f64;
        self.pos += n;
        self.ms_count += 1;
    }

    /// Bit synchronization: the histogram of sign changes between successive 1-ms prompts (period
    /// `k`), decided after `bit_sync_bits` bits: the bin of most changes is the bit edge when it holds
    /// at least 5 and twice the runner-up.
    fn bit_sync_step(&mut self, k: u64, prompt: Complex64) {
        if let Some(prev) = self.prev_ms_prompt {
            if (prev.conj() * prompt).re < 0.0 {
                self.histogram[(k % CODE_PERIODS_PER_BIT as u64) as usize] += 1;
            }
            self.histogram_ms += 1;
        }
        if self.histogram_ms < self.config.bit_sync_bits * CODE_PERIODS_PER_BIT as u32 {
            return;
        }
        let (best, &count) = self
            .histogram
            .iter()
            .enumerate()
            .max_by_key(|(_, c)| **c)
            .expect("the histogram has 20 bins");
        let second = self
            .histogram
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != best)
            .map(|(_, c)| *c)
            .max()
            .unwrap_or(0);
        if count >= 5 && count >= 2 * second.max(1) {
            self.bit_synced = true;
            self.bit_edge = best as u64;
            self.nwpr.reset();
        }
        self.histogram = [0; CODE_PERIODS_PER_BIT];
        self.histogram_ms = 0;
    }

    /// The C/N0 estimators on the 1-ms prompt of period `k`: NWPR on bit-aligned blocks once
    /// synchronized, M2M4 always.
    fn feed_cn0_estimators(&mut self, k: u64, prompt: Complex64) {
        self.m2m4.push(prompt);
        if self.bit_synced {
            if (k + CODE_PERIODS_PER_BIT as u64 - self.bit_edge)
                .is_multiple_of(CODE_PERIODS_PER_BIT as u64)
            {
                self.nwpr.restart_block();
            }
            self.nwpr.push(prompt);
        }
    }

    /// Add code period `k` (`n` samples) to the integration in progress, which starts with a length
    /// of 1 ms, or `coherent_ms` at a bit-aligned period once synchronized in a state that allows
    /// long integrations; returns whether the integration is complete.
    fn integrate(&mut self, corr: &Correlation, prompt: Complex64, k: u64, n: u64) -> bool {
        if self.acc_ms == 0 {
            let long = self.machine.row().long_integration;
            let kk = self.config.coherent_ms as u64;
            self.acc_target =
                if long && self.bit_synced && (k + 20 * kk - self.bit_edge).is_multiple_of(kk) {
                    kk as u32
                } else {
                    1
                };
            self.acc_first_ms = k;
        }
        self.acc_e += corr.early;
        self.acc_l += corr.late;
        self.acc_p += prompt;
        self.acc_first = corr.first_half;
        self.acc_second = corr.second_half;
        self.acc_ms += 1;
        self.acc_samples += n;
        self.acc_ms >= self.acc_target
    }

    /// The end of an integration: discriminators, lock metrics, loops (unless `lost`), C/N0, state
    /// machine, and the record.
    fn end_integration(&mut self, lost: bool) -> EpochOutput {
        let t = self.acc_samples as f64 / self.fs_hz;
        let (p, e, l) = (self.acc_p, self.acc_e, self.acc_l);
        let row = self.machine.row().clone();
        // The previous prompt, where it integrated as long as this one (the inter-epoch
        // frequency discriminator and the FLI compare prompts of the same length).
        let same_length_prev = self
            .prev_prompt
            .filter(|(_, len)| *len == self.acc_target)
            .map(|(q, _)| q);
        let errors = self.discriminators(&row, t, same_length_prev);
        self.smooth_lock_metrics(p, t, same_length_prev);
        if !lost {
            self.update_loops(&row, &errors, t);
        }
        self.cn0_dbhz = self.cn0_estimate(&row);
        let lock = self.lock_indicators(t);
        let integration_ms = self.acc_target;
        let state_before = self.machine.state();
        if !lost {
            let indicators = Indicators {
                pli: lock.pli_compensated,
                fli: lock.fli_compensated,
                cn0_dbhz: if self.cn0_dbhz.is_nan() {
                    99.0
                } else {
                    self.cn0_dbhz
                },
            };
            self.machine.step(&indicators, integration_ms);
        }
        self.prev_prompt = Some((p, self.acc_target));
        let record = EpochOutput {
            epoch_sample: self.pos,
            code_phase_chips: self.code_phase,
            code_rate_cps: self.code_rate_cps,
            carrier_cycles: self.carrier_cycles,
            doppler_hz: self.doppler_hz,
            prompt_i: p.re,
            prompt_q: p.im,
            early_power: e.norm_sqr(),
            late_power: l.norm_sqr(),
            pli: lock.pli,
            fli: lock.fli,
            pli_compensated: lock.pli_compensated,
            fli_compensated: lock.fli_compensated,
            cn0_dbhz: self.cn0_dbhz,
            state: state_before,
            bit_sync: self.bit_synced,
            integration_ms,
            ms_index: self.acc_first_ms,
            phase_error_cycles: errors.phase_cycles,
            freq_error_hz: errors.freq_hz,
            code_error_chips: errors.code_chips,
        };
        self.reset_integration();
        record
    }

    /// The phase, frequency and code discriminators of the integration that ends (length `t` s),
    /// with the state's frequency discriminator; `previous` is the last prompt of the same length.
    fn discriminators(
        &self,
        row: &StateRow,
        t: f64,
        previous: Option<Complex64>,
    ) -> Discriminators {
        let p = self.acc_p;
        let phase_cycles = if self.config.costas {
            costas_atan(p)
        } else {
            phase_atan2(p)
        };
        let freq_hz = match row.freq_discriminator {
            FreqDiscriminator::None => 0.0,
            FreqDiscriminator::IntraEpochAtan2 => {
                freq_atan2(self.acc_first, self.acc_second, t / 2.0)
            }
            FreqDiscriminator::InterEpochAtan => previous.map_or(0.0, |q| freq_atan(q, p, t)),
        };
        let d = self.config.correlator_offset_chips;
        let code_chips = match self.config.dll_discriminator {
            DllDiscriminator::Envelope => dll_envelope(self.acc_e, self.acc_l, d),
            DllDiscriminator::Power => dll_power(self.acc_e, self.acc_l, d),
        };
        Discriminators {
            phase_cycles,
            freq_hz,
            code_chips,
        }
    }

    /// Update the smoothed lock metrics with prompt `p` of `t` s (and the previous prompt of the
    /// same length, for the FLI); a new integration length restarts the smoothing (the powers scale
    /// with T²).
    fn smooth_lock_metrics(&mut self, p: Complex64, t: f64, previous: Option<Complex64>) {
        let alpha = (t * 1e3 / self.config.indicator_time_ms).min(1.0);
        let restart = self
            .prev_prompt
            .is_some_and(|(_, len)| len != self.acc_target);
        for s in [&mut self.nbd, &mut self.nbp, &mut self.fld, &mut self.flp] {
            s.alpha = if restart { 1.0 } else { alpha };
        }
        self.fli_restart |= restart;
        self.nbd.update(p.re * p.re - p.im * p.im);
        self.nbp.update(p.norm_sqr());
        if let Some(q) = previous {
            if self.fli_restart {
                self.fld.alpha = 1.0;
                self.flp.alpha = 1.0;
                self.fli_restart = false;
            }
            let z = q.conj() * p;
            self.fld.update(z.re * z.re - z.im * z.im);
            self.flp.update(z.norm_sqr());
        }
    }

    /// The loop update of the state `row` from the discriminator outputs of `t` s: the DLL's code
    /// rate correction, the FLL/PLL's carrier NCO, and the carrier-aided code NCO.
    fn update_loops(&mut self, row: &StateRow, errors: &Discriminators, t: f64) {
        if let Some((order, bn)) = row.dll {
            self.dll_correction_cps = self.code_filter.update(order, bn, errors.code_chips, t);
        }
        if row.fll.is_some() || row.pll.is_some() {
            let design = CarrierLoopDesign {
                pll_order: row.pll.map_or(self.config.pll_order, |x| x.0),
                pll_bn_hz: row.pll.map_or(0.0, |x| x.1),
                fll_order: row.fll.map_or(self.config.fll_order, |x| x.0),
                fll_bn_hz: row.fll.map_or(0.0, |x| x.1),
            };
            self.doppler_hz =
                self.carrier_filter
                    .update(&design, errors.phase_cycles, errors.freq_hz, t);
        }
        self.code_rate_cps =
            CA_CHIP_RATE_CPS * (1.0 + self.doppler_hz / L1_FREQUENCY_HZ) + self.dll_correction_cps;
    }

    /// The C/N0 estimate, dB-Hz: NWPR needs phase coherence over its 20-ms blocks, so only in the PLL
    /// state (after 5 blocks); M2M4 otherwise (after 20 prompts); NaN before.
    fn cn0_estimate(&self, row: &StateRow) -> f64 {
        if self.bit_synced && row.state == TrackState::Pll && self.nwpr.blocks() >= 5 {
            self.nwpr.cn0_dbhz()
        } else if self.m2m4.len() >= 20 {
            self.m2m4.cn0_dbhz()
        } else {
            f64::NAN
        }
    }

    /// The lock indicators of an integration of `t` s, and the SNR-compensated ones the state machine
    /// uses: E[I²−Q²]/E[I²+Q²] = cos 2φ·s/(1+s) and the FLI ratio carries (s/(1+s))², with s the
    /// prompt SNR from the C/N0 estimate, so that one threshold means the same phase (frequency)
    /// error at every C/N0 and integration time.
    fn lock_indicators(&self, t: f64) -> LockIndicators {
        let pli = ratio(self.nbd.value, self.nbp.value);
        let fli = ratio(self.fld.value, self.flp.value);
        let (pli_compensated, fli_compensated) = if self.cn0_dbhz.is_finite() {
            let snr = 10f64.powf(self.cn0_dbhz / 10.0) * t;
            let g = (1.0 + snr) / snr.max(1e-6);
            ((pli * g).clamp(-1.0, 1.0), (fli * g * g).clamp(-1.0, 1.0))
        } else {
            (pli, fli)
        };
        LockIndicators {
            pli,
            fli,
            pli_compensated,
            fli_compensated,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::tone::{synthesize, ToneSatellite, ToneSignalConfig};

    fn signal(
        doppler: f64,
        delay: f64,
        cn0: f64,
        ms: usize,
        fs: f64,
        data: bool,
    ) -> Vec<Complex32> {
        let sat = ToneSatellite {
            prn: 5,
            doppler_hz: doppler,
            code_phase_chips: delay,
            cn0_dbhz: cn0,
            carrier_phase_rad: 0.4,
            with_data: data,
        };
        let cfg = ToneSignalConfig {
            fs_hz: fs,
            if_hz: 0.25e6,
            noise_sigma: 1.0,
            seed: 3,
        };
        synthesize(&[sat], &cfg, 0, (fs * ms as f64 * 1e-3) as usize).unwrap()
    }

    #[test]
    fn locks_and_block_splits_do_not_matter() {
        let fs = 2.046e6;
        let x = signal(1200.0, 300.3, 45.0, 1500, fs, true);
        let run = |chunks: &[usize]| {
            let mut ch = TrackingChannel::new(
                5,
                fs,
                0.25e6,
                1200.0 + 80.0,
                300.3 + 0.3,
                TrackingConfig::default(),
            )
            .unwrap();
            let mut out = Vec::new();
            let mut at = 0usize;
            let mut i = 0;
            while at < x.len() {
                let len = chunks[i % chunks.len()].min(x.len() - at);
                out.extend(ch.process(&x[at..at + len], at as u64).unwrap());
                at += len;
                i += 1;
            }
            out
        };
        let a = run(&[x.len()]);
        let b = run(&[777, 10_000, 1, 4093]);
        assert_eq!(a.len(), b.len());
        for (i, (u, v)) in a.iter().zip(b.iter()).enumerate() {
            assert_eq!(format!("{u:?}"), format!("{v:?}"), "record {i}");
        }
        let last = a.last().unwrap();
        assert!(
            matches!(last.state, TrackState::FllPll | TrackState::Pll),
            "{:?}",
            last.state
        );
        assert!(
            (last.doppler_hz - 1200.0).abs() < 5.0,
            "{}",
            last.doppler_hz
        );
    }

    #[test]
    fn contiguity_is_checked() {
        let mut ch =
            TrackingChannel::new(5, 2.046e6, 0.0, 0.0, 0.0, TrackingConfig::default()).unwrap();
        ch.process(&[Complex32::new(0.0, 0.0); 100], 0).unwrap();
        assert!(ch.process(&[Complex32::new(0.0, 0.0); 100], 50).is_err());
    }
}
