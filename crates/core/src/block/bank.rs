//! Stage 1 of block processing: per-code-period correlations of a stream with a reference-following
//! replica at a comb of code-delay offsets and at two noise delays.

use num_complex::Complex32;

use super::pair_sums::{chip_phasors, ChipPhasor, PairSums};
use super::{CodeComb, ReplicaSegment};
use crate::codes::ca_code;
use crate::constants::CA_CODE_LENGTH;
use crate::replica::IqSample;

const PAD: usize = 2;
const TABLE: usize = 4096;
const MASK: usize = TABLE - 1;

/// Per-code-period correlations of one stream (row-major: one row per period).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PeriodCorrelations {
    /// Fractional stream index of each period's code epoch (its first chip), samples.
    pub epoch_sample: Vec<f64>,
    /// Number of samples in each period.
    pub samples: Vec<u32>,
    /// `comb.len()` correlations per period, offsets in [`CodeComb::offsets_chips`] order.
    pub values: Vec<Complex32>,
    /// The two noise correlations per period.
    pub noise: Vec<Complex32>,
}

/// Two code delays (whole chips) at which the C/A code of `prn` is uncorrelated with itself: the
/// periodic autocorrelation is −1/1023 at the shift and at both neighbours, so a sampled replica at
/// that delay sees −60 dB of the signal whatever the fractional alignment (a Gold code's other
/// values, ±63/1023 and −65/1023, are only −24 dB down). The shifts nearest 1/3 and 2/3 of the code.
pub fn quiet_shifts(prn: u8) -> Result<[usize; 2], String> {
    static CACHE: [std::sync::OnceLock<Result<[usize; 2], String>>; 38] =
        [const { std::sync::OnceLock::new() }; 38];
    match CACHE.get(prn as usize) {
        Some(cell) => cell.get_or_init(|| find_quiet_shifts(prn)).clone(),
        None => Err(format!("no C/A code for PRN {prn}")),
    }
}

fn find_quiet_shifts(prn: u8) -> Result<[usize; 2], String> {
    let code = ca_code(prn).ok_or_else(|| format!("no C/A code for PRN {prn}"))?;
    let n = CA_CODE_LENGTH;
    let autocorrelation: Vec<i32> = (0..n)
        .map(|k| {
            (0..n)
                .map(|i| code[i] as i32 * code[(i + k) % n] as i32)
                .sum()
        })
        .collect();
    let quiet: Vec<usize> = (2..n - 1)
        .filter(|&k| (k - 1..=k + 1).all(|j| autocorrelation[j] == -1))
        .collect();
    let nearest = |target: usize| quiet.iter().copied().min_by_key(|&k| k.abs_diff(target));
    match (nearest(n / 3), nearest(2 * n / 3)) {
        (Some(a), Some(b)) if a != b => Ok([a, b]),
        _ => Err(format!(
            "PRN {prn}: no two code delays with a quiet autocorrelation"
        )),
    }
}

/// The ±1 code of `prn` repeated over a power-of-two table, index = chip + PAD, so that the chip
/// before, after and at a noise shift (< 1023 chips) are all in range without bounds checks.
fn code_table(prn: u8) -> Result<Box<[f32; TABLE]>, String> {
    let code = ca_code(prn).ok_or_else(|| format!("no C/A code for PRN {prn}"))?;
    let mut table = Box::new([0f32; TABLE]);
    let mut chip = CA_CODE_LENGTH - PAD;
    for value in table.iter_mut() {
        *value = code[chip] as f32;
        chip = if chip + 1 == CA_CODE_LENGTH {
            0
        } else {
            chip + 1
        };
    }
    Ok(table)
}

/// One satellite's work for [`correlate_jobs`]: the replica of `prn` described by `segments`
/// (ascending starts; the last one ends at `end_sample`), correlated with the streams listed in
/// `streams` (indices into the streams of the call), whose IF is `if_hz`.
#[derive(Clone, Debug)]
pub struct Job<'a> {
    pub prn: u8,
    pub segments: &'a [ReplicaSegment],
    pub end_sample: u64,
    pub streams: Vec<usize>,
    pub if_hz: f64,
}

/// The largest difference between a replica's carrier frequency and its stream's IF (the Doppler and
/// the receiver's frequency offset) that the bank accepts, Hz: over a chip, a residual carrier this
/// far off turns by 2π·0.049 rad, and the correlation loses sinc²(0.049) = 0.03 dB.
pub const MAX_RESIDUAL_HZ: f64 = 50_000.0;

/// Correlate each of `streams` (sample slices of equal length, stream indices `first_sample`..; the
/// reference and the rover on one clock) with the replica of `prn` described by `segments` (ascending
/// starts; the last one ends at `end_sample`), one code period at a time: for every whole code period
/// inside both the samples and its segment, the samples, mixed down by the replica's carrier, are
/// correlated with the code delayed by each offset of `comb` and by its two noise shifts. One output
/// per stream.
///
/// A period is the span between two successive code epochs of the replica; periods are counted as
/// the tracking channel counts them (`ceil((1023 − phase)/step)` samples from each epoch), so that a
/// tracking integration is a whole number of periods. The code geometry of a period (the chip
/// bounds, the comb's bins) is computed once and applied to every stream.
///
/// The carrier is wiped off in two stages: the streams are mixed down by their IF `if_hz` once for
/// all the satellites, and the residual carrier (the replica's frequency less the IF, its Doppler) is
/// applied once per chip, at the chip's centre, to the chip's sums; see [`MAX_RESIDUAL_HZ`].
#[allow(clippy::too_many_arguments)]
pub fn correlate_periods<T: IqSample>(
    streams: &[&[T]],
    first_sample: u64,
    fs_hz: f64,
    if_hz: f64,
    prn: u8,
    segments: &[ReplicaSegment],
    end_sample: u64,
    comb: &CodeComb,
) -> Result<Vec<PeriodCorrelations>, String> {
    let job = Job {
        prn,
        segments,
        end_sample,
        streams: (0..streams.len()).collect(),
        if_hz,
    };
    let mut outs = correlate_jobs(
        streams,
        first_sample,
        fs_hz,
        &[job],
        comb.step_chips,
        comb.steps_per_side,
        &[comb.noise_shifts],
    )?;
    Ok(outs.pop().unwrap_or_default())
}

