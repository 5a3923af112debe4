"""The reference-rover receiver's differential Doppler against the Cramér-Rao bound
(thesis Section 3.2.3, Equations 3-7 and 3-8), on a short simulated recording: a static rover in the
"line-of-sight" environment (no fading, no multipath) behind an attenuator, 5 m from a static reference.

The bound the tests use is the two-antenna one, var(f_rr) = CRB(C/N0_rover) + CRB(C/N0_reference) with
CRB = (1/T_c²)·B_d/(C/N0)/(2π)² Hz² and B_d = 6/T_c (Eq 3-7, 3-8): the reference's own per-millisecond
prompt phase wipes the rover's correlations, so its phase noise adds to the rover's. With the reference
10 dB stronger (the attenuation) the sum is 10 % larger in variance than Eq 3-7 alone (5 % in σ); it is
what the receiver can reach, and a test against Eq 3-7 alone would have to widen its tolerance by that.
The blocks used are non-overlapping (T_c 100 ms at 10 Hz), so they are independent: a standard deviation
from n of them has a relative standard error of 1/sqrt(2(n − 1)).

benchmarks/rr_doppler_accuracy.py draws the whole curve (15 to 50 dB-Hz, T_c 50 to 200 ms, detection).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from indoorgnss.io.ifdata import open_if
from indoorgnss.io.rinex_nav import read_rinex_nav
from indoorgnss.receiver.block_processing import BlockConfig, process_rover
from indoorgnss.runs.reference_rover import run_reference_rover
from indoorgnss.sim.presets import preset
from indoorgnss.sim.scenario import scenario_from_dict
from indoorgnss.sim.simulate import simulate

pytestmark = pytest.mark.slow

DURATION_S = 8.0
SEED = 11
LOSS_DB = 12.0
"""Rover attenuation: open-sky-static's satellites (39.4-40.5 and 48.6-52.7 dB-Hz) at 27.4-40.7 dB-Hz."""
NOISE_LOSS_DB = 60.0
"""A rover of noise alone: every satellite below -7 dB-Hz (a 100-ms block's SNR under 0.02)."""
CN0_RANGE_DBHZ = (27.0, 45.0)
"""Truth C/N0 of the blocks checked: 6 dB and more above where detection drops below 90 % at T_c 100 ms
(~21 dB-Hz), where the ML estimate's excess over the bound is under 1 % (C/N0·T_c ≥ 17 dB)."""
CONFIG = BlockConfig(coherent_s=0.1, rate_hz=10.0)
NOISE_CONFIG = BlockConfig(coherent_s=0.1, rate_hz=10.0, false_alarm_probability=0.05)
"""A false-alarm probability large enough that a few hundred noise blocks count it."""


def _scenario(loss_db: float):
    data = preset("open-sky-static").model_dump()
    data.update(duration_s=DURATION_S, seed=SEED)
    data["reference"].update(environment="line-of-sight")
    data["rover"].update(environment="line-of-sight", extra_loss_db=loss_db)
    return scenario_from_dict(data, source=f"open-sky-static, line of sight, rover -{loss_db:g} dB")


def crb_hz(cn0_dbhz, coherent_s: float = CONFIG.coherent_s):
    """Equations 3-7 and 3-8 in Hz."""
    return np.sqrt(6.0 / (coherent_s**3 * 10.0 ** (np.asarray(cn0_dbhz, dtype=float) / 10.0))) / (2 * math.pi)


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    """The attenuated rover and the noise-only rover; one seed, so both reference streams are the same."""
    out = tmp_path_factory.mktemp("rr_accuracy")
    return {loss: simulate(_scenario(loss), out / f"loss_{loss:g}") for loss in (LOSS_DB, NOISE_LOSS_DB)}


@pytest.fixture(scope="module")
def run(recordings):
    files = recordings[LOSS_DB].files
    reference = open_if(files["metadata"], stream="reference")
    rover = open_if(files["metadata"], stream="rover")
    return run_reference_rover(reference, rover, config=CONFIG, navigation=read_rinex_nav(files["navigation"]))


