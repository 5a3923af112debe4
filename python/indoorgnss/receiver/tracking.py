"""Tracking of GPS L1 C/A signals: the Python front of the Rust tracking channel.

Each channel (`indoorgnss._core.TrackingChannel`) runs an FLL-assisted PLL and a carrier-aided DLL on
early/prompt/late correlators, with a table-driven state machine (pull-in → FLL → FLL+PLL → PLL, and
lost), bit synchronization (1-ms integrations until then, up to 20 ms after), phase and frequency lock
indicators and a C/N0 estimate (docs/tracking.md). `track` feeds blocks of samples to one channel per
detected satellite and returns one DataFrame per PRN, one row per integration; a channel that loses
lock is reacquired by an assisted search around the Doppler and code delay predicted from its last
locked (PLL) state, in a window that widens with the time since then.

Code phase convention (as in acquisition): the code delay is the number of chips after the first sample
at which a C/A code epoch begins.
"""

from __future__ import annotations

import functools
from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np

from indoorgnss.errors import ConfigurationError
from indoorgnss.gnss.constants import (
    CA_CHIPS_PER_L1_CYCLE,
    CA_CODE_LENGTH_CHIPS,
    ca_code_rate_cps,
)
from indoorgnss.io.sources import SampleSource

if TYPE_CHECKING:
    from indoorgnss.receiver.acquisition import AcquisitionSettings, AssistWindow

STATE_NAMES = {0: "pull-in", 1: "fll", 2: "fll+pll", 3: "pll", 4: "lost"}
"""The `state` column's codes."""
STATE_PLL = 3
STATE_LOST = 4


@dataclass(frozen=True)
class TrackingConfig:
    """Parameters of a tracking channel. Defaults: thesis Table 5.1 (the standard GSNRx receiver: FLL
    order 2 with 8 Hz, PLL order 3 with 15 Hz, at most 20 ms of coherent integration) and a carrier-aided
    first-order DLL of 2 Hz. Durations in ms, bandwidths in Hz (one-sided noise bandwidth)."""

    fll_order: int = 2
    fll_bandwidth_hz: float = 8.0
    pll_order: int = 3
    pll_bandwidth_hz: float = 15.0
    dll_order: int = 1
    dll_bandwidth_hz: float = 2.0
    fll_assist_bandwidth_hz: float = 0.5
    """FLL bandwidth in the FLL+PLL state: a narrower assist once the PLL is closed (an 8-Hz FLL on 1-ms
    prompts adds ≈10 Hz rms of frequency noise at 35 dB-Hz, which keeps the PLL from locking)."""
    pullin_fll_bandwidth_hz: float = 10.0
    """FLL bandwidth of the pull-in state (intra-code-period discriminator, range ±1 kHz)."""
    pullin_dll_bandwidth_hz: float = 5.0
    pullin_ms: int = 200
    fll_min_ms: int = 500
    fll_lock_hold_ms: int = 100
    fll_timeout_ms: int = 5000
    """Time in FLL or FLL+PLL without reaching the next state after which lock is declared lost."""
    fli_lock_threshold: float = 0.9
    """SNR-compensated frequency lock indicator for FLL → FLL+PLL."""
    fli_loss_threshold: float = 0.7
    pli_lock_threshold: float = 0.7
    """SNR-compensated phase lock indicator (cos 2φ) for FLL+PLL → PLL."""
    pli_loss_threshold: float = 0.3
    pll_lock_hold_ms: int = 100
    loss_hold_ms: int = 200
    cn0_lost_dbhz: float = 20.0
    """C/N0 estimate below which (for `lost_hold_ms`) the channel declares loss of lock."""
    lost_hold_ms: int = 100
    correlator_offset_chips: float = 0.5
    """Early and late correlators this far from the prompt (0.5: early-minus-late spacing 1 chip)."""
    coherent_ms: int = 20
    """Coherent integration after bit synchronization, ms (1, 2, 4, 5, 10 or 20)."""
    bit_sync_bits: int = 50
    """Data bits (20 ms each) of 1-ms sign-change histogram per bit-synchronization attempt."""
    costas: bool = True
    dll_discriminator: str = "envelope"
    """'envelope' ((|E|−|L|)/(|E|+|L|)) or 'power' ((|E|²−|L|²)/(|E|²+|L|²)), both normalized."""
    indicator_time_ms: float = 100.0
    """Time constant of the lock-indicator smoothing."""
    cn0_window_ms: int = 1000
    """Window of the C/N0 estimators (M2M4 before bit sync, NWPR on bit-aligned 20-ms blocks after)."""

    def __post_init__(self) -> None:
        if self.dll_discriminator not in ("envelope", "power"):
            raise ConfigurationError(f"dll_discriminator must be 'envelope' or 'power', not {self.dll_discriminator!r}")
        if self.coherent_ms not in (1, 2, 4, 5, 10, 20):
            raise ConfigurationError(f"coherent_ms must divide 20 (1, 2, 4, 5, 10 or 20), not {self.coherent_ms}")

    def to_core(self) -> dict:
        """The fields as the Rust channel takes them."""
        return asdict(self)


