"""Tracking the real recordings of ../shared/data/if: every satellite that acquisition finds above
35 dB-Hz stays tracked (never declared lost) for the whole recording, with its Doppler near the
acquisition's. The recordings are 100 to 200 ms long — shorter than the pull-in and FLL phases of the
state machine (about 0.9 s to reach the PLL state), so this checks that the loops hold the signal from
an acquisition-level start, not the steady state (which the simulated tests cover)."""

from __future__ import annotations

import pytest

from conftest import shared_file
from indoorgnss.io.ifdata import open_if
from indoorgnss.receiver.acquisition import AcquisitionSettings, acquire_source
from indoorgnss.receiver.tracking import STATE_LOST, track

pytestmark = pytest.mark.real

RECORDINGS = [
    ("if/pocketsdr/L1_20211125_004000_12MHz_I.bin", dict(fs_hz=12e6, if_hz=3e6, sample_format="int8")),
    pytest.param("if/pocketsdr/L1_20211201_054600_24MHz_I.bin", dict(fs_hz=24e6, if_hz=6e6, sample_format="int8"),
                 marks=pytest.mark.xfail(strict=True, reason="known problem: PRN 10's loop frequency wanders 400 Hz "
                                         "from the acquisition's in the 100 ms of this 24 MHz recording (open)")),
    ("if/ion-codc/20170911_1118Z.dat", dict(metadata="if/ion-codc/20170911_1118Z.sdrx")),
]


@pytest.mark.parametrize("relative, options", RECORDINGS, ids=["pocketsdr-12MHz", "pocketsdr-24MHz", "codc"])
def test_channels_hold_every_strong_satellite(shared_data, relative, options):
    options = dict(options)
    if "metadata" in options:
        options["metadata"] = shared_file(shared_data, options["metadata"])
    source = open_if(shared_file(shared_data, relative), **options)
    found = [r for r in acquire_source(source, settings=AcquisitionSettings(coherent_ms=2, noncoherent=10))
             if r.detected and r.cn0_dbhz > 35.0]
    assert len(found) >= 5
    tracks = track(source, None, None, found, reacquire=False)
    for result in found:
        frame = tracks[result.prn]
        assert len(frame) > 0.09 * 1000, result.prn  # one record per ms over the recording
        assert not (frame["state"] == STATE_LOST).any(), (result.prn, frame["state_name"].unique())
        # The loop's frequency stays within a few bins of 1/(2 ms) of where acquisition put it.
        assert abs(frame["doppler_hz"].iloc[-1] - result.doppler_hz) < 150.0, (result.prn, frame["doppler_hz"].iloc[-1])