/// [`correlate_periods`] for several satellites over the same samples at once: one output per job,
/// one [`PeriodCorrelations`] per stream of the job. The combs have `steps_per_side` offsets of
/// `step_chips` on each side, and job i's noise shifts are `noise_shifts[i]`. The streams are mixed
/// down by their IF once for all the jobs (the jobs that share a stream must agree on its IF), a
/// short stretch at a time, and the satellites take turns over each stretch while it is in the cache.
pub fn correlate_jobs<T: IqSample>(
    streams: &[&[T]],
    first_sample: u64,
    fs_hz: f64,
    jobs: &[Job],
    step_chips: f64,
    steps_per_side: usize,
    noise_shifts: &[[usize; 2]],
) -> Result<Vec<Vec<PeriodCorrelations>>, String> {
    if !(fs_hz > 0.0 && fs_hz.is_finite()) {
        return Err(format!(
            "the sampling rate must be positive, not {fs_hz} Hz"
        ));
    }
    let count = streams.first().map_or(0, |s| s.len());
    if streams.iter().any(|s| s.len() != count) {
        return Err("the streams must hold the same samples (equal lengths)".into());
    }
    if noise_shifts.len() != jobs.len() {
        return Err(format!(
            "{} jobs but {} pairs of noise shifts",
            jobs.len(),
            noise_shifts.len()
        ));
    }
    if streams.len() > MAX_STREAMS {
        return Err(format!(
            "at most {MAX_STREAMS} streams, not {}",
            streams.len()
        ));
    }
    let mut tables = Vec::with_capacity(jobs.len());
    for (job, &shifts) in jobs.iter().zip(noise_shifts) {
        let distinct = job
            .streams
            .iter()
            .enumerate()
            .all(|(i, s)| !job.streams[..i].contains(s));
        if !distinct || job.streams.iter().any(|&s| s >= streams.len()) {
            return Err(format!(
                "PRN {}: the job's streams {:?} must be distinct streams of the {}",
                job.prn,
                job.streams,
                streams.len()
            ));
        }
        check_segments(job.segments, job.end_sample, fs_hz, job.if_hz)?;
        let comb = CodeComb {
            step_chips,
            steps_per_side,
            noise_shifts: shifts,
        };
        tables.push((ChipTables::new(&*code_table(job.prn)?, &comb), comb));
    }
    let mut if_hz: Vec<Option<f64>> = vec![None; streams.len()];
    for job in jobs {
        for &s in &job.streams {
            match if_hz[s] {
                Some(f) if f != job.if_hz => {
                    return Err(format!(
                        "stream {s} has the IF {f} Hz for one job and {} Hz for PRN {}",
                        job.if_hz, job.prn
                    ))
                }
                _ => if_hz[s] = Some(job.if_hz),
            }
        }
    }
    let mixes = Mixes {
        cycles_per_sample: if_hz.iter().map(|f| f.unwrap_or(0.0) / fs_hz).collect(),
        used: if_hz.iter().map(|f| f.is_some()).collect(),
    };
    let mut outs: Vec<Vec<PeriodCorrelations>> = jobs
        .iter()
        .map(|job| vec![PeriodCorrelations::default(); job.streams.len()])
        .collect();
    if count == 0 {
        return Ok(outs);
    }
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the features the function is compiled for were just detected.
            unsafe {
                run_jobs_avx2(
                    streams,
                    first_sample,
                    fs_hz,
                    jobs,
                    &tables,
                    &mixes,
                    &mut outs,
                )
            };
            return Ok(outs);
        }
    }
    // SAFETY: the plain path needs no processor feature.
    unsafe {
        run_jobs::<T, false>(
            streams,
            first_sample,
            fs_hz,
            jobs,
            &tables,
            &mixes,
            &mut outs,
        )
    };
    Ok(outs)
}

fn check_segments(
    segments: &[ReplicaSegment],
    end_sample: u64,
    fs_hz: f64,
    if_hz: f64,
) -> Result<(), String> {
    if !if_hz.is_finite() {
        return Err(format!("the IF must be finite, not {if_hz} Hz"));
    }
    for (i, segment) in segments.iter().enumerate() {
        let segment_end = segments
            .get(i + 1)
            .map_or(end_sample, |next| next.start_sample);
        if segment_end < segment.start_sample {
            return Err(format!(
                "replica segments must be in ascending order (segment {i})"
            ));
        }
        if !(segment.code_rate_cps > 0.0
            && segment.code_phase_chips.is_finite()
            && segment.carrier_freq_hz.is_finite())
        {
            return Err(format!(
                "replica segment {i} has an invalid code rate or phase"
            ));
        }
        if segment.code_rate_cps >= fs_hz {
            return Err(format!("the sampling rate {fs_hz} Hz must exceed the code rate ({} chips/s of segment {i})", segment.code_rate_cps));
        }
        if (segment.carrier_freq_hz - if_hz).abs() > MAX_RESIDUAL_HZ {
            return Err(format!("replica segment {i}'s carrier, {} Hz, is more than {MAX_RESIDUAL_HZ} Hz from the IF {if_hz} Hz", segment.carrier_freq_hz));
        }
    }
    Ok(())
}

/// Samples the satellites take turns over (a few code periods at 5 MHz: the streams' mixed-down sums of
/// a stretch stay in the cache while every satellite correlates them).
const STRETCH_SAMPLES: u64 = 16_384;

/// The IF mixing of each stream, cycles a sample, and whether a job uses the stream.
struct Mixes {
    cycles_per_sample: Vec<f64>,
    used: Vec<bool>,
}

