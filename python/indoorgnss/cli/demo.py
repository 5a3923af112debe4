"""`indoorgnss demo`: the built-in default job — synthesize a short signal, acquire it, print the table."""

from __future__ import annotations

import json

import click

from indoorgnss.cli.options import record_default
from indoorgnss.cli.tables import acquisition_table, print_table
from indoorgnss.receiver.acquisition import AcquisitionSettings

DEMO_SATELLITES = (
    # prn, Doppler Hz, code delay chips, C/N0 dB-Hz
    (3, -3210.0, 100.3, 47.0),
    (8, 1250.0, 711.6, 44.0),
    (14, 4470.0, 870.8, 42.0),
    (21, -850.0, 45.2, 40.0),
    (26, 2830.0, 333.3, 38.0),
    (31, -4260.0, 512.0, 36.0),
)


@click.command()
@click.option("--seed", type=int, default=1, show_default=True, help="Seed of the noise and data bits.")
@click.option(
    "--coherent-ms",
    type=click.IntRange(1, 10),
    default=record_default(AcquisitionSettings, "coherent_ms"),
    show_default=True,
    help="Coherent integration time, ms.",
)
@click.option(
    "--noncoherent",
    type=click.IntRange(1, 100),
    default=record_default(AcquisitionSettings, "noncoherent"),
    show_default=True,
    help="Number of coherent sums added in power.",
)
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of a table.")
def demo(seed, coherent_ms, noncoherent, as_json):
    """Synthesize 5 MHz complex samples (IF 0.42 MHz) of six satellites at 36 to 47 dB-Hz, search all 32 PRNs
    and print what was found beside the truth."""
    from indoorgnss.receiver.acquisition import acquire
    from indoorgnss.sim.tone_signal import ToneSatellite, ToneSignalConfig, synthesize_tone_signal

    satellites = [ToneSatellite(p, d, c, n, carrier_phase_rad=0.5 * p) for p, d, c, n in DEMO_SATELLITES]
    config = ToneSignalConfig(fs_hz=5e6, if_hz=0.42e6, seed=seed)
    settings = AcquisitionSettings(coherent_ms=coherent_ms, noncoherent=noncoherent)
    samples = synthesize_tone_signal(satellites, config, settings.duration_s + 1e-3)
    results = acquire(samples, config.fs_hz, config.if_hz, range(1, 33), settings)
    truth = {s.prn: s for s in satellites}
    if as_json:
        click.echo(json.dumps([r.to_record() for r in results], indent=1))
        return
    title = (
        f"demo: synthetic 5 MHz I/Q, IF 0.42 MHz, {len(satellites)} satellites; "
        f"acquisition {coherent_ms} ms x {noncoherent}, ±{settings.doppler_halfwidth_hz / 1e3:g} kHz"
    )
    print_table(acquisition_table(results, title, truth=truth))
    found = sum(r.detected and r.prn in truth for r in results)
    false = sum(r.detected and r.prn not in truth for r in results)
    click.echo(f"found {found} of {len(satellites)} satellites, {false} false detections")
