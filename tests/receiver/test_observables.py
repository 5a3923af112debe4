"""Observables of tracked channels, on hand-built channel records with a known geometry: each satellite's
code epochs leave it at the times the LNAV bits say and arrive after a flight time that grows linearly
(a constant range rate), so the pseudorange differences, the Doppler, the carrier phase and the lock flag
at every observation epoch are known exactly (linear interpolation of linear functions is exact)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from indoorgnss.gnss.constants import SPEED_OF_LIGHT_MPS
from indoorgnss.gnss.lnav_encode import navigation_bits
from indoorgnss.io.rinex_nav import read_rinex_nav
from indoorgnss.receiver.observables import (
    INITIAL_FLIGHT_TIME_S,
    channel_bits,
    observables,
    observation_epochs,
    transmit_times,
)
from indoorgnss.receiver.tracking import STATE_PLL

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
WEEK = 2051
START_TOW_S = 51000.0  # a subframe start (a multiple of 6 s)
BIT_S = 0.02
RATE_HZ = 10.0
STATE_FLL = 1
DOPPLER_DRIFT_HZPS = 0.5
TOW_RESOLUTION_M = 4 * np.spacing(START_TOW_S) * SPEED_OF_LIGHT_MPS
"""A few float64 steps of a time of week near START_TOW_S, in metres (about 1.4 cm): the exactness floor of
pseudoranges formed as differences of times of week."""


def channel_frame(
    prn: int,
    range_m: float,
    range_rate_mps: float,
    skipped_bits: int,
    residue: int,
    records: int = 700,
    clock_offset_s: float = START_TOW_S,
) -> pd.DataFrame:
    """The records of a channel in the PLL state with 20-ms bit-aligned integrations: record k carries
    data bit `skipped_bits + k` of the satellite's LNAV stream (from START_TOW_S), its code epoch (the end
    of that bit) left the satellite at START_TOW_S + (skipped_bits + k + 1)·20 ms and reached the receiver
    at sample-clock time t with c·(t + clock_offset_s − transmit) = range_m + range_rate_mps·t. The
    Doppler of the next integration and the carrier phase follow the same range rate."""
    ephemeris = next(e for e in read_rinex_nav(FIXTURES / "synthetic_gps.19n").ephemerides if e.prn == prn)
    bits, _ = navigation_bits(ephemeris, None, WEEK, START_TOW_S, (skipped_bits + records) * BIT_S)
    k = np.arange(records)
    transmit = START_TOW_S + (skipped_bits + k + 1) * BIT_S
    c = SPEED_OF_LIGHT_MPS
    time_s = (transmit - clock_offset_s + range_m / c) / (1.0 - range_rate_mps / c)
    wavelength_m = c / 1575.42e6
    doppler_hz = -range_rate_mps / wavelength_m
    return pd.DataFrame(
        {
            "ms_index": residue + 20 * k,
            "integration_ms": 20,
            "bit_sync": True,
            "prompt_i": 1000.0 * bits[skipped_bits + k],
            "time_s": time_s,
            # the NCO frequency of the NEXT integration, drifting so that its placement (the middle of that
            # integration) matters: f(t) = doppler_hz + DOPPLER_DRIFT_HZPS·t
            "doppler_hz": doppler_hz + DOPPLER_DRIFT_HZPS * (time_s + 0.5 * BIT_S),
            # accumulated NCO cycles: minus the range change in wavelengths (RINEX phase = −NCO cycles)
            "carrier_cycles": -(range_rate_mps * time_s) / wavelength_m,
            "cn0_dbhz": 40.0 + 0.01 * k,
            "state": STATE_PLL,
        }
    )


@pytest.fixture(scope="module")
def tracks():
    return {
        3: channel_frame(3, 21_000_000.0, -120.0, skipped_bits=37, residue=7),
        7: channel_frame(7, 23_500_000.0, 450.0, skipped_bits=201, residue=13),
    }


def test_channel_bits_are_the_prompt_signs_keyed_by_bit():
    frame = channel_frame(3, 21e6, 0.0, skipped_bits=0, residue=7, records=40)
    bits, residue, first_key = channel_bits(frame)
    assert residue == 7 and first_key == 0
    np.testing.assert_array_equal(bits, np.sign(frame.prompt_i))
    # a missing integration leaves a zero in its place
    bits, _, _ = channel_bits(frame.drop(index=5))
    assert bits[5] == 0 and len(bits) == 40


def test_transmit_times_come_from_the_frame_synchronization():
    frame = channel_frame(3, 21e6, 0.0, skipped_bits=37, residue=7)
    timed, sync = transmit_times(frame)
    assert sync is not None
    assert sync.first_bit == 300 - 37  # the first whole subframe in the channel's bit count
    expected = START_TOW_S + (37 + np.arange(len(frame)) + 1) * BIT_S
    np.testing.assert_allclose(timed.transmit_tow_s, expected, rtol=0, atol=1e-9)


def test_no_frame_synchronization_gives_an_empty_table():
    rng = np.random.default_rng(1)
    frame = channel_frame(3, 21e6, 0.0, skipped_bits=0, residue=0, records=400)
    frame["prompt_i"] = rng.choice([-1.0, 1.0], size=len(frame))
    table = observables({3: frame}, WEEK, RATE_HZ)
    assert table.empty
    assert list(table.columns)[:8] == [
        "gps_week",
        "tow_s",
        "prn",
        "pseudorange_m",
        "doppler_hz",
        "carrier_cycles",
        "cn0_dbhz",
        "lock",
    ]


def test_epochs_are_multiples_of_the_rate_inside_the_timed_spans(tracks):
    timed = {prn: transmit_times(frame)[0] for prn, frame in tracks.items()}
    epochs = observation_epochs(timed, RATE_HZ)
    first = min(t.time_s.iloc[0] for t in timed.values())
    last = max(t.time_s.iloc[-1] for t in timed.values())
    assert epochs[0] >= first and epochs[0] - first < 1 / RATE_HZ
    assert epochs[-1] <= last + 1e-9 and last - epochs[-1] < 1 / RATE_HZ
    np.testing.assert_allclose(np.diff(epochs), 1 / RATE_HZ, atol=1e-12)
    np.testing.assert_allclose(epochs * RATE_HZ, np.round(epochs * RATE_HZ), atol=1e-9)


def test_pseudoranges_follow_the_geometry_and_the_clock_is_set_by_the_nearest_satellite(tracks):
    table = observables(tracks, WEEK, RATE_HZ)
    assert set(table.prn) == {3, 7}
    assert (table.gps_week == WEEK).all()
    # the receiver clock is set so that the first epoch's shortest pseudorange is the nominal flight time
    first = table[table.tow_s == table.tow_s.min()]
    assert first.pseudorange_m.min() == pytest.approx(INITIAL_FLIGHT_TIME_S * SPEED_OF_LIGHT_MPS, abs=TOW_RESOLUTION_M)
    # every pseudorange is range + range rate · t plus one common clock term
    model = {3: (21_000_000.0, -120.0), 7: (23_500_000.0, 450.0)}
    geometric = np.array([model[p][0] + model[p][1] * t for p, t in zip(table.prn, table.receiver_time_s)])
    clock_m = table.pseudorange_m.to_numpy() - geometric
    np.testing.assert_allclose(clock_m - clock_m[0], 0.0, atol=TOW_RESOLUTION_M)
    # tow_s is the receiver clock: the sample clock plus one offset
    np.testing.assert_allclose(np.diff(np.unique(table.tow_s)), 1 / RATE_HZ, atol=1e-9)


def test_doppler_carrier_and_cn0_are_interpolated_to_the_epoch(tracks):
    table = observables(tracks, WEEK, RATE_HZ)
    wavelength_m = SPEED_OF_LIGHT_MPS / 1575.42e6
    for prn, rate_mps in [(3, -120.0), (7, 450.0)]:
        rows = table[table.prn == prn]
        expected = -rate_mps / wavelength_m + DOPPLER_DRIFT_HZPS * rows.receiver_time_s
        np.testing.assert_allclose(rows.doppler_hz, expected, rtol=0, atol=1e-9)
        # RINEX carrier phase grows with the range
        np.testing.assert_allclose(rows.carrier_cycles, rate_mps * rows.receiver_time_s / wavelength_m, atol=1e-6)
        frame = tracks[prn]
        np.testing.assert_allclose(rows.cn0_dbhz, np.interp(rows.receiver_time_s, frame.time_s, frame.cn0_dbhz))
    assert table.lock.all()


def test_an_integration_outside_the_pll_state_clears_the_lock_of_the_epochs_that_span_it(tracks):
    frame = tracks[3].copy()
    frame.loc[300, "state"] = STATE_FLL
    table = observables({3: frame, 7: tracks[7]}, WEEK, RATE_HZ)
    rows = table[table.prn == 3]
    outside = frame.time_s[300]
    # an epoch is locked when every integration from the one before the previous epoch's to its own was in PLL
    spans = (rows.receiver_time_s >= outside) & (rows.receiver_time_s - 1 / RATE_HZ < frame.time_s[301])
    assert not rows.lock[spans].any()
    assert rows.lock[~spans].all()
    assert 1 <= spans.sum() <= 2
    assert table[table.prn == 7].lock.all()