impl Mixes {
    /// The streams of pair `pair`: 2·pair and 2·pair + 1, or the last stream twice.
    fn pair_streams(&self, pair: usize) -> [usize; 2] {
        [2 * pair, (2 * pair + 1).min(self.used.len() - 1)]
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_jobs_avx2<T: IqSample>(
    streams: &[&[T]],
    first_sample: u64,
    fs_hz: f64,
    jobs: &[Job],
    tables: &[(ChipTables, CodeComb)],
    mixes: &Mixes,
    outs: &mut [Vec<PeriodCorrelations>],
) {
    // SAFETY: the caller has checked the features this function is compiled for.
    unsafe { run_jobs::<T, true>(streams, first_sample, fs_hz, jobs, tables, mixes, outs) };
}

/// The period loop of `correlate_jobs` over validated jobs (compiled twice: inside an AVX2/FMA
/// function with `AVX2`, plain without). Each round mixes the samples from the first pending period
/// to the end of the next stretch down once, and every job correlates its periods that end within
/// them.
///
/// # Safety
/// With `AVX2`, the processor must have AVX2 and FMA.
#[inline(always)]
unsafe fn run_jobs<T: IqSample, const AVX2: bool>(
    streams: &[&[T]],
    first_sample: u64,
    fs_hz: f64,
    jobs: &[Job],
    tables: &[(ChipTables, CodeComb)],
    mixes: &Mixes,
    outs: &mut [Vec<PeriodCorrelations>],
) {
    let stream_end = first_sample + streams[0].len() as u64;
    let mut cursors: Vec<Cursor> = jobs
        .iter()
        .map(|job| {
            Cursor::new(
                job.segments,
                job.end_sample,
                fs_hz,
                first_sample,
                stream_end,
            )
        })
        .collect();
    let pairs = streams.len().div_ceil(2);
    let mut sums: Vec<PairSums> = vec![PairSums::default(); pairs];
    let mut work = PeriodWork::default();
    let mut limit = first_sample;
    loop {
        limit = (limit + STRETCH_SAMPLES).min(stream_end);
        let mut base = None;
        let mut pending = false;
        for cursor in cursors.iter_mut() {
            if let Some(period) = cursor.peek() {
                pending = true;
                if period.pos + period.n <= limit {
                    base = Some(base.map_or(period.pos, |b: u64| b.min(period.pos)));
                }
            }
        }
        if !pending {
            break;
        }
        let Some(base) = base else { continue };
        let range = (base - first_sample) as usize..(limit - first_sample) as usize;
        for (pair, sums) in sums.iter_mut().enumerate() {
            let lanes = mixes.pair_streams(pair);
            if lanes.iter().any(|&s| mixes.used[s]) {
                let step = lanes.map(|s| mixes.cycles_per_sample[s]);
                let start = step.map(|step| fraction(base as f64 * step));
                sums.fill(lanes.map(|s| &streams[s][range.clone()]), start, step);
            }
        }
        for (j, cursor) in cursors.iter_mut().enumerate() {
            let (chips, comb) = (&tables[j].0, &tables[j].1);
            while let Some(period) = cursor.peek() {
                if period.pos + period.n > limit {
                    break;
                }
                // SAFETY: as for this function.
                unsafe {
                    process_period::<AVX2>(
                        &mut work,
                        &sums,
                        &jobs[j].streams,
                        base,
                        &period,
                        mixes,
                        comb,
                        chips,
                        &mut outs[j],
                    )
                };
                for out in outs[j].iter_mut() {
                    out.epoch_sample
                        .push(period.pos as f64 - period.phase / period.step);
                    out.samples.push(period.n as u32);
                }
                cursor.advance(&period);
            }
        }
    }
}

/// x − ⌊x⌋ (floor is one instruction; rem_euclid a libm call).
#[inline(always)]
fn fraction(x: f64) -> f64 {
    x - x.floor()
}

/// One code period of a replica: its first sample, length, code phase at the first sample (chips, in
/// [0, step)), code step (chips a sample), carrier phase at the first sample (cycles, fraction) and
/// carrier step (cycles a sample).
#[derive(Clone, Copy, Debug)]
struct Period {
    pos: u64,
    n: u64,
    phase: f64,
    step: f64,
    start_cycles: f64,
    carrier_step: f64,
}

/// Walks a replica's segments period by period (as a tracking channel counts them), over the periods
/// inside the samples first_sample..stream_end.
struct Cursor<'a> {
    segments: &'a [ReplicaSegment],
    end_sample: u64,
    fs_hz: f64,
    first_sample: u64,
    stream_end: u64,
    segment: usize,
    /// The next period's first sample and code phase in the current segment (None: not yet walked to
    /// the segment's first code epoch).
    at: Option<(u64, f64)>,
}

impl<'a> Cursor<'a> {
    fn new(
        segments: &'a [ReplicaSegment],
        end_sample: u64,
        fs_hz: f64,
        first_sample: u64,
        stream_end: u64,
    ) -> Self {
        Cursor {
            segments,
            end_sample,
            fs_hz,
            first_sample,
            stream_end,
            segment: 0,
            at: None,
        }
    }

    /// The next period, or None when the segments or the samples end.
    #[inline(always)]
    fn peek(&mut self) -> Option<Period> {
        let length = CA_CODE_LENGTH as f64;
        loop {
            let segment = self.segments.get(self.segment)?;
            let segment_end = self
                .segments
                .get(self.segment + 1)
                .map_or(self.end_sample, |next| next.start_sample);
            let step = segment.code_rate_cps / self.fs_hz;
            let (mut pos, mut phase) = match self.at {
                Some(at) => at,
                None => {
                    // Walk to the first code epoch at or after the segment start.
                    let mut phase = segment.code_phase_chips.rem_euclid(length);
                    let mut pos = segment.start_sample;
                    if phase >= step {
                        let n = ((length - phase) / step).ceil() as u64;
                        pos += n;
                        phase += n as f64 * step - length;
                    }
                    (pos, phase)
                }
            };
            loop {
                let n = ((length - phase) / step).ceil().max(1.0) as u64;
                if pos + n > segment_end || pos + n > self.stream_end {
                    break;
                }
                if pos >= self.first_sample {
                    self.at = Some((pos, phase));
                    let carrier_step = segment.carrier_freq_hz / self.fs_hz;
                    let cycles =
                        segment.carrier_cycles + (pos - segment.start_sample) as f64 * carrier_step;
                    return Some(Period {
                        pos,
                        n,
                        phase,
                        step,
                        start_cycles: fraction(cycles),
                        carrier_step,
                    });
                }
                pos += n;
                phase += n as f64 * step - length;
            }
            self.segment += 1;
            self.at = None;
        }
    }

