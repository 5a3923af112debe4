"""RINEX observation files: read 2.11 and 3.0x, write 3.05; GPS L1 C/A only.

Reading keeps, for each GPS satellite, the L1 C/A code pseudorange, carrier phase, Doppler and C/N0
(RINEX 3 ``C1C L1C D1C S1C``; RINEX 2 ``C1 L1 D1 S1``) and skips every other signal and system. The
loss-of-lock indicator (bit 0 of the phase's LLI) gives ``lock = False``. Epochs with event flags 2-5
are skipped with their special records. The epoch time is the receiver's time tag in GPS time
(``tow_s``). The result is the observation table of ``indoorgnss.io.observations``.

Writing produces a GPS-only RINEX 3.05 file with ``C1C L1C D1C S1C``; values are rounded to the format's
F14.3 (1 mm, 0.001 cycle, 0.001 Hz, 0.001 dB-Hz).
"""

from __future__ import annotations

import datetime as _dt
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from indoorgnss.errors import InputFileError
from indoorgnss.gnss.constants import SECONDS_PER_DAY
from indoorgnss.gnss.time import datetime_from_gps, gps_from_datetime
from indoorgnss.io.atomic import write_text_atomically
from indoorgnss.io.observations import OBSERVATION_COLUMNS, observation_table
from indoorgnss.io.rinex_common import read_version_line

_V3_CODES = {"pseudorange_m": "C1C", "carrier_cycles": "L1C", "doppler_hz": "D1C", "cn0_dbhz": "S1C"}
_V2_CODES = {"pseudorange_m": "C1", "carrier_cycles": "L1", "doppler_hz": "D1", "cn0_dbhz": "S1"}


@dataclass
class RinexObsHeader:
    """What the header says that matters here: version, the approximate marker position (ECEF m, or
    None), the GPS observation types in file order, and the time system."""

    version: float
    approx_position_m: np.ndarray | None
    gps_types: list[str]
    time_system: str = "GPS"
    skipped_systems: dict[str, int] = field(default_factory=dict)


def _week_tow(year: int, month: int, day: int, hour: int, minute: int, second: float) -> tuple[int, float]:
    """GPS week and seconds of week of a calendar epoch in GPS time, without losing sub-microseconds."""
    if year < 100:
        year += 2000 if year < 80 else 1900
    week, day_start = gps_from_datetime(_dt.datetime(year, month, day))
    return week, day_start + hour * 3600 + minute * 60 + second


def _parse_header(lines: list[str], path: Path) -> tuple[RinexObsHeader, int]:
    """The header and the index of the first line after END OF HEADER."""
    version, file_type, _ = read_version_line(lines, path)
    if file_type != "O":
        raise InputFileError(f"{path}: line 1: expected an observation file (type O), found {lines[0][20:21]!r}")
    if not (2.0 <= version < 4.0):
        raise InputFileError(f"{path}: line 1: RINEX version {version} is not supported (expected 2.11 or 3.0x)")
    header = RinexObsHeader(version=version, approx_position_m=None, gps_types=[])
    system = lines[0][40:41].upper() or "G"
    pending: tuple[str, int] | None = None  # (system, count) of a multi-line SYS / # / OBS TYPES
    for index, line in enumerate(lines[1:], start=1):
        label = line[60:].strip()
        if label == "END OF HEADER":
            if not header.gps_types:
                raise InputFileError(f"{path}: the header lists no GPS observation types")
            return header, index + 1
        if label == "APPROX POSITION XYZ":
            try:
                header.approx_position_m = np.array([float(line[14 * k : 14 * (k + 1)]) for k in range(3)])
            except ValueError:
                header.approx_position_m = None
        elif label == "# / TYPES OF OBSERV" and version < 3 and system in "GM ":
            header.gps_types += line[6:60].split()
        elif label == "SYS / # / OBS TYPES":
            if line[0] != " ":
                pending = (line[0], int(line[3:6]))
                types = line[7:60].split()
            else:
                types = line[7:60].split()
            if pending and pending[0] == "G":
                header.gps_types += types
        elif label == "TIME OF FIRST OBS":
            header.time_system = line[48:51].strip() or "GPS"
    raise InputFileError(f"{path}: no 'END OF HEADER' line")


def _value(field_text: str) -> float:
    """An F14.3 observation (NaN when blank)."""
    text = field_text[:14].strip()
    return float(text) if text else math.nan


def _lli(field_text: str) -> int:
    """The loss-of-lock indicator digit of an observation field (0 when blank)."""
    text = field_text[14:15].strip()
    return int(text) if text.isdigit() else 0


class _Rows:
    """Accumulates observation rows column by column."""

    def __init__(self):
        self.data = {name: [] for name in OBSERVATION_COLUMNS}

    def add(self, week: int, tow: float, prn: int, values: dict[str, float], lock: bool) -> None:
        """Append one satellite's observables."""
        self.data["gps_week"].append(week)
        self.data["tow_s"].append(tow)
        self.data["prn"].append(prn)
        for name in ("pseudorange_m", "doppler_hz", "carrier_cycles", "cn0_dbhz"):
            self.data[name].append(values.get(name, math.nan))
        self.data["lock"].append(lock)


