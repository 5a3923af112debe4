"""``indoorgnss position`` and ``indoorgnss velocity``: single-point solutions of an observation file."""

from __future__ import annotations

import sys
from pathlib import Path

import click
import pandas as pd

from indoorgnss.cli.options import enum_choices, record_default
from indoorgnss.errors import ConfigurationError, InputFileError
from indoorgnss.gnss.ephemeris import NavigationData
from indoorgnss.io.rinex_nav import read_rinex_nav
from indoorgnss.io.rinex_obs import read_rinex_obs
from indoorgnss.io.trajectory import read_truth, write_trajectory_csv
from indoorgnss.io.ubx import is_ubx_file, read_ubx
from indoorgnss.positioning.epochs import iter_solutions
from indoorgnss.positioning.evaluate import evaluate, evaluate_velocity
from indoorgnss.positioning.weighting import WeightingConfig, WeightingModel
from indoorgnss.positioning.wls import SolverConfig


def load_observations(obs: Path, nav: Path | None):
    """The observation table of a RINEX or UBX file and the navigation data to use with it: the nav file
    when given, else the UBX file's own decoded ephemeris."""
    if is_ubx_file(obs):
        table, navigation = read_ubx(obs)
    else:
        table, navigation = read_rinex_obs(obs), NavigationData()
    if nav is not None:
        navigation = read_rinex_nav(nav)
    if not navigation.ephemerides:
        raise InputFileError(f"{obs}: no ephemeris: give a RINEX navigation file with --nav")
    return table, navigation


def _config(
    weighting: str,
    sigma_pr: float,
    sigma_doppler: float,
    cn0_zenith: float,
    cn0_mask: float,
    elevation_mask: float,
    exclude: bool,
) -> SolverConfig:
    """The solver configuration of the command-line options (ConfigurationError on bad values)."""
    if not 0.0 <= elevation_mask < 90.0:
        raise ConfigurationError(f"--elevation-mask {elevation_mask}: expected 0 to 90 degrees")
    return SolverConfig(
        weighting=WeightingConfig(weighting, sigma_pr, sigma_doppler, cn0_zenith),
        cn0_mask_dbhz=cn0_mask if cn0_mask > 0 else None,
        elevation_mask_deg=elevation_mask,
        exclude_outliers=exclude,
    )


def _common(function):
    """The options shared by ``position`` and ``velocity``."""
    options = [
        click.argument("obs", type=click.Path(exists=True, dir_okay=False, path_type=Path)),
        click.option(
            "--nav",
            type=click.Path(exists=True, dir_okay=False, path_type=Path),
            default=None,
            help="RINEX 2.10/2.11/3.0x GPS navigation file (default for UBX input: its own subframes).",
        ),
        click.option(
            "--weighting",
            type=enum_choices(WeightingModel),
            default=record_default(WeightingConfig, "model"),
            show_default=True,
            help="Weighting model (thesis Eq 5-2, 5-4, 5-6); dimensionless cofactor.",
        ),
        click.option(
            "--sigma-pseudorange",
            "sigma_pr",
            type=float,
            default=record_default(WeightingConfig, "sigma_pseudorange_m"),
            show_default=True,
            help="Pseudorange standard deviation at the zenith, m (thesis Table 5.3).",
        ),
        click.option(
            "--sigma-doppler",
            type=float,
            default=record_default(WeightingConfig, "sigma_doppler_hz"),
            show_default=True,
            help="Doppler standard deviation at the zenith, Hz (thesis Table 5.3).",
        ),
        click.option(
            "--cn0-zenith",
            type=float,
            default=record_default(WeightingConfig, "cn0_zenith_dbhz"),
            show_default=True,
            help="C/N0 at the zenith for the cn0 model, dB-Hz.",
        ),
        click.option(
            "--cn0-mask",
            type=float,
            default=record_default(SolverConfig, "cn0_mask_dbhz"),
            show_default=True,
            help="C/N0 pre-filter: drop observations below this, dB-Hz (0 disables).",
        ),
        click.option(
            "--elevation-mask",
            type=float,
            default=record_default(SolverConfig, "elevation_mask_deg"),
            show_default=True,
            help="Elevation mask, degrees.",
        ),
        click.option(
            "--exclude-outliers/--keep-outliers",
            default=record_default(SolverConfig, "exclude_outliers"),
            show_default=True,
            help=f"Exclude observations failing the residual test (|w| > {record_default(SolverConfig, 'outlier_threshold')}, "
            "dimensionless) or only flag them.",
        ),
        click.option(
            "--truth",
            type=click.Path(exists=True, dir_okay=False, path_type=Path),
            default=None,
            help="Truth CSV: GPS week, seconds of week (s), latitude (deg), longitude (deg), height (m).",
        ),
        click.option(
            "--out",
            type=click.Path(dir_okay=False, path_type=Path),
            default=None,
            help="Output trajectory CSV (SI units; default OBS-name.position.csv / .velocity.csv in the current folder).",
        ),
    ]
    for option in reversed(options):
        function = option(function)
    return function


