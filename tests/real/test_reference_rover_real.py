"""The reference-rover receiver on the IFEN SX3 dual-front-end recording (two L1 front ends fed through
a splitter, one clock: a zero baseline): for every satellite, f_rr and the differential code delay are
zero within their noise. The recording is 41.9 ms long, so the reference is followed open loop from its
acquisition and T_c = 40 ms."""

from __future__ import annotations

import math

import pytest

from conftest import shared_file
from indoorgnss.io.ifdata import open_if
from indoorgnss.receiver.block_processing import BlockConfig
from indoorgnss.runs.reference_rover import run_reference_rover

LISTED = {3, 32, 1, 23, 17, 19, 11, 31, 6, 22, 9}
"""The satellites the data README lists for both streams."""
TC_S = 0.04


def crb_doppler_hz(cn0_dbhz: float, tc_s: float) -> float:
    """Equation 3-7 with B_d = 6/T_c (Equation 3-8), in Hz."""
    return math.sqrt(6.0 / (tc_s**3 * 10 ** (cn0_dbhz / 10))) / (2 * math.pi)


def code_noise_chips(cn0_dbhz: float, tc_s: float) -> float:
    """Coherent early-minus-late noise of a half-chip correlator pair over T_c, sqrt(d/(2·C/N0·T_c)) chips
    with d = 1/2: an upper bound for the comb's ML estimate, whose neighbouring offsets are 0.02 chip apart."""
    return math.sqrt(0.5 / (2 * 10 ** (cn0_dbhz / 10) * tc_s))


@pytest.fixture(scope="module")
def ifen_run(shared_data):
    metadata = shared_file(shared_data, "if/ion-ifen-dual/SX3_AltBOC_DualRF.smfx")
    reference = open_if(metadata, stream="ANT0-E1L1")
    rover = open_if(metadata, stream="ANT1-E1L1")
    return run_reference_rover(reference, rover, config=BlockConfig(coherent_s=TC_S, rate_hz=25.0))


def test_every_listed_satellite_is_detected_at_the_rover(ifen_run):
    assert ifen_run.open_loop
    blocks = ifen_run.blocks
    assert LISTED <= set(blocks.prn)
    assert blocks.detected.all() and (blocks.periods >= 38).all()


def test_differential_doppler_and_code_delay_are_zero_within_their_noise(ifen_run):
    """Both antennas' noise enters f_rr: σ² = CRB(rover) + CRB(reference). Four sigma per satellite (13
    satellites: a false failure has probability below 1e-3)."""
    for row in ifen_run.blocks.itertuples():
        sigma_f = math.hypot(crb_doppler_hz(row.cn0_dbhz, TC_S), crb_doppler_hz(row.reference_cn0_dbhz, TC_S))
        sigma_c = math.hypot(code_noise_chips(row.cn0_dbhz, TC_S), code_noise_chips(row.reference_cn0_dbhz, TC_S))
        assert abs(row.differential_doppler_hz) < 4 * sigma_f, (row.prn, row.differential_doppler_hz, sigma_f)
        assert abs(row.differential_code_chips) < 4 * sigma_c, (row.prn, row.differential_code_chips, sigma_c)
        # Through a splitter both front ends see the same signal power.
        assert abs(row.cn0_dbhz - row.reference_cn0_dbhz) < 1.5, row.prn
