"""Observables of tracked channels at a common receive time: pseudorange, Doppler, carrier phase, C/N0.

Per channel (one DataFrame of `receiver.tracking.track`, one row per integration):

1. **Data bits** are the signs of the prompt I of the bit-synchronized 20-ms integrations; integration
   k covers code periods `ms_index` … `ms_index + 19`, so its bit key is (ms_index − r)/20 with r the
   bit-edge residue of the channel.
2. **Frame synchronization** (`receiver.navigation.find_subframes`) ties a bit key to the transmit time
   of week of the bit's start; so the start of code period m left the satellite at
   T0 + (m − m0)·1 ms, where m0 is the first code period of the synchronized subframe.
3. Each integration ends at a code epoch whose **receive time** (receiver sample clock) the channel
   reports (`time_s`) and whose **transmit time** follows from 2. Between those (20 ms apart) the
   transmit time is interpolated linearly to each observation epoch t (a multiple of 1/rate on the
   sample clock).
4. **Pseudorange** P = c·(T_rx(t) − t_tx(t)), with the receiver clock's time of week T_rx = T_init + t
   set once, so that the first epoch's shortest pseudorange is 68 ms of flight (the position solution
   estimates the clock bias). **Doppler** from the loop's carrier NCO (the frequency of the next
   integration, placed at its middle); **carrier phase** in RINEX's sign (the phase grows with the range,
   −accumulated NCO cycles) with loss-of-lock where the channel was not in the PLL state; **C/N0** from
   the channel's estimator.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from indoorgnss.gnss.constants import CA_CODE_PERIOD_S, CA_CODE_PERIODS_PER_BIT, SPEED_OF_LIGHT_MPS
from indoorgnss.io.observations import empty_observation_table
from indoorgnss.io.schema import OBSERVATIONS, check_table
from indoorgnss.receiver.navigation import Subframe, find_subframes
from indoorgnss.receiver.tracking import STATE_PLL

DEFAULT_OBSERVATION_RATE_HZ = 10.0
"""Rate of the observation epochs (and of the PVT) when none is given, Hz."""
INITIAL_FLIGHT_TIME_S = 0.068
"""Flight time assumed for the nearest satellite when the receiver clock is first set, s."""


def channel_bits(frame: pd.DataFrame) -> tuple[np.ndarray, int, int]:
    """The signed data bits of a channel's bit-synchronized 20-ms integrations (0 where a bit is
    missing), the bit-edge residue r (ms_index mod 20) and the key of the first bit."""
    synced = frame[frame["bit_sync"] & (frame["integration_ms"] == CA_CODE_PERIODS_PER_BIT)]
    if synced.empty:
        return np.zeros(0), 0, 0
    ms_index = synced["ms_index"].to_numpy().astype(np.int64)
    residue = int(ms_index[0] % CA_CODE_PERIODS_PER_BIT)
    synced = synced[(ms_index % CA_CODE_PERIODS_PER_BIT) == residue]
    keys = (synced["ms_index"].to_numpy().astype(np.int64) - residue) // CA_CODE_PERIODS_PER_BIT
    bits = np.zeros(int(keys.max() - keys.min() + 1))
    bits[keys - keys.min()] = np.sign(synced["prompt_i"].to_numpy())
    return bits, residue, int(keys.min())


def transmit_times(frame: pd.DataFrame) -> tuple[pd.DataFrame, Subframe | None]:
    """Receive time (sample clock, s) and transmit time (GPS time of week, s) of the code epoch that ends
    each integration, once the channel's frame is synchronized; empty before."""
    bits, residue, first_key = channel_bits(frame)
    subframes = find_subframes(bits, first_index=first_key)
    if not subframes:
        return pd.DataFrame(columns=["time_s", "transmit_tow_s"]), None
    sync = subframes[0]
    first_period = sync.first_bit * CA_CODE_PERIODS_PER_BIT + residue
    end_period = frame["ms_index"].to_numpy().astype(np.int64) + frame["integration_ms"].to_numpy().astype(np.int64)
    transmit = sync.transmit_tow_s + (end_period - first_period) * CA_CODE_PERIOD_S
    # Before the channel's first bit-synchronized integration the code-period count is still the same
    # (the channel counts periods from its start), so every record can be timed.
    return pd.DataFrame({"time_s": frame["time_s"].to_numpy(), "transmit_tow_s": transmit}), sync


