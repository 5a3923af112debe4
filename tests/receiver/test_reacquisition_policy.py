"""The reacquisition policy of `track`: its validation, the assisted search it configures and the
window it predicts after an outage (closed forms of the ReacquisitionPolicy docstring)."""

from __future__ import annotations

import numpy as np
import pytest

from indoorgnss.errors import ConfigurationError
from indoorgnss.receiver.tracking import ReacquisitionPolicy, channel_starts, reacquisition_window

FS = 2.5e6
L1 = 1575.42e6


def test_defaults_and_search_settings():
    policy = ReacquisitionPolicy()
    search = policy.search_settings()
    assert (search.coherent_ms, search.noncoherent, search.doppler_halfwidth_hz) == (1, 10, 500.0)
    assert search.duration_s == pytest.approx(0.01)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("interval_s", -1.0),
        ("doppler_halfwidth_hz", 0.0),
        ("code_halfwidth_chips", -0.5),
        ("doppler_growth_hz_per_s", -2.0),
        ("lock_lag_s", -1.0),
    ],
)
def test_bad_values_are_rejected(field, value):
    with pytest.raises(ConfigurationError, match=f"reacquisition: {field}"):
        ReacquisitionPolicy(**{field: value})


def test_window_right_after_the_loss_is_the_base_window():
    policy = ReacquisitionPolicy()
    window = reacquisition_window(5, (1000, 100.25, -1200.0), 1000, FS, policy)
    assert window.doppler_hz == -1200.0
    assert window.doppler_halfwidth_hz == 500.0
    assert window.code_halfwidth_chips == 5.0
    assert window.code_phase_chips == pytest.approx(1023 - 100.25)


def test_window_grows_with_the_outage_and_stops_at_its_cap():
    policy = ReacquisitionPolicy(doppler_growth_hz_per_s=20.0, max_doppler_halfwidth_hz=900.0)
    doppler = 800.0
    outage_s = 10.0
    window = reacquisition_window(5, (0, 3.5, doppler), int(outage_s * FS), FS, policy)
    assert window.doppler_halfwidth_hz == pytest.approx(500.0 + 20.0 * outage_s)
    assert window.code_halfwidth_chips == pytest.approx(5.0 + 700.0 * outage_s / 1540.0)
    # The code extrapolated at the carrier-aided rate of the anchor's Doppler.
    chips = 3.5 + outage_s * 1.023e6 * (1 + doppler / L1)
    assert window.code_phase_chips == pytest.approx(np.mod(-chips, 1023), abs=1e-6)
    capped = reacquisition_window(5, (0, 3.5, doppler), int(100.0 * FS), FS, policy)
    assert capped.doppler_halfwidth_hz == 900.0
    assert capped.code_halfwidth_chips == pytest.approx(5.0 + 900.0 * 100.0 / 1540.0)
    # After 1000 s, ±(5 + 900·1000/1540) chips is more than half a code period: every delay is searched.
    everywhere = reacquisition_window(5, (0, 3.5, doppler), int(1000.0 * FS), FS, policy)
    assert everywhere.code_phase_chips is None


def test_channel_starts_skip_undetected_satellites():
    results = [
        {"prn": 3, "doppler_hz": 100.0, "code_phase_chips": 12.5, "detected": True},
        {"prn": 4, "doppler_hz": 0.0, "code_phase_chips": 0.0, "detected": False},
        {"prn": 9, "doppler_hz": -50.0, "code_phase_chips": 800.0},
    ]
    assert [(s.prn, s.doppler_hz, s.code_phase_chips) for s in channel_starts(results)] == [
        (3, 100.0, 12.5),
        (9, -50.0, 800.0),
    ]
