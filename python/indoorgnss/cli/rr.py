"""`indoorgnss rr`: the reference-rover receiver on two IF streams on one clock."""

from __future__ import annotations

from pathlib import Path

import click

from indoorgnss.errors import ConfigurationError
from indoorgnss.io.sample_format import SAMPLE_FORMATS
from indoorgnss.receiver.block_processing import BlockConfig

_DEFAULT = BlockConfig()


def _open_streams(
    metadata, reference_stream, rover_stream, reference_path, rover_path, fs_hz, if_hz, sample_format, conjugate
):
    """The two IfSources from either one ION metadata file with two stream ids or two files in one format."""
    from indoorgnss.io.ifdata import open_if

    if metadata:
        if reference_path or rover_path:
            raise ConfigurationError(
                "give either --metadata with --reference-stream/--rover-stream, or --reference and --rover, not both"
            )
        if not (reference_stream and rover_stream):
            raise ConfigurationError("--metadata needs --reference-stream and --rover-stream")
        return (
            open_if(metadata, stream=reference_stream, conjugate=conjugate),
            open_if(metadata, stream=rover_stream, conjugate=conjugate),
        )
    if not (reference_path and rover_path):
        raise ConfigurationError(
            "give --metadata FILE --reference-stream ID --rover-stream ID, or --reference PATH --rover PATH with --fs, --if and --format"
        )
    return tuple(
        open_if(p, fs_hz=fs_hz, if_hz=if_hz, sample_format=sample_format, conjugate=conjugate)
        for p in (reference_path, rover_path)
    )


