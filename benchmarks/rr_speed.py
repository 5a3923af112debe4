"""Throughput of the reference-rover receiver on one core (the real-time factor for both streams
at 5 MHz, 9 satellites, the Table 5.2 grid and T_c = 100 ms; target: 10 times faster than real time),
and how it scales with T_c and with the grid, against the tracking channel measured in the same run.

    .venv/bin/python benchmarks/rr_speed.py [--seconds S] [--repeat N] [--quick]

Signal: the open-sky-static preset shortened to --seconds, with nine satellites (the eight above the
preset's 10-degree mask and PRN 14 at 1 degree), simulated once into a temporary folder (or --work).
The standard receiver (`run_receiver`, RINEX ephemerides) tracks the reference once; its nine channels'
NCOs are the replicas. Timed, on one thread (RAYON_NUM_THREADS=1 is set before indoorgnss is
imported), best of --repeat, the repetitions interleaved so that a change of load hits every row alike:

(a) `process_rover` for the nine replicas (both streams read a window at a time and shared by every
    satellite, the Rust correlator bank, the Rust block search, the per-block Python), with the time of
    reading the int16 files, of the bank and of the search shown;
(b) the same with T_c of 20 to 500 ms and with other Doppler and code grids (one block per 100-ms
    epoch, so blocks overlap above T_c = 100 ms);
(c) the standard receiver on the reference alone (`run_receiver`: acquisition of 32 PRNs, tracking of
    the nine channels, observables and PVT) and, once, the whole `run_reference_rover` (that, then (a));
(d) the baselines: ten tracking channels on tracking_speed.py's test signal (45 dB-Hz, 100-ms blocks),
    and `track` of the nine channels on the simulated reference file.

Real-time factor (RTF) = seconds of signal / seconds of wall time, or of this process's CPU time (user
and system, all threads), for all nine satellites; "× tracking" divides the cost per second of signal and
satellite by that of one tracking channel in (d). The search's RTF counts the seconds of the epochs that
have blocks (none where the reference is not usable, nor within T_c/2 of the ends). The machine's load
average is printed: on a shared machine the wall figures move with it, the CPU figures and the ratios less.
"""

from __future__ import annotations

import os