    /// Step past `period` (the one `peek` returned).
    #[inline(always)]
    fn advance(&mut self, period: &Period) {
        self.at = Some((
            period.pos + period.n,
            period.phase + period.n as f64 * period.step - CA_CODE_LENGTH as f64,
        ));
    }
}

/// What the comb needs of a PRN's code: the chips of the prompt and noise replicas, and the code's
/// transitions.
struct ChipTables {
    /// The chips m = 0..1023 of the prompt replica and of the two noise replicas (the code delayed by
    /// the noise shifts).
    prompt: Vec<f32>,
    noise_a: Vec<f32>,
    noise_b: Vec<f32>,
    /// The boundaries m in 1..=1022 where the code changes, and whether c[m−1] − c[m] is negative.
    transitions: Vec<(u32, bool)>,
    /// The chips of the transitions, as numbers, and at each transition the offset of the bins of the
    /// sign of the later side's weight (c[m−1] − c[m]; 0 for +, sides + 1 for −) and of the earlier
    /// side's (the opposite sign).
    transition_chips: Vec<f64>,
    later_offsets: Vec<u32>,
    earlier_offsets: Vec<u32>,
    /// c[1022] − c[0]: the transition at the start (and, cyclically, the end) of every period.
    wrap: f32,
}

impl ChipTables {
    fn new(table: &[f32; TABLE], comb: &CodeComb) -> Self {
        let [shift_a, shift_b] = comb.noise_shifts;
        let at = |m: usize| table[(m + PAD) & MASK];
        let chips =
            |shift: usize| -> Vec<f32> { (0..CA_CODE_LENGTH).map(|m| at(m + shift)).collect() };
        let transitions: Vec<(u32, bool)> = (1..CA_CODE_LENGTH)
            .filter(|&m| at(m - 1) != at(m))
            .map(|m| (m as u32, at(m - 1) < at(m)))
            .collect();
        let half = comb.steps_per_side as u32 + 1;
        ChipTables {
            prompt: chips(0),
            noise_a: chips(shift_a),
            noise_b: chips(shift_b),
            transition_chips: transitions.iter().map(|&(m, _)| m as f64).collect(),
            later_offsets: transitions
                .iter()
                .map(|&(_, negative)| if negative { half } else { 0 })
                .collect(),
            earlier_offsets: transitions
                .iter()
                .map(|&(_, negative)| if negative { 0 } else { half })
                .collect(),
            transitions,
            wrap: at(CA_CODE_LENGTH - 1) - at(0),
        }
    }
}

/// The bins of a comb of `sides` offsets of `step_chips` a side: a sample whose fraction u (chips past
/// its chip's start, or before its end) is below the span `sides·step_chips` goes to bin
/// ⌊u/step_chips⌋, the last bin being sides − 1.
#[derive(Clone, Copy)]
struct CombBins {
    inv_s: f64,
    span: f64,
    last_bin: f64,
    sides: usize,
}

impl CombBins {
    fn new(comb: &CodeComb) -> Self {
        let sides = comb.steps_per_side;
        CombBins {
            inv_s: 1.0 / comb.step_chips,
            span: sides as f64 * comb.step_chips,
            last_bin: sides.max(1) as f64 - 1.0,
            sides,
        }
    }

    /// The bin of a fraction u ≥ 0 below the span (clamped to the last bin, so that any u ≥ 0 gives
    /// an index in 0..sides).
    #[inline(always)]
    fn bin(&self, u: f64) -> usize {
        let x = u * self.inv_s;
        let x = if x < self.last_bin { x } else { self.last_bin };
        // SAFETY: u ≥ 0, and x is at most last_bin: in range.
        unsafe { x.to_int_unchecked::<i32>() as usize }
    }
}

/// One side of the transitions of a period's code, for the passes of `PeriodWork::fill_bins` beyond
/// the first: the later side takes the samples after a transition at boundary m (chip m, fraction
/// u_m + t·step), the earlier side those before it (chip m − 1, fraction step − u_m + t·step). The two
/// sides differ only in these choices; [`SideGeometry::pass`] and [`SideGeometry::wrap`] are written once
/// for both.
trait Side {
    /// The fraction of the side's first sample at a boundary of fraction `u`.
    fn first_fraction(u: f64, step: f64) -> f64;
    /// Whether the side's bins for a transition of sign `negative` are the negative half.
    fn negative_half(negative: u32) -> bool;
    /// The chip whose phasor turns the side's samples at boundary m.
    fn chip(m: usize) -> usize;
    /// The sample t steps into the side from boundary sample b.
    fn sample(b: usize, t: usize) -> usize;
    /// The boundary of the period from which the side of the cyclic transition c[1022] → c[0] starts
    /// (0, the period's first sample, or 1023, one past its last), and the chip of its phasor.
    const WRAP_BOUNDARY: usize;
    const WRAP_CHIP: usize;
}

/// The samples after a transition.
struct Later;
/// The samples before a transition.
struct Earlier;

impl Side for Later {
    #[inline(always)]
    fn first_fraction(u: f64, _step: f64) -> f64 {
        u
    }
    #[inline(always)]
    fn negative_half(negative: u32) -> bool {
        negative != 0
    }
    #[inline(always)]
    fn chip(m: usize) -> usize {
        m
    }
    #[inline(always)]
    fn sample(b: usize, t: usize) -> usize {
        b + t
    }
    const WRAP_BOUNDARY: usize = 0;
    const WRAP_CHIP: usize = 0;
}

impl Side for Earlier {
    #[inline(always)]
    fn first_fraction(u: f64, step: f64) -> f64 {
        step - u
    }
    #[inline(always)]
    fn negative_half(negative: u32) -> bool {
        negative == 0
    }
    #[inline(always)]
    fn chip(m: usize) -> usize {
        m - 1
    }
    #[inline(always)]
    fn sample(b: usize, t: usize) -> usize {
        b - 1 - t
    }
    const WRAP_BOUNDARY: usize = CA_CODE_LENGTH;
    const WRAP_CHIP: usize = CA_CODE_LENGTH - 1;
}

/// What the passes of `fill_bins` read: a period's boundaries and fractions, its chips' phasors and
/// the comb's bins (`half` bins a sign).
struct SideGeometry<'a> {
    bounds: &'a [u32],
    fractions: &'a [f64],
    phasors: &'a [ChipPhasor],
    bins: &'a CombBins,
    half: usize,
    step: f64,
}

