"""Reference-assisted block processing of a rover stream (thesis Section 3.2.3).

The reference channel's NCOs (from the standard receiver's tracking, or open loop from an acquisition)
define a replica; both streams are correlated with it period by period at a comb of code-delay offsets
(Rust `block_correlate_jobs`). The reference's own prompt phasor of each period wipes the data bits,
the reference's tracking error and the shared oscillator's phase off the rover's correlations; each
block of coherent length T_c is then searched on a grid of Doppler and code-delay offsets (Rust
`block_search`). The grid's maximum is the maximum-likelihood estimate of the differential Doppler
f_rr = f_rov − f_ref (Equation 4-1) and of the differential code delay; its energy against the noise
floor of two far noise correlators gives the rover's C/N0 and a detection decision. See
docs/reference-rover.md.

The module reads in the order of the data: the configuration (`BlockConfig`, its detection threshold),
the replica (`Replica`, from tracking or open loop), the correlation of both streams with it
(`correlate_jobs`, `PeriodTable`), the blocks' placement and estimates (`block_spans`,
`estimate_block_columns`), the cross-correlation flag, and the window loop that drives them over two
recordings (`process_rover`: both streams read once, a window at a time, for every satellite).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from indoorgnss import _core
from indoorgnss.errors import ConfigurationError
from indoorgnss.gnss.constants import CA_CHIP_M, CA_CODE_LENGTH_CHIPS, ca_code_rate_cps
from indoorgnss.io.schema import BLOCK_ESTIMATES, check_table
from indoorgnss.io.sources import SampleSource
from indoorgnss.receiver.tracking import STATE_LOST


@dataclass(frozen=True)
class BlockConfig:
    """Parameters of the rover's block processing. Defaults: thesis Table 5.2 (T_c 100 ms, ±10 Hz in
    0.2 Hz steps, ±0.24 chips in 0.02 chip steps)."""

    coherent_s: float = 0.1
    """Coherent integration time T_c of a block, s (20 to 500 ms)."""
    doppler_span_hz: float = 10.0
    """Half-width of the Doppler grid around the reference, Hz."""
    doppler_step_hz: float = 0.2
    code_span_chips: float = 0.24
    """Half-width of the code-delay grid around the reference, chips (below 1)."""
    code_step_chips: float = 0.02
    rate_hz: float = 10.0
    """Output rate: one block centred on every multiple of 1/rate_hz s of receiver time (blocks overlap
    when rate_hz·T_c > 1)."""
    false_alarm_probability: float = 1e-3
    """Probability that a block of noise alone is declared detected."""
    noise_window_s: float = 1.0
    """Span of the rover's noise correlators averaged for each block's noise floor, s."""
    subblock_ms: int | None = None
    """Coherent sub-block before the Doppler transform, ms; None: the longest whose loss at the
    grid's edge is under 0.05 dB."""
    min_reference_cn0_dbhz: float = 30.0
    """Reference channels weaker than this (tracking estimate) do not assist a block."""
    chunk_s: float = 0.25
    """Samples of both streams read at a time (and shared by every satellite), s."""

    def __post_init__(self) -> None:
        checks = [
            (
                0.02 - 1e-9 <= self.coherent_s <= 0.5 + 1e-9,
                f"coherent_s must be 20 to 500 ms, not {self.coherent_s * 1e3:g} ms",
            ),
            (
                self.doppler_span_hz >= 0 and self.doppler_step_hz > 0,
                "doppler_span_hz must be ≥ 0 and doppler_step_hz > 0",
            ),
            (
                0 <= self.code_span_chips < 1 and self.code_step_chips > 0,
                "code_span_chips must be in [0, 1) and code_step_chips > 0",
            ),
            (self.rate_hz > 0, f"rate_hz must be positive, not {self.rate_hz}"),
            (0 < self.false_alarm_probability < 1, "false_alarm_probability must be in (0, 1)"),
            (self.noise_window_s > 0 and self.chunk_s > 0, "noise_window_s and chunk_s must be positive"),
            (self.subblock_ms is None or self.subblock_ms >= 1, "subblock_ms must be at least 1"),
        ]
        for ok, message in checks:
            if not ok:
                raise ConfigurationError(message)

    @property
    def doppler_offsets_hz(self) -> np.ndarray:
        """The Doppler grid, Hz."""
        n = int(round(self.doppler_span_hz / self.doppler_step_hz))
        return np.arange(-n, n + 1) * self.doppler_step_hz

    @property
    def subblock_periods(self) -> int:
        """Sub-block length in code periods: given, or the longest with sinc² loss ≤ 0.05 dB at the span."""
        if self.subblock_ms is not None:
            return int(self.subblock_ms)
        if self.doppler_span_hz == 0:
            return int(round(self.coherent_s * 1e3))
        # sinc²(x) ≈ 1 − (πx)²/3 ≥ 10^(−0.005) for x = span·T_sub.
        limit = math.sqrt(3 * (1 - 10**-0.005)) / math.pi / self.doppler_span_hz
        return max(1, min(int(limit * 1e3), int(round(self.coherent_s * 1e3))))

    def threshold(self) -> float:
        """Detection threshold u on the normalized peak energy E/(N·σ²) such that the grid's maximum over
        noise alone exceeds it with `false_alarm_probability`:
        P_fa(u) = 1 − exp(−e^(−u)·(1 + L_f·sqrt(u/π))·(1 + L_c·u)).
        Each cell is exponential; along Doppler the grid is a smooth field (Rice's formula, with
        L_f = 2·span·2π·T_c/√12 from the curvature of the block's Dirichlet kernel); along code it is not
        (the triangle correlation 1 − |Δτ| has no derivative at 0), so its excursions grow like u
        (Pickands; L_c = 1.25 per chip of the span 2·code_span, fitted to a Monte Carlo of the comb).
        Checked against `grid_false_alarm_threshold` (a Monte Carlo of the search) in the tests."""
        lf = 2 * self.doppler_span_hz * 2 * math.pi * self.coherent_s / math.sqrt(12)
        lc = 1.25 * 2 * self.code_span_chips
        target = -math.log1p(-self.false_alarm_probability)
        u = math.log(1 / self.false_alarm_probability)
        for _ in range(50):  # a contraction: converges in a few steps
            u = math.log((1 + lf * math.sqrt(u / math.pi)) * (1 + lc * u) / target)
        return u


