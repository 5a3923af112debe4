"""The ``indoorgnss`` command line: one sub-command per stage of the data flow."""

from __future__ import annotations

import sys

import click

from indoorgnss.errors import IndoorGnssError


class _Group(click.Group):
    """A click group that turns user errors (IndoorGnssError) into a one-line message and exit code 2."""

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except IndoorGnssError as error:
            click.echo(f"error: {error}", err=True)
            sys.exit(2)
        except KeyboardInterrupt:
            click.echo("interrupted", err=True)
            sys.exit(130)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(package_name="indoorgnss")
def main() -> None:
    """indoorgnss: GPS L1 C/A software receiver and GNSS/INS toolkit for weak (indoor) signals.

    Units are SI (s, Hz, m) unless an option says otherwise. Run `indoorgnss COMMAND --help` for the
    options of a command.
    """


def _register() -> None:
    from indoorgnss.cli.acquire import acquire
    from indoorgnss.cli.demo import demo
    from indoorgnss.cli.positioning import position, velocity
    from indoorgnss.cli.rr import rr
    from indoorgnss.cli.simulate import simulate
    from indoorgnss.cli.track import track

    main.add_command(demo)
    main.add_command(acquire)
    main.add_command(position)
    main.add_command(velocity)
    main.add_command(simulate)
    main.add_command(track)
    main.add_command(rr)


_register()
