"""Epoch-by-epoch single-point solutions over an observation table, into the trajectory table.

For each epoch: keep GPS rows with a pseudorange and a serving ephemeris (``EphemerisStore.select``) and
C/N0 at or above the pre-filter; compute each satellite's state at its transmit time
(``orbits.transmit_state``); solve position and clock (``wls.solve_position``), starting from the
previous epoch's solution; optionally solve velocity and clock drift from Doppler at that position
(``wls.solve_velocity``). Failed epochs stay in the table with their status and NaN coordinates.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pandas as pd

from indoorgnss.gnss.ephemeris import EphemerisStore, NavigationData
from indoorgnss.gnss.frames import ecef_to_geodetic
from indoorgnss.gnss.orbits import transmit_state
from indoorgnss.io.observations import epochs
from indoorgnss.io.schema import SOLUTIONS, check_table
from indoorgnss.positioning.wls import (
    Fit,
    PseudorangeInput,
    SolverConfig,
    Status,
    satellite_geometry,
    solve_position,
    solve_velocity,
)


def epoch_input(
    rows: pd.DataFrame, week: int, tow: float, store: EphemerisStore, config: SolverConfig
) -> tuple[PseudorangeInput, np.ndarray]:
    """The usable pseudoranges of one epoch's rows (finite, ephemeris, C/N0 pre-filter) and their
    Doppler (Hz, NaN where absent)."""
    prns, ranges, cn0, states, doppler = [], [], [], [], []
    for row in rows.itertuples(index=False):
        if not np.isfinite(row.pseudorange_m) or row.pseudorange_m <= 0:
            continue
        if config.cn0_mask_dbhz is not None and not (row.cn0_dbhz >= config.cn0_mask_dbhz):
            continue
        eph = store.select(int(row.prn), week, tow)
        if eph is None:
            continue
        state, _t = transmit_state(eph, week, tow, float(row.pseudorange_m))
        prns.append(int(row.prn))
        ranges.append(float(row.pseudorange_m))
        cn0.append(float(row.cn0_dbhz) if np.isfinite(row.cn0_dbhz) else np.nan)
        states.append(state)
        doppler.append(float(row.doppler_hz))
    return PseudorangeInput(prns, np.array(ranges), np.array(cn0), states, tow), np.array(doppler)


def _velocity_fit(data: PseudorangeInput, doppler: np.ndarray, position: np.ndarray, config: SolverConfig) -> Fit:
    """Velocity and drift from the epoch's Doppler at the solved position, on the satellites above the
    elevation mask that have a Doppler."""
    geometry = satellite_geometry(position, data.states)
    keep = np.isfinite(doppler) & (geometry.elevation >= np.radians(config.elevation_mask_deg))
    if keep.sum() < 4:
        return Fit(Status.TOO_FEW_SATELLITES)
    index = np.flatnonzero(keep)
    return solve_velocity(
        geometry.subset(index),
        [data.states[i] for i in index],
        [data.prns[i] for i in index],
        doppler[index],
        data.cn0_dbhz[index],
        config,
    )


def _row(week: int, tow: float, fit: Fit, velocity: Fit | None) -> dict:
    """One trajectory-table row from a position fit and an optional velocity fit."""
    row = {
        "gps_week": week,
        "tow_s": tow,
        "lat_deg": np.nan,
        "lon_deg": np.nan,
        "height_m": np.nan,
        "ve_mps": np.nan,
        "vn_mps": np.nan,
        "vu_mps": np.nan,
        "clock_bias_m": np.nan,
        "clock_drift_mps": np.nan,
        "gdop": fit.dops.gdop,
        "pdop": fit.dops.pdop,
        "hdop": fit.dops.hdop,
        "vdop": fit.dops.vdop,
        "tdop": fit.dops.tdop,
        "num_sats": len(fit.used) if fit.status is Status.OK else 0,
        "num_excluded": len(fit.excluded),
        "num_flagged": len(fit.flagged),
        "status": fit.status.value,
    }
    if fit.status is Status.OK:
        lat, lon, height = ecef_to_geodetic(fit.x[:3])
        row.update(
            lat_deg=float(np.degrees(lat)),
            lon_deg=float(np.degrees(lon)),
            height_m=float(height),
            clock_bias_m=fit.x[3],
        )
    if velocity is not None:
        row["velocity_status"] = velocity.status.value
        row["num_sats_doppler"] = len(velocity.used) if velocity.status is Status.OK else 0
        if velocity.status is Status.OK:
            row.update(ve_mps=velocity.x[0], vn_mps=velocity.x[1], vu_mps=velocity.x[2], clock_drift_mps=velocity.x[3])
    return row


def iter_solutions(
    observations: pd.DataFrame,
    navigation: NavigationData,
    config: SolverConfig = SolverConfig(),
    velocity: bool = False,
) -> Iterator[dict]:
    """Trajectory-table rows, one per epoch of the observation table, as they are solved."""
    store = EphemerisStore(navigation)
    previous = None
    for week, tow, epoch_rows in epochs(observations):
        data, doppler = epoch_input(epoch_rows, week, tow, store, config)
        fit = solve_position(data, navigation.ionosphere, config, previous)
        previous = fit.x.copy() if fit.status is Status.OK else None
        velocity_fit = None
        if velocity:
            velocity_fit = (
                _velocity_fit(data, doppler, fit.x[:3], config) if fit.status is Status.OK else Fit(fit.status)
            )
        yield _row(week, tow, fit, velocity_fit)


def solve_table(
    observations: pd.DataFrame,
    navigation: NavigationData,
    config: SolverConfig = SolverConfig(),
    velocity: bool = False,
) -> pd.DataFrame:
    """The trajectory table (DESIGN.md columns plus clock, DOP, satellite-count and status columns:
    `io.schema.SOLUTIONS`) of single-point solutions at every epoch of an observation table (no columns
    without epochs)."""
    rows = list(iter_solutions(observations, navigation, config, velocity))
    table = pd.DataFrame(rows)
    return check_table(table, SOLUTIONS) if rows else table