impl SideGeometry<'_> {
    /// Pass t ≥ 1 of side `S` over the transitions listed in `list` (chip, sign): each adds its
    /// sample t steps into the side, turned by its chip's phasor, to the bin of its fraction in `out`,
    /// and stays on the list while the next sample's fraction is below the span. Returns how many
    /// stay (kept at the front of `list`).
    ///
    /// # Safety
    /// Every listed transition m must be in 1..=1022, with its side's sample t inside the period's
    /// `sums` and its bin inside `out` (as `fill_bins` guarantees for a fraction below the span).
    #[inline(always)]
    unsafe fn pass<S: Side>(
        &self,
        list: &mut [(u32, u32)],
        t: usize,
        sums: &PairSums,
        out: &mut [[Complex32; 2]],
    ) -> usize {
        let shift = t as f64 * self.step;
        let span = self.bins.span;
        let mut kept = 0;
        for e in 0..list.len() {
            let (m, negative) = unsafe { *list.get_unchecked(e) };
            let (b, u) = unsafe {
                (
                    *self.bounds.get_unchecked(m as usize) as usize,
                    *self.fractions.get_unchecked(m as usize),
                )
            };
            let fraction = S::first_fraction(u, self.step) + shift;
            let slot = self.bins.bin(fraction) + S::negative_half(negative) as usize * self.half;
            unsafe {
                self.phasors.get_unchecked(S::chip(m as usize)).add_turned(
                    out.get_unchecked_mut(slot),
                    sums.sample_unchecked(S::sample(b, t)),
                );
                *list.get_unchecked_mut(kept) = (m, negative);
            }
            kept += (fraction + self.step < span) as usize;
        }
        kept
    }

    /// Side `S` of the cyclic transition c[1022] → c[0] of a period of samples first..end: the
    /// period's first samples (later side) or its last (earlier side), while their fraction is below
    /// the span, added to the bins `out` (those of the transition's sign).
    #[inline(always)]
    fn wrap<S: Side>(&self, first: usize, end: usize, sums: &PairSums, out: &mut [[Complex32; 2]]) {
        let phasor = &self.phasors[S::WRAP_CHIP];
        let boundary = self.bounds[S::WRAP_BOUNDARY] as usize;
        let mut fraction = S::first_fraction(self.fractions[S::WRAP_BOUNDARY], self.step);
        let mut t = 0;
        while fraction < self.bins.span && t < end - first {
            // SAFETY: the side's samples t < end − first lie in first..end, inside the period's sums.
            phasor.add_turned(&mut out[self.bins.bin(fraction)], unsafe {
                sums.sample_unchecked(S::sample(boundary, t))
            });
            t += 1;
            fraction += self.step;
        }
    }
}

/// The parameters of a period's chip geometry (see `PeriodWork::set_geometry`).
struct Geometry {
    origin: u32,
    n: f64,
    phase: f64,
    step: f64,
    inv_step: f64,
    bins: CombBins,
}

/// The outputs of `Geometry::fill`: one value per boundary m = 0..=1023 (bounds, fractions) and one per
/// transition of the code (the rest).
struct GeometryOut<'a> {
    bounds: &'a mut [u32],
    fractions: &'a mut [f64],
    transition_bounds: &'a mut [u32],
    later_slots: &'a mut [u32],
    earlier_slots: &'a mut [u32],
}

impl Geometry {
    fn new(origin: usize, n: usize, phase: f64, step: f64, comb: &CodeComb) -> Self {
        Geometry {
            origin: origin as u32,
            n: n as f64,
            phase,
            step,
            inv_step: 1.0 / step,
            bins: CombBins::new(comb),
        }
    }

    /// Boundary m: chip m covers samples bounds[m]..bounds[m + 1], from the first sample whose code
    /// phase reaches m (phase is in [0, step), so chip 0 starts at sample 0; increasing in m by
    /// construction; chip 1023 is the next period's first); its fraction u_m = phase + b_m·step − m.
    /// At each transition (of chip `transition_chips`, sign offsets `offsets`): its bound, and the bins
    /// of u_m (later side) and of step − u_m (earlier side) with the sign offsets, or the scratch slot
    /// `sides` where outside the span, with bit 16 set where the next sample is inside too.
    #[inline(always)]
    fn fill(&self, transition_chips: &[f64], offsets: [&[u32]; 2], out: GeometryOut) {
        let bins = self.bins;
        let bin = |u: f64, offset: u32| -> u32 {
            let next = ((u + self.step < bins.span) as u32) << 16;
            if u < bins.span {
                (bins.bin(u) as u32 + offset) | next
            } else {
                bins.sides as u32
            }
        };
        // The first sample of chip m and its fraction (the same operations for every boundary and
        // every transition, so the same values).
        let first = |chip: f64| {
            ((chip - self.phase) * self.inv_step)
                .ceil()
                .clamp(0.0, self.n)
        };
        // SAFETY: clamped to [0, n], and n < 2^31 (a code period of samples).
        let bound = |first: f64| self.origin + unsafe { first.to_int_unchecked::<i32>() } as u32;
        let fraction = |first: f64, chip: f64| (self.phase + first * self.step - chip).max(0.0);
        // Two loops, each of which compiles to vector instructions.
        for (m, (b, u)) in out
            .bounds
            .iter_mut()
            .zip(out.fractions.iter_mut())
            .enumerate()
        {
            let chip = m as i32 as f64;
            let f = first(chip);
            (*b, *u) = (bound(f), fraction(f, chip));
        }
        out.bounds[CA_CODE_LENGTH] = self.origin + self.n as u32;
        out.fractions[CA_CODE_LENGTH] =
            (self.phase + self.n * self.step - CA_CODE_LENGTH as f64).max(0.0);
        if bins.sides == 0 {
            return;
        }
        let slots = out.later_slots.iter_mut().zip(out.earlier_slots.iter_mut());
        let per_transition = out.transition_bounds.iter_mut().zip(slots);
        for ((b, (later, earlier)), (&chip, (&later_offset, &earlier_offset))) in per_transition
            .zip(
                transition_chips
                    .iter()
                    .zip(offsets[0].iter().zip(offsets[1])),
            )
        {
            let f = first(chip);
            let u = fraction(f, chip);
            *b = bound(f);
            *later = bin(u, later_offset);
            *earlier = bin(self.step - u, earlier_offset);
        }
    }
}

