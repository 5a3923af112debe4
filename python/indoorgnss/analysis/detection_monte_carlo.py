"""Monte Carlo detection and false-alarm probabilities of the acquisition, for comparison with
`indoorgnss.analysis.detection_theory`.

Each trial synthesizes one satellite at a random Doppler (uniform over the searched window), code delay
and carrier phase in fresh noise, searches its PRN and some absent PRNs over the same window, and counts
a detection when the peak passes the threshold within one Doppler bin and one chip of the truth; any
detection of an absent PRN is a false alarm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from indoorgnss.gnss.constants import CA_CODE_LENGTH_CHIPS
from indoorgnss.receiver.acquisition import AcquisitionSettings, AssistWindow, acquire
from indoorgnss.sim.tone_signal import ToneSatellite, ToneSignalConfig, synthesize_tone_signal

ABSENT_PRNS = (2, 3)


@dataclass(frozen=True)
class MonteCarloPoint:
    """Counts of one C/N0 point."""

    cn0_dbhz: float
    trials: int
    detections: int
    false_alarm_searches: int
    false_alarms: int
    cells: int

    @property
    def detection_probability(self) -> float:
        return self.detections / self.trials

    @property
    def false_alarm_probability(self) -> float:
        return self.false_alarms / max(self.false_alarm_searches, 1)


def run_point(
    cn0_dbhz: float,
    settings: AcquisitionSettings,
    trials: int,
    *,
    fs_hz: float = 5e6,
    if_hz: float = 0.42e6,
    with_data: bool = False,
    seed: int = 0,
) -> MonteCarloPoint:
    """Run `trials` searches of a satellite at `cn0_dbhz` (PRN 1) and of the absent PRNs 2 and 3."""
    rng = np.random.default_rng(seed)
    halfwidth = settings.doppler_halfwidth_hz
    detections = false_alarms = cells = 0
    for _trial in range(trials):
        truth = ToneSatellite(
            prn=1,
            doppler_hz=float(rng.uniform(-halfwidth, halfwidth) * 0.95),
            code_phase_chips=float(rng.uniform(0, CA_CODE_LENGTH_CHIPS)),
            cn0_dbhz=cn0_dbhz,
            carrier_phase_rad=float(rng.uniform(0, 2 * np.pi)),
            with_data=with_data,
        )
        config = ToneSignalConfig(fs_hz=fs_hz, if_hz=if_hz, seed=int(rng.integers(1 << 62)))
        samples = synthesize_tone_signal([truth], config, settings.duration_s + 2e-3)
        windows = [AssistWindow(prn, 0.0, halfwidth) for prn in (1, *ABSENT_PRNS)]
        results = acquire(samples, fs_hz, if_hz, settings=settings, windows=windows)
        present = results[0]
        half_code = CA_CODE_LENGTH_CHIPS / 2
        chip_error = abs(
            (present.code_phase_chips - truth.code_phase_chips + half_code) % CA_CODE_LENGTH_CHIPS - half_code
        )
        if present.detected and abs(present.doppler_hz - truth.doppler_hz) <= settings.step_hz and chip_error <= 1.0:
            detections += 1
        false_alarms += sum(r.detected for r in results[1:])
        cells = present.cells
    return MonteCarloPoint(cn0_dbhz, trials, detections, trials * len(ABSENT_PRNS), false_alarms, cells)


def binomial_interval(successes: int, trials: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 % by default)."""
    if trials == 0:
        return (0.0, 1.0)
    p = successes / trials
    denominator = 1 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denominator
    half = z * np.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denominator
    return (max(0.0, centre - half), min(1.0, centre + half))