def observation_epochs(timed: dict[int, pd.DataFrame], rate_hz: float) -> np.ndarray:
    """Observation epochs on the sample clock (s, multiples of 1/rate) covered by at least one channel's
    timed code epochs (`transmit_times` of the frame-synchronized channels)."""
    spans = [(t["time_s"].iloc[0], t["time_s"].iloc[-1]) for t in timed.values() if len(t) > 1]
    if not spans:
        return np.zeros(0)
    first = math.ceil(min(start for start, _ in spans) * rate_hz) / rate_hz
    return np.arange(first, max(end for _, end in spans) + 1e-9, 1.0 / rate_hz)


def observables(
    tracks: dict[int, pd.DataFrame], gps_week: int, rate_hz: float = DEFAULT_OBSERVATION_RATE_HZ
) -> pd.DataFrame:
    """The observation table (DESIGN.md columns) of tracked channels at a common receive time every
    1/rate_hz s: gps_week, tow_s (receiver clock), prn, pseudorange_m, doppler_hz, carrier_cycles (RINEX
    sign), cn0_dbhz, lock (PLL state, no loss since the previous epoch), and receiver_time_s (the epoch
    on the receiver's sample clock, seconds from the first sample)."""
    synchronized = {prn: transmit_times(frame) for prn, frame in tracks.items()}
    timed = {prn: (t, tracks[prn]) for prn, (t, sync) in synchronized.items() if sync is not None}
    epochs = observation_epochs({prn: t for prn, (t, _) in timed.items()}, rate_hz)
    if not timed or epochs.size == 0:
        return empty_observation_table()
    # The receiver clock: the first epoch's latest transmit time plus the nominal flight time.
    latest = max(
        np.interp(epochs[0], t["time_s"], t["transmit_tow_s"])
        for t, _ in timed.values()
        if t["time_s"].iloc[0] <= epochs[0] <= t["time_s"].iloc[-1]
    )
    clock_offset = latest + INITIAL_FLIGHT_TIME_S - epochs[0]
    rows = []
    for prn, (t, frame) in timed.items():
        times = t["time_s"].to_numpy()
        inside = (epochs >= times[0]) & (epochs <= times[-1])
        if not inside.any():
            continue
        at = epochs[inside]
        transmit = np.interp(at, times, t["transmit_tow_s"].to_numpy())
        next_middle = times + frame["integration_ms"].to_numpy() * 0.5e-3
        doppler = np.interp(at, next_middle, frame["doppler_hz"].to_numpy())
        carrier = -np.interp(at, times, frame["carrier_cycles"].to_numpy())
        cn0 = np.interp(at, times, frame["cn0_dbhz"].to_numpy())
        in_pll = frame["state"].to_numpy() == STATE_PLL
        # Locked at an epoch when every integration since the previous epoch was in the PLL state.
        index = np.searchsorted(times, at, side="right") - 1
        previous = np.searchsorted(times, at - 1.0 / rate_hz, side="right") - 1
        locked = np.array([in_pll[max(p, 0) : i + 1].all() for p, i in zip(previous, index)])
        rows.append(
            pd.DataFrame(
                {
                    "gps_week": gps_week,
                    "tow_s": np.round(clock_offset + at, 9),
                    "prn": prn,
                    "pseudorange_m": SPEED_OF_LIGHT_MPS * (clock_offset + at - transmit),
                    "doppler_hz": doppler,
                    "carrier_cycles": carrier,
                    "cn0_dbhz": cn0,
                    "lock": locked,
                    "receiver_time_s": at,
                }
            )
        )
    table = pd.concat(rows, ignore_index=True).sort_values(["tow_s", "prn"], kind="stable").reset_index(drop=True)
    return check_table(table, OBSERVATIONS)