def _run(
    velocity: bool,
    obs,
    nav,
    weighting,
    sigma_pr,
    sigma_doppler,
    cn0_zenith,
    cn0_mask,
    elevation_mask,
    exclude_outliers,
    truth,
    out,
):
    """Read, solve every epoch, write the trajectory CSV, and print the summary and, with a truth file, the
    position errors (m) or, for ``velocity``, the velocity errors (m/s) against it."""
    config = _config(weighting, sigma_pr, sigma_doppler, cn0_zenith, cn0_mask, elevation_mask, exclude_outliers)
    truth_table = read_truth(truth) if truth is not None else None
    table, navigation = load_observations(obs, nav)
    n_epochs = table.groupby(["gps_week", "tow_s"]).ngroups
    out = out if out is not None else Path(f"{obs.stem}.{'velocity' if velocity else 'position'}.csv")
    rows = []
    try:
        with click.progressbar(length=n_epochs, label="epochs", file=sys.stderr) as bar:
            for row in iter_solutions(table, navigation, config, velocity=velocity):
                rows.append(row)
                bar.update(1)
    except KeyboardInterrupt:
        if rows:
            write_trajectory_csv(pd.DataFrame(rows), out)
            click.echo(f"interrupted after {len(rows)} of {n_epochs} epochs; wrote them to {out}", err=True)
        raise
    trajectory = pd.DataFrame(rows)
    write_trajectory_csv(trajectory, out)
    solved = int((trajectory["status"] == "ok").sum())
    click.echo(f"{solved} of {len(trajectory)} epochs solved; wrote {out}")
    if truth_table is not None and velocity:
        result = evaluate_velocity(trajectory, truth_table)
        click.echo(
            f"availability {100 * result.availability:.1f} % of {result.truth_epochs} truth epochs; "
            f"RMS velocity error horizontal {result.rms_horizontal_mps:.3f} m/s, vertical {result.rms_vertical_mps:.3f} m/s, "
            f"3D {result.rms_3d_mps:.3f} m/s ({result.compared} epochs compared; truth velocity by central "
            f"differences of the truth positions)"
        )
    elif truth_table is not None:
        result = evaluate(trajectory, truth_table)
        click.echo(
            f"availability {100 * result.availability:.1f} % of {result.truth_epochs} truth epochs; "
            f"RMS error horizontal {result.rms_horizontal_m:.2f} m, vertical {result.rms_vertical_m:.2f} m, "
            f"3D {result.rms_3d_m:.2f} m ({result.compared} epochs compared)"
        )


@click.command("position")
@_common
def position(**kwargs):
    """Position and clock bias from pseudoranges by weighted least squares, epoch by epoch.

    OBS is a RINEX 2.11/3.0x observation file or a u-blox UBX file (RXM-RAWX, RXM-SFRBX). Writes the
    trajectory table (lat_deg, lon_deg, height_m, clock_bias_m, DOPs, num_sats, status) as CSV.
    """
    _run(False, **kwargs)


@click.command("velocity")
@_common
def velocity(**kwargs):
    """Velocity and clock drift from Doppler by weighted least squares (thesis Eq 4-22), at the
    pseudorange position of each epoch. Writes the trajectory table with ve/vn/vu_mps, clock_drift_mps.

    With --truth, prints the velocity errors (m/s) against the truth velocity, which is derived from the
    truth positions by central differences.
    """
    _run(True, **kwargs)
