"""Trajectory files: read a ground-truth CSV, write the trajectory table as CSV (atomically).

Truth files have five columns — GPS week, seconds of week, latitude (deg), longitude (deg), ellipsoidal
height (m) — separated by commas or whitespace, with or without a header line (as UrbanNav's
``groundTruth_TST.csv``; ``io.schema.REFERENCE_TRUTH``). Trajectory tables use DESIGN.md's columns
(``io.schema.TRAJECTORY``: ``gps_week``, ``tow_s``, ``lat_deg``, ``lon_deg``, ``height_m``, ``ve_mps``,
``vn_mps``, ``vu_mps``) plus any extra columns.
"""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd

from indoorgnss.errors import InputFileError
from indoorgnss.io.atomic import write_text_atomically
from indoorgnss.io.schema import REFERENCE_TRUTH, TRAJECTORY, check_table


def read_truth(path: str | Path) -> pd.DataFrame:
    """The ground truth of a CSV of GPS week, seconds of week, latitude deg, longitude deg and ellipsoidal
    height m (comma or whitespace separated; a non-numeric first line is taken as a header)."""
    path = Path(path)
    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError as error:
        raise InputFileError(f"{path}: cannot read the truth file ({error.strerror})") from None
    rows = []
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        fields = [f for f in re.split(r"[,\s;]+", text) if f]
        try:
            values = [float(f) for f in fields[:5]]
        except ValueError:
            if not rows and number == 1:
                continue  # a header line
            raise InputFileError(
                f"{path}: line {number}: expected numbers 'week, tow_s, lat_deg, lon_deg, height_m'"
            ) from None
        if len(values) < 5:
            raise InputFileError(
                f"{path}: line {number}: expected 5 columns (week, tow_s, lat_deg, lon_deg, height_m), found {len(values)}"
            )
        if not (-90 <= values[2] <= 90 and -360 <= values[3] <= 360):
            raise InputFileError(f"{path}: line {number}: latitude/longitude out of range (expected degrees)")
        rows.append(values)
    if not rows:
        raise InputFileError(f"{path}: no truth rows")
    table = pd.DataFrame(rows, columns=list(REFERENCE_TRUTH.names))
    table["gps_week"] = table["gps_week"].astype("int64")
    return check_table(
        table.sort_values(["gps_week", "tow_s"]).reset_index(drop=True), REFERENCE_TRUTH, source=str(path)
    )


def format_trajectory_csv(table: pd.DataFrame) -> str:
    """CSV text of a trajectory table: DESIGN.md's columns first, then the others; NaN as empty."""
    return check_table(table, TRAJECTORY, order=True).to_csv(index=False, na_rep="", float_format="%.12g")


def write_trajectory_csv(table: pd.DataFrame, path: str | Path) -> None:
    """Write a trajectory table as CSV via a temporary file and a rename (never half-written)."""
    write_text_atomically(path, format_trajectory_csv(table))


def read_trajectory_csv(path: str | Path) -> pd.DataFrame:
    """A trajectory table written by ``write_trajectory_csv``."""
    try:
        table = pd.read_csv(path)
    except (OSError, pd.errors.ParserError) as error:
        raise InputFileError(f"{path}: cannot read the trajectory CSV ({error})") from None
    return check_table(table, TRAJECTORY, source=str(path))
