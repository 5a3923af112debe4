"""What RINEX navigation and observation files share: the first header line."""

from __future__ import annotations

from pathlib import Path

from indoorgnss.errors import InputFileError


def read_version_line(lines: list[str], path: Path) -> tuple[float, str, str]:
    """The RINEX version, file type (column 21: "N", "O", ...) and satellite system (column 41, "G" when
    blank) of the first header line, or an InputFileError naming the file and what was expected."""
    if not lines or "RINEX VERSION / TYPE" not in lines[0]:
        raise InputFileError(f"{path}: line 1: expected 'RINEX VERSION / TYPE' (not a RINEX file)")
    try:
        version = float(lines[0][:9])
    except ValueError:
        raise InputFileError(f"{path}: line 1: expected the RINEX version in columns 1-9") from None
    return version, lines[0][20:21].upper(), lines[0][40:41].upper() or "G"