def new_channel(
    prn: int,
    fs_hz: float,
    if_hz: float,
    doppler_hz: float,
    code_phase_chips: float,
    config: TrackingConfig = TrackingConfig(),
):
    """A Rust tracking channel for `prn` started from an acquisition's Doppler and code delay (relative to
    the first sample fed to it)."""
    from indoorgnss import _core

    try:
        return _core.TrackingChannel(
            int(prn), float(fs_hz), float(if_hz), float(doppler_hz), float(code_phase_chips), config.to_core()
        )
    except ConfigurationError as error:
        raise ConfigurationError(f"tracking PRN {prn}: {error}") from None


def records_to_frame(prn: int, columns: Sequence[dict], fs_hz: float):
    """One DataFrame from the dicts of arrays that `TrackingChannel.process` returned."""
    import pandas as pd

    columns = [c for c in columns if len(c["epoch_sample"])]
    if not columns:
        return pd.DataFrame()
    data = {k: np.concatenate([c[k] for c in columns]) for k in columns[0]}
    frame = pd.DataFrame(data)
    frame.insert(0, "prn", prn)
    # Receiver time of the code epoch that ended each integration, s (fractional sample).
    frame.insert(
        1, "time_s", (frame["epoch_sample"] - frame["code_phase_chips"] * fs_hz / frame["code_rate_cps"]) / fs_hz
    )
    frame["state_name"] = frame["state"].map(STATE_NAMES)
    return frame


def _reader(source_or_samples, start_sample: int, fs_hz: float):
    if isinstance(source_or_samples, SampleSource):
        total = int(source_or_samples.sample_count)
        return (lambda first, count: source_or_samples.read_samples(first, count)), total
    samples = np.asarray(source_or_samples)
    if samples.ndim != 1:
        raise ConfigurationError(f"samples must be one-dimensional, not of shape {samples.shape}")
    if not np.iscomplexobj(samples):
        samples = samples.astype(np.complex64)
    return (lambda first, count: np.ascontiguousarray(samples[first : first + count], dtype=np.complex64)), samples.size


@dataclass(frozen=True)
class ReacquisitionPolicy:
    """How `track` reacquires a channel in the lost state: an assisted search around the Doppler and code
    delay extrapolated (carrier-aided code rate of that Doppler) from a record in the PLL state
    `lock_lag_s` before the last one (the acquisition before the first lock), not from the NCOs at the
    loss: the loops run on noise for a few hundred ms of fade before the loss is declared, which pulls
    their Doppler and, through the DLL correction, their code rate away.

    After an outage of T s the window is ±(doppler_halfwidth_hz + doppler_growth_hz_per_s·T), at most
    ±max_doppler_halfwidth_hz, in Doppler and ±(code_halfwidth_chips + that half-width·T/1540) in code
    delay (the code drift of that Doppler error), every delay once this reaches half a code period.
    Searches start at most every `interval_s`, stretched in proportion to the Doppler window, so that a
    channel's search cost per second stays that of the base window however many channels are lost."""

    enabled: bool = True
    """Reacquire lost channels at all (False: a lost channel stays lost)."""
    interval_s: float = 0.5
    """Shortest time between two searches of one channel at the base Doppler window, s."""
    doppler_halfwidth_hz: float = 500.0
    """Half-width of the Doppler window right after the loss, Hz."""
    code_halfwidth_chips: float = 5.0
    """Half-width of the code-delay window right after the loss, chips."""
    doppler_growth_hz_per_s: float = 2.0
    """Growth of the Doppler half-width per second of outage, Hz/s."""
    max_doppler_halfwidth_hz: float = 2000.0
    """Largest Doppler half-width the window grows to, Hz."""
    lock_lag_s: float = 1.0
    """Age of the locked (PLL) record the prediction starts from, relative to the newest one, s (rounded
    up to whole blocks of `track`, at least one)."""
    search_coherent_ms: int = 1
    """Coherent integration of the assisted search, ms."""
    search_noncoherent: int = 10
    """Coherent sums of the assisted search added in power."""

    def __post_init__(self) -> None:
        checks = [
            (self.interval_s >= 0, f"interval_s must not be negative, not {self.interval_s} s"),
            (self.doppler_halfwidth_hz > 0, f"doppler_halfwidth_hz must be positive, not {self.doppler_halfwidth_hz}"),
            (self.code_halfwidth_chips >= 0, f"code_halfwidth_chips must not be negative: {self.code_halfwidth_chips}"),
            (
                self.doppler_growth_hz_per_s >= 0,
                f"doppler_growth_hz_per_s must not be negative: {self.doppler_growth_hz_per_s}",
            ),
            (self.lock_lag_s >= 0, f"lock_lag_s must not be negative, not {self.lock_lag_s} s"),
        ]
        for ok, message in checks:
            if not ok:
                raise ConfigurationError(f"reacquisition: {message}")

    def search_settings(self) -> AcquisitionSettings:
        """The AcquisitionSettings of the assisted search (its Doppler half-width the base window's)."""
        from indoorgnss.receiver.acquisition import AcquisitionSettings

        return AcquisitionSettings(
            coherent_ms=self.search_coherent_ms,
            noncoherent=self.search_noncoherent,
            doppler_halfwidth_hz=self.doppler_halfwidth_hz,
        )


