"""The reference-rover receiver end to end on the simulated open-sky recording (reference and rover 5 m
apart on one clock): the reference tracked by the standard receiver, the rover block-processed, the
differential estimates against the truth of both antennas (`runs.reference_rover.run_reference_rover`)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from indoorgnss.io.ifdata import open_if
from indoorgnss.io.rinex_nav import read_rinex_nav
from indoorgnss.receiver.block_processing import BlockConfig
from indoorgnss.runs.reference_rover import run_reference_rover

CONFIG = BlockConfig()


@pytest.fixture(scope="module")
def rr_run(simulated):
    _, result = simulated
    reference = open_if(result.files["metadata"], stream="reference")
    rover = open_if(result.files["metadata"], stream="rover")
    return run_reference_rover(reference, rover, config=CONFIG, navigation=read_rinex_nav(result.files["navigation"]))


@pytest.fixture(scope="module")
def truth(simulated):
    """Truth per (t, prn): rover minus reference Doppler and pseudorange, and the rover's C/N0."""
    _, result = simulated
    table = pd.read_csv(result.files["truth_observations"])
    table["t"] = np.round(table.tow_s - table.tow_s.min(), 3)
    wide = table.pivot_table(index=["t", "prn"], columns="antenna", values=["doppler_hz", "pseudorange_m", "cn0_dbhz"])
    return pd.DataFrame(
        {
            "true_f_rr": wide["doppler_hz"]["rover"] - wide["doppler_hz"]["reference"],
            "true_code_m": wide["pseudorange_m"]["rover"] - wide["pseudorange_m"]["reference"],
            "true_rover_pseudorange_m": wide["pseudorange_m"]["rover"],
            "true_cn0": wide["cn0_dbhz"]["rover"],
        }
    ).reset_index()


def cross_correlation_loss_db(other_cn0_dbhz) -> float:
    """How much the other satellites lower C/(N0 + I0) below C/N0: a C/A code correlated with another
    satellite's signal (kHz apart in Doppler) collects its power like white noise of density C_j/R_c (R_c
    the chip rate), so I0/N0 = Σ_j (C/N0)_j / 1.023 MHz (an upper value: the front end's filter and the
    codes' spectral lines make it smaller)."""
    return 10 * math.log10(1 + sum(10 ** (c / 10) for c in other_cn0_dbhz) / 1.023e6)


def _merged(rr_run, truth):
    table = rr_run.observations.assign(t=np.round(rr_run.observations.receiver_time_s, 3))
    merged = table.merge(truth, on=["t", "prn"])
    assert len(merged) == len(table)
    return merged


def test_every_tracked_satellite_is_processed_and_detected(rr_run):
    assert set(rr_run.blocks.prn) == set(rr_run.reference.tracks)
    assert rr_run.blocks.detected.all()
    # Blocks every 100 ms once the reference is in lock: most of the 14 s.
    assert rr_run.blocks.groupby("prn").size().min() > 100


def test_differential_doppler_and_code_delay_match_the_truth(rr_run, truth):
    """Per satellite free of cross-correlation lines: the mean error of f_rr within 4 standard errors of
    zero and its scatter at most 1.5 times Eq 3-7 for both antennas at their C/N0 (139 blocks: the
    standard error of a standard deviation is 6 %), and of the differential code delay (m) within 4 standard errors of its scatter
    plus 0.3 m (the grid's parabolic refinement on a rounded correlation peak)."""
    merged = _merged(rr_run, truth)
    clean = merged[merged.cross_correlation_prn == 0]
    # PRN 22 (40 dB-Hz) beats with PRN 7 (51 dB-Hz) at 4 Hz and PRN 4 at 40 Hz: lines inside the reach.
    assert merged[merged.prn == 22].cross_correlation_prn.isin([4, 7]).all()
    assert clean.prn.nunique() >= 4
    for prn, rows in clean.groupby("prn"):
        n = len(rows)
        error_f = rows.differential_doppler_hz - rows.true_f_rr
        sigma = np.hypot(
            np.sqrt(6 / (0.1**3 * 10 ** (rows.cn0_dbhz / 10))),
            np.sqrt(6 / (0.1**3 * 10 ** (rows.reference_cn0_dbhz / 10))),
        ).mean() / (2 * math.pi)
        assert abs(error_f.mean()) < 4 * sigma / math.sqrt(n), (prn, error_f.mean(), sigma)
        assert error_f.std() < 1.5 * sigma, (prn, error_f.std(), sigma)
        error_m = rows.differential_code_m - rows.true_code_m
        assert abs(error_m.mean()) < 4 * error_m.std() / math.sqrt(n) + 0.3, (prn, error_m.mean(), error_m.std())
        # The noise correlators see the other satellites' cross-correlation as noise, like the signal
        # correlators do: the estimate is C/(N0 + I0), between the truth and the truth less the loss.
        others = merged[(merged.prn != prn) & merged.t.isin(rows.t)].groupby("prn").true_cn0.mean()
        loss = cross_correlation_loss_db(others.to_numpy())
        assert -loss - 0.5 < rows.cn0_dbhz.mean() - rows.true_cn0.mean() < 0.5, (
            prn,
            rows.cn0_dbhz.mean(),
            rows.true_cn0.mean(),
            loss,
        )


def test_rover_pseudoranges_match_the_truth_after_the_common_clock(rr_run, truth):
    merged = _merged(rr_run, truth).dropna(subset=["pseudorange_m"])
    assert len(merged) > 0.5 * len(rr_run.observations)
    difference = merged.pseudorange_m - merged.true_rover_pseudorange_m
    error = difference - difference.groupby(merged.t).transform("mean")
    # The reference's DLL (2 Hz, 45-50 dB-Hz: under 1 m) plus the rover's block estimate (under 3 m).
    assert np.sqrt(np.mean(error**2)) < 3.0, error.describe()
