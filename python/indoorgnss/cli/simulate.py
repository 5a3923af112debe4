"""`indoorgnss simulate`: IF samples of a reference and a rover antenna on one clock, with truth."""

from __future__ import annotations

import click

from indoorgnss.errors import ConfigurationError


@click.command()
@click.argument("scenario_file", required=False, type=click.Path(dir_okay=False))
@click.option(
    "--preset", "preset_name", default=None, help="Run a named preset instead of a scenario file (see --list-presets)."
)
@click.option(
    "--out", "out_dir", type=click.Path(file_okay=False), default=None, help="Output folder (created if missing)."
)
@click.option("--duration", "duration_s", type=float, default=None, help="Override the scenario's duration, s.")
@click.option("--seed", type=int, default=None, help="Override the scenario's random seed (noise, fading, oscillator).")
@click.option("--list-presets", is_flag=True, help="List the named presets and exit.")
@click.option("--print-scenario", is_flag=True, help="Print the scenario as TOML (a template to edit) and exit.")
def simulate(scenario_file, preset_name, out_dir, duration_s, seed, list_presets, print_scenario):
    """Simulate GPS L1 C/A IF samples for an outdoor reference and a rover antenna on one oscillator,
    through the rover's indoor channel, and write the truth.

    Give SCENARIO_FILE (TOML; `--print-scenario --preset NAME` prints one to start from) or --preset. The
    folder gets reference.dat and rover.dat (int16 or int8 I/Q), simulation.sdrx (ION GNSS SDR metadata
    of both streams: `indoorgnss acquire OUT/simulation.sdrx --stream rover`), truth_observations.csv
    (per epoch, PRN and antenna), truth_trajectory.csv, scenario.toml (resolved) and summary.json.
    Interrupted with Ctrl-C, it keeps the whole seconds already made.
    """
    from indoorgnss.sim.presets import list_presets as presets
    from indoorgnss.sim.presets import preset
    from indoorgnss.sim.scenario import load_scenario, scenario_to_toml, with_overrides

    if list_presets:
        for name, description in presets():
            click.echo(f"{name:24s} {description}")
        return
    if (scenario_file is None) == (preset_name is None):
        raise ConfigurationError("give either a scenario file or --preset NAME (see --list-presets)")
    scenario = load_scenario(scenario_file) if scenario_file else preset(preset_name)
    scenario = with_overrides(scenario, duration_s=duration_s, seed=seed)
    if print_scenario:
        click.echo(scenario_to_toml(scenario), nl=False)
        return
    if out_dir is None:
        raise ConfigurationError("--out DIR is required to run a simulation")

    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from indoorgnss.sim.simulate import simulate as run

    with Progress(
        TextColumn("[bold]simulating[/] {task.description}"),
        BarColumn(),
        TextColumn("{task.completed:.0f}/{task.total:.0f} s"),
        TimeRemainingColumn(),
        transient=True,
    ) as progress:
        task = progress.add_task(scenario.name, total=scenario.duration_s)
        try:
            result = run(scenario, out_dir, progress=lambda done, total: progress.update(task, completed=done))
        except KeyboardInterrupt:
            progress.stop()
            click.echo(f"interrupted: kept the finished seconds in {out_dir}", err=True)
            raise
    click.echo(
        f"{scenario.name}: {result.duration_s:g} s of reference and rover samples, "
        f"{len(result.prns)} satellites (PRN {', '.join(map(str, result.prns))}) in {result.out_dir}"
    )
    for name, path in result.files.items():
        click.echo(f"  {name:20s} {path}")