def reacquisition_window(
    prn: int, anchor: tuple[int, float, float], sample: int, fs_hz: float, policy: ReacquisitionPolicy
) -> AssistWindow:
    """The assisted-search window at stream sample `sample` of a channel last locked at `anchor` =
    (sample, code phase in chips, Doppler in Hz): the code extrapolated at the carrier-aided rate of
    that Doppler, the window widened with the outage as `ReacquisitionPolicy` says."""
    from indoorgnss.receiver.acquisition import AssistWindow

    at, phase, doppler = anchor
    rate = ca_code_rate_cps(doppler)
    outage_s = max(0.0, (sample - at) / fs_hz)
    delay = float(np.mod(-(phase + (sample - at) * rate / fs_hz), CA_CODE_LENGTH_CHIPS))
    doppler_hw = min(
        max(policy.doppler_halfwidth_hz, policy.max_doppler_halfwidth_hz),
        policy.doppler_halfwidth_hz + policy.doppler_growth_hz_per_s * outage_s,
    )
    code_hw = policy.code_halfwidth_chips + doppler_hw * outage_s * CA_CHIPS_PER_L1_CYCLE
    if code_hw >= CA_CODE_LENGTH_CHIPS / 2:
        return AssistWindow(prn, doppler, doppler_hw, None, 0.0)
    return AssistWindow(prn, doppler, doppler_hw, delay, code_hw)


@dataclass(frozen=True)
class ChannelStart:
    """Where a channel starts: a detected satellite's Doppler (Hz) and code delay (chips after the first
    sample tracked at which a code epoch begins)."""

    prn: int
    doppler_hz: float
    code_phase_chips: float


def channel_starts(acquisition_results: Iterable) -> list[ChannelStart]:
    """The ChannelStart of every detected satellite of `acquisition_results` (AcquisitionResult objects,
    or dicts with prn, doppler_hz, code_phase_chips and optionally detected)."""
    starts = []
    for r in acquisition_results:
        get = r.get if isinstance(r, dict) else functools.partial(getattr, r)
        if not get("detected", True):
            continue
        starts.append(ChannelStart(int(get("prn")), get("doppler_hz"), get("code_phase_chips")))
    return starts


def _sample_span(total: int, start_sample: int, duration_s: float | None, fs_hz: float) -> int:
    """The sample after the last one to track (of `total`), checking that the span is not empty."""
    stop = total if duration_s is None else min(total, start_sample + int(round(duration_s * fs_hz)))
    if start_sample < 0 or start_sample >= stop:
        raise ConfigurationError(f"nothing to track: samples {start_sample} to {stop}")
    return stop


@dataclass
class _ChannelRun:
    """One channel of a `track` run: the Rust channel, its outputs block by block, its lock anchors
    (sample, code phase in chips, Doppler in Hz of one PLL record a block, the oldest about
    `ReacquisitionPolicy.lock_lag_s` before the newest) and the sample of its last search."""

    channel: object
    anchors: deque
    outputs: list
    last_attempt_sample: float = -np.inf


def _start_run(
    start: ChannelStart, fs_hz: float, if_hz: float, config: TrackingConfig, start_sample: int, depth: int
) -> _ChannelRun:
    """A _ChannelRun started from `start`, anchored at the acquisition (`depth` anchors kept)."""
    channel = new_channel(start.prn, fs_hz, if_hz, start.doppler_hz, start.code_phase_chips, config)
    anchor = (start_sample, -float(start.code_phase_chips), float(start.doppler_hz))
    return _ChannelRun(channel, deque([anchor], maxlen=depth), [])


