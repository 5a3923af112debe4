"""The standard receiver end to end on a simulated open-sky recording: IF samples → acquisition →
tracking → frame synchronization → observables → positions (`runs.receiver.run_receiver`)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from indoorgnss.gnss.constants import CA_CHIP_M
from indoorgnss.gnss.frames import geodetic_to_ecef
from indoorgnss.io.ifdata import open_if
from indoorgnss.io.rinex_nav import read_rinex_nav
from indoorgnss.positioning.wls import SolverConfig
from indoorgnss.runs.receiver import run_receiver


@pytest.fixture(scope="module")
def run(simulated):
    scenario, result = simulated
    source = open_if(result.files["metadata"], stream="reference")
    navigation = read_rinex_nav(result.files["navigation"])
    return run_receiver(source, navigation=navigation, solver=SolverConfig(cn0_mask_dbhz=None, elevation_mask_deg=0))


def test_every_satellite_is_tracked_and_timed(simulated, run):
    scenario, result = simulated
    assert sorted(run.tracks) == sorted(result.prns)
    assert set(run.observations["prn"]) == set(result.prns)
    assert all(frame["state_name"].iloc[-1] == "pll" for frame in run.tracks.values())


def test_pseudoranges_match_the_truth_within_the_code_loop_noise(simulated, run):
    """After removing the common receiver clock, each satellite's pseudorange error has a mean under 1 m
    and an RMS within three times the DLL's thermal noise, λc·sqrt(B_n·d/(2·C/N0)) (B_n 2 Hz, d 0.5
    chip), plus 0.5 m."""
    scenario, result = simulated
    truth = pd.read_csv(result.files["truth_observations"])
    truth = truth[truth.antenna == "reference"].copy()
    truth["t"] = np.round(truth.tow_s - truth.tow_s.min(), 3)  # the truth starts at the first sample
    observations = run.observations.assign(t=np.round(run.observations.receiver_time_s, 3))
    merged = observations.merge(
        truth[["t", "prn", "pseudorange_m", "cn0_dbhz"]], on=["t", "prn"], suffixes=("", "_true")
    )
    assert len(merged) == len(observations)
    difference = merged.pseudorange_m - merged.pseudorange_m_true
    errors = merged.assign(error=difference - difference.groupby(merged.t).transform("mean"))
    for prn, rows in errors.groupby("prn"):
        cn0 = 10 ** (rows["cn0_dbhz_true"].mean() / 10)
        sigma = CA_CHIP_M * math.sqrt(2.0 * 0.5 / (2 * cn0))
        assert abs(rows.error.mean()) < 1.0, prn
        assert math.sqrt(np.mean(rows.error**2)) < 3 * sigma + 0.5, (prn, rows.error.std(), sigma)


def test_positions_are_within_metres_of_the_truth(simulated, run):
    scenario, _ = simulated
    solved = run.pvt[run.pvt.status == "ok"]
    assert len(solved) == len(run.pvt) > 50
    site = scenario.site
    truth = geodetic_to_ecef(math.radians(site.lat_deg), math.radians(site.lon_deg), site.height_m)
    errors = np.array(
        [
            np.linalg.norm(geodetic_to_ecef(math.radians(r.lat_deg), math.radians(r.lon_deg), r.height_m) - truth)
            for r in solved.itertuples()
        ]
    )
    assert np.median(errors) < 8.0 and errors.max() < 25.0, np.percentile(errors, [50, 95, 100])
    assert np.sqrt(np.mean(solved[["ve_mps", "vn_mps", "vu_mps"]].to_numpy() ** 2)) < 0.5  # static antenna