/// The code geometry of one period, shared by the streams, and the work buffers of a pair of streams.
///
/// The prompt and the two noise replicas are constant over each chip, so each correlation is a sum
/// over the chips of the chip's sums of mixed-down samples (differences of [`PairSums`] prefix sums at
/// the chip bounds), each turned by the residual carrier at the chip's centre, ρ_m, and weighted by
/// the chip. A replica delayed by i·s chips differs from the prompt only on the first samples of a
/// chip m that follows a transition, those with fraction u < i·s, by (c[m−1] − c[m])·ρ_m·y; so bin j
/// of the later bins collects (c[m−1] − c[m])·ρ_m·y for u in [j·s, (j+1)·s), and the delayed
/// correlations are the prompt plus prefix sums of the bins. Likewise the earlier bins collect
/// (c[m] − c[m−1])·ρ_{m−1}·y for 1 − u in [j·s, (j+1)·s) from the last samples of chip m − 1. (A sample
/// with u < span < 1 is in chip m, so these samples never leave their chip, and each keeps the phasor
/// of its chip.) The bins are kept by sign of the weight (±2): slots 0..sides for +2 and `sides + 1`..
/// for −2, for the two streams of the pair side by side.
#[derive(Default)]
struct PeriodWork {
    /// First sample b_m of each chip m, and the period's end (1024 entries), counted in the samples of
    /// the pair sums.
    bounds: Vec<u32>,
    /// u_m = phase + b_m·step − m: the code phase of the first sample of chip m past the chip's start,
    /// chips, in [0, step).
    fractions: Vec<f64>,
    /// The residual carrier's phasor at the centre of each chip, for the two streams of the pair.
    phasors: Vec<ChipPhasor>,
    /// The later and earlier bins, 2·(sides + 1) of them.
    later: Vec<[Complex32; 2]>,
    earlier: Vec<[Complex32; 2]>,
    /// At each transition of the code, its bound and the bins of the first later and earlier samples
    /// (with the offsets of `ChipTables`; the scratch slot `sides` where outside the span), each with
    /// bit 16 set where the next sample is inside the span too.
    transition_bounds: Vec<u32>,
    later_slots: Vec<u32>,
    earlier_slots: Vec<u32>,
    /// The transitions (chip, negative) whose later or earlier samples go on to the next pass.
    later_list: Vec<(u32, u32)>,
    earlier_list: Vec<(u32, u32)>,
}

impl PeriodWork {
    /// The geometry of a period of `n` samples from sample `origin` of the pair sums, whose first
    /// sample has code phase `phase` (chips, in [0, step)) and whose code advances `step` chips a
    /// sample (below 1): the chip bounds, the fractions, and the bins of the first samples on either
    /// side of each boundary for `comb`.
    #[inline(always)]
    fn set_geometry(
        &mut self,
        origin: usize,
        n: usize,
        phase: f64,
        step: f64,
        comb: &CodeComb,
        chips: &ChipTables,
    ) {
        const BOUNDS: usize = CA_CODE_LENGTH + 1;
        let transitions = chips.transitions.len();
        self.bounds.resize(BOUNDS, 0);
        self.fractions.resize(BOUNDS, 0.0);
        self.transition_bounds.resize(transitions, 0);
        self.later_slots.resize(transitions, 0);
        self.earlier_slots.resize(transitions, 0);
        let geometry = Geometry::new(origin, n, phase, step, comb);
        let out = GeometryOut {
            bounds: &mut self.bounds[..BOUNDS],
            fractions: &mut self.fractions[..BOUNDS],
            transition_bounds: &mut self.transition_bounds[..transitions],
            later_slots: &mut self.later_slots[..transitions],
            earlier_slots: &mut self.earlier_slots[..transitions],
        };
        let offsets = [
            &chips.later_offsets[..transitions],
            &chips.earlier_offsets[..transitions],
        ];
        geometry.fill(&chips.transition_chips[..transitions], offsets, out);
    }

    /// The residual carrier's phasors at the chip centres of a period from absolute sample `pos` (code
    /// phase `phase`, code step `step`; replica carrier phase `start_cycles`, step `carrier_step`
    /// cycles a sample) for two streams mixed down by `mix` cycles a sample (from phase 0 at sample 0):
    /// ρ_m = exp(−j2π·r(c_m)), r the replica's carrier phase less the mixing phase, c_m the centre of
    /// chip m, (m + 0.5 − phase)/step samples from pos.
    #[inline(always)]
    fn set_phasors(
        &mut self,
        pos: u64,
        phase: f64,
        step: f64,
        start_cycles: f64,
        carrier_step: f64,
        mix: [f64; 2],
    ) {
        let residual = mix.map(|mix| carrier_step - mix);
        let start = [0, 1].map(|s| {
            start_cycles - fraction(pos as f64 * mix[s]) + (0.5 - phase) / step * residual[s]
        });
        chip_phasors(
            start,
            residual.map(|r| r / step),
            CA_CODE_LENGTH,
            &mut self.phasors,
        );
    }