@click.command()
@click.option(
    "--metadata",
    type=click.Path(exists=True, dir_okay=False),
    help="ION GNSS SDR metadata file describing both streams.",
)
@click.option("--reference-stream", help="Stream id of the outdoor reference antenna in --metadata.")
@click.option("--rover-stream", help="Stream id of the rover antenna in --metadata.")
@click.option(
    "--reference", "reference_path", type=click.Path(dir_okay=False), help="Reference IF file (without --metadata)."
)
@click.option(
    "--rover",
    "rover_path",
    type=click.Path(dir_okay=False),
    help="Rover IF file (without --metadata; same format, rate and clock).",
)
@click.option("--fs", "fs_hz", type=float, help="Sampling rate of both files, Hz (without --metadata).")
@click.option("--if", "if_hz", type=float, help="Intermediate frequency of both files, Hz (without --metadata).")
@click.option(
    "--format",
    "sample_format",
    help=f"Sample format of both files (without --metadata): {', '.join(SAMPLE_FORMATS)}.",
)
@click.option("--conjugate", is_flag=True, help="Conjugate complex samples (I − jQ).")
@click.option(
    "--tc",
    "coherent_s",
    type=float,
    default=_DEFAULT.coherent_s,
    show_default=True,
    help="Coherent integration time T_c of a block, s (0.02 to 0.5; thesis Table 5.2: 0.1).",
)
@click.option(
    "--doppler-span",
    "doppler_span_hz",
    type=float,
    default=_DEFAULT.doppler_span_hz,
    show_default=True,
    help="Half-width of the Doppler grid around the reference, Hz.",
)
@click.option(
    "--doppler-step",
    "doppler_step_hz",
    type=float,
    default=_DEFAULT.doppler_step_hz,
    show_default=True,
    help="Doppler grid step, Hz.",
)
@click.option(
    "--code-span",
    "code_span_chips",
    type=float,
    default=_DEFAULT.code_span_chips,
    show_default=True,
    help="Half-width of the code-delay grid around the reference, chips (below 1).",
)
@click.option(
    "--code-step",
    "code_step_chips",
    type=float,
    default=_DEFAULT.code_step_chips,
    show_default=True,
    help="Code-delay grid step, chips.",
)
@click.option(
    "--rate",
    "rate_hz",
    type=float,
    default=_DEFAULT.rate_hz,
    show_default=True,
    help="Output rate, Hz: one block centred on each epoch (blocks overlap when rate × T_c > 1).",
)
@click.option(
    "--pfa",
    "false_alarm_probability",
    type=float,
    default=_DEFAULT.false_alarm_probability,
    show_default=True,
    help="Probability that a block of noise is declared a detected rover signal.",
)
@click.option(
    "--nav",
    "nav_path",
    type=click.Path(exists=True, dir_okay=False),
    default=None,
    help="RINEX navigation file for the reference's PVT [default: ephemerides decoded from the reference, about 30 s].",
)
@click.option(
    "--duration", "duration_s", type=float, default=None, help="Seconds of the recordings to process [default: all]."
)
@click.option(
    "--open-loop",
    is_flag=True,
    default=None,
    help="Follow the reference's acquisition open loop instead of tracking it (automatic for recordings under 1 s).",
)
@click.option(
    "--out", "out_dir", type=click.Path(file_okay=False), required=True, help="Output folder (created if missing)."
)
@click.option("--no-plots", is_flag=True, help="Skip the per-satellite plots.")
def rr(
    metadata,
    reference_stream,
    rover_stream,
    reference_path,
    rover_path,
    fs_hz,
    if_hz,
    sample_format,
    conjugate,
    coherent_s,
    doppler_span_hz,
    doppler_step_hz,
    code_span_chips,
    code_step_chips,
    rate_hz,
    false_alarm_probability,
    nav_path,
    duration_s,
    open_loop,
    out_dir,
    no_plots,
):
    """The reference-rover receiver: track the reference, block-process the rover (thesis Section 3.2.3).

    Every satellite the reference tracks is searched at the rover in blocks of T_c on a grid of Doppler
    and code-delay offsets around the reference; the grid's maximum gives the differential Doppler
    f_rr = f_rov − f_ref (Eq 4-1), the differential code delay, the rover's absolute Doppler
    f_rov = f_rr + f_ref (Eq 4-12) and pseudorange, and the rover's C/N0 with a detection flag.

    Writes to --out: rover_observations.csv (one row per block and satellite), rover_observations.rnx
    (RINEX 3.05 of the detected rover observations with a pseudorange), rr_PRNnn.png per satellite
    (Doppler and C/N0 of rover and reference, like thesis Figures 4-4 and 4-9), and the reference's
    standard-receiver outputs in reference/ (observations, PVT, tracking plots).
    """
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from indoorgnss.io.rinex_nav import read_rinex_nav
    from indoorgnss.runs.reference_rover import run_reference_rover

    config = BlockConfig(
        coherent_s=coherent_s,
        doppler_span_hz=doppler_span_hz,
        doppler_step_hz=doppler_step_hz,
        code_span_chips=code_span_chips,
        code_step_chips=code_step_chips,
        rate_hz=rate_hz,
        false_alarm_probability=false_alarm_probability,
    )
    reference, rover = _open_streams(
        metadata, reference_stream, rover_stream, reference_path, rover_path, fs_hz, if_hz, sample_format, conjugate
    )
    navigation = read_rinex_nav(nav_path) if nav_path else None
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with Progress(
        TextColumn("[bold]{task.description}[/]"),
        BarColumn(),
        TextColumn("{task.percentage:>3.0f} %"),
        TimeRemainingColumn(),
        transient=True,
    ) as progress:
        tasks = {}

        def report(stage, done, total):
            if stage not in tasks:
                tasks[stage] = progress.add_task(f"{stage:9s}", total=total)
            progress.update(tasks[stage], completed=done, total=total)

        run = run_reference_rover(
            reference,
            rover,
            config=config,
            navigation=navigation,
            duration_s=duration_s,
            open_loop=open_loop or None,
            progress=report,
        )
    run.write(out, Path(reference.path).name, plots=not no_plots)
    detected = run.blocks.groupby("prn").detected.mean() if not run.blocks.empty else {}
    summary = ", ".join(f"{prn} {100 * share:.0f} %" for prn, share in detected.items()) or "none"
    mode = "open loop from the reference's acquisition" if run.open_loop else "reference tracked"
    click.echo(
        f"{len(run.replicas)} satellites ({mode}); {len(run.blocks)} blocks; rover detected per PRN: {summary}; wrote {out}"
    )
