"""Reading TOML files (configurations, scenarios) with errors that name the file."""

from __future__ import annotations

from pathlib import Path

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

from indoorgnss.errors import InputFileError


def read_toml(path: str | Path, kind: str = "configuration file") -> dict:
    """The tables of the TOML file at `path`; InputFileError naming the file (as a `kind`) if it cannot be
    read, is not UTF-8 or is not valid TOML."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except OSError as error:
        raise InputFileError(f"{path}: cannot read the {kind} ({error.strerror})") from None
    except UnicodeDecodeError:
        raise InputFileError(f"{path}: the {kind} is not UTF-8 text") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputFileError(f"{path}: not valid TOML: {error}") from None
