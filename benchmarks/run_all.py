"""Run every benchmark in this folder in turn (`make bench`), printing each one's figures.

    .venv/bin/python benchmarks/run_all.py [--quick]

--quick passes the benchmarks' own short settings where they have them (fewer trials, fewer PRNs).
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
BENCHMARKS = (
    ("acquisition_speed.py", ["--quick"]),
    ("acquisition_detection.py", ["--trials", "20"]),
    ("positioning_urbannav.py", []),
    ("simulator_speed.py", ["--seconds", "2"]),
    ("tracking_speed.py", ["--seconds", "1"]),
    ("sim_speed.py", ["--quick"]),
    ("open_sky_accuracy.py", ["--quick"]),
    ("rr_doppler_accuracy.py", ["--quick"]),
    ("gnss_sdr_comparison.py", ["--seconds", "50"]),
    ("rr_speed.py", ["--quick"]),
    ("rr_basement_availability.py", ["--quick"]),
)


def main() -> int:
    quick = "--quick" in sys.argv[1:]
    failures = 0
    for script, quick_arguments in BENCHMARKS:
        print(f"\n## {script}\n", flush=True)
        started = time.perf_counter()
        result = subprocess.run([sys.executable, str(HERE / script), *(quick_arguments if quick else [])])
        print(f"\n({script}: exit {result.returncode}, {time.perf_counter() - started:.0f} s)", flush=True)
        failures += result.returncode != 0
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
