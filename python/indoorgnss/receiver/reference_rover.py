"""The reference-rover receiver (thesis GSNRx-rr, Section 3.2.3; issue 6): the standard receiver tracks
the reference stream; every satellite it tracks is block-processed at the rover stream on the same clock
(`block_processing`); the rover's observations are the reference's plus the differential estimates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from indoorgnss.errors import ConfigurationError
from indoorgnss.receiver.acquisition import AcquisitionSettings, acquire_source
from indoorgnss.receiver.block_processing import (BLOCK_COLUMNS, CHIP_M, BlockConfig, Replica, correlate_stream,
                                                  correlate_streams,
                                                  estimate_blocks, flag_cross_correlation, replica_from_tracking,
                                                  replica_open_loop)
from indoorgnss.receiver.pipeline import ReceiverRun, run_receiver

OPEN_LOOP_BELOW_S = 1.0
"""Recordings shorter than this are too short for tracking to pull in: the reference's acquisition
gives an open-loop replica instead."""

ROVER_COLUMNS = ["gps_week", "tow_s", "prn", "pseudorange_m", "doppler_hz", "carrier_cycles", "cn0_dbhz", "lock",
                 "receiver_time_s", "differential_doppler_hz", "differential_code_chips", "differential_code_m",
                 "reference_doppler_hz", "reference_cn0_dbhz", "detected", "detection_statistic", "threshold",
                 "cross_correlation_prn", "elevation_deg", "azimuth_deg"]
"""The rover observation table: the DESIGN.md observation columns (rover's absolute values; carrier phase is
not estimated, NaN; lock = detected) plus the differential estimates of `BLOCK_COLUMNS`."""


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


def _reader(source, count: int):
    return lambda first, n: np.ascontiguousarray(source.read_samples(first, min(n, count - first)), dtype=np.complex64)


def check_streams(reference, rover) -> None:
    """Both streams must share the sampling rate (one clock)."""
    if abs(reference.fs_hz - rover.fs_hz) > 1e-6 * reference.fs_hz:
        raise ConfigurationError(f"the reference ({reference.fs_hz:g} Hz) and rover ({rover.fs_hz:g} Hz) streams have "
                                 "different sampling rates: they must come from front ends on one clock")


def shift_replica_if(replica: Replica, if_hz: float, fs_hz: float) -> Replica:
    """The replica for a stream whose IF is `if_hz` (front ends with different IFs on one clock)."""
    delta = if_hz - replica.if_hz
    if delta == 0:
        return replica
    from dataclasses import replace

    return replace(replica, carrier_freq_hz=replica.carrier_freq_hz + delta, if_hz=if_hz,
                   carrier_cycles=np.mod(replica.carrier_cycles + replica.start_sample.astype(np.float64) * delta / fs_hz, 1.0))


def rover_observations(blocks: pd.DataFrame, reference_observations: pd.DataFrame | None,
                       replicas: dict[int, Replica], fs_hz: float) -> pd.DataFrame:
    """The rover observation table from the block estimates and the reference's observations: pseudorange
    = the reference's (at the block's receiver time) plus the rover's code offset from the replica."""
    if blocks.empty:
        return pd.DataFrame(columns=ROVER_COLUMNS)
    out = blocks.copy()
    for column in ["gps_week", "tow_s", "pseudorange_m", "elevation_deg", "azimuth_deg"]:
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
            for column in ["tow_s", "pseudorange_m", "elevation_deg", "azimuth_deg"]:
                if column in mine:
                    out.loc[index, column] = np.interp(at[inside], t, mine[column].to_numpy(dtype=float))
            out.loc[index, "gps_week"] = mine.gps_week.iloc[0]
        out["pseudorange_m"] = out.pseudorange_m + out.rover_code_offset_chips * CHIP_M
    out["carrier_cycles"] = np.nan
    out["lock"] = out.detected
    return out[ROVER_COLUMNS].sort_values(["receiver_time_s", "prn"], kind="stable").reset_index(drop=True)


def process_rover(reference_source, rover_source, replicas: dict[int, Replica], config: BlockConfig,
                  progress=None, from_start: bool = False) -> pd.DataFrame:
    """Block-process the rover for every replica: `BLOCK_COLUMNS` rows (blocks placed as `block_spans`
    places them). `progress(done, total)` counts samples over all satellites."""
    fs = reference_source.fs_hz
    count = min(reference_source.sample_count, rover_source.sample_count)
    total = sum(int(r.end_sample - r.start_sample[0]) for r in replicas.values())
    done = 0
    tables = []
    for prn, replica in replicas.items():
        base = done
        step = (lambda last, base=base, start=int(replica.start_sample[0]): progress(base + last - start, total)) if progress else None
        if rover_source.if_hz == reference_source.if_hz:
            reference, rover = correlate_streams([_reader(reference_source, count), _reader(rover_source, count)],
                                                 replica, fs, config, step)
        else:
            reference = correlate_stream(_reader(reference_source, count), replica, fs, config)
            rover = correlate_stream(_reader(rover_source, count), shift_replica_if(replica, rover_source.if_hz, fs), fs,
                                     config, step)
        tables.append(estimate_blocks(rover, reference, replica, fs, config, from_start))
        done += int(replica.end_sample - replica.start_sample[0])
    tables = [t for t in tables if not t.empty]
    if not tables:
        return pd.DataFrame(columns=BLOCK_COLUMNS)
    return flag_cross_correlation(pd.concat(tables, ignore_index=True), config)


def run_reference_rover(reference_source, rover_source, *, config: BlockConfig = BlockConfig(), navigation=None,
                        duration_s: float | None = None, open_loop: bool | None = None, receiver_options: dict | None = None,
                        progress=None) -> ReferenceRoverRun:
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
        settings = AcquisitionSettings(coherent_ms=coherent, noncoherent=max(1, min(4, int(count / fs * 1e3) // coherent)))
        found = [r for r in acquire_source(reference_source, range(1, 33), settings) if r.detected]
        replicas = {r.prn: replica_open_loop(r.prn, r.doppler_hz, r.code_phase_chips, fs, reference_source.if_hz, count,
                                             r.cn0_dbhz) for r in found}
    else:
        options = dict(receiver_options or {})
        reference_run = run_receiver(reference_source, navigation=navigation, duration_s=count / fs,
                                     progress=(lambda done, total: progress("reference", done, total)) if progress else None,
                                     **options)
        replicas = {prn: replica_from_tracking(frame, fs, reference_source.if_hz)
                    for prn, frame in reference_run.tracks.items() if len(frame) >= 2}
    blocks = process_rover(reference_source, rover_source, replicas, config,
                           (lambda done, total: progress("rover", done, total)) if progress else None, from_start=open_loop)
    observations = rover_observations(blocks, reference_run.observations if reference_run else None, replicas, fs)
    return ReferenceRoverRun(reference_run, replicas, blocks, observations, open_loop)
