"""`indoorgnss acquire`: search an IF recording for GPS L1 C/A satellites."""

from __future__ import annotations

import json

import click

from indoorgnss.cli.options import if_input_options, open_if_input, parse_prn_list, record_default
from indoorgnss.cli.tables import acquisition_table, print_table
from indoorgnss.receiver.acquisition import AcquisitionSettings


@click.command()
@click.argument("path", type=click.Path(dir_okay=False))
@if_input_options
@click.option(
    "--start",
    "start_s",
    type=float,
    default=0.0,
    show_default=True,
    help="Time into the recording at which the search starts, s.",
)
@click.option(
    "--coherent-ms",
    type=click.IntRange(1, 10),
    default=record_default(AcquisitionSettings, "coherent_ms"),
    show_default=True,
    help="Coherent integration time, ms (1 to 10).",
)
@click.option(
    "--noncoherent",
    type=click.IntRange(1, 1000),
    default=record_default(AcquisitionSettings, "noncoherent"),
    show_default=True,
    help="Number of coherent sums added in power.",
)
@click.option(
    "--doppler-range",
    "doppler_halfwidth_hz",
    type=float,
    default=record_default(AcquisitionSettings, "doppler_halfwidth_hz"),
    show_default=True,
    help="Search Doppler from minus to plus this value, Hz.",
)
@click.option(
    "--doppler-step",
    "doppler_step_hz",
    type=float,
    default=None,
    help="Doppler bin spacing, Hz [default: 1/(2 x coherent time), 500 Hz at 1 ms].",
)
@click.option(
    "--pfa",
    "false_alarm_probability",
    type=float,
    default=record_default(AcquisitionSettings, "false_alarm_probability"),
    show_default=True,
    help="False-alarm probability of the search of one PRN (sets the threshold).",
)
@click.option("--prn", "prn_list", default=None, help="PRNs to search, e.g. 1,3,7-9 [default: 1-32].")
@click.option("--json", "as_json", is_flag=True, help="Print a JSON list with one object per PRN instead of a table.")
@click.option(
    "--plot",
    "plot_path",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write a PNG of the metric per PRN and the strongest satellite's correlation surface.",
)
def acquire(
    path,
    metadata,
    stream_id,
    fs_hz,
    if_hz,
    sample_format,
    conjugate,
    start_s,
    coherent_ms,
    noncoherent,
    doppler_halfwidth_hz,
    doppler_step_hz,
    false_alarm_probability,
    prn_list,
    as_json,
    plot_path,
):
    """Search the IF recording PATH for GPS L1 C/A signals (cold start: every PRN, code delay and Doppler bin).

    Describe PATH either with --metadata (an ION GNSS SDR metadata file) or with --fs, --if and --format.
    The output gives per PRN: detected, Doppler (Hz), code delay (chips after the first sample at which a
    code epoch begins), C/N0 (dB-Hz), the peak-to-noise-floor metric and its threshold.
    """
    from indoorgnss.receiver.acquisition import acquire_source

    prns = parse_prn_list(prn_list)
    settings = AcquisitionSettings(
        coherent_ms=coherent_ms,
        noncoherent=noncoherent,
        doppler_halfwidth_hz=doppler_halfwidth_hz,
        doppler_step_hz=doppler_step_hz,
        false_alarm_probability=false_alarm_probability,
    )
    source = open_if_input(path, metadata, stream_id, fs_hz, if_hz, sample_format, conjugate)
    results = acquire_source(source, prns, settings, start_s=start_s)
    if as_json:
        click.echo(json.dumps([r.to_record() for r in results], indent=1))
    else:
        title = (
            f"{path}: fs {source.fs_hz / 1e6:g} MHz, IF {source.if_hz / 1e6:g} MHz, "
            f"{coherent_ms} ms x {noncoherent}, Pfa {false_alarm_probability:g}"
        )
        print_table(acquisition_table(results, title))
    if plot_path:
        from indoorgnss.receiver.acquisition_plot import plot_acquisition

        best = max(results, key=lambda r: r.metric / r.threshold)
        strongest = acquire_source(source, [best.prn], settings, start_s=start_s, keep_surface=True)[0]
        plot_acquisition(results, strongest, plot_path, title=str(path))
        if not as_json:
            click.echo(f"plot written to {plot_path}")