    /// Fill the later and earlier bins of a pair of streams from its sums (after `set_geometry` and
    /// `set_phasors`).
    ///
    /// # Safety
    /// With `AVX2`, the processor must have AVX2.
    #[inline(always)]
    unsafe fn fill_bins<const AVX2: bool>(
        &mut self,
        sums: &PairSums,
        step: f64,
        comb: &CodeComb,
        chips: &ChipTables,
    ) {
        let sides = comb.steps_per_side;
        let half = sides + 1;
        let zero = [Complex32::new(0.0, 0.0); 2];
        self.later.clear();
        self.later.resize(2 * half, zero);
        self.earlier.clear();
        self.earlier.resize(2 * half, zero);
        if sides == 0 {
            return;
        }
        let bins = CombBins::new(comb);
        let span = bins.span;
        let n = sums.len();
        assert!(
            self.bounds.len() == CA_CODE_LENGTH + 1
                && self.fractions.len() == CA_CODE_LENGTH + 1
                && step < 1.0
                && span < 1.0
        );
        assert!(self.phasors.len() == CA_CODE_LENGTH && self.bounds[CA_CODE_LENGTH] as usize <= n);
        let (later, earlier, phasors) = (
            &mut self.later[..],
            &mut self.earlier[..],
            &self.phasors[..],
        );
        let (bounds, fractions) = (&self.bounds[..], &self.fractions[..]);
        // Boundaries 1..=1022: sample b_m + t of chip m (later side, fraction u_m + t·step) and sample
        // b_m − 1 − t of chip m − 1 (earlier side, 1 − fraction = step − u_m + t·step), t = 0, 1, ...
        // while below the span. Pass t = 0 visits every transition (branch-free: an entry outside the
        // span goes to the scratch slot `sides`) and lists those that go on to t = 1; each later pass
        // visits only its list.
        // SAFETY (the unchecked accesses): for m in 1..=1022 and step < 1, the period's samples have
        // b_0 < b_m < b_1023 ≤ n; a sample whose fraction (or 1 − fraction) is below span < 1 lies
        // inside its chip, so the later side reads samples up to b_{m+1} − 1 < n and the earlier side
        // down to b_{m−1} ≥ 0; chips m − 1 and m are < 1023; slots are < 2·half.
        let (mut later_next, mut earlier_next) = (
            std::mem::take(&mut self.later_list),
            std::mem::take(&mut self.earlier_list),
        );
        later_next.resize(chips.transitions.len(), (0, 0));
        earlier_next.resize(chips.transitions.len(), (0, 0));
        let (mut later_count, mut earlier_count) = (0usize, 0usize);
        let count = chips.transitions.len();
        let per_transition = (
            &self.transition_bounds[..count],
            &self.later_slots[..count],
            &self.earlier_slots[..count],
        );
        for (e, &(m, negative)) in chips.transitions.iter().enumerate() {
            let m = m as usize;
            // SAFETY: e < count, the length of each.
            let (b, later_slot, earlier_slot) = unsafe {
                (
                    *per_transition.0.get_unchecked(e) as usize,
                    *per_transition.1.get_unchecked(e),
                    *per_transition.2.get_unchecked(e),
                )
            };
            unsafe {
                *later_next.get_unchecked_mut(later_count) = (m as u32, negative as u32);
                *earlier_next.get_unchecked_mut(earlier_count) = (m as u32, negative as u32);
            }
            later_count += (later_slot >> 16) as usize;
            earlier_count += (earlier_slot >> 16) as usize;
            let (later_slot, earlier_slot) = (
                (later_slot & 0xffff) as usize,
                (earlier_slot & 0xffff) as usize,
            );
            // SAFETY: as above; with AVX2 the caller has checked the processor (`run_jobs`).
            unsafe {
                let (before, after) = (phasors.get_unchecked(m - 1), phasors.get_unchecked(m));
                sums.add_edges::<AVX2>(
                    b,
                    before,
                    after,
                    earlier.get_unchecked_mut(earlier_slot),
                    later.get_unchecked_mut(later_slot),
                );
            }
        }
        let geometry = SideGeometry {
            bounds,
            fractions,
            phasors,
            bins: &bins,
            half,
            step,
        };
        let mut t = 1;
        while later_count > 0 || earlier_count > 0 {
            // SAFETY: the lists hold transitions m in 1..=1022 whose samples b_m + t (later side) and
            // b_m − 1 − t (earlier side) lie in the period while their fractions stay below the span
            // (see above).
            unsafe {
                later_count =
                    geometry.pass::<Later>(&mut later_next[..later_count], t, sums, later);
                earlier_count =
                    geometry.pass::<Earlier>(&mut earlier_next[..earlier_count], t, sums, earlier);
            }
            t += 1;
        }
        self.later_list = later_next;
        self.earlier_list = earlier_next;
        // The transition c[1022] → c[0]: the first samples of this period (later side) and its last
        // samples (earlier side).
        if chips.wrap != 0.0 {
            let (later_slot, earlier_slot) = if chips.wrap < 0.0 {
                (half, 0)
            } else {
                (0, half)
            };
            let (first, end) = (bounds[0] as usize, bounds[CA_CODE_LENGTH] as usize);
            geometry.wrap::<Later>(first, end, sums, &mut later[later_slot..]);
            geometry.wrap::<Earlier>(first, end, sums, &mut earlier[earlier_slot..]);
        }
    }

