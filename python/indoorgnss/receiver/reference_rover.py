"""The reference-rover receiver (thesis GSNRx-rr, Section 3.2.3; issue 6): the standard receiver tracks
the reference stream; every satellite it tracks is block-processed at the rover stream on the same clock
(`block_processing`); the rover's observations are the reference's plus the differential estimates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from indoorgnss.errors import ConfigurationError
from indoorgnss.gnss.constants import CA_CHIP_M
from indoorgnss.io.schema import ROVER_FROM_REFERENCE, ROVER_OBSERVATIONS, check_table
from indoorgnss.receiver.acquisition import AcquisitionSettings, acquire_source
from indoorgnss.receiver.block_processing import (
    BLOCK_COLUMNS,
    BlockConfig,
    PeriodTable,
    Replica,
    blocks_frame,
    concatenate_tables,
    correlate_jobs,
    estimate_block_columns,
    flag_cross_correlation,
    replica_from_tracking,
    replica_open_loop,
)
from indoorgnss.receiver.pipeline import ReceiverRun, run_receiver

OPEN_LOOP_BELOW_S = 1.0
"""Recordings shorter than this are too short for tracking to pull in: the reference's acquisition
gives an open-loop replica instead."""

ROVER_COLUMNS = list(ROVER_OBSERVATIONS.names)
"""The rover observation table (`io.schema.ROVER_OBSERVATIONS`): the DESIGN.md observation columns
(rover's absolute values; carrier phase is not estimated, NaN; lock = detected) plus the differential
estimates of `BLOCK_COLUMNS`."""


@dataclass
class ReferenceRoverRun:
    """What one run of the reference-rover receiver produced."""

    reference: ReceiverRun | None
    """The standard receiver's run on the reference (None in open loop)."""
    replicas: dict[int, Replica]
    blocks: pd.DataFrame
    """One row per (block, PRN), `BLOCK_COLUMNS`."""
    observations: pd.DataFrame
    """The rover observation table, `ROVER_COLUMNS`."""
    open_loop: bool


def check_streams(reference, rover) -> None:
    """Both streams must share the sampling rate (one clock)."""
    if abs(reference.fs_hz - rover.fs_hz) > 1e-6 * reference.fs_hz:
        raise ConfigurationError(
            f"the reference ({reference.fs_hz:g} Hz) and rover ({rover.fs_hz:g} Hz) streams have "
            "different sampling rates: they must come from front ends on one clock"
        )


def shift_replica_if(replica: Replica, if_hz: float, fs_hz: float) -> Replica:
    """The replica for a stream whose IF is `if_hz` (front ends with different IFs on one clock)."""
    delta = if_hz - replica.if_hz
    if delta == 0:
        return replica
    from dataclasses import replace

    return replace(
        replica,
        carrier_freq_hz=replica.carrier_freq_hz + delta,
        if_hz=if_hz,
        carrier_cycles=np.mod(replica.carrier_cycles + replica.start_sample.astype(np.float64) * delta / fs_hz, 1.0),
    )


def rover_observations(
    blocks: pd.DataFrame, reference_observations: pd.DataFrame | None, replicas: dict[int, Replica], fs_hz: float
) -> pd.DataFrame:
    """The rover observation table from the block estimates and the reference's observations: pseudorange
    = the reference's (at the block's receiver time) plus the rover's code offset from the replica."""
    if blocks.empty:
        return pd.DataFrame(columns=ROVER_COLUMNS)
    out = blocks.copy()
    for column in ["gps_week", *ROVER_FROM_REFERENCE]:
        out[column] = np.nan
    if reference_observations is not None and not reference_observations.empty:
        ref = reference_observations
        for prn, rows in out.groupby("prn"):
            mine = ref[ref.prn == prn].sort_values("receiver_time_s")
            if len(mine) < 2:
                continue
            t = mine.receiver_time_s.to_numpy()
            at = rows.receiver_time_s.to_numpy()
            inside = (at >= t[0] - 1e-9) & (at <= t[-1] + 1e-9)
            index = rows.index[inside]
            for column in ROVER_FROM_REFERENCE:
                if column in mine:
                    out.loc[index, column] = np.interp(at[inside], t, mine[column].to_numpy(dtype=float))
            out.loc[index, "gps_week"] = mine.gps_week.iloc[0]
        out["pseudorange_m"] = out.pseudorange_m + out.rover_code_offset_chips * CA_CHIP_M
    out["carrier_cycles"] = np.nan
    out["lock"] = out.detected
    out = out[ROVER_COLUMNS].sort_values(["receiver_time_s", "prn"], kind="stable").reset_index(drop=True)
    return check_table(out, ROVER_OBSERVATIONS)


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


def _read_window(reference_source, rover_source, first: int, count: int) -> tuple:
    """Both streams' samples first..first+count: as recorded (int16 I/Q views of the files, which the Rust
    bank reads directly) where both streams allow it, else decoded to complex64."""
    sources = (reference_source, rover_source)
    raw = tuple(getattr(source, "read_iq16", lambda *_: None)(first, count) for source in sources)
    if all(r is not None for r in raw):
        return raw
    return tuple(np.ascontiguousarray(source.read_samples(first, count), dtype=np.complex64) for source in sources)


def process_rover(
    reference_source,
    rover_source,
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


def run_reference_rover(
    reference_source,
    rover_source,
    *,
    config: BlockConfig = BlockConfig(),
    navigation=None,
    duration_s: float | None = None,
    open_loop: bool | None = None,
    receiver_options: dict | None = None,
    progress=None,
) -> ReferenceRoverRun:
    """Track the reference with the standard receiver (or, for recordings shorter than OPEN_LOOP_BELOW_S or
    when `open_loop`, acquire it and follow the acquisition open loop), then block-process the rover for
    every satellite the reference tracks. `progress(stage, done, total)` reports "reference" (s) and
    "rover" (samples)."""
    check_streams(reference_source, rover_source)
    fs = reference_source.fs_hz
    count = min(reference_source.sample_count, rover_source.sample_count)
    if duration_s is not None:
        count = min(count, int(round(duration_s * fs)))
    if open_loop is None:
        open_loop = count / fs < OPEN_LOOP_BELOW_S
    reference_run = None
    if open_loop:
        coherent = max(1, min(10, int(count / fs * 1e3) // 4))
        settings = AcquisitionSettings(
            coherent_ms=coherent, noncoherent=max(1, min(4, int(count / fs * 1e3) // coherent))
        )
        found = [r for r in acquire_source(reference_source, range(1, 33), settings) if r.detected]
        replicas = {
            r.prn: replica_open_loop(
                r.prn, r.doppler_hz, r.code_phase_chips, fs, reference_source.if_hz, count, r.cn0_dbhz
            )
            for r in found
        }
    else:
        options = dict(receiver_options or {})
        reference_run = run_receiver(
            reference_source,
            navigation=navigation,
            duration_s=count / fs,
            progress=(lambda done, total: progress("reference", done, total)) if progress else None,
            **options,
        )
        replicas = {
            prn: replica_from_tracking(frame, fs, reference_source.if_hz)
            for prn, frame in reference_run.tracks.items()
            if len(frame) >= 2
        }
    blocks = process_rover(
        reference_source,
        rover_source,
        replicas,
        config,
        (lambda done, total: progress("rover", done, total)) if progress else None,
        from_start=open_loop,
    )
    observations = rover_observations(blocks, reference_run.observations if reference_run else None, replicas, fs)
    return ReferenceRoverRun(reference_run, replicas, blocks, observations, open_loop)
