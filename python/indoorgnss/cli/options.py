"""Option parsing shared by the commands: PRN lists, the IF-input options, and option defaults read from
the configuration records (never retyped)."""

from __future__ import annotations

import enum

import click

from indoorgnss.errors import ConfigurationError


def record_default(record_type: type, field: str):
    """The default of a configuration record's field (dotted, e.g. "weighting.sigma_doppler_hz", for a
    nested record's field), an Enum as its value: the `default=` of an option that sets that field, so
    that `--help` shows the record's default (with show_default=True) instead of a retyped copy."""
    value = record_type()
    for name in field.split("."):
        value = getattr(value, name)
    return value.value if isinstance(value, enum.Enum) else value


def enum_choices(enum_type: type[enum.Enum]) -> click.Choice:
    """A click.Choice of an Enum's values (e.g. the weighting models)."""
    return click.Choice([member.value for member in enum_type])


def parse_prn_list(text: str | None) -> list[int]:
    """PRNs from a list such as "1,3,7-9" (default: 1 to 32)."""
    if not text:
        return list(range(1, 33))
    prns: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        try:
            if "-" in part:
                low, high = (int(x) for x in part.split("-", 1))
                prns.extend(range(low, high + 1))
            else:
                prns.append(int(part))
        except ValueError:
            raise ConfigurationError(f"--prn: '{part}' is not a PRN or a range like 5-9") from None
    bad = [p for p in prns if not 1 <= p <= 37]
    if bad:
        raise ConfigurationError(f"--prn: {bad} outside 1 to 37 (the PRNs with a C/A code)")
    return sorted(set(prns))


def if_input_options(function):
    """Decorate a command with the options that say how to read an IF recording."""
    from indoorgnss.io.ifdata import SAMPLE_FORMATS

    options = [
        click.option(
            "--metadata",
            type=click.Path(dir_okay=False),
            help="ION GNSS SDR metadata file (.sdrx/.smfx) that describes PATH; gives rate, IF and format.",
        ),
        click.option(
            "--stream", "stream_id", help="Stream id in the metadata file (needed when the file holds several streams)."
        ),
        click.option("--fs", "fs_hz", type=float, help="Sampling rate, Hz (without --metadata)."),
        click.option(
            "--if",
            "if_hz",
            type=float,
            help="Intermediate frequency, Hz: the carrier of a zero-Doppler signal in the samples (without --metadata).",
        ),
        click.option(
            "--format",
            "sample_format",
            type=click.Choice(list(SAMPLE_FORMATS)),
            help="Sample format (without --metadata): int8 real, int8-iq, int16-iq little-endian, float32-iq, 2bit (4 a byte, MSB first, levels ±1/±3), 1bit (8 a byte, MSB first).",
        ),
        click.option(
            "--conjugate", is_flag=True, help="Conjugate complex samples (I − jQ), as PocketSDR recordings need."
        ),
    ]
    for option in reversed(options):
        function = option(function)
    return function


def open_if_input(path, metadata, stream_id, fs_hz, if_hz, sample_format, conjugate):
    """The IfSource of the recording PATH as the options of `if_input_options` describe it."""
    from indoorgnss.io.ifdata import open_if

    return open_if(
        path,
        fs_hz=fs_hz,
        if_hz=if_hz,
        sample_format=sample_format,
        conjugate=conjugate,
        metadata=metadata,
        stream=stream_id,
    )
