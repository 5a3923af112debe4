"""Detection theory against closed forms and against the Rust threshold."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from indoorgnss import _core
from indoorgnss.analysis.detection_theory import detection_probability, metric_threshold, per_cell_false_alarm


@pytest.mark.parametrize("k", [1.0, 2.0, 7.3, 10.0, 50.0])
@pytest.mark.parametrize("pfa, cells", [(1e-3, 205_000), (1e-2, 1000), (0.1, 1)])
def test_rust_threshold_equals_scipy(k, pfa, cells):
    assert _core.metric_threshold(pfa, cells, k) == pytest.approx(metric_threshold(pfa, cells, k), rel=1e-9)


def test_per_cell_probability_reproduces_the_search_probability():
    p = per_cell_false_alarm(1e-3, 5000)
    assert 1 - (1 - p) ** 5000 == pytest.approx(1e-3, rel=1e-9)


def test_detection_probability_limits():
    """Pd rises monotonically from near the per-cell false-alarm rate to one, and the K = 1 case
    matches the closed form of a Rician cell: Pd = Q_1(sqrt(2·SNR), sqrt(2·γ))."""
    cn0 = np.arange(20.0, 50.0, 1.0)
    pd = detection_probability(cn0, 1, 10, 1e-3, 41 * 5000, 5e6)
    assert np.all(np.diff(pd) >= 0)
    assert pd[0] < 1e-6 and pd[-1] > 0.999999
    threshold = metric_threshold(1e-3, 1000, 1)
    snr = 10**4.5 * 1e-3
    marcum = stats.ncx2.sf(2 * threshold, 2, 2 * snr)
    from indoorgnss.analysis.detection_theory import cell_detection_probability

    assert cell_detection_probability(45.0, 1e-3, 1, threshold) == pytest.approx(marcum)