@pytest.fixture(scope="module")
def blocks(recordings, run):
    """The blocks with their truth: rover and reference C/N0, true f_rr (rover minus reference Doppler),
    interpolated at each block's receiver time."""
    truth = pd.read_csv(recordings[LOSS_DB].files["truth_observations"])
    truth["t"] = np.round(truth.tow_s - truth.tow_s.min(), 6)
    parts = []
    for prn, rows in run.blocks.groupby("prn"):
        t = rows.receiver_time_s.to_numpy()

        def at(antenna, column, prn=prn, t=t):
            mine = truth[(truth.prn == prn) & (truth.antenna == antenna)].sort_values("t")
            return np.interp(t, mine.t, mine[column])

        parts.append(
            rows.assign(
                truth_cn0=at("rover", "cn0_dbhz"),
                truth_reference_cn0=at("reference", "cn0_dbhz"),
                truth_f_rr=at("rover", "doppler_hz") - at("reference", "doppler_hz"),
            )
        )
    table = pd.concat(parts)
    table["error_hz"] = table.differential_doppler_hz - table.truth_f_rr
    table["sigma_hz"] = np.hypot(crb_hz(table.truth_cn0), crb_hz(table.truth_reference_cn0))
    return table


@pytest.fixture(scope="module")
def checked(blocks):
    """The blocks in CN0_RANGE_DBHZ without a C/A cross-correlation line of another satellite near the grid
    (Eq 3-7 assumes white noise; the receiver flags those blocks)."""
    inside = blocks[blocks.truth_cn0.between(*CN0_RANGE_DBHZ)]
    return inside[inside.cross_correlation_prn == 0]


def test_every_block_well_above_the_threshold_is_detected(blocks, checked):
    inside = blocks[blocks.truth_cn0.between(*CN0_RANGE_DBHZ)]
    assert inside.prn.nunique() >= 6 and len(checked) >= 250, (inside.prn.unique(), len(checked))
    assert inside.detected.all(), inside[~inside.detected][
        ["prn", "receiver_time_s", "truth_cn0", "detection_statistic"]
    ]


def test_the_scatter_of_f_rr_follows_the_two_antenna_cramer_rao_bound(checked):
    """std(error/σ) within 3 standard errors of 1 (and never more than 15 % off): pooling the normalized
    errors lets satellites of different C/N0 count together."""
    z = checked.error_hz / checked.sigma_hz
    n = len(z)
    ratio = float(z.std(ddof=1))
    tolerance = min(3.0 / math.sqrt(2 * (n - 1)), 0.15)
    per_prn = z.groupby(checked.prn).std().round(3).to_dict()
    plain = float((checked.error_hz / crb_hz(checked.truth_cn0)).std(ddof=1))  # against Eq 3-7 alone
    assert abs(ratio - 1.0) <= tolerance, (ratio, tolerance, n, per_prn, plain)


def test_f_rr_is_unbiased(checked):
    z = checked.error_hz / checked.sigma_hz
    assert abs(z.mean()) <= 3.0 / math.sqrt(len(z)), (z.mean(), len(z), checked.error_hz.mean())


def test_the_estimated_cn0_is_within_1_db_of_the_truth(checked):
    """Per satellite, the mean over its blocks (one block's estimate scatters by ~0.8 dB at 27 dB-Hz)."""
    error = (checked.cn0_dbhz - checked.truth_cn0).groupby(checked.prn).mean()
    assert (error.abs() < 1.0).all(), error.round(2).to_dict()


def test_the_false_alarm_rate_on_noise_matches_the_configuration(recordings, run):
    """The rover of NOISE_LOSS_DB, processed with the replicas of the reference (the same stream as in `run`):
    the number of blocks declared detected is binomial(n, P_fa); within 3 standard deviations."""
    files = recordings[NOISE_LOSS_DB].files
    reference = open_if(files["metadata"], stream="reference")
    rover = open_if(files["metadata"], stream="rover")
    shared = open_if(recordings[LOSS_DB].files["metadata"], stream="reference")
    assert np.array_equal(reference.read_samples(0, 100_000), shared.read_samples(0, 100_000))
    noise = process_rover(reference, rover, run.replicas, NOISE_CONFIG)
    n, p = len(noise), NOISE_CONFIG.false_alarm_probability
    assert n >= 300
    detected = int(noise.detected.sum())
    assert abs(detected - n * p) <= 3 * math.sqrt(n * p * (1 - p)), (detected, n, n * p)