for _variable in ("RAYON_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_variable] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from indoorgnss import _core  # noqa: E402
from indoorgnss.io.ifdata import open_if  # noqa: E402
from indoorgnss.io.rinex_nav import read_rinex_nav  # noqa: E402
from indoorgnss.io.sources import SampleSource  # noqa: E402
from indoorgnss.receiver import block_processing  # noqa: E402
from indoorgnss.receiver.block_processing import BlockConfig, process_rover, replica_from_tracking  # noqa: E402
from indoorgnss.receiver.tracking import track  # noqa: E402
from indoorgnss.runs.receiver import run_receiver  # noqa: E402
from indoorgnss.runs.reference_rover import run_reference_rover  # noqa: E402
from indoorgnss.sim.presets import preset  # noqa: E402
from indoorgnss.sim.simulate import simulate  # noqa: E402
from tracking_speed import test_signal, time_tracking  # noqa: E402  (the baseline, as tracking_speed.py runs it)

SATELLITES = [3, 4, 7, 10, 11, 14, 19, 22, 23]
"""Above 0 degrees at the preset's start: the preset's eight and PRN 14 (PRN 12, at 1.0 degree, left out)."""
TRACKING_SECONDS = 2.0


class Span:
    """Adds up wall seconds (`wall`) and this process's CPU seconds (`cpu`) over the `with` blocks."""

    def __init__(self):
        self.wall = self.cpu = 0.0

    def __enter__(self):
        self._started = (time.perf_counter(), time.process_time())
        return self

    def __exit__(self, *exc):
        self.wall += time.perf_counter() - self._started[0]
        self.cpu += time.process_time() - self._started[1]
        return False


def timed(function, *args, **kwargs):
    """(result, Span) of one call."""
    with Span() as span:
        result = function(*args, **kwargs)
    return result, span


class _Timed:
    """Stands in for `indoorgnss._core` inside block_processing and adds up the wall time of two calls."""

    def __init__(self):
        self.seconds = {"block_correlate_jobs": Span(), "block_search": Span()}

    def __getattr__(self, name):
        function = getattr(_core, name)
        if name not in self.seconds:
            return function

        def timed(*args, **kwargs):
            with self.seconds[name]:
                return function(*args, **kwargs)

        return timed


class _TimedSource(SampleSource):
    """An IfSource whose `read_samples` adds its time to a Span."""

    def __init__(self, source, span: Span):
        self._source, self._span = source, span

    def __getattr__(self, name):
        return getattr(self._source, name)

    def read_samples(self, first, count):
        with self._span:
            return self._source.read_samples(first, count)

    def read_iq16(self, first, count):
        with self._span:
            return self._source.read_iq16(first, count)


def measure(reference, rover, replicas, config):
    """`process_rover` on the replicas, timed: (blocks, {"total", "read", "bank", "search"}: Span) — the whole
    call, reading the samples (int16 views of the files, or decoded to complex64), the Rust bank
    `block_correlate_jobs` and the Rust `block_search` (the rest is Python per window and per block)."""
    proxy, reading, total = _Timed(), Span(), Span()
    block_processing._core = proxy
    try:
        with total:
            blocks = process_rover(_TimedSource(reference, reading), _TimedSource(rover, reading), replicas, config)
    finally:
        block_processing._core = _core
    return len(blocks), {
        "total": total,
        "read": reading,
        "bank": proxy.seconds["block_correlate_jobs"],
        "search": proxy.seconds["block_search"],
    }


def simulated(seconds: float, work: Path) -> dict[str, Path]:
    scenario = preset("open-sky-static").model_copy(
        update={"duration_s": seconds, "elevation_mask_deg": 0.0, "satellites": SATELLITES}
    )
    result = simulate(scenario, work)
    return {key: Path(result.files[key]) for key in ("metadata", "navigation")}


def variants() -> list[tuple[str, BlockConfig]]:
    """(label, config) of (b); the first is the default (Table 5.2)."""
    base = BlockConfig()
    rows = [("Table 5.2 (default)", base)]
    rows += [(f"T_c {tc * 1e3:g} ms", replace(base, coherent_s=tc)) for tc in (0.02, 0.05, 0.2, 0.5)]
    rows += [
        ("Doppler ±10 Hz / 0.5 Hz", replace(base, doppler_step_hz=0.5)),
        ("Doppler ±20 Hz / 0.2 Hz", replace(base, doppler_span_hz=20.0)),
        ("code ±0.48 / 0.02 chip", replace(base, code_span_chips=0.48)),
        ("code ±0.24 / 0.01 chip", replace(base, code_step_chips=0.01)),
    ]
    return rows


class Best:
    """The least wall and the least CPU seconds seen for each key."""

    def __init__(self):
        self.wall: dict[str, float] = {}
        self.cpu: dict[str, float] = {}

    def keep(self, key: str, span: Span) -> None:
        self.wall[key] = min(self.wall.get(key, float("inf")), span.wall)
        self.cpu[key] = min(self.cpu.get(key, float("inf")), span.cpu)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "--seconds", type=float, default=6.0, help="seconds of simulated signal per stream, s [default: 6; --quick: 3]"
    )
    parser.add_argument(
        "--repeat", type=int, default=3, help="repetitions of each timing, the best kept [default: 3; --quick: 1]"
    )
    parser.add_argument(
        "--work",
        type=Path,
        default=None,
        help="keep the simulated streams in this folder (40 MB per s of signal) [default: a temporary folder]",
    )
    parser.add_argument("--quick", action="store_true", help="3 s of signal, one repetition")
    args = parser.parse_args()
    seconds = 3.0 if args.quick and args.seconds == 6.0 else args.seconds
    repeat = 1 if args.quick and args.repeat == 3 else max(1, args.repeat)
    load_start = os.getloadavg()
    best = Best()
    blocks: dict[str, int] = {}
    configs = variants()
    default_label, default = configs[0]
    with tempfile.TemporaryDirectory() as temporary:
        work = args.work or Path(temporary)
        files, simulation = timed(simulated, seconds, work)
        reference = open_if(files["metadata"], stream="reference")
        rover = open_if(files["metadata"], stream="rover")
        navigation = read_rinex_nav(files["navigation"])
        fs = reference.fs_hz
        signal_s = min(reference.sample_count, rover.sample_count) / fs

        receiver = run_receiver(reference, navigation=navigation, duration_s=signal_s)  # replicas; timed below
        replicas = {
            prn: replica_from_tracking(frame, fs, reference.if_hz)
            for prn, frame in receiver.tracks.items()
            if len(frame) >= 2
        }
        n = len(replicas)
        found = [r for r in receiver.acquisition if r.prn in replicas]

        test_samples, test_satellites = test_signal(TRACKING_SECONDS)
        for _ in range(repeat):
            (tracking_s, channels), span = timed(time_tracking, test_samples, test_satellites)
            best.keep("tracking", span)
            best.keep("track file", timed(track, reference, None, None, found, signal_s)[1])
            best.keep("run_receiver", timed(run_receiver, reference, navigation=navigation, duration_s=signal_s)[1])
            for label, config in configs:
                count, spans = measure(reference, rover, replicas, config)
                blocks[label] = count
                for key, span in spans.items():
                    best.keep(f"{key} {label}", span)
        whole, span = timed(run_reference_rover, reference, rover, config=default, navigation=navigation)
        best.keep("run_reference_rover", span)
        in_pll = sum(channel.state == 3 for channel in channels)
    load_end = os.getloadavg()

    wall, cpu = best.wall, best.cpu
    tracking_wall = wall["tracking"] / (len(test_satellites) * TRACKING_SECONDS)  # s per s of signal and channel
    tracking_cpu = cpu["tracking"] / (len(test_satellites) * TRACKING_SECONDS)

    def cells(key, covered_s=None):
        """wall s | CPU s | RTF wall | RTF CPU | × tracking channel wall | CPU, for the n satellites."""
        covered_s = signal_s if covered_s is None else covered_s
        w, c = wall[key], cpu[key]
        return (
            f"{w:.2f} | {c:.2f} | {covered_s / w:.1f} | {covered_s / c:.1f} | "
            f"{w / (n * covered_s) / tracking_wall:.2f} | {c / (n * covered_s) / tracking_cpu:.2f}"
        )

    print(
        f"Reference-rover throughput: {n} satellites (PRNs {', '.join(map(str, replicas))}), 5 MHz complex int16, "
        f"{signal_s:g} s of open-sky-static per stream (simulated in {simulation.wall:.0f} s), one thread, best of {repeat}; "
        f"load average {load_start[0]:.2f} {load_start[1]:.2f} {load_start[2]:.2f} at the start, "
        f"{load_end[0]:.2f} {load_end[1]:.2f} {load_end[2]:.2f} at the end ({os.cpu_count()} cores)\n"
    )
    print(
        "RTF = seconds of signal / seconds of wall (or of this process's CPU) time for all the satellites; "
        "× tracking = cost per satellite and second of signal over that of one tracking channel in (d).\n"
    )

    head = "| wall s | CPU s | RTF wall | RTF CPU | × tracking (wall) | × tracking (CPU) |"
    rule = "|---:|---:|---:|---:|---:|---:|"
    d = default_label
    print(
        f"(a) Rover block processing of both streams (`process_rover`), Table 5.2 grid (T_c 100 ms, ±10 Hz / 0.2 Hz, "
        f"±0.24 / 0.02 chip), {n} satellites, {blocks[d]} blocks\n"
    )
    print("| stage " + head)
    print("|---" + rule)
    for label, key in [
        ("`process_rover`: both streams read once per window for every satellite, bank, search", f"total {d}"),
        ("… of which reading the samples (int16 views of the files: the page faults fall in the bank)", f"read {d}"),
        ("… of which the Rust bank `block_correlate_jobs` (both streams, every satellite)", f"bank {d}"),
        ("… of which the Rust `block_search`", f"search {d}"),
    ]:
        print(f"| {label} | {cells(key)} |")
    rest_wall = wall[f"total {d}"] - wall[f"read {d}"] - wall[f"bank {d}"] - wall[f"search {d}"]
    print(f"| … the rest (Python per window and per block) | {rest_wall:.2f} | – | – | – | – | – |")
    rtf_wall, rtf_cpu = signal_s / wall[f"total {d}"], signal_s / cpu[f"total {d}"]
    print(
        f"\nThe target, 10 times faster than real time on one core: {'met' if rtf_cpu >= 10 else 'not met'} "
        f"(RTF {rtf_wall:.1f} wall, {rtf_cpu:.1f} CPU).\n"
    )

    print(f"(b) Scaling with T_c and the grid ({n} satellites, {default.rate_hz:g} blocks/s)\n")
    print(
        "| variant | grid (Doppler × code) | sub-block ms | blocks | total wall s | bank wall s | search wall s | total RTF wall | total RTF CPU |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for label, config in configs:
        grid = f"{len(config.doppler_offsets_hz)} × {2 * round(config.code_span_chips / config.code_step_chips) + 1}"
        print(
            f"| {label} | {grid} | {config.subblock_periods} | {blocks[label]} | {wall[f'total {label}']:.2f} | "
            f"{wall[f'bank {label}']:.2f} | {wall[f'search {label}']:.2f} | {signal_s / wall[f'total {label}']:.1f} | "
            f"{signal_s / cpu[f'total {label}']:.1f} |"
        )
    print()

    print(
        f"(c) The whole reference-rover run ({n} reference channels): `run_receiver` best of {repeat}, `run_reference_rover` once\n"
    )
    print("| work " + head)
    print("|---" + rule)
    print(
        f"| standard receiver on the reference (`run_receiver`: acquire 32 PRNs, track, observables, PVT) | {cells('run_receiver')} |"
    )
    print(
        f"| `run_reference_rover` (the above, then `process_rover`; {len(whole.blocks)} blocks) | {cells('run_reference_rover')} |"
    )

    print(f"\n(d) Baselines in the same run, best of {repeat}\n")
    print("| work | wall s | CPU s | RTF wall | RTF CPU | wall s per s and channel | CPU s per s and channel |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    m = len(test_satellites)
    print(
        f"| {m} tracking channels, tracking_speed.py's test signal ({TRACKING_SECONDS:g} s, 45 dB-Hz; {in_pll} in PLL at the end) | "
        f"{wall['tracking']:.2f} | {cpu['tracking']:.2f} | {TRACKING_SECONDS / wall['tracking']:.1f} | {TRACKING_SECONDS / cpu['tracking']:.1f} | "
        f"{tracking_wall:.4f} | {tracking_cpu:.4f} |"
    )
    k = len(found)
    print(
        f"| `track` of the {k} reference channels on the simulated file | {wall['track file']:.2f} | {cpu['track file']:.2f} | "
        f"{signal_s / wall['track file']:.1f} | {signal_s / cpu['track file']:.1f} | {wall['track file'] / (k * signal_s):.4f} | "
        f"{cpu['track file'] / (k * signal_s):.4f} |"
    )
    per = {key: cpu[f"{key} {d}"] / (n * signal_s) / tracking_cpu for key in ("total", "read", "bank", "search")}
    print(
        f"\nRatios (CPU): one satellite's block processing of both streams costs {per['total']:.2f} tracking channels "
        f"(reading {per['read']:.2f}, Rust bank {per['bank']:.2f}, Rust search {per['search']:.2f}); against `track` on the "
        f"file: {cpu[f'total {d}'] / (n * signal_s) / (cpu['track file'] / (k * signal_s)):.2f}."
    )


if __name__ == "__main__":
    main()
