"""The observation table container: standard columns first with their dtypes, rows in time then PRN
order, missing columns refused by name, extra columns kept, epochs iterated in time order."""

from __future__ import annotations

import numpy as np
import pytest

from indoorgnss.errors import IndoorGnssError
from indoorgnss.io.observations import OBSERVATION_COLUMNS, empty_observation_table, epochs, observation_table


def columns(**extra):
    """Three rows of two epochs, out of order, with integer-valued floats where ints belong."""
    base = {
        "elevation_deg": [40.0, 10.0, 70.0],
        "gps_week": [2051.0, 2051.0, 2051.0],
        "tow_s": [51000.2, 51000.1, 51000.1],
        "prn": [5.0, 12.0, 3.0],
        "pseudorange_m": [2.1e7, 2.2e7, 2.3e7],
        "doppler_hz": [100.0, -200.0, np.nan],
        "carrier_cycles": [np.nan, 1.0, 2.0],
        "cn0_dbhz": [40.0, 35.0, 45.0],
        "lock": [1, 0, 1],
    }
    base.update(extra)
    return base


def test_standard_columns_first_with_their_dtypes_and_rows_in_time_then_prn_order():
    table = observation_table(columns())
    assert tuple(table.columns[: len(OBSERVATION_COLUMNS)]) == OBSERVATION_COLUMNS
    assert list(table.columns[len(OBSERVATION_COLUMNS) :]) == ["elevation_deg"]
    assert table.gps_week.dtype == np.int64 and table.prn.dtype == np.int64 and table.lock.dtype == bool
    assert list(zip(table.tow_s, table.prn)) == [(51000.1, 3), (51000.1, 12), (51000.2, 5)]
    assert list(table.elevation_deg) == [70.0, 10.0, 40.0]  # extra columns travel with their rows
    assert np.isnan(table.doppler_hz[0]) and np.isnan(table.carrier_cycles[2])


def test_a_missing_column_is_named():
    data = columns()
    del data["doppler_hz"], data["lock"]
    with pytest.raises(IndoorGnssError, match="doppler_hz") as error:
        observation_table(data, source="rover.csv")
    assert "lock" in str(error.value) and "rover.csv" in str(error.value)


def test_the_empty_table_has_the_standard_columns():
    table = empty_observation_table()
    assert table.empty and tuple(table.columns) == OBSERVATION_COLUMNS
    assert table.prn.dtype == np.int64


def test_epochs_come_in_time_order_with_their_rows():
    found = [(week, tow, sorted(rows.prn)) for week, tow, rows in epochs(observation_table(columns()))]
    assert found == [(2051, 51000.1, [3, 12]), (2051, 51000.2, [5])]
