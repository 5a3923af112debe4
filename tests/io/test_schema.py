"""The table schemas: the checker accepts good tables and names the table and columns of bad ones; the
schemas hold the column lists the producers use; docs/tables.md is the rendered schema module."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from indoorgnss.errors import InputFileError
from indoorgnss.io import schema
from indoorgnss.io.schema import OBSERVATIONS, TABLES, TableSchemaError, check_table

DOCS_PAGE = Path(__file__).resolve().parents[2] / "docs" / "tables.md"


def good_observations(rows: int = 3) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "gps_week": np.full(rows, 2190),
            "tow_s": np.arange(rows) * 0.1,
            "prn": np.arange(1, rows + 1),
            "pseudorange_m": np.full(rows, 2.2e7),
            "doppler_hz": np.zeros(rows),
            "carrier_cycles": np.zeros(rows),
            "cn0_dbhz": np.full(rows, 45.0),
            "lock": np.ones(rows, bool),
        }
    )


def test_accepts_a_good_table_and_returns_it():
    frame = good_observations()
    assert check_table(frame, OBSERVATIONS) is frame


def test_accepts_optional_and_extra_columns():
    frame = good_observations().assign(elevation_deg=30.0, my_extra="x")
    assert check_table(frame, OBSERVATIONS) is frame


def test_integers_are_accepted_as_floats():
    frame = good_observations().assign(cn0_dbhz=45)
    check_table(frame, OBSERVATIONS)


def test_rejects_missing_required_columns_naming_table_and_columns():
    frame = good_observations().drop(columns=["prn", "lock"])
    with pytest.raises(TableSchemaError, match=r"the observation table lacks the column\(s\) prn, lock"):
        check_table(frame, OBSERVATIONS)


def test_the_error_names_the_source_and_is_an_input_file_error():
    with pytest.raises(InputFileError, match=r"^obs\.csv: the observation table lacks"):
        check_table(pd.DataFrame({"gps_week": [1]}), OBSERVATIONS, source="obs.csv")


def test_rejects_mistyped_columns_naming_them():
    frame = good_observations().assign(prn=["G01", "G02", "G03"], lock=1.0)
    with pytest.raises(
        TableSchemaError, match=r"observation table has mistyped column\(s\) prn \(object, expected int\)"
    ):
        check_table(frame, OBSERVATIONS)
    with pytest.raises(TableSchemaError, match=r"lock \(float64, expected bool\)"):
        check_table(frame, OBSERVATIONS)


def test_rejects_a_mistyped_optional_column():
    frame = good_observations().assign(elevation_deg="high")
    with pytest.raises(TableSchemaError, match=r"elevation_deg \(object, expected float\)"):
        check_table(frame, OBSERVATIONS)


def test_bool_is_not_a_number():
    frame = good_observations().assign(cn0_dbhz=True)
    with pytest.raises(TableSchemaError, match="cn0_dbhz"):
        check_table(frame, OBSERVATIONS)


def test_types_can_be_left_unchecked():
    frame = good_observations().assign(prn="G01")
    check_table(frame, OBSERVATIONS, types=False)


def test_a_table_without_rows_passes_any_type():
    check_table(pd.DataFrame(columns=list(OBSERVATIONS.required_names)), OBSERVATIONS)


def test_order_puts_the_required_columns_first_and_keeps_the_rest():
    frame = good_observations()
    shuffled = frame[list(reversed(frame.columns))].assign(extra=1.0)
    ordered = check_table(shuffled, OBSERVATIONS, order=True)
    assert list(ordered.columns) == [*OBSERVATIONS.required_names, "extra"]


@pytest.mark.parametrize("table", TABLES, ids=lambda t: t.name)
def test_every_schema_is_well_formed(table):
    names = table.names
    assert len(set(names)) == len(names), "a column is declared twice"
    assert set(table.key) <= set(table.required_names), "a key column is not required"
    assert all(c.kind in ("int", "float", "bool", "str") for c in table.columns)
    assert all(c.description for c in table.columns)
    assert table.produced_by and table.read_by


def test_table_names_are_unique():
    assert len({t.name for t in TABLES}) == len(TABLES)


def test_every_table_of_the_module_is_listed():
    declared = {id(v) for v in vars(schema).values() if isinstance(v, schema.TableSchema)}
    assert declared == {id(t) for t in TABLES}


def test_proposed_tables_follow_the_design():
    assert schema.IMU_INCREMENTS.names[2:] == ("dvx_mps", "dvy_mps", "dvz_mps", "dthx_rad", "dthy_rad", "dthz_rad")
    assert schema.IMU_RATES.names[2:] == ("ax_mps2", "ay_mps2", "az_mps2", "wx_radps", "wy_radps", "wz_radps")
    assert schema.IMU_TRUTH.names[: len(schema.IMU_INCREMENTS.names)] == schema.IMU_INCREMENTS.names
    filter_names = schema.FILTER_TRAJECTORY.names
    assert filter_names[:8] == schema.TRAJECTORY.required_names
    for name in ("roll_deg", "clock_bias_m", "clock_drift_mps", "east_sd_m", "yaw_sd_deg", "status"):
        assert name in filter_names
    assert schema.INNOVATIONS.key == ("gps_week", "tow_s", "prn", "kind")
    assert schema.DOPPLER_ERRORS.key == OBSERVATIONS.key
    assert all(t.proposal for t in (schema.IMU_INCREMENTS, schema.FILTER_TRAJECTORY, schema.DOPPLER_ERRORS))


def test_producers_column_lists_come_from_the_schemas():
    from indoorgnss.io.observations import OBSERVATION_COLUMNS
    from indoorgnss.receiver.block_processing import BLOCK_COLUMNS
    from indoorgnss.receiver.reference_rover import ROVER_COLUMNS

    assert OBSERVATION_COLUMNS == OBSERVATIONS.required_names
    assert tuple(ROVER_COLUMNS) == schema.ROVER_OBSERVATIONS.names
    assert tuple(BLOCK_COLUMNS) == schema.BLOCK_ESTIMATES.names
    assert schema.ROVER_OBSERVATIONS.names[:8] == OBSERVATIONS.required_names


def test_docs_page_is_the_rendered_schema():
    assert DOCS_PAGE.read_text() == schema.render_markdown(), (
        "docs/tables.md differs from io/schema.py: regenerate it with io.schema.render_markdown() (see its head)"
    )
