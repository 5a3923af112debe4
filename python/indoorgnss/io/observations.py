"""The observation table: one row per (epoch, PRN), the same columns everywhere (DESIGN.md).

Container: a ``pandas.DataFrame`` — long format, one row per measurement, with the columns of
``OBSERVATION_COLUMNS`` (and optionally ``elevation_deg``, ``azimuth_deg`` and others). A DataFrame is
chosen because it is the standard table of the scientific Python stack, reads and writes CSV and Parquet,
and groups by epoch directly; ``observation_table`` builds one from a dict of numpy columns (the form the
Rust receiver and the readers produce) and checks it.

Columns: ``gps_week`` (int), ``tow_s`` (receiver time of reception, s of week), ``prn`` (GPS PRN, int),
``pseudorange_m``, ``doppler_hz`` (positive when the range shrinks), ``carrier_cycles``, ``cn0_dbhz``,
``lock`` (bool: carrier phase tracked continuously since the previous epoch, no loss-of-lock). Missing
values are NaN.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pandas as pd

from indoorgnss.errors import InputFileError

OBSERVATION_COLUMNS = ("gps_week", "tow_s", "prn", "pseudorange_m", "doppler_hz", "carrier_cycles", "cn0_dbhz", "lock")

_DTYPES = {
    "gps_week": "int64",
    "tow_s": "float64",
    "prn": "int64",
    "pseudorange_m": "float64",
    "doppler_hz": "float64",
    "carrier_cycles": "float64",
    "cn0_dbhz": "float64",
    "lock": "bool",
}


def observation_table(columns: dict | pd.DataFrame, source: str = "observations") -> pd.DataFrame:
    """A checked observation table from a dict of equal-length columns (or a DataFrame): the standard
    columns first with their dtypes, rows sorted by time then PRN. ``source`` names the data in errors."""
    frame = pd.DataFrame(columns).copy() if not isinstance(columns, pd.DataFrame) else columns.copy()
    missing = [name for name in OBSERVATION_COLUMNS if name not in frame.columns]
    if missing:
        raise InputFileError(f"{source}: the observation table lacks the column(s) {', '.join(missing)}")
    frame = frame.astype(_DTYPES)
    extra = [name for name in frame.columns if name not in OBSERVATION_COLUMNS]
    frame = frame[list(OBSERVATION_COLUMNS) + extra]
    return frame.sort_values(["gps_week", "tow_s", "prn"], kind="stable").reset_index(drop=True)


def empty_observation_table() -> pd.DataFrame:
    """An observation table with no rows."""
    return observation_table({name: np.array([], dtype=_DTYPES[name]) for name in OBSERVATION_COLUMNS})


def epochs(table: pd.DataFrame) -> Iterator[tuple[int, float, pd.DataFrame]]:
    """(gps_week, tow_s, rows of that epoch) in time order."""
    for (week, tow), rows in table.groupby(["gps_week", "tow_s"], sort=True):
        yield int(week), float(tow), rows
