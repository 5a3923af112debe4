"""The observation table: one row per (epoch, PRN), the same columns everywhere (DESIGN.md).

Container: a ``pandas.DataFrame`` — long format, one row per measurement, with the columns of
``OBSERVATION_COLUMNS`` (the required columns of ``io.schema.OBSERVATIONS``; optionally ``elevation_deg``,
``azimuth_deg`` and others). A DataFrame is chosen because it is the standard table of the scientific Python
stack, reads and writes CSV and Parquet, and groups by epoch directly; ``observation_table`` builds one
from a dict of numpy columns (the form the Rust receiver and the readers produce) and checks it.

Columns: ``gps_week`` (int), ``tow_s`` (receiver time of reception, s of week), ``prn`` (GPS PRN, int),
``pseudorange_m``, ``doppler_hz`` (positive when the range shrinks), ``carrier_cycles``, ``cn0_dbhz``,
``lock`` (bool: carrier phase tracked continuously since the previous epoch, no loss-of-lock). Missing
values are NaN.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pandas as pd

from indoorgnss.io.schema import OBSERVATIONS, check_table

OBSERVATION_COLUMNS = OBSERVATIONS.required_names
"""The columns every observation table has, in order (``io.schema.OBSERVATIONS``)."""


def observation_table(columns: dict | pd.DataFrame, source: str = "observations") -> pd.DataFrame:
    """A checked observation table from a dict of equal-length columns (or a DataFrame): the standard
    columns first with their dtypes, rows sorted by time then PRN. ``source`` names the data in errors."""
    frame = pd.DataFrame(columns).copy() if not isinstance(columns, pd.DataFrame) else columns.copy()
    check_table(frame, OBSERVATIONS, types=False, source=source)
    frame = check_table(frame.astype(OBSERVATIONS.dtypes()), OBSERVATIONS, order=True, types=False, source=source)
    return frame.sort_values(list(OBSERVATIONS.key), kind="stable").reset_index(drop=True)


def empty_observation_table() -> pd.DataFrame:
    """An observation table with no rows."""
    return observation_table({name: np.array([], dtype=dtype) for name, dtype in OBSERVATIONS.dtypes().items()})


def epochs(table: pd.DataFrame) -> Iterator[tuple[int, float, pd.DataFrame]]:
    """(gps_week, tow_s, rows of that epoch) in time order."""
    for (week, tow), rows in table.groupby(["gps_week", "tow_s"], sort=True):
        yield int(week), float(tow), rows