    /// The comb's correlations and the noise correlations of the lanes `lanes` of a pair of streams
    /// (after `fill_bins`), appended to `outs` (one per lane).
    #[inline(always)]
    fn correlate(
        &self,
        sums: &PairSums,
        comb: &CodeComb,
        chips: &ChipTables,
        lanes: &[(usize, usize)],
        outs: &mut [PeriodCorrelations],
    ) {
        let correlations = sums.chip_dot3(
            &self.bounds,
            &self.phasors,
            [&chips.prompt, &chips.noise_a, &chips.noise_b],
        );
        let sides = comb.steps_per_side;
        let half = sides + 1;
        for &(lane, i) in lanes {
            let out = &mut outs[i];
            let [prompt, noise_a, noise_b] = correlations[lane];
            // Offsets −sides·s .. −s (earlier replicas), 0, s .. sides·s (later replicas).
            let start = out.values.len();
            out.values
                .resize(start + comb.len(), Complex32::new(0.0, 0.0));
            let row = &mut out.values[start..];
            row[sides] = prompt;
            let (mut up, mut down) = (prompt, prompt);
            for i in 1..=sides {
                up += (self.later[i - 1][lane] - self.later[half + i - 1][lane]) * 2.0;
                down += (self.earlier[i - 1][lane] - self.earlier[half + i - 1][lane]) * 2.0;
                row[sides + i] = up;
                row[sides - i] = down;
            }
            out.noise.push(noise_a);
            out.noise.push(noise_b);
        }
    }
}

/// One period of a job: the geometry once, then for each pair of streams the job reads, the residual
/// carrier's phasors, the bins and the correlations of the job's streams in the pair.
///
/// # Safety
/// With `AVX2`, the processor must have AVX2 and FMA.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn process_period<const AVX2: bool>(
    work: &mut PeriodWork,
    sums: &[PairSums],
    job_streams: &[usize],
    base: u64,
    period: &Period,
    mixes: &Mixes,
    comb: &CodeComb,
    chips: &ChipTables,
    outs: &mut [PeriodCorrelations],
) {
    work.set_geometry(
        (period.pos - base) as usize,
        period.n as usize,
        period.phase,
        period.step,
        comb,
        chips,
    );
    let mut done = [false; MAX_STREAMS.div_ceil(2)];
    for &first in job_streams {
        let pair = first / 2;
        if std::mem::replace(&mut done[pair], true) {
            continue;
        }
        // (lane, output index) of the job's streams in this pair.
        let mut lanes = [(0, 0); 2];
        let mut count = 0;
        for (i, &s) in job_streams.iter().enumerate() {
            if s / 2 == pair && count < 2 {
                lanes[count] = (s - 2 * pair, i);
                count += 1;
            }
        }
        let mix = mixes.pair_streams(pair).map(|s| mixes.cycles_per_sample[s]);
        work.set_phasors(
            period.pos,
            period.phase,
            period.step,
            period.start_cycles,
            period.carrier_step,
            mix,
        );
        // SAFETY: as for this function.
        unsafe { work.fill_bins::<AVX2>(&sums[pair], period.step, comb, chips) };
        work.correlate(&sums[pair], comb, chips, &lanes[..count], outs);
    }
}

/// The most streams one call correlates.
pub const MAX_STREAMS: usize = 8;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::tone::{synthesize, ToneSatellite, ToneSignalConfig};

    #[test]
    fn the_avx2_and_the_plain_period_loops_give_the_same_correlations() {
        #[cfg(target_arch = "x86_64")]
        {
            if !(std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")) {
                eprintln!("no AVX2/FMA on this processor: only the plain period loop runs here");
                return;
            }
            let (fs, if_hz) = (5e6, 0.42e6);
            let cfg = |seed| ToneSignalConfig {
                fs_hz: fs,
                if_hz,
                noise_sigma: 1.0,
                seed,
            };
            let sat = |prn, doppler_hz| ToneSatellite {
                prn,
                doppler_hz,
                code_phase_chips: 321.4,
                cn0_dbhz: 45.0,
                carrier_phase_rad: 0.3,
                with_data: true,
            };
            let a = synthesize(&[sat(7, 1234.5), sat(12, -2500.0)], &cfg(1), 0, 40_000).unwrap();
            let b = synthesize(&[sat(7, 1236.5), sat(12, -2501.0)], &cfg(2), 0, 40_000).unwrap();
            let segment = |doppler_hz: f64, phase: f64| ReplicaSegment {
                start_sample: 0,
                code_phase_chips: phase,
                code_rate_cps: 1.023e6 * (1.0 + doppler_hz / 1575.42e6),
                carrier_cycles: 0.1,
                carrier_freq_hz: if_hz + doppler_hz,
            };
            let segments = [[segment(1234.5, 700.1)], [segment(-2500.0, 701.3)]];
            let jobs: Vec<Job> = [7u8, 12]
                .iter()
                .zip(&segments)
                .map(|(&prn, s)| Job {
                    prn,
                    segments: s,
                    end_sample: 40_000,
                    streams: vec![0, 1],
                    if_hz,
                })
                .collect();
            let combs: Vec<CodeComb> = jobs
                .iter()
                .map(|j| CodeComb::new(j.prn, 0.24, 0.02).unwrap())
                .collect();
            let tables: Vec<(ChipTables, CodeComb)> = jobs
                .iter()
                .zip(&combs)
                .map(|(j, c)| (ChipTables::new(&code_table(j.prn).unwrap(), c), c.clone()))
                .collect();
            let mixes = Mixes {
                cycles_per_sample: vec![if_hz / fs; 2],
                used: vec![true; 2],
            };
            let empty = || -> Vec<Vec<PeriodCorrelations>> {
                jobs.iter()
                    .map(|_| vec![PeriodCorrelations::default(); 2])
                    .collect()
            };
            let (mut plain, mut avx2) = (empty(), empty());
            // SAFETY: the plain loop needs no feature; AVX2 and FMA were detected above.
            unsafe {
                run_jobs::<Complex32, false>(&[&a, &b], 0, fs, &jobs, &tables, &mixes, &mut plain);
                run_jobs_avx2::<Complex32>(&[&a, &b], 0, fs, &jobs, &tables, &mixes, &mut avx2);
            }
            assert!(plain
                .iter()
                .all(|job| job.iter().all(|out| out.samples.len() == 7)));
            assert_eq!(plain, avx2);
        }
    }
}
