"""`indoorgnss track`: the standard receiver from IF samples to observations and positions."""

from __future__ import annotations

from pathlib import Path

import click

from indoorgnss.cli.options import enum_choices, if_input_options, open_if_input, record_default
from indoorgnss.positioning.weighting import WeightingConfig, WeightingModel
from indoorgnss.runs.receiver import DEFAULT_OBSERVATION_RATE_HZ


@click.command()
@click.argument("path", type=click.Path(dir_okay=False))
@if_input_options
@click.option(
    "--nav",
    "nav_path",
    type=click.Path(exists=True, dir_okay=False),
    default=None,
    help="RINEX navigation file [default: the ephemerides decoded from the signals, which needs about 30 s].",
)
@click.option(
    "--duration", "duration_s", type=float, default=None, help="Seconds of the recording to process [default: all]."
)
@click.option(
    "--rate",
    "rate_hz",
    type=float,
    default=DEFAULT_OBSERVATION_RATE_HZ,
    show_default=True,
    help="Observation and PVT rate, Hz.",
)
@click.option(
    "--weighting",
    type=enum_choices(WeightingModel),
    default=record_default(WeightingConfig, "model"),
    show_default=True,
    help="Weighting model of the position solution (thesis Eq 5-2, 5-4, 5-6).",
)
@click.option(
    "--out", "out_dir", type=click.Path(file_okay=False), required=True, help="Output folder (created if missing)."
)
@click.option("--no-plots", is_flag=True, help="Skip the per-channel tracking plots.")
def track(
    path,
    metadata,
    stream_id,
    fs_hz,
    if_hz,
    sample_format,
    conjugate,
    nav_path,
    duration_s,
    rate_hz,
    weighting,
    out_dir,
    no_plots,
):
    """Acquire, track, decode and solve: the standard GPS L1 C/A receiver on the IF recording PATH.

    Writes to --out: observations.csv and observations.rnx (RINEX 3.05: pseudorange, carrier phase,
    Doppler, C/N0 at --rate), pvt.csv (position, velocity, clock, DOPs per epoch), pvt.kml, pvt.geojson,
    pvt.nmea (GGA), acquisition.csv, and tracking_PRNnn.png per channel (C/N0, Doppler, state, prompt I/Q).
    """
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from indoorgnss.io.rinex_nav import read_rinex_nav
    from indoorgnss.positioning.wls import SolverConfig
    from indoorgnss.runs.receiver import run_receiver

    source = open_if_input(path, metadata, stream_id, fs_hz, if_hz, sample_format, conjugate)
    navigation = read_rinex_nav(nav_path) if nav_path else None
    solver = SolverConfig(weighting=WeightingConfig(model=WeightingModel(weighting)), cn0_mask_dbhz=None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    total = source.duration_s if duration_s is None else min(duration_s, source.duration_s)
    with Progress(
        TextColumn("[bold]tracking[/]"),
        BarColumn(),
        TextColumn("{task.completed:.1f}/{task.total:.1f} s"),
        TimeRemainingColumn(),
        transient=True,
    ) as progress:
        task = progress.add_task("track", total=total)
        run = run_receiver(
            source,
            navigation=navigation,
            duration_s=duration_s,
            solver=solver,
            observation_rate_hz=rate_hz,
            progress=lambda done, _: progress.update(task, completed=done),
        )
    run.write(out, Path(path).name, plots=not no_plots)
    solved = int((run.pvt["status"] == "ok").sum()) if not run.pvt.empty else 0
    click.echo(
        f"{len(run.tracks)} channels tracked, ephemeris for PRN {', '.join(map(str, run.decoded_prns)) or 'none'}; "
        f"{len(run.observations)} observations, {solved} of {len(run.pvt)} epochs solved; wrote {out}"
    )
