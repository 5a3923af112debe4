"""Read u-blox UBX binary files: RXM-RAWX into the observation table, RXM-SFRBX GPS LNAV subframes
into broadcast ephemeris (``indoorgnss.gnss.lnav``). Parsing of the frames is done by pyubx2.

RAWX: GPS (gnssId 0) L1 C/A (sigId 0) measurements only; ``pseudorange_m`` is NaN when prValid is 0,
``carrier_cycles`` NaN when cpValid is 0; ``lock`` is cpValid and a positive lock time; ``doppler_hz``
is doMes (positive for approaching satellites, as DESIGN.md). The epoch is rcvTow and week (receiver
time, GPS). SFRBX: each GPS L1 C/A word's 24 data bits are bits 29..6 of the 32-bit word (u-blox
interface description, RXM-SFRBX), already corrected for polarity.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from indoorgnss.errors import InputFileError
from indoorgnss.gnss.ephemeris import NavigationData
from indoorgnss.gnss.lnav import LnavAssembler
from indoorgnss.io.observations import OBSERVATION_COLUMNS, observation_table

UBX_SYNC = b"\xb5\x62"


def is_ubx_file(path: str | Path) -> bool:
    """True when the file's first bytes hold a UBX frame sync (0xB5 0x62) — a cheap format sniff."""
    with open(path, "rb") as stream:
        head = stream.read(4096)
    return UBX_SYNC in head and b"RINEX" not in head


def _as_int(value) -> int:
    """A pyubx2 field that may be rendered as a name ('GPS') instead of its number."""
    if isinstance(value, str):
        return {"GPS": 0, "L1_C/A": 0, "L1 C/A": 0}.get(value, -1)
    return int(value)


def _rawx_rows(message, data: dict[str, list]) -> None:
    """Append the GPS L1 C/A measurements of one RXM-RAWX message to the column lists."""
    for k in range(1, int(message.numMeas) + 1):
        suffix = f"_{k:02d}"
        if _as_int(getattr(message, "gnssId" + suffix)) != 0 or _as_int(getattr(message, "sigId" + suffix, 0)) != 0:
            continue
        pr_valid = bool(getattr(message, "prValid" + suffix))
        cp_valid = bool(getattr(message, "cpValid" + suffix))
        data["gps_week"].append(int(message.week))
        data["tow_s"].append(float(message.rcvTow))
        data["prn"].append(int(getattr(message, "svId" + suffix)))
        data["pseudorange_m"].append(float(getattr(message, "prMes" + suffix)) if pr_valid else math.nan)
        data["doppler_hz"].append(float(getattr(message, "doMes" + suffix)))
        data["carrier_cycles"].append(float(getattr(message, "cpMes" + suffix)) if cp_valid else math.nan)
        data["cn0_dbhz"].append(float(getattr(message, "cno" + suffix)))
        data["lock"].append(cp_valid and int(getattr(message, "locktime" + suffix)) > 0)


def read_ubx(path: str | Path) -> tuple[pd.DataFrame, NavigationData]:
    """The observation table of a UBX file's RXM-RAWX messages and the ephemerides (and ionosphere, if
    subframe 4 page 18 was received) decoded from its RXM-SFRBX GPS subframes."""
    from pyubx2 import UBXReader  # imported here: only UBX users need it
    from pyubx2.exceptions import UBXMessageError, UBXParseError, UBXStreamError, UBXTypeError

    path = Path(path)
    data = {name: [] for name in OBSERVATION_COLUMNS}
    assembler = LnavAssembler()
    navigation = NavigationData()
    week = None
    sfrbx_waiting = []  # subframes seen before the first RAWX gave the week
    try:
        stream = open(path, "rb")
    except OSError as error:
        raise InputFileError(f"{path}: cannot read the UBX file ({error.strerror})") from None
    with stream:
        reader = UBXReader(stream, protfilter=2, quitonerror=0)
        try:
            for _raw, message in reader:
                if message is None:
                    continue
                identity = message.identity
                if identity == "RXM-RAWX":
                    week = int(message.week)
                    _rawx_rows(message, data)
                elif identity == "RXM-SFRBX" and _as_int(message.gnssId) == 0 and int(message.numWords) == 10:
                    words = [(int(getattr(message, f"dwrd_{k:02d}")) >> 6) & 0xFFFFFF for k in range(1, 11)]
                    sfrbx_waiting.append((int(message.svId), words))
                if week is not None:
                    for prn, words in sfrbx_waiting:
                        eph = assembler.add(prn, words, week)
                        if eph is not None:
                            navigation.ephemerides.append(eph)
                    sfrbx_waiting.clear()
        except (UBXMessageError, UBXParseError, UBXStreamError, UBXTypeError) as error:
            raise InputFileError(f"{path}: not a readable UBX stream ({error})") from None
    if not data["gps_week"]:
        raise InputFileError(f"{path}: no GPS L1 C/A measurements in RXM-RAWX messages")
    navigation.ionosphere = assembler.ionosphere
    return observation_table(data, str(path)), navigation
