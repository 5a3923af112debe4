//! Reference-assisted block processing of a rover stream (thesis Section 3.2.3, GSNRx-rr).
//!
//! Two stages, so that the per-sample work runs once per stream whatever the block length, overlap
//! and output rate:
//!
//! 1. [`bank::correlate_periods`] (per sample): a replica that follows the reference channel's code
//!    and carrier NCOs (piecewise-linear [`ReplicaSegment`]s, one per tracking integration) is
//!    correlated with a stream, code period by code period, at a comb of code-delay offsets around
//!    the replica and at two far "noise" delays. The comb costs O(1) per sample for any number of
//!    offsets: a delayed replica differs from the prompt only on samples near a chip transition, so
//!    the differences are binned by where the sample falls within its chip and the offsets are
//!    prefix sums of the bins (exact for offsets that are multiples of the step).
//! 2. [`search::search_blocks`] (per millisecond): for each block of periods, the rover's per-period
//!    correlations are multiplied by the reference's unit prompt phasors (which wipes off the data
//!    bits, the reference's tracking error and the common oscillator's phase noise at once), summed
//!    coherently over short sub-blocks, and transformed onto a grid of Doppler offsets. The energy
//!    grid's maximum is the maximum-likelihood estimate of the rover's differential Doppler and code
//!    delay ([`search::find_peak`] refines it between grid points).

pub mod bank;
mod pair_sums;
pub mod search;
#[cfg(test)]
mod tests;

/// The replica NCOs over one span of samples: the code phase and carrier phase are linear in the
/// sample index from `start_sample` until the next segment's start (as in a tracking channel, whose
/// loops update once per integration).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReplicaSegment {
    /// Stream index of the segment's first sample.
    pub start_sample: u64,
    /// Replica code phase at `start_sample`, chips in [0, 1023); a code epoch (the start of a code
    /// period) is where it passes a multiple of 1023.
    pub code_phase_chips: f64,
    /// Code NCO rate, chips/s.
    pub code_rate_cps: f64,
    /// Replica carrier phase at `start_sample`, including the IF, cycles (only its fraction matters).
    pub carrier_cycles: f64,
    /// Carrier NCO frequency, IF plus Doppler, Hz.
    pub carrier_freq_hz: f64,
}

/// The comb of code-delay offsets: `2·steps_per_side + 1` offsets `i·step_chips`, i = −steps..steps,
/// where a positive offset is a replica delayed by that many chips (a rover signal arriving later, a
/// longer pseudorange). `noise_shifts` are far code delays (whole chips) at which the correlation is
/// noise only.
#[derive(Clone, Debug, PartialEq)]
pub struct CodeComb {
    pub step_chips: f64,
    pub steps_per_side: usize,
    pub noise_shifts: [usize; 2],
}

impl CodeComb {
    /// The comb for offsets up to ±`span_chips` in steps of `step_chips` (the span is rounded to a
    /// whole number of steps), with noise shifts chosen for `prn` by [`bank::quiet_shifts`].
    pub fn new(prn: u8, span_chips: f64, step_chips: f64) -> Result<Self, String> {
        if !(step_chips > 0.0 && step_chips.is_finite()) {
            return Err(format!(
                "the code step must be positive, not {step_chips} chips"
            ));
        }
        if !(0.0..1.0).contains(&span_chips) {
            return Err(format!(
                "the code span must be in [0, 1) chip, not {span_chips} chips"
            ));
        }
        let steps_per_side = (span_chips / step_chips).round() as usize;
        if steps_per_side as f64 * step_chips >= 1.0 {
            return Err(format!("the code span {span_chips} chips rounds to a whole chip or more with step {step_chips}"));
        }
        Ok(CodeComb {
            step_chips,
            steps_per_side,
            noise_shifts: bank::quiet_shifts(prn)?,
        })
    }

    pub fn len(&self) -> usize {
        2 * self.steps_per_side + 1
    }

    pub fn is_empty(&self) -> bool {
        false
    }

    /// The offsets, chips, in output order.
    pub fn offsets_chips(&self) -> Vec<f64> {
        let s = self.steps_per_side as i64;
        (-s..=s).map(|i| i as f64 * self.step_chips).collect()
    }
}
