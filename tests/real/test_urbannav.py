"""Single-point positioning on a slice of UrbanNav TST (real u-blox data, dense urban, GPS only).

Not an accuracy claim (see benchmarks/positioning_urbannav.py for the figure): checks that the chain
reads the real files and produces solutions at the level the benchmark measured on the full file
(horizontal RMS 35-70 m, availability 0.75-0.96 depending on settings), with generous margins."""

import numpy as np
import pytest

from conftest import shared_file
from indoorgnss.io.rinex_nav import read_rinex_nav
from indoorgnss.io.rinex_obs import read_rinex_obs
from indoorgnss.io.trajectory import read_truth
from indoorgnss.positioning.epochs import solve_table
from indoorgnss.positioning.evaluate import evaluate
from indoorgnss.positioning.weighting import WeightingConfig
from indoorgnss.positioning.wls import SolverConfig

FOLDER = "obs/urbannav-tst-20190428/"


@pytest.fixture(scope="module")
def data(shared_data):
    observations = read_rinex_obs(shared_file(shared_data, FOLDER + "COM3_190428_124409.obs"))
    observations = observations[
        (observations.tow_s > 46700) & (observations.tow_s < 46820)
    ]  # 2 minutes of the truth span
    return (
        observations,
        read_rinex_nav(shared_file(shared_data, FOLDER + "hksc1180.19n")),
        read_truth(shared_file(shared_data, FOLDER + "groundTruth_TST.csv")),
    )


@pytest.mark.real
@pytest.mark.parametrize("model", ["identical", "elevation", "cn0"])
def test_slice_solutions(data, model):
    observations, navigation, truth = data
    trajectory = solve_table(
        observations, navigation, SolverConfig(weighting=WeightingConfig(model), cn0_mask_dbhz=None), velocity=True
    )
    result = evaluate(trajectory, truth)
    assert result.truth_epochs >= 115
    assert result.availability > 0.8
    assert result.rms_horizontal_m < 150.0 and result.rms_3d_m < 400.0
    ok = trajectory[trajectory.velocity_status == "ok"]
    assert len(ok) > 0.5 * len(trajectory)
    # the vehicle drives through the city: speeds are road speeds, not satellite-sized blunders
    assert np.median(np.hypot(ok.ve_mps, ok.vn_mps)) < 20.0


@pytest.mark.real
def test_truth_reader(data):
    truth = data[2]
    assert list(truth.columns) == ["gps_week", "tow_s", "lat_deg", "lon_deg", "height_m"]
    assert truth.gps_week.unique().tolist() == [2051] and np.all(np.diff(truth.tow_s) > 0)
