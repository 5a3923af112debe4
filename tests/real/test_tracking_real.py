"""Tracking the real recordings of ../shared/data/if: every satellite that acquisition finds above
35 dB-Hz stays tracked for the whole contiguous part of the recording: never declared lost, its prompt
amplitude at the end still that of the start, and its Doppler near the acquisition's. The recordings are
100 to 200 ms long — shorter than the pull-in and FLL phases of the state machine (about 0.9 s to reach
the PLL state, and pull-in has no loss-of-lock transition), so this checks that the loops hold the signal
from an acquisition-level start, not the steady state (which the simulated tests cover).

The PocketSDR recordings are not contiguous: samples are missing at every 2^20 samples (1 MiB of the
int8 file: 43.7 ms at 24 MHz, 87.4 ms at 12 MHz), where the code delay of every satellite jumps by the
same amount (test_pocketsdr_recordings_drop_samples_every_2_20). A channel cannot hold a signal across
that, so those files are tracked up to their first gap."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import shared_file
from indoorgnss.io.ifdata import open_if
from indoorgnss.receiver.acquisition import AcquisitionSettings, acquire, acquire_source
from indoorgnss.receiver.tracking import STATE_LOST, ReacquisitionPolicy, track

pytestmark = pytest.mark.real

GAP = 2**20
"""Sample index near which the PocketSDR recordings lose samples (and at its multiples)."""

RECORDINGS = [
    ("if/pocketsdr/L1_20211125_004000_12MHz_I.bin", dict(fs_hz=12e6, if_hz=3e6, sample_format="int8"), 0.087),
    ("if/pocketsdr/L1_20211201_054600_24MHz_I.bin", dict(fs_hz=24e6, if_hz=6e6, sample_format="int8"), 0.043),
    ("if/ion-codc/20170911_1118Z.dat", dict(metadata="if/ion-codc/20170911_1118Z.sdrx"), None),
]


def _open(shared_data, relative, options):
    options = dict(options)
    if "metadata" in options:
        options["metadata"] = shared_file(shared_data, options["metadata"])
    return open_if(shared_file(shared_data, relative), **options)


@pytest.mark.parametrize(
    "relative, options, contiguous_s", RECORDINGS, ids=["pocketsdr-12MHz", "pocketsdr-24MHz", "codc"]
)
def test_channels_hold_every_strong_satellite(shared_data, relative, options, contiguous_s):
    source = _open(shared_data, relative, options)
    found = [
        r
        for r in acquire_source(source, settings=AcquisitionSettings(coherent_ms=2, noncoherent=10))
        if r.detected and r.cn0_dbhz > 35.0
    ]
    assert len(found) >= 5
    tracks = track(source, None, None, found, duration_s=contiguous_s, reacquisition=ReacquisitionPolicy(enabled=False))
    duration_ms = 1e3 * (contiguous_s if contiguous_s is not None else source.sample_count / source.fs_hz)
    for result in found:
        frame = tracks[result.prn]
        assert len(frame) > 0.9 * duration_ms, result.prn  # one record per ms
        assert not (frame["state"] == STATE_LOST).any(), (result.prn, frame["state_name"].unique())
        # The signal is still in the prompt: pull-in cannot declare loss, so look at the amplitude.
        amplitude = np.hypot(frame["prompt_i"], frame["prompt_q"])
        assert amplitude.iloc[-10:].mean() > 0.5 * amplitude.iloc[:10].mean(), result.prn
        # The loop's frequency stays within a few bins of 1/(2 ms) of where acquisition put it.
        assert abs(frame["doppler_hz"].iloc[-1] - result.doppler_hz) < 150.0, (result.prn, frame["doppler_hz"].iloc[-1])


@pytest.mark.parametrize(
    "relative, options", [r[:2] for r in RECORDINGS[:2]], ids=["pocketsdr-12MHz", "pocketsdr-24MHz"]
)
def test_pocketsdr_recordings_drop_samples_every_2_20(shared_data, relative, options):
    """The code delays of all strong satellites, acquired on 10 ms ending 2 ms before and 10 ms starting 2 ms after sample 2^20
    (starts a whole number of ms apart), differ by one common amount: samples are missing there."""
    source = _open(shared_data, relative, options)
    fs, ms = source.fs_hz, int(round(source.fs_hz * 1e-3))
    settings = AcquisitionSettings(coherent_ms=1, noncoherent=10)
    before_start = GAP - 12 * ms
    after_start = GAP + 2 * ms
    before = [
        r
        for r in acquire(source.read_samples(before_start, 10 * ms), fs, source.if_hz, settings=settings)
        if r.detected and r.cn0_dbhz > 40.0
    ]
    assert len(before) >= 4
    windows_prns = [r.prn for r in before]
    after = {
        r.prn: r
        for r in acquire(
            source.read_samples(after_start, 10 * ms), fs, source.if_hz, prns=windows_prns, settings=settings
        )
    }
    # Code delay change (chips) per satellite, beyond the Doppler's code drift over 14 ms.
    jumps = np.array([((after[r.prn].code_phase_chips - r.code_phase_chips + 511.5) % 1023) - 511.5 for r in before])
    assert np.all(np.abs(jumps - np.median(jumps)) < 0.5), jumps
    assert abs(np.median(jumps)) > 5.0, jumps
