"""Per-satellite availability of the standard receiver on the simulated house walks, shaped like thesis
Tables 5.5 (main floor) and 5.9 (basement): elevation, reference and rover C/N0 while the rover is
indoors, the C/N0 at which the standard receiver is not tracking (average and 95th percentile), and its
availability indoors.

    .venv/bin/python benchmarks/house_walk_availability.py [--preset NAME] [--duration S]

The simulated rover stream is acquired at the start (outdoors) and tracked by `receiver.tracking.track`
with reacquisition; "tracking" means the channel is in the PLL state. C/N0 values are the simulator's
applied truth (the direct path), averaged in dB over the indoor epochs (10 Hz).
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np
import pandas as pd

from indoorgnss.io.ifdata import open_if
from indoorgnss.receiver.acquisition import AcquisitionSettings, acquire_source
from indoorgnss.receiver.tracking import STATE_PLL, track
from indoorgnss.sim.presets import preset
from indoorgnss.sim.scenario import with_overrides
from indoorgnss.sim.simulate import simulate

ACQUISITION = AcquisitionSettings(coherent_ms=4, noncoherent=10)
"""The start-up acquisition of the rover stream (4 ms × 10, outdoors)."""


def rover_tracks(source):
    """The standard receiver on one stream: acquire at the start, track with reacquisition. Returns the
    acquisition results and `track`'s {prn: DataFrame}."""
    found = acquire_source(source, settings=ACQUISITION)
    return found, track(source, None, None, found)


def pll_at(frame: pd.DataFrame, times_s: np.ndarray) -> np.ndarray:
    """Whether a channel's latest record at or before each receiver time (s) is in the PLL state."""
    if frame.empty:
        return np.zeros(len(times_s), dtype=bool)
    index = np.searchsorted(frame["time_s"].to_numpy(), np.asarray(times_s), side="right") - 1
    return (index >= 0) & (frame["state"].to_numpy()[np.clip(index, 0, None)] == STATE_PLL)


def availability_table(truth: pd.DataFrame, tracks: dict[int, pd.DataFrame]) -> pd.DataFrame:
    """The Table 5.5-shaped rows from the simulator's truth and the rover's tracking records."""
    t0 = truth["tow_s"].min()
    rover = truth[truth.antenna == "rover"].assign(t=lambda d: d.tow_s - t0)
    reference = truth[truth.antenna == "reference"].assign(t=lambda d: d.tow_s - t0)
    indoor = rover[rover.environment != "outdoor"]
    rows = []
    for prn, epochs in indoor.groupby("prn"):
        tracking = pll_at(tracks.get(prn, pd.DataFrame()), epochs["t"].to_numpy())
        lost_cn0 = epochs["cn0_dbhz"].to_numpy()[~tracking]
        ref = reference[(reference.prn == prn) & reference.t.isin(epochs.t)]
        rows.append(
            {
                "PRN": prn,
                "elevation (deg)": round(epochs["elevation_deg"].mean()),
                "reference C/N0 (dB-Hz)": round(ref["cn0_dbhz"].mean(), 1),
                "rover C/N0 (dB-Hz)": round(epochs["cn0_dbhz"].mean(), 1),
                "lose-lock C/N0 average": round(lost_cn0.mean(), 1) if lost_cn0.size else float("nan"),
                "lose-lock C/N0 95th percentile": round(np.percentile(lost_cn0, 95), 1)
                if lost_cn0.size
                else float("nan"),
                "availability": f"{100 * tracking.mean():.0f}%",
            }
        )
    return pd.DataFrame(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "--preset", default="house-main-floor-walk", help="house-main-floor-walk or house-basement-walk"
    )
    parser.add_argument("--duration", type=float, default=None, help="shorten the scenario, s")
    args = parser.parse_args()
    scenario = with_overrides(preset(args.preset), duration_s=args.duration)
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        result = simulate(scenario, folder)
        simulated = time.perf_counter()
        source = open_if(result.files["metadata"], stream="rover")
        found, tracks = rover_tracks(source)
        truth = pd.read_csv(result.files["truth_observations"])
    table = availability_table(truth, tracks)
    if table.empty:
        print(f"{scenario.name}: the rover never went indoors in {scenario.duration_s:g} s (give a longer --duration)")
        return
    indoors = truth[(truth.antenna == "rover") & (truth.environment != "outdoor")]
    print(
        f"{scenario.name}: {scenario.duration_s:g} s simulated ({simulated - started:.0f} s), rover tracked "
        f"({time.perf_counter() - simulated:.0f} s); indoors {indoors.tow_s.nunique() / scenario.observation_rate_hz:.0f} s; "
        f"{sum(r.detected for r in found)} satellites acquired at the start\n"
    )
    print("| " + " | ".join(table.columns) + " |")
    print("|" + "---|" * len(table.columns))
    for row in table.itertuples(index=False):
        print("| " + " | ".join(str(v) for v in row) + " |")
    lost = table["lose-lock C/N0 average"].dropna()
    print(
        f"\nmean rover insertion loss {np.mean(table['reference C/N0 (dB-Hz)'] - table['rover C/N0 (dB-Hz)']):.1f} dB; "
        f"mean lose-lock C/N0 {lost.mean():.1f} dB-Hz"
    )


if __name__ == "__main__":
    main()
