"""Read GPS broadcast ephemeris from RINEX 2.10, 2.11 and 3.0x navigation files.

RINEX 2 GPS files ('N') hold GPS only. RINEX 3 files may be mixed ('M'): GPS records are read, the
records of the other systems are counted by system letter (``NavigationData.skipped``) and skipped.
The header's Klobuchar coefficients (2.x ION ALPHA / ION BETA, 3.x IONOSPHERIC CORR GPSA / GPSB) and
LEAP SECONDS are kept. Values are converted to SI (semicircles are already radians in RINEX).
"""

from __future__ import annotations

import datetime as _dt
from pathlib import Path

from indoorgnss.errors import InputFileError
from indoorgnss.gnss.constants import HALF_WEEK_S
from indoorgnss.gnss.ephemeris import GpsEphemeris, KlobucharCoefficients, NavigationData
from indoorgnss.gnss.time import gps_from_datetime
from indoorgnss.io.rinex_common import read_version_line

# Broadcast-orbit lines after a record's first line, by RINEX 3 system letter (RINEX 3.04 Tables A8-A16).
_RECORD_LINES = {"G": 7, "E": 7, "C": 7, "J": 7, "I": 7, "R": 3, "S": 3}


def _number(text: str, path: Path, line_no: int) -> float:
    """A RINEX floating-point field (Fortran D or E exponent; blank is 0)."""
    text = text.strip().replace("D", "E").replace("d", "e")
    if not text:
        return 0.0
    try:
        return float(text)
    except ValueError:
        raise InputFileError(f"{path}: line {line_no}: expected a number, found {text!r}") from None


def _fields(line: str, start: int, path: Path, line_no: int) -> list[float]:
    """The four 19-character numbers of a broadcast-orbit line, starting at column ``start``."""
    return [_number(line[start + 19 * k : start + 19 * (k + 1)], path, line_no) for k in range(4)]


def _read_header(lines: list[str], path: Path) -> tuple[float, str, int, NavigationData]:
    """Version, file type / system, index of the first data line, and the header's contents."""
    version, file_type, system = read_version_line(lines, path)
    if file_type != "N":
        raise InputFileError(f"{path}: line 1: expected a navigation file (type N), found type {file_type!r}")
    if version >= 3 and system not in "GM ":
        raise InputFileError(f"{path}: line 1: expected GPS or mixed navigation data, found system {system!r}")
    nav = NavigationData()
    alpha = beta = None
    for index, line in enumerate(lines[1:], start=1):
        label = line[60:].strip()
        if label == "END OF HEADER":
            if alpha and beta:
                nav.ionosphere = KlobucharCoefficients(tuple(alpha), tuple(beta))
            return version, system, index + 1, nav
        if label == "ION ALPHA":
            alpha = [_number(line[2 + 12 * k : 14 + 12 * k], path, index + 1) for k in range(4)]
        elif label == "ION BETA":
            beta = [_number(line[2 + 12 * k : 14 + 12 * k], path, index + 1) for k in range(4)]
        elif label == "IONOSPHERIC CORR" and line[:4] in ("GPSA", "GPSB"):
            values = [_number(line[5 + 12 * k : 17 + 12 * k], path, index + 1) for k in range(4)]
            alpha, beta = (values, beta) if line[:4] == "GPSA" else (alpha, values)
        elif label == "LEAP SECONDS":
            try:
                nav.leap_seconds = int(line[:6])
            except ValueError:
                raise InputFileError(f"{path}: line {index + 1}: expected an integer LEAP SECONDS") from None
    raise InputFileError(f"{path}: no 'END OF HEADER' line")


def _epoch(fields: list[str], path: Path, line_no: int) -> _dt.datetime:
    """The toc calendar epoch from year, month, day, hour, minute, second fields."""
    try:
        year, month, day, hour, minute = (int(f) for f in fields[:5])
        second = float(fields[5])
    except (ValueError, IndexError):
        raise InputFileError(f"{path}: line {line_no}: expected the epoch 'yyyy mm dd hh mm ss'") from None
    if year < 100:
        year += 2000 if year < 80 else 1900
    return _dt.datetime(year, month, day, hour, minute) + _dt.timedelta(seconds=second)


def _ephemeris(prn: int, toc: _dt.datetime, clock: list[float], orbit: list[list[float]]) -> GpsEphemeris:
    """A GpsEphemeris from the toc epoch, the clock fields of line 1 and broadcast-orbit lines 2-8."""
    (
        (iode, crs, delta_n, m0),
        (cuc, e, cus, sqrt_a),
        (toe, cic, omega0, cis),
        (i0, crc, omega, omega_dot),
        (idot, _codes, week, _l2p),
        (accuracy, health, tgd, iodc),
        (transmit, fit, _s1, _s2),
    ) = orbit
    toc_week, toc_s = gps_from_datetime(toc)
    week = int(week)
    # The RINEX week goes with toe; keep toe within half a week of toc to be safe at week ends.
    if toe - toc_s > HALF_WEEK_S and week == toc_week:
        week -= 1
    elif toc_s - toe > HALF_WEEK_S and week == toc_week:
        week += 1
    return GpsEphemeris(
        prn=prn,
        week=week,
        toe_s=toe,
        toc_week=toc_week,
        toc_s=toc_s,
        af0_s=clock[0],
        af1_sps=clock[1],
        af2_sps2=clock[2],
        iode=int(iode),
        iodc=int(iodc),
        crs_m=crs,
        crc_m=crc,
        cus_rad=cus,
        cuc_rad=cuc,
        cis_rad=cis,
        cic_rad=cic,
        delta_n_radps=delta_n,
        m0_rad=m0,
        e=e,
        sqrt_a_sqrtm=sqrt_a,
        omega0_rad=omega0,
        i0_rad=i0,
        omega_rad=omega,
        omega_dot_radps=omega_dot,
        idot_radps=idot,
        tgd_s=tgd,
        health=int(health),
        ura_m=accuracy,
        fit_interval_h=fit if fit > 0 else 4.0,
        transmit_tow_s=transmit,
    )