def _satellite_values(fields: list[str], types: list[str], codes: dict[str, str]) -> tuple[dict[str, float], bool]:
    """The four observables of one satellite from its 16-character fields, and the lock flag."""
    values = {}
    lock = False
    for name, code in codes.items():
        if code in types:
            text = fields[types.index(code)]
            values[name] = _value(text)
            if name == "carrier_cycles":
                lock = not math.isnan(values[name]) and not (_lli(text) & 1)
    return values, lock


def _split_fields(text: str, count: int) -> list[str]:
    """``count`` 16-character observation fields of a line (padded)."""
    text = text.ljust(16 * count)
    return [text[16 * k : 16 * (k + 1)] for k in range(count)]


def _flag_and_count(flag_text: str, count_text: str, path: Path, index: int) -> tuple[int, int]:
    """The epoch flag and the satellite (or special-record) count of an epoch line."""
    try:
        return int(flag_text.strip() or 0), int(count_text)
    except ValueError:
        raise InputFileError(f"{path}: line {index + 1}: expected an epoch record with a flag and a count") from None


def _read_v3(lines: list[str], start: int, header: RinexObsHeader, path: Path, rows: _Rows) -> None:
    """Epochs of a RINEX 3 body into ``rows``."""
    index = start
    types = header.gps_types
    while index < len(lines):
        line = lines[index]
        if not line.strip():
            index += 1
            continue
        if line[0] != ">":
            raise InputFileError(f"{path}: line {index + 1}: expected an epoch record starting with '>'")
        flag, count = _flag_and_count(line[31:32], line[32:35], path, index)
        if flag > 1:  # events (2-5) and cycle-slip records (6) are skipped with their lines
            index += 1 + count
            continue
        try:
            year, month, day, hour, minute = (int(line[a:b]) for a, b in ((2, 6), (6, 9), (9, 12), (12, 15), (15, 18)))
            second = float(line[18:29])
        except ValueError:
            raise InputFileError(f"{path}: line {index + 1}: expected '> yyyy mm dd hh mm ss.sssssss f nnn'") from None
        week, tow = _week_tow(year, month, day, hour, minute, second)
        for line_no in range(index + 1, index + 1 + count):
            if line_no >= len(lines):
                raise InputFileError(f"{path}: line {line_no + 1}: the file ends inside an epoch")
            text = lines[line_no]
            system = text[0]
            if system != "G":
                header.skipped_systems[system] = header.skipped_systems.get(system, 0) + 1
                continue
            try:
                prn = int(text[1:3])
            except ValueError:
                raise InputFileError(f"{path}: line {line_no + 1}: expected a satellite 'Gnn'") from None
            values, lock = _satellite_values(_split_fields(text[3:], len(types)), types, _V3_CODES)
            rows.add(week, tow, prn, values, lock)
        index += 1 + count


