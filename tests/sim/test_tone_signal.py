"""The test-signal generator: reproducible, piecewise-consistent, with the power its C/N0 implies."""

from __future__ import annotations

import numpy as np

from indoorgnss.sim.tone_signal import ToneSatellite, ToneSignalConfig, synthesize_tone_signal


def test_same_seed_same_samples_and_pieces_join():
    sats = [ToneSatellite(3, 1000.0, 5.0, 45.0)]
    config = ToneSignalConfig(seed=9)
    whole = synthesize_tone_signal(sats, config, 0.004)
    again = synthesize_tone_signal(sats, config, 0.004)
    first = synthesize_tone_signal(sats, config, 0.0013)
    rest = synthesize_tone_signal(sats, config, 0.0027, first_sample=first.size)
    assert np.array_equal(whole, again)
    assert np.array_equal(whole, np.concatenate([first, rest]))
    assert not np.array_equal(whole, synthesize_tone_signal(sats, ToneSignalConfig(seed=10), 0.004))


def test_signal_power_follows_cn0():
    """Without noise the mean power is C = 10^(C/N0/10)·σ²/fs with σ = 1."""
    sats = [ToneSatellite(1, 0.0, 0.0, 50.0), ToneSatellite(2, 500.0, 300.0, 44.0)]
    clean = synthesize_tone_signal(sats, ToneSignalConfig(noise_sigma=0.0), 0.01)
    expected = (10**5.0 + 10**4.4) / 5e6
    assert abs(np.mean(np.abs(clean) ** 2) / expected - 1.0) < 0.01
