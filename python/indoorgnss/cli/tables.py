"""Readable terminal tables of results."""

from __future__ import annotations

import math
from collections.abc import Sequence

from rich.console import Console
from rich.table import Table

from indoorgnss.receiver.acquisition import AcquisitionResult


def _fmt(value: float, digits: int) -> str:
    return "—" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def acquisition_table(results: Sequence[AcquisitionResult], title: str, truth: dict | None = None) -> Table:
    """A table of acquisition results, one row per PRN; with `truth` (prn -> ToneSatellite) also errors."""
    table = Table(title=title, title_justify="left")
    for name in ("PRN", "detected", "Doppler Hz", "code chips", "C/N0 dB-Hz", "metric", "threshold"):
        table.add_column(name, justify="right")
    if truth is not None:
        for name in ("true Doppler", "true chips", "true C/N0"):
            table.add_column(name, justify="right")
    for r in results:
        row = [
            str(r.prn),
            "yes" if r.detected else "no",
            _fmt(r.doppler_hz, 0) if r.detected else "",
            _fmt(r.code_phase_chips, 2) if r.detected else "",
            _fmt(r.cn0_dbhz, 1) if r.detected else "",
            _fmt(r.metric, 2),
            _fmt(r.threshold, 2),
        ]
        if truth is not None:
            sat = truth.get(r.prn)
            row += (
                ["", "", ""]
                if sat is None
                else [f"{sat.doppler_hz:.0f}", f"{sat.code_phase_chips:.2f}", f"{sat.cn0_dbhz:.1f}"]
            )
        table.add_row(*row, style=None if r.detected else "dim")
    return table


def print_table(table: Table) -> None:
    """Print a table to standard output."""
    Console(width=140).print(table)