def _read_v2(lines: list[str], start: int, header: RinexObsHeader, path: Path, rows: _Rows) -> None:
    """Epochs of a RINEX 2 body into ``rows``."""
    index = start
    types = header.gps_types
    lines_per_sat = (len(types) + 4) // 5
    while index < len(lines):
        line = lines[index]
        if not line.strip():
            index += 1
            continue
        flag, count = _flag_and_count(line[28:29], line[29:32], path, index)
        if flag > 1:  # events and their special records
            index += 1 + count
            continue
        try:
            year, month, day, hour, minute = (int(line[k : k + 3]) for k in (0, 3, 6, 9, 12))
            second = float(line[15:26])
        except ValueError:
            raise InputFileError(
                f"{path}: line {index + 1}: expected an epoch record ' yy mm dd hh mm ss.sssssss  f nn'"
            ) from None
        satellites = []
        sat_line = index
        while len(satellites) < count:
            text = lines[sat_line] if sat_line < len(lines) else ""
            for k in range(12):
                sat = text[32 + 3 * k : 35 + 3 * k]
                if len(satellites) < count and sat.strip():
                    satellites.append(sat)
            sat_line += 1
            if sat_line - index > 1 + count // 12:
                break
        week, tow = _week_tow(year, month, day, hour, minute, second)
        index = sat_line
        for sat in satellites:
            block = "".join(lines[index + k].ljust(80)[:80] for k in range(lines_per_sat) if index + k < len(lines))
            index += lines_per_sat
            system = sat[0] if sat[0] != " " else "G"
            if system != "G":
                header.skipped_systems[system] = header.skipped_systems.get(system, 0) + 1
                continue
            fields = [
                block[80 * (k // 5) + 16 * (k % 5) : 80 * (k // 5) + 16 * (k % 5) + 16] for k in range(len(types))
            ]
            values, lock = _satellite_values(fields, types, _V2_CODES)
            rows.add(week, tow, int(sat[1:3]), values, lock)


def read_rinex_obs_with_header(path: str | Path) -> tuple[pd.DataFrame, RinexObsHeader]:
    """The GPS L1 C/A observation table of a RINEX 2.11 or 3.0x observation file, and its header."""
    path = Path(path)
    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError as error:
        raise InputFileError(f"{path}: cannot read the observation file ({error.strerror})") from None
    header, start = _parse_header(lines, path)
    if header.time_system not in ("GPS", "GAL", ""):
        raise InputFileError(f"{path}: time system {header.time_system!r} is not supported (expected GPS)")
    codes = _V3_CODES if header.version >= 3 else _V2_CODES
    if codes["pseudorange_m"] not in header.gps_types:
        raise InputFileError(f"{path}: the header lists no GPS L1 C/A pseudorange ({codes['pseudorange_m']})")
    rows = _Rows()
    (_read_v3 if header.version >= 3 else _read_v2)(lines, start, header, path, rows)
    return observation_table(rows.data, str(path)), header


def read_rinex_obs(path: str | Path) -> pd.DataFrame:
    """The GPS L1 C/A observation table of a RINEX 2.11 or 3.0x observation file."""
    return read_rinex_obs_with_header(path)[0]


def _field(value: float, lli: int | None = None) -> str:
    """An F14.3 observation field with its LLI and blank SSI (16 characters; blank when NaN)."""
    if value is None or not np.isfinite(value):
        return " " * 16
    return f"{value:14.3f}{'' if not lli else lli:1}".ljust(15)[:15] + " "


def _epoch_line(week: int, tow: float, count: int) -> str:
    """A RINEX 3 epoch record for a GPS time."""
    day_index = int(tow // SECONDS_PER_DAY)
    seconds_of_day = tow - SECONDS_PER_DAY * day_index
    hour = int(seconds_of_day // 3600)
    minute = int((seconds_of_day - 3600 * hour) // 60)
    second = seconds_of_day - 3600 * hour - 60 * minute
    date = datetime_from_gps(week, SECONDS_PER_DAY * day_index)
    return f"> {date.year:4d} {date.month:02d} {date.day:02d} {hour:02d} {minute:02d}{second:11.7f}  0{count:3d}"


def _header_line(text: str, label: str) -> str:
    """A header line: 60 columns of content and the label."""
    return f"{text:<60.60}{label}"


def format_rinex3(table: pd.DataFrame, approx_position_m=None, marker: str = "indoorgnss") -> str:
    """The text of a GPS-only RINEX 3.05 observation file holding the observation table."""
    table = observation_table(table)
    if table.empty:
        raise InputFileError("cannot write a RINEX file of an empty observation table")
    first = table.iloc[0]
    first_epoch = _epoch_line(int(first.gps_week), float(first.tow_s), 0)[2:29]
    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%d %H%M%S UTC")
    position = np.zeros(3) if approx_position_m is None else np.asarray(approx_position_m, dtype=float)
    lines = [
        _header_line("     3.05           OBSERVATION DATA    G", "RINEX VERSION / TYPE"),
        _header_line(f"{'indoorgnss':<20}{'':<20}{now:<20}", "PGM / RUN BY / DATE"),
        _header_line(marker, "MARKER NAME"),
        _header_line("", "MARKER TYPE"),
        _header_line("", "OBSERVER / AGENCY"),
        _header_line("", "REC # / TYPE / VERS"),
        _header_line("", "ANT # / TYPE"),
        _header_line("".join(f"{v:14.4f}" for v in position), "APPROX POSITION XYZ"),
        _header_line("        0.0000        0.0000        0.0000", "ANTENNA: DELTA H/E/N"),
        _header_line("G    4 C1C L1C D1C S1C", "SYS / # / OBS TYPES"),
        _header_line(
            f"  {first_epoch[0:4]}    {first_epoch[5:7]}    {first_epoch[8:10]}    {first_epoch[11:13]}    "
            f"{first_epoch[14:16]}  {float(first_epoch[16:27]):11.7f}     GPS",
            "TIME OF FIRST OBS",
        ),
        _header_line("G L1C  0.00000", "SYS / PHASE SHIFT"),
        _header_line("", "END OF HEADER"),
    ]
    for (week, tow), rows in table.groupby(["gps_week", "tow_s"], sort=True):
        lines.append(_epoch_line(int(week), float(tow), len(rows)))
        for row in rows.itertuples(index=False):
            lli = 0 if row.lock or not np.isfinite(row.carrier_cycles) else 1
            lines.append(
                f"G{row.prn:02d}"
                + _field(row.pseudorange_m)
                + _field(row.carrier_cycles, lli)
                + _field(row.doppler_hz)
                + _field(row.cn0_dbhz).rstrip()
            )
    return "\n".join(line.rstrip() for line in lines) + "\n"


def write_rinex_obs(table: pd.DataFrame, path: str | Path, approx_position_m=None) -> None:
    """Write the observation table as a GPS-only RINEX 3.05 observation file (atomic)."""
    write_text_atomically(path, format_rinex3(table, approx_position_m))
