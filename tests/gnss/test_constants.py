"""The signal and time constants have one definition (gnss/constants.py): no other module of the package
writes their values as bare numbers, and the derived values are what IS-GPS-200 gives."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import indoorgnss
from indoorgnss.gnss import constants

PACKAGE = Path(indoorgnss.__file__).parent

FORBIDDEN_VALUES = {
    1.023e6: "CA_CHIP_RATE_CPS",
    1023: "CA_CODE_LENGTH_CHIPS",
    511.5: "CA_CODE_LENGTH_CHIPS / 2",
    20460: "CA_CHIPS_PER_BIT",
    1540: "L1_CYCLES_PER_CA_CHIP",
    2.046e6: "CA_MAIN_LOBE_HZ",
    1575.42e6: "GPS_L1_HZ",
    299_792_458: "SPEED_OF_LIGHT_MPS",
    constants.GPS_L1_WAVELENGTH_M: "GPS_L1_WAVELENGTH_M",
    constants.CA_CHIP_M: "CA_CHIP_M",
    604_800: "SECONDS_PER_WEEK",
    302_400: "HALF_WEEK_S",
    86_400: "SECONDS_PER_DAY",
}
"""Values that only gnss/constants.py may write as numbers, with the name to use instead."""


def numeric_literals(path: Path):
    """(line, value) of every number written in the code of a Python file (not in strings or comments)."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Constant) and type(node.value) in (int, float):
            yield node.lineno, node.value


def test_no_bare_signal_or_time_constants_outside_the_constants_module():
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path == Path(constants.__file__):
            continue
        for line, value in numeric_literals(path):
            if value in FORBIDDEN_VALUES:
                name = FORBIDDEN_VALUES[value]
                found.append(f"{path.relative_to(PACKAGE)}:{line}: {value!r} (use gnss.constants.{name})")
    assert not found, "bare constants outside gnss/constants.py:\n" + "\n".join(found)


def test_derived_values():
    assert constants.CA_CODE_PERIOD_S == 1e-3
    assert constants.LNAV_BIT_PERIOD_S == 0.02
    assert constants.CA_CHIPS_PER_BIT == 20 * 1023
    assert constants.GPS_L1_HZ == constants.L1_CYCLES_PER_CA_CHIP * constants.CA_CHIP_RATE_CPS
    assert constants.CA_CHIPS_PER_L1_CYCLE == pytest.approx(1 / 1540, rel=1e-15)
    assert constants.GPS_L1_WAVELENGTH_M == pytest.approx(0.190293672798365, rel=1e-15)
    assert constants.CA_CHIP_M == pytest.approx(293.0522561094819, rel=1e-15)
    assert constants.LNAV_BITS_PER_SUBFRAME == 10 * constants.LNAV_BITS_PER_WORD
    assert constants.LNAV_SUBFRAME_S * constants.LNAV_BIT_RATE_BPS == constants.LNAV_BITS_PER_SUBFRAME
    assert 2 * constants.HALF_WEEK_S == constants.SECONDS_PER_WEEK == 7 * constants.SECONDS_PER_DAY