def grid_false_alarm_threshold(
    coherent_s: float,
    doppler_span_hz: float,
    doppler_step_hz: float,
    code_span_chips: float,
    code_step_chips: float,
    subblock_periods: int,
    false_alarm_probability: float,
    trials: int = 4000,
    seed: int = 20261213,
) -> float:
    """The level u that the maximum of a noise-only grid, E/(N·σ²), exceeds with the given probability, by
    Monte Carlo: `trials` noise blocks through the same search (white per-period noise with the comb's code
    covariance 1 − |Δτ| chips); the tail of the maximum's distribution is fitted by the Euler-characteristic
    form P(max > u) = e^{−u}·(a + b·√u + c·u) and solved for the probability (so the fit extrapolates
    below 1/trials). The reference for `BlockConfig.threshold`'s closed form."""
    periods = int(round(coherent_s * 1e3))
    n_code = 2 * int(round(code_span_chips / code_step_chips)) + 1
    offsets = (np.arange(n_code) - n_code // 2) * code_step_chips
    covariance = np.clip(1.0 - np.abs(offsets[:, None] - offsets[None, :]), 0.0, None)
    factor = np.linalg.cholesky(covariance + 1e-9 * np.eye(n_code))
    n_dopp = 2 * int(round(doppler_span_hz / doppler_step_hz)) + 1
    dopplers = (np.arange(n_dopp) - n_dopp // 2) * doppler_step_hz
    rng = np.random.default_rng(seed)
    times = (np.arange(periods) + 0.5) * 1e-3
    batch = max(1, min(trials, 500))
    maxima = []
    for start in range(0, trials, batch):
        count = min(batch, trials - start)
        white = (
            rng.standard_normal((count * periods, n_code)) + 1j * rng.standard_normal((count * periods, n_code))
        ) / math.sqrt(2)
        values = (white @ factor.T).astype(np.complex64)
        grids = _core.block_search(
            values,
            np.ones(count * periods, np.complex64),
            np.tile(times, count),
            {
                "first_period": (np.arange(count) * periods).astype(np.uint64),
                "periods": np.full(count, periods, np.uint64),
            },
            dopplers,
            int(subblock_periods),
        )
        maxima.append(grids.reshape(count, -1).max(axis=1) / periods)
    maxima = np.sort(np.concatenate(maxima))
    exceed = 1.0 - np.arange(1, len(maxima) + 1) / len(maxima)
    tail = (exceed <= 0.3) & (exceed * len(maxima) >= 10)
    u, prob = maxima[tail], exceed[tail]
    design = np.column_stack([np.ones_like(u), np.sqrt(u), u]) * np.exp(-u)[:, None]
    coefficients, *_ = np.linalg.lstsq(design / prob[:, None], np.ones_like(prob), rcond=None)

    def model(level: float) -> float:
        return math.exp(-level) * (coefficients[0] + coefficients[1] * math.sqrt(level) + coefficients[2] * level)

    low, high = float(u[0]), float(u[-1]) + 40.0
    for _ in range(100):  # the model decreases in u over the tail: bisection
        middle = 0.5 * (low + high)
        low, high = (middle, high) if model(middle) > false_alarm_probability else (low, middle)
    return 0.5 * (low + high)


@dataclass(frozen=True)
class Replica:
    """The reference's NCO as piecewise-linear segments (arrays of equal length; segment i runs from
    start_sample[i] to start_sample[i+1], the last to end_sample), with the reference's state per segment."""

    prn: int
    start_sample: np.ndarray
    code_phase_chips: np.ndarray
    code_rate_cps: np.ndarray
    carrier_cycles: np.ndarray
    carrier_freq_hz: np.ndarray
    end_sample: int
    reference_cn0_dbhz: np.ndarray
    reference_locked: np.ndarray
    phase_error_cycles: np.ndarray
    """The reference PLL's phase discriminator over each segment (NaN in open loop)."""
    if_hz: float
    """The IF included in carrier_freq_hz."""


def replica_from_tracking(frame: pd.DataFrame, fs_hz: float, if_hz: float) -> Replica:
    """The replica that follows a tracking channel's NCOs: record i of the channel holds the NCO state at
    the start of the integration that record i+1 reports (its prompt, C/N0, state)."""
    epoch = frame["epoch_sample"].to_numpy().astype(np.uint64)
    if len(frame) < 2:
        raise ConfigurationError(f"PRN {frame['prn'].iloc[0] if len(frame) else '?'}: too few tracking records")
    start = epoch[:-1]
    if_cycles = np.mod(start.astype(np.float64) * (if_hz / fs_hz), 1.0)
    nxt = frame.iloc[1:]
    return Replica(
        prn=int(frame["prn"].iloc[0]),
        start_sample=start,
        code_phase_chips=frame["code_phase_chips"].to_numpy()[:-1],
        code_rate_cps=frame["code_rate_cps"].to_numpy()[:-1],
        carrier_cycles=np.mod(if_cycles + np.mod(frame["carrier_cycles"].to_numpy()[:-1], 1.0), 1.0),
        carrier_freq_hz=if_hz + frame["doppler_hz"].to_numpy()[:-1],
        end_sample=int(epoch[-1]),
        reference_cn0_dbhz=np.nan_to_num(nxt["cn0_dbhz"].to_numpy(), nan=0.0),
        reference_locked=nxt["state"].to_numpy() != STATE_LOST,
        phase_error_cycles=np.where(
            nxt["state_name"].to_numpy() == "pll", nxt["phase_error_cycles"].to_numpy(), np.nan
        ),
        if_hz=if_hz,
    )


def replica_open_loop(
    prn: int,
    doppler_hz: float,
    code_delay_chips: float,
    fs_hz: float,
    if_hz: float,
    sample_count: int,
    cn0_dbhz: float = 99.0,
    segment_s: float = 0.02,
) -> Replica:
    """A constant-Doppler replica from an acquisition (code delay in chips after sample 0, as acquisition
    reports it), for recordings too short to track: segments of `segment_s` starting at code epochs."""
    rate = ca_code_rate_cps(doppler_hz)
    step = rate / fs_hz
    period = CA_CODE_LENGTH_CHIPS / step
    per_segment = max(1, int(segment_s * 1e3))
    starts, phases = [], []
    k = 0
    while True:
        epoch = (code_delay_chips % CA_CODE_LENGTH_CHIPS) / step + k * period  # fractional sample of code epoch k
        start = math.ceil(epoch)
        if start >= sample_count:
            break
        starts.append(start)
        phases.append((start - epoch) * step)
        k += per_segment
    if not starts:
        raise ConfigurationError(f"PRN {prn}: no code epoch in {sample_count} samples")
    starts = np.array(starts, dtype=np.uint64)
    n = len(starts)
    return Replica(
        prn=prn,
        start_sample=starts,
        code_phase_chips=np.array(phases),
        code_rate_cps=np.full(n, rate),
        carrier_cycles=np.mod(starts.astype(np.float64) * (if_hz + doppler_hz) / fs_hz, 1.0),
        carrier_freq_hz=np.full(n, if_hz + doppler_hz),
        end_sample=int(sample_count),
        reference_cn0_dbhz=np.full(n, cn0_dbhz),
        reference_locked=np.ones(n, bool),
        phase_error_cycles=np.full(n, np.nan),
        if_hz=if_hz,
    )


@dataclass
class PeriodTable:
    """Per-code-period correlations of one stream with a replica (as `block_correlate_jobs`)."""

    epoch_sample: np.ndarray
    samples: np.ndarray
    values: np.ndarray
    noise: np.ndarray
    offsets_chips: np.ndarray
    segment: np.ndarray
    """Index of the replica segment of each period."""


def correlate_segments(
    buffers,
    first_sample: int,
    replica: Replica,
    first_segment: int,
    stop_segment: int,
    fs_hz: float,
    config: BlockConfig,
) -> list[PeriodTable]:
    """Correlate streams on one clock (`buffers`: complex64 samples from stream index `first_sample`) with
    segments first_segment..stop_segment of `replica`; one PeriodTable per stream."""
    return correlate_jobs(
        buffers, first_sample, [(replica, first_segment, stop_segment, list(range(len(buffers))))], fs_hz, config
    )[0]


def correlate_jobs(buffers, first_sample: int, jobs, fs_hz: float, config: BlockConfig) -> list[list[PeriodTable]]:
    """`correlate_segments` for several replicas over the same samples in one Rust call (the satellites take
    turns over stretches that stay in the processor's cache): `jobs` holds (replica, first_segment,
    stop_segment, stream indices into `buffers`); one list of PeriodTables (one per listed stream) per job."""
    arguments = []
    for replica, i, j, streams in jobs:
        end = int(replica.start_sample[j]) if j < len(replica.start_sample) else int(replica.end_sample)
        arguments.append(
            {
                "prn": replica.prn,
                "start_sample": replica.start_sample[i:j],
                "code_phase_chips": replica.code_phase_chips[i:j],
                "code_rate_cps": replica.code_rate_cps[i:j],
                "carrier_cycles": replica.carrier_cycles[i:j],
                "carrier_freq_hz": replica.carrier_freq_hz[i:j],
                "end_sample": end,
                "streams": list(streams),
                "if_hz": float(replica.if_hz),
            }
        )
    outs = _core.block_correlate_jobs(
        list(buffers), first_sample, fs_hz, arguments, config.code_span_chips, config.code_step_chips
    )
    tables = []
    for (replica, i, j, _), job in zip(jobs, outs):
        starts = replica.start_sample[i:j].astype(np.int64)
        epochs = job[0]["epoch_sample"] if job else np.zeros(0)
        segment = i + np.searchsorted(starts, np.ceil(epochs).astype(np.int64), side="right") - 1
        tables.append([table_from_core(out, segment) for out in job])
    return tables


def correlate_streams(reads, replica: Replica, fs_hz: float, config: BlockConfig, progress=None) -> list[PeriodTable]:
    """Correlate streams on one clock (each `read(first, count)` → complex64 samples) with `replica`, chunk
    by chunk along segment boundaries; one PeriodTable per stream. `progress(last_sample)` after each chunk."""
    starts = replica.start_sample.astype(np.int64)
    ends = np.append(starts[1:], replica.end_sample)
    chunk = max(1, int(config.chunk_s * fs_hz))
    parts = []
    i = 0
    while i < len(starts):
        j = i + 1
        while j < len(starts) and ends[j] - starts[i] <= chunk:
            j += 1
        first, last = int(starts[i]), int(ends[j - 1])
        parts.append(
            correlate_segments([read(first, last - first) for read in reads], first, replica, i, j, fs_hz, config)
        )
        if progress is not None:
            progress(last)
        i = j
    return [concatenate_tables([tables[s] for tables in parts]) for s in range(len(reads))]


def _prefix_sums(x) -> np.ndarray:
    """Cumulative sums along the first axis with a leading zero row: sums over a..b are p[b] − p[a]."""
    x = np.asarray(x)
    return np.concatenate([np.zeros((1,) + x.shape[1:], x.dtype), np.cumsum(x, axis=0)])


def concatenate_tables(parts: list[PeriodTable]) -> PeriodTable:
    """The periods of consecutive PeriodTables as one."""
    return PeriodTable(
        *(np.concatenate([getattr(p, name) for p in parts]) for name in ("epoch_sample", "samples", "values", "noise")),
        parts[0].offsets_chips,
        np.concatenate([p.segment for p in parts]),
    )


def table_from_core(out: dict, segment: np.ndarray) -> PeriodTable:
    """A PeriodTable from one stream's output of `block_correlate_jobs` and the periods' segment indices."""
    return PeriodTable(out["epoch_sample"], out["samples"], out["values"], out["noise"], out["offsets_chips"], segment)


def correlate_stream(read, replica: Replica, fs_hz: float, config: BlockConfig, progress=None) -> PeriodTable:
    """`correlate_streams` for one stream."""
    return correlate_streams([read], replica, fs_hz, config, progress)[0]


def block_spans(
    mid_times_s: np.ndarray,
    usable: np.ndarray,
    config: BlockConfig,
    from_start: bool = False,
    origin_s: float | None = None,
    centres_between: tuple[float, float] | None = None,
) -> pd.DataFrame:
    """Blocks centred on multiples of 1/rate_hz (the observation epochs of the standard receiver), or, with
    `from_start`, every 1/rate_hz from `origin_s` (default: the first period's start plus T_c/2; for
    recordings shorter than an epoch): the periods whose mid time lies within ±T_c/2 of the centre, kept
    when at least 95 % of T_c is present and every period is usable. `centres_between` = (low, high)
    keeps only the centres in (low, high] (blocks made window by window)."""
    time_s, first, periods = _block_span_arrays(mid_times_s, usable, config, from_start, origin_s, centres_between)
    return pd.DataFrame({"time_s": time_s, "first_period": first, "periods": periods})


def _block_span_arrays(
    mid_times_s,
    usable,
    config: BlockConfig,
    from_start: bool = False,
    origin_s: float | None = None,
    centres_between: tuple[float, float] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`block_spans` as three arrays: centre times (s), first periods and period counts."""
    if mid_times_s.size == 0:
        return np.zeros(0), np.zeros(0, np.int64), np.zeros(0, np.int64)
    half = config.coherent_s / 2
    rate = config.rate_hz
    if from_start:
        origin = mid_times_s[0] - 0.5e-3 + half if origin_s is None else origin_s
        k0 = math.ceil((mid_times_s[0] - 0.5e-3 + half - origin) * rate - 1e-6)
        k1 = math.floor((mid_times_s[-1] + 0.5e-3 + 1e-6 - half - origin) * rate)
        centres = origin + np.arange(k0, k1 + 1) / rate
    else:
        centres = (
            np.arange(math.ceil((mid_times_s[0] + half) * rate), math.floor((mid_times_s[-1] - half) * rate + 1e-6) + 1)
            / rate
        )
    if centres_between is not None:
        low, high = centres_between
        centres = centres[(centres > low + 1e-9) & (centres <= high + 1e-9)]
    first = np.searchsorted(mid_times_s, centres - half, side="left")
    stop = np.searchsorted(mid_times_s, centres + half, side="left")
    bad = np.concatenate([[0], np.cumsum(~usable)])
    expected = config.coherent_s * 1e3
    keep = ((stop - first) >= 0.95 * expected) & (bad[stop] - bad[first] == 0)
    return centres[keep], first[keep].astype(np.int64), (stop[keep] - first[keep]).astype(np.int64)


def estimate_blocks(
    rover: PeriodTable,
    reference: PeriodTable,
    replica: Replica,
    fs_hz: float,
    config: BlockConfig,
    from_start: bool = False,
    origin_s: float | None = None,
    centres_between: tuple[float, float] | None = None,
) -> pd.DataFrame:
    """One row per block of the rover's differential estimates (see `BLOCK_COLUMNS`; the blocks are placed
    as `block_spans` places them)."""
    return blocks_frame(
        [estimate_block_columns(rover, reference, replica, fs_hz, config, from_start, origin_s, centres_between)]
    )


def blocks_frame(parts: list[dict[str, np.ndarray]]) -> pd.DataFrame:
    """One table of blocks (`BLOCK_COLUMNS`) from the columns of `estimate_block_columns` calls."""
    parts = [p for p in parts if p is not None]
    if not parts:
        return pd.DataFrame(columns=BLOCK_COLUMNS)
    return check_table(
        pd.DataFrame({name: np.concatenate([p[name] for p in parts]) for name in BLOCK_COLUMNS}), BLOCK_ESTIMATES
    )


def estimate_block_columns(
    rover: PeriodTable,
    reference: PeriodTable,
    replica: Replica,
    fs_hz: float,
    config: BlockConfig,
    from_start: bool = False,
    origin_s: float | None = None,
    centres_between: tuple[float, float] | None = None,
) -> dict[str, np.ndarray] | None:
    """`estimate_blocks` as columns (one array per name of `BLOCK_COLUMNS`), or None without blocks."""
    if not np.array_equal(rover.epoch_sample, reference.epoch_sample):
        raise ConfigurationError(f"PRN {replica.prn}: the two streams' periods differ (not one replica?)")
    mid = (rover.epoch_sample + 0.5 * rover.samples) / fs_hz
    centre = rover.values.shape[1] // 2
    prompt = reference.values[:, centre]
    magnitude = np.abs(prompt)
    seg = rover.segment
    usable = (
        (magnitude > 0)
        & replica.reference_locked[seg]
        & (replica.reference_cn0_dbhz[seg] >= config.min_reference_cn0_dbhz)
    )
    wipe = np.where(magnitude > 0, np.conj(prompt) / np.where(magnitude > 0, magnitude, 1), 0).astype(np.complex64)
    centres, first, count = _block_span_arrays(mid, usable, config, from_start, origin_s, centres_between)
    if centres.size == 0:
        return None
    dopplers = config.doppler_offsets_hz
    offsets = rover.offsets_chips
    grids = _core.block_search(
        np.ascontiguousarray(rover.values),
        wipe,
        mid,
        {"first_period": first.astype(np.uint64), "periods": count.astype(np.uint64)},
        dopplers,
        config.subblock_periods,
    )
    stop = first + count
    blocks = np.arange(len(centres))
    # The grid maxima, refined (Rust `find_peak` on each grid), and the parabola's peak value along each axis.
    peaks = _core.block_find_peaks(grids)
    f, c = peaks["doppler_index"].astype(np.int64), peaks["code_index"].astype(np.int64)
    f_frac, c_frac, on_edge = peaks["doppler_fraction"], peaks["code_fraction"], peaks["on_edge"]
    peak = peaks["energy"].copy()
    for axis_index, size, step in ((f, grids.shape[1], (1, 0)), (c, grids.shape[2], (0, 1))):
        inside = (axis_index > 0) & (axis_index < size - 1)
        b = blocks[inside]
        fi, ci = f[inside], c[inside]
        lower = grids[b, fi - step[0], ci - step[1]].astype(np.float64)
        centre_value = grids[b, fi, ci].astype(np.float64)
        upper = grids[b, fi + step[0], ci + step[1]].astype(np.float64)
        peak[inside] = np.maximum(peak[inside], parabola_peak(lower, centre_value, upper))
    # Noise floors: the rover's and the reference's noise correlators over a window centred on each block
    # (clipped at the data's ends, so that the periods within noise_window_s/2 of a block suffice).
    prefix = _prefix_sums
    window = max(1, int(round(config.noise_window_s * 1e3)))
    middle = first + count // 2
    lo = np.maximum(0, middle - window // 2)
    hi = np.minimum(len(mid), middle + window // 2)
    rover_noise = prefix(np.mean(np.abs(rover.noise.astype(np.complex128)) ** 2, axis=1))
    reference_noise = prefix(np.mean(np.abs(reference.noise.astype(np.complex128)) ** 2, axis=1))
    sigma2 = (rover_noise[hi] - rover_noise[lo]) / (hi - lo)
    ref_sigma2 = (reference_noise[hi] - reference_noise[lo]) / (hi - lo)
    samples = prefix(rover.samples.astype(np.float64))
    period_s = (samples[stop] - samples[first]) / count / fs_hz
    statistic = peak / (count * sigma2)
    threshold = config.threshold()
    with np.errstate(divide="ignore", invalid="ignore"):
        amplitude2 = (peak - count * sigma2) / count.astype(np.float64) ** 2
        cn0 = np.where(amplitude2 > 0, 10 * np.log10(amplitude2 / (sigma2 * period_s)), np.nan)
        # The reference's C/N0 from the same bank: mean prompt power minus its noise floor.
        ref_power = prefix(magnitude.astype(np.float64) ** 2)
        ref_signal = (ref_power[stop] - ref_power[first]) / count - ref_sigma2
        ref_cn0 = np.where(ref_signal > 0, 10 * np.log10(ref_signal / (ref_sigma2 * period_s)), np.nan)
    # The reference's delay relative to its NCO: the maximum of its coherent code profile (the Rust search
    # at zero Doppler offset: the energy of the block's coherent sum at each code offset).
    profiles = _core.block_search(
        np.ascontiguousarray(reference.values),
        wipe,
        mid,
        {"first_period": first.astype(np.uint64), "periods": count.astype(np.uint64)},
        np.zeros(1),
        config.subblock_periods,
    )
    reference_peaks = _core.block_find_peaks(profiles)
    r, r_frac = reference_peaks["code_index"], reference_peaks["code_fraction"]
    rover_offset = offsets[c] + c_frac * config.code_step_chips
    reference_offset = offsets[r.astype(np.int64)] + r_frac * config.code_step_chips
    differential_doppler = dopplers[f] + f_frac * config.doppler_step_hz
    reference_doppler = reference_block_doppler(replica, seg, mid, first, stop)
    differential_code = rover_offset - reference_offset
    columns = {
        "prn": np.full(len(centres), replica.prn, dtype=np.int64),
        "receiver_time_s": centres,
        "periods": count,
        "differential_doppler_hz": differential_doppler,
        "differential_code_chips": differential_code,
        "differential_code_m": differential_code * CA_CHIP_M,
        "doppler_hz": differential_doppler + reference_doppler,  # Equation 4-12
        "reference_doppler_hz": reference_doppler,
        "cn0_dbhz": cn0,
        "reference_cn0_dbhz": ref_cn0,
        "detected": statistic > threshold,
        "detection_statistic": statistic,
        "threshold": np.full(len(centres), threshold),
        "rover_code_offset_chips": rover_offset,
        "reference_code_offset_chips": reference_offset,
        "peak_on_edge": on_edge,
        "cross_correlation_prn": np.zeros(len(centres), dtype=np.int64),
    }
    return {name: columns[name] for name in BLOCK_COLUMNS}


def parabola_peak(a, b, c):
    """Peak value of the parabola through (−1, a), (0, b), (1, c) (b where it does not open downwards)."""
    a, b, c = np.asarray(a, float), np.asarray(b, float), np.asarray(c, float)
    d = a - 2 * b + c
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(d < 0, b - (a - c) ** 2 / (8 * np.where(d < 0, d, -1.0)), b)


GOLD_CROSS_CORRELATION_DB = 23.9
"""How far below a C/A signal its strongest cross-correlation with another C/A code lies (63/1023)."""


def flag_cross_correlation(blocks: pd.DataFrame, config: BlockConfig) -> pd.DataFrame:
    """Set `cross_correlation_prn` of each block to the strongest other satellite of the same epoch whose
    C/A cross-correlation line (the Doppler difference modulo 1 kHz) falls within the Doppler span plus
    five resolution cells (5/T_c, at least 60 Hz: the data bits spread each line over about ±50 Hz) and
    whose line can stand out of the block's noise: its C/N0 less 23.9 dB (the Gold codes' worst
    cross-correlation) integrated over T_c reaches 0 dB. Such a line is coherent over the block and can
    pull the estimate (0 where none)."""
    out = blocks.copy()
    out["cross_correlation_prn"] = 0
    if out.empty:
        return out
    reach = config.doppler_span_hz + max(5.0 / config.coherent_s, 60.0)
    floor_dbhz = GOLD_CROSS_CORRELATION_DB - 10 * math.log10(config.coherent_s)
    # The blocks of each epoch side by side: row g of the (epochs × most satellites) arrays holds epoch g.
    times = out.receiver_time_s.to_numpy(dtype=float)
    order = np.argsort(times, kind="stable")
    _, group, sizes = np.unique(times[order], return_inverse=True, return_counts=True)
    slot = np.arange(len(order)) - np.concatenate([[0], np.cumsum(sizes)[:-1]])[group]
    shape = (len(sizes), int(sizes.max()))
    present = np.zeros(shape, bool)
    present[group, slot] = True
    doppler, cn0, prns = np.zeros(shape), np.full(shape, -np.inf), np.zeros(shape, np.int64)
    doppler[group, slot] = out.reference_doppler_hz.to_numpy(dtype=float)[order]
    cn0[group, slot] = np.nan_to_num(out.cn0_dbhz.to_numpy(dtype=float)[order], nan=-np.inf)
    prns[group, slot] = out.prn.to_numpy()[order]
    beat = np.abs((doppler[:, :, None] - doppler[:, None, :] + 500.0) % 1000.0 - 500.0)
    audible = (cn0 >= floor_dbhz)[:, None, :]
    candidate = (beat <= reach) & audible & present[:, None, :] & ~np.eye(shape[1], dtype=bool)[None]
    power = np.where(candidate, cn0[:, None, :], -np.inf)
    worst = np.argmax(power, axis=2)
    flagged = np.where(candidate.any(axis=2), np.take_along_axis(prns, worst, axis=1), 0)
    values = np.zeros(len(order), np.int64)
    values[order] = flagged[group, slot]
    out["cross_correlation_prn"] = values
    return out


BLOCK_COLUMNS = list(BLOCK_ESTIMATES.names)
"""Columns of `estimate_blocks` (`io.schema.BLOCK_ESTIMATES`): per block, the differential Doppler f_rr (Hz) and code
delay (chips, m), the rover's absolute Doppler f_rov = f_rr + f_ref (Equation 4-12), the reference's Doppler, both
C/N0 (the rover's from the coherent peak, the reference's from its mean prompt power, each against its own noise
correlators), the detection decision and statistic (peak energy over the noise floor) against its threshold, and the
rover's and reference's code offsets from the replica (chips; the rover's pseudorange is the reference's plus the
rover offset); cross_correlation_prn is 0 or the satellite whose C/A cross-correlation may bias the block
(`flag_cross_correlation`)."""


def reference_block_doppler(
    replica: Replica, segments: np.ndarray, mid_times_s: np.ndarray, first: np.ndarray, stop: np.ndarray
) -> np.ndarray:
    """The reference's Doppler over each block (periods first..stop): the mean NCO frequency, plus, where
    every period of the block is in the PLL state and the block spans at least three loop updates, the
    least-squares slope of the PLL's phase error over the block's periods (the NCO lags the true phase by
    that error)."""
    prefix = _prefix_sums
    freq = replica.carrier_freq_hz[segments] - replica.if_hz
    count = (stop - first).astype(np.float64)
    freq_sums = prefix(freq)
    doppler = (freq_sums[stop] - freq_sums[first]) / count
    errors = replica.phase_error_cycles[segments]
    finite = np.isfinite(errors)
    e = np.where(finite, errors, 0.0)
    t = mid_times_s - mid_times_s[0]
    sums = [prefix(x) for x in (t, t * t, e, t * e)]
    st, stt, se, ste = (x[stop] - x[first] for x in sums)
    bad = prefix((~finite).astype(np.float64))
    usable = (bad[stop] - bad[first] == 0) & (segments[stop - 1] - segments[first] >= 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = (count * ste - st * se) / (count * stt - st * st)
    return doppler + np.where(usable & np.isfinite(slope), slope, 0.0)


# ---------------------------------------------------------------------------------------------- the window loop
# Both streams read once, a window at a time, for every satellite: correlated with each replica
# (`correlate_jobs`), the periods kept until the blocks that need them are estimated
# (`estimate_block_columns`), then flagged for cross-correlation (`flag_cross_correlation`).


def shift_replica_if(replica: Replica, if_hz: float, fs_hz: float) -> Replica:
    """The replica for a stream whose IF is `if_hz` (front ends with different IFs on one clock)."""
    delta = if_hz - replica.if_hz
    if delta == 0:
        return replica
    return replace(
        replica,
        carrier_freq_hz=replica.carrier_freq_hz + delta,
        if_hz=if_hz,
        carrier_cycles=np.mod(replica.carrier_cycles + replica.start_sample.astype(np.float64) * delta / fs_hz, 1.0),
    )


EMIT_EVERY_S = 2.0
"""Blocks are estimated once this much new signal is covered (the per-call cost is mostly fixed)."""


class _Satellite:
    """One satellite's periods not yet needed by no future block, and where its next block may start."""

    def __init__(self, replica: Replica, rover_replica: Replica):
        self.replica = replica
        self.rover_replica = rover_replica
        self.starts = replica.start_sample.astype(np.int64)
        self.ends = np.append(self.starts[1:], replica.end_sample)
        self.next_segment = 0
        self.reference: list[PeriodTable] = []
        self.rover: list[PeriodTable] = []
        self.done_until_s = -np.inf
        self.origin_s: float | None = None


def _correlate_window(picks, buffers, first_sample: int, fs: float, config: BlockConfig) -> None:
    """Correlate each picked satellite's segments next_segment..last_segment (`picks`: (satellite,
    last_segment)) with both streams' samples (`buffers`, starting at `first_sample`) in one Rust call, and
    keep the periods."""
    jobs = []
    for sat, j in picks:
        if sat.rover_replica is sat.replica:
            jobs.append((sat.replica, sat.next_segment, j, [0, 1]))
        else:  # front ends with different IFs: one replica per stream
            jobs += [(sat.replica, sat.next_segment, j, [0]), (sat.rover_replica, sat.next_segment, j, [1])]
    tables = iter(correlate_jobs(buffers, first_sample, jobs, fs, config))
    for sat, j in picks:
        if sat.rover_replica is sat.replica:
            reference, rover = next(tables)
        else:
            (reference,), (rover,) = next(tables), next(tables)
        sat.reference.append(reference)
        sat.rover.append(rover)
        sat.next_segment = j


def _emit_blocks(sat: _Satellite, fs: float, config: BlockConfig, from_start: bool, final: bool) -> dict | None:
    """Estimate the blocks whose span and noise window the kept periods cover (all that remain when
    `final`), then drop the periods no later block needs: their columns (`estimate_block_columns`)."""
    kept = [t for t in sat.rover if len(t.samples)]
    if not kept:
        return None
    half = config.coherent_s / 2
    reach = max(half, config.noise_window_s / 2) + 2e-3
    first_mid = (kept[0].epoch_sample[0] + 0.5 * kept[0].samples[0]) / fs
    last_mid = (kept[-1].epoch_sample[-1] + 0.5 * kept[-1].samples[-1]) / fs
    high = np.inf if final else last_mid - reach
    if not final and high - max(sat.done_until_s, first_mid) < EMIT_EVERY_S:
        return None  # wait for more periods (fewer, larger estimate calls)
    reference, rover = concatenate_tables(sat.reference), concatenate_tables(sat.rover)
    mid = (rover.epoch_sample + 0.5 * rover.samples) / fs
    if sat.origin_s is None:
        sat.origin_s = mid[0] - 0.5e-3 + half
    blocks = estimate_block_columns(
        rover, reference, sat.replica, fs, config, from_start, sat.origin_s, (sat.done_until_s, high)
    )
    if not final:
        sat.done_until_s = high
        keep = mid >= high - reach
        first = int(np.argmax(keep)) if keep.any() else len(mid)
        sat.reference = [
            PeriodTable(
                *(getattr(reference, n)[first:] for n in ("epoch_sample", "samples", "values", "noise")),
                reference.offsets_chips,
                reference.segment[first:],
            )
        ]
        sat.rover = [
            PeriodTable(
                *(getattr(rover, n)[first:] for n in ("epoch_sample", "samples", "values", "noise")),
                rover.offsets_chips,
                rover.segment[first:],
            )
        ]
    return blocks


def _read_window(reference_source: SampleSource, rover_source: SampleSource, first: int, count: int) -> tuple:
    """Both streams' samples first..first+count: as recorded (int16 I/Q views of the files, which the Rust
    bank reads directly) where both streams allow it, else decoded to complex64."""
    sources = (reference_source, rover_source)
    raw = tuple(source.read_iq16(first, count) for source in sources)
    if all(r is not None for r in raw):
        return raw
    return tuple(np.ascontiguousarray(source.read_samples(first, count), dtype=np.complex64) for source in sources)


def process_rover(
    reference_source: SampleSource,
    rover_source: SampleSource,
    replicas: dict[int, Replica],
    config: BlockConfig,
    progress=None,
    from_start: bool = False,
) -> pd.DataFrame:
    """Block-process the rover for every replica: `BLOCK_COLUMNS` rows (blocks placed as `block_spans`
    places them). Both streams are read once, `config.chunk_s` at a time, for all satellites; each
    satellite keeps only the periods its next blocks need (memory bounded by T_c and the noise window).
    `progress(done, total)` counts samples."""
    fs = reference_source.fs_hz
    count = min(reference_source.sample_count, rover_source.sample_count)
    satellites = [_Satellite(r, shift_replica_if(r, rover_source.if_hz, fs)) for r in replicas.values()]
    satellites = [sat for sat in satellites if len(sat.starts)]
    if not satellites:
        return pd.DataFrame(columns=BLOCK_COLUMNS)
    begin = int(min(sat.starts[0] for sat in satellites))
    finish = int(min(count, max(sat.ends[-1] for sat in satellites)))
    step = max(1, int(round(config.chunk_s * fs)))
    tables = []
    for window_start in range(begin, finish, step):
        window_end = window_start + step
        picks = [(sat, int(np.searchsorted(sat.starts, window_end, side="left"))) for sat in satellites]
        picks = [(sat, j) for sat, j in picks if j > sat.next_segment]
        if picks:
            need = min(count, max(int(sat.ends[j - 1]) for sat, j in picks))
            buffers = _read_window(reference_source, rover_source, window_start, need - window_start)
            _correlate_window(picks, buffers, window_start, fs, config)
            for sat, _ in picks:
                tables.append(_emit_blocks(sat, fs, config, from_start, final=False))
        if progress is not None:
            progress(min(window_end, finish) - begin, finish - begin)
    tables += [_emit_blocks(sat, fs, config, from_start, final=True) for sat in satellites]
    blocks = blocks_frame(tables)
    if blocks.empty:
        return blocks
    blocks = blocks.sort_values(["prn", "receiver_time_s"], kind="stable").reset_index(drop=True)
    return flag_cross_correlation(blocks, config)