def _last_lock(out: dict) -> tuple[int, float, float] | None:
    """(sample, code phase in chips, Doppler in Hz) of the last PLL-state record of a block's outputs."""
    locked = np.flatnonzero(np.asarray(out["state"]) == STATE_PLL)
    if not locked.size:
        return None
    i = locked[-1]
    return (int(out["epoch_sample"][i]), float(out["code_phase_chips"][i]), float(out["doppler_hz"][i]))


def _maybe_reacquire(
    prn: int,
    run: _ChannelRun,
    block: np.ndarray,
    first: int,
    fs_hz: float,
    if_hz: float,
    policy: ReacquisitionPolicy,
    search: AcquisitionSettings,
) -> None:
    """Search for a lost channel's signal in `block` (stream sample `first` on) when the policy's interval
    has passed, and restart the channel from a detection."""
    from indoorgnss.receiver.acquisition import acquire

    channel = run.channel
    if not (
        policy.enabled
        and channel.state == STATE_LOST
        and block.size >= search.duration_s * fs_hz
        and (first - run.last_attempt_sample) / fs_hz >= policy.interval_s
    ):
        return
    window = reacquisition_window(prn, run.anchors[0], first, fs_hz, policy)
    interval = policy.interval_s * window.doppler_halfwidth_hz / policy.doppler_halfwidth_hz
    if (first - run.last_attempt_sample) / fs_hz < interval:
        return
    run.last_attempt_sample = first
    result = acquire(block, fs_hz, if_hz, settings=search, windows=[window], threads=1)[0]
    if result.detected:
        channel.reacquire(result.doppler_hz, result.code_phase_chips, first)


def _process_block(prn: int, run: _ChannelRun, block: np.ndarray, first: int) -> None:
    """Feed one block to a channel, keep its outputs and its last locked record as an anchor."""
    channel = run.channel
    try:
        out = channel.process(block, first)
    except ConfigurationError as error:
        raise ConfigurationError(f"tracking PRN {prn}: {error}") from None
    run.outputs.append(out)
    anchor = _last_lock(out)
    if anchor is not None:
        run.anchors.append(anchor)


def track(
    source_or_samples,
    fs_hz: float | None,
    if_hz: float | None,
    acquisition_results: Iterable,
    duration_s: float | None = None,
    config: TrackingConfig = TrackingConfig(),
    *,
    start_sample: int = 0,
    block_s: float = 0.1,
    reacquisition: ReacquisitionPolicy = ReacquisitionPolicy(),
    progress=None,
) -> dict:
    """Track every detected satellite of `acquisition_results` (AcquisitionResult objects, or dicts
    with prn, doppler_hz, code_phase_chips and optionally detected), whose code delays refer to sample
    `start_sample`, over `duration_s` seconds (to the end if None) of an IfSource or a complex array, in
    blocks of `block_s` seconds.

    Returns {prn: DataFrame} with one row per integration: the output fields of the Rust channel
    (epoch_sample, code_phase_chips, code_rate_cps, carrier_cycles, doppler_hz, prompt_i, prompt_q,
    early_power, late_power, pli, fli, pli_compensated, fli_compensated, cn0_dbhz, state, bit_sync,
    integration_ms, ms_index and the discriminator outputs), plus prn, time_s (receiver time of the
    code epoch, s) and state_name. A channel in the lost state is reacquired as `reacquisition` says
    (`ReacquisitionPolicy`). `progress(done_s, total_s)` is called after every block.
    """
    if isinstance(source_or_samples, SampleSource):
        fs_hz = source_or_samples.fs_hz if fs_hz is None else fs_hz
        if_hz = source_or_samples.if_hz if if_hz is None else if_hz
    if fs_hz is None or if_hz is None:
        raise ConfigurationError("track needs fs_hz and if_hz for an array of samples")
    if not block_s > 0:
        raise ConfigurationError(f"block_s must be positive, not {block_s}")
    read, total = _reader(source_or_samples, start_sample, fs_hz)
    stop = _sample_span(total, start_sample, duration_s, fs_hz)
    anchor_depth = max(1, int(np.ceil(reacquisition.lock_lag_s / block_s))) + 1
    runs = {
        start.prn: _start_run(start, fs_hz, if_hz, config, start_sample, anchor_depth)
        for start in channel_starts(acquisition_results)
    }
    search = reacquisition.search_settings()
    step = max(1, int(round(block_s * fs_hz)))
    for first in range(start_sample, stop, step):
        block = read(first, min(step, stop - first))
        for prn, run in runs.items():
            _maybe_reacquire(prn, run, block, first, fs_hz, if_hz, reacquisition, search)
            _process_block(prn, run, block, first)
        if progress is not None:
            progress((first + block.size - start_sample) / fs_hz, (stop - start_sample) / fs_hz)
    return {prn: records_to_frame(prn, run.outputs, fs_hz) for prn, run in runs.items()}
