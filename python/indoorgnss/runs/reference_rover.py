"""The reference-rover receiver on two IF streams on one clock (thesis GSNRx-rr, Section 3.2.3): the
standard receiver tracks the reference stream (`runs.receiver`); every satellite it tracks is
block-processed at the rover stream (`receiver.block_processing`); the rover's observations are the
reference's plus the differential estimates (`receiver.reference_rover`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from indoorgnss.io.atomic import atomic_output
from indoorgnss.io.ifdata import IfSource
from indoorgnss.io.rinex_obs import write_rinex_obs
from indoorgnss.receiver.block_processing import BlockConfig, Replica, process_rover
from indoorgnss.receiver.reference_rover import (
    OPEN_LOOP_BELOW_S,
    check_streams,
    common_sample_count,
    open_loop_replicas,
    rover_observations,
    tracking_replicas,
)
from indoorgnss.receiver.reference_rover_plot import plot_reference_rover
from indoorgnss.runs.receiver import ReceiverRun, run_receiver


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
    config: BlockConfig = BlockConfig()
    """The block processing the rover went through."""

    def write(self, out: Path, reference_name: str, plots: bool = True) -> None:
        """The run's files in `out` (created if missing): rover_observations.csv (one row per block and
        satellite), rover_observations.rnx (RINEX 3.05 of the detected rover observations with a
        pseudorange), rr_PRNnn.png per satellite, and the reference's standard-receiver outputs in
        reference/ (`ReceiverRun.write`; `reference_name`, the reference recording's, titles them)."""
        out.mkdir(parents=True, exist_ok=True)
        if self.reference is not None:
            self.reference.write(out / "reference", reference_name, plots=plots)
        with atomic_output(out / "rover_observations.csv") as temporary:
            self.observations.to_csv(temporary, index=False, float_format="%.12g")
        usable = self.observations[self.observations.detected.astype(bool) & self.observations.pseudorange_m.notna()]
        if not usable.empty:
            write_rinex_obs(usable, out / "rover_observations.rnx")
        if plots:
            for prn, rows in self.blocks.groupby("prn"):
                plot_reference_rover(
                    rows,
                    out / f"rr_PRN{prn:02d}.png",
                    title=f"reference-rover: PRN {prn} (T_c {self.config.coherent_s * 1e3:g} ms)",
                )


def run_reference_rover(
    reference_source: IfSource,
    rover_source: IfSource,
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
    count = common_sample_count(reference_source, rover_source, duration_s)
    if open_loop is None:
        open_loop = count / fs < OPEN_LOOP_BELOW_S
    reference_run = None
    if open_loop:
        replicas = open_loop_replicas(reference_source, count)
    else:
        reference_run = run_receiver(
            reference_source,
            navigation=navigation,
            duration_s=count / fs,
            progress=(lambda done, total: progress("reference", done, total)) if progress else None,
            **dict(receiver_options or {}),
        )
        replicas = tracking_replicas(reference_run.tracks, fs, reference_source.if_hz)
    blocks = process_rover(
        reference_source,
        rover_source,
        replicas,
        config,
        (lambda done, total: progress("rover", done, total)) if progress else None,
        from_start=open_loop,
    )
    observations = rover_observations(blocks, reference_run.observations if reference_run else None, replicas, fs)
    return ReferenceRoverRun(reference_run, replicas, blocks, observations, open_loop, config)
