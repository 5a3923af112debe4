"""The reference-rover receiver's own logic (thesis GSNRx-rr, Section 3.2.3): the checks that the two
streams share one clock, the replicas that assist the rover (from the reference's tracking, or open loop
from its acquisition for recordings too short to track), and the rover observation table: the
reference's observations plus the differential estimates of block processing (`block_processing`).
`indoorgnss.runs.reference_rover` strings these together with the standard receiver.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from indoorgnss.errors import ConfigurationError
from indoorgnss.gnss.constants import CA_CHIP_M
from indoorgnss.io.ifdata import IfSource
from indoorgnss.io.schema import ROVER_FROM_REFERENCE, ROVER_OBSERVATIONS, check_table
from indoorgnss.io.sources import SampleSource
from indoorgnss.receiver.acquisition import AcquisitionSettings, acquire_source
from indoorgnss.receiver.block_processing import Replica, replica_from_tracking, replica_open_loop

OPEN_LOOP_BELOW_S = 1.0
"""Recordings shorter than this are too short for tracking to pull in: the reference's acquisition
gives an open-loop replica instead."""

ROVER_COLUMNS = list(ROVER_OBSERVATIONS.names)
"""The rover observation table (`io.schema.ROVER_OBSERVATIONS`): the DESIGN.md observation columns
(rover's absolute values; carrier phase is not estimated, NaN; lock = detected) plus the differential
estimates of `BLOCK_COLUMNS`."""


def check_streams(reference: SampleSource, rover: SampleSource) -> None:
    """Both streams must share the sampling rate (one clock)."""
    if abs(reference.fs_hz - rover.fs_hz) > 1e-6 * reference.fs_hz:
        raise ConfigurationError(
            f"the reference ({reference.fs_hz:g} Hz) and rover ({rover.fs_hz:g} Hz) streams have "
            "different sampling rates: they must come from front ends on one clock"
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


def common_sample_count(reference: SampleSource, rover: SampleSource, duration_s: float | None = None) -> int:
    """Samples that both streams hold (the first `duration_s` seconds of them where given)."""
    count = min(reference.sample_count, rover.sample_count)
    if duration_s is not None:
        count = min(count, int(round(duration_s * reference.fs_hz)))
    return count


def open_loop_replicas(reference_source: IfSource, sample_count: int) -> dict[int, Replica]:
    """Constant-Doppler replicas of every satellite detected in the first `sample_count` samples of the
    reference: coherent and non-coherent lengths as long as the recording allows (at most 10 ms x 4)."""
    fs = reference_source.fs_hz
    coherent = max(1, min(10, int(sample_count / fs * 1e3) // 4))
    settings = AcquisitionSettings(
        coherent_ms=coherent, noncoherent=max(1, min(4, int(sample_count / fs * 1e3) // coherent))
    )
    found = [r for r in acquire_source(reference_source, range(1, 33), settings) if r.detected]
    return {
        r.prn: replica_open_loop(
            r.prn, r.doppler_hz, r.code_phase_chips, fs, reference_source.if_hz, sample_count, r.cn0_dbhz
        )
        for r in found
    }


def tracking_replicas(tracks: dict[int, pd.DataFrame], fs_hz: float, if_hz: float) -> dict[int, Replica]:
    """The replicas that follow the reference's tracking channels (those with at least two records)."""
    return {prn: replica_from_tracking(frame, fs_hz, if_hz) for prn, frame in tracks.items() if len(frame) >= 2}
