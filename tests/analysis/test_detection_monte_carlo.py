"""Monte Carlo detection and false-alarm probability of the acquisition against theory.

At 35 dB-Hz, 1 ms x 10 over ±10 kHz, the nearest-cell theory (averaged over code and Doppler offsets)
gives Pd = 0.47 and is a lower bound; the signal in the cell centre gives 0.70, an upper bound. With 60
trials the binomial standard deviation is at most 0.065, so the measured Pd must lie within three of
them outside [0.47, 0.70]: a threshold or C/N0 scale wrong by 1 dB moves Pd by more than 0.2 here.
The false-alarm probability is bounded by its nominal value (union bound over the cells) plus three
standard deviations of its 120 noise-only searches.
"""

from __future__ import annotations

import math

from indoorgnss.analysis.detection_monte_carlo import run_point
from indoorgnss.analysis.detection_theory import cell_detection_probability, detection_probability, metric_threshold
from indoorgnss.receiver.acquisition import AcquisitionSettings


def test_detection_and_false_alarm_probability_follow_theory():
    settings = AcquisitionSettings(coherent_ms=1, noncoherent=10, false_alarm_probability=0.05)
    point = run_point(35.0, settings, trials=60, seed=7)
    lower = detection_probability(35.0, 1, 10, 0.05, point.cells, 5e6)
    upper = float(cell_detection_probability(35.0, 1e-3, 10, metric_threshold(0.05, point.cells, 10)))
    sigma = math.sqrt(0.25 / point.trials)
    assert lower - 3 * sigma <= point.detection_probability <= upper + 3 * sigma, (lower, point, upper)
    pfa_sigma = math.sqrt(0.05 * 0.95 / point.false_alarm_searches)
    assert point.false_alarm_probability <= 0.05 + 3 * pfa_sigma, point