def orbit_line_present(lines: list[str], index: int) -> bool:
    """True when line ``index`` exists and is a continuation (broadcast-orbit) line."""
    return index < len(lines) and not lines[index][:3].strip() and bool(lines[index].strip())


def read_rinex_nav(path: str | Path) -> NavigationData:
    """All GPS ephemerides and the header's ionosphere and leap seconds of a RINEX 2.10/2.11/3.0x
    navigation file; other systems' records are counted in ``skipped`` and ignored."""
    path = Path(path)
    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError as error:
        raise InputFileError(f"{path}: cannot read the navigation file ({error.strerror})") from None
    version, _system, index, nav = _read_header(lines, path)
    start = 3 if version < 3 else 4
    while index < len(lines):
        line = lines[index]
        if not line.strip():
            index += 1
            continue
        if version < 3:
            letter, prn_text = "G", line[:2]
            epoch_fields = line[2:22].split()
        else:
            letter, prn_text = line[0], line[1:3]
            epoch_fields = line[3:23].split()
        if letter not in _RECORD_LINES:
            raise InputFileError(f"{path}: line {index + 1}: expected a satellite record 'Gnn ...', found {line[:3]!r}")
        n_lines = _RECORD_LINES[letter]
        if letter != "G":
            nav.skipped[letter] = nav.skipped.get(letter, 0) + 1
            index += 1 + n_lines
            continue
        try:
            prn = int(prn_text)
        except ValueError:
            raise InputFileError(
                f"{path}: line {index + 1}: expected a PRN in the first columns, found {prn_text!r}"
            ) from None
        toc = _epoch(epoch_fields, path, index + 1)
        clock = [_number(line[start + 19 + 19 * k : start + 38 + 19 * k], path, index + 1) for k in range(3)]
        orbit = []
        for k in range(1, 8):
            line_no = index + k
            text = lines[line_no] if line_no < len(lines) else ""
            if text[:3].strip():  # the next record starts: this record is short
                if k < 7:
                    raise InputFileError(
                        f"{path}: line {line_no + 1}: record of G{prn:02d} ends early (expected 8 lines)"
                    )
                text = ""
            orbit.append(_fields(text.ljust(start + 76), start, path, line_no + 1))
        nav.ephemerides.append(_ephemeris(prn, toc, clock, orbit))
        index += 1 + n_lines if orbit_line_present(lines, index + 7) else n_lines  # line 8 may be missing
    return nav


def _nav_field(value: float) -> str:
    """A RINEX 3 navigation field: 19 characters, 12 decimals, exponent letter E."""
    return f"{value:19.12E}"


def format_rinex3_nav(
    ephemerides: list[GpsEphemeris], ionosphere: KlobucharCoefficients | None = None, program: str = "indoorgnss"
) -> str:
    """The text of a RINEX 3.05 GPS navigation file with these ephemerides (and the Klobuchar
    coefficients in IONOSPHERIC CORR GPSA/GPSB), in time order."""
    from indoorgnss.gnss.time import datetime_from_gps

    def header(text: str, label: str) -> str:
        return f"{text:<60}{label}"

    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%d %H%M%S UTC")
    lines = [
        header("     3.05           N: GNSS NAV DATA    G: GPS", "RINEX VERSION / TYPE"),
        header(f"{program:<20}{'':<20}{now}", "PGM / RUN BY / DATE"),
    ]
    if ionosphere is not None:
        lines.append(header("GPSA " + "".join(f"{v:12.4E}" for v in ionosphere.alpha), "IONOSPHERIC CORR"))
        lines.append(header("GPSB " + "".join(f"{v:12.4E}" for v in ionosphere.beta), "IONOSPHERIC CORR"))
    lines.append(header("", "END OF HEADER"))
    for e in sorted(ephemerides, key=lambda e: (e.toc_week, e.toc_s, e.prn)):
        toc = datetime_from_gps(e.toc_week, e.toc_s)
        transmit = e.transmit_tow_s if e.transmit_tow_s is not None else e.toe_s
        rows = [
            (e.iode, e.crs_m, e.delta_n_radps, e.m0_rad),
            (e.cuc_rad, e.e, e.cus_rad, e.sqrt_a_sqrtm),
            (e.toe_s, e.cic_rad, e.omega0_rad, e.cis_rad),
            (e.i0_rad, e.crc_m, e.omega_rad, e.omega_dot_radps),
            (e.idot_radps, 1.0, e.week, 0.0),
            (e.ura_m, e.health, e.tgd_s, e.iodc),
            (transmit, e.fit_interval_h),
        ]
        lines.append(
            f"G{e.prn:02d} {toc:%Y %m %d %H %M %S}" + "".join(_nav_field(v) for v in (e.af0_s, e.af1_sps, e.af2_sps2))
        )
        lines += ["    " + "".join(_nav_field(v) for v in row) for row in rows]
    return "\n".join(lines) + "\n"


def write_rinex_nav(
    ephemerides: list[GpsEphemeris], path: str | Path, ionosphere: KlobucharCoefficients | None = None
) -> None:
    """Write a RINEX 3.05 GPS navigation file (atomic)."""
    from indoorgnss.io.atomic import write_text_atomically

    write_text_atomically(path, format_rinex3_nav(ephemerides, ionosphere))
