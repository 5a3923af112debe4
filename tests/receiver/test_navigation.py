"""Frame synchronization and decoding of the navigation message from a channel's data bits."""

from __future__ import annotations

import numpy as np
import pytest

from indoorgnss.receiver.navigation import NavigationDecoder, find_subframes
from indoorgnss.sim.presets import preset
from indoorgnss.sim.scenario import with_overrides
from indoorgnss.sim.simulate import Simulator


@pytest.fixture(scope="module")
def satellite():
    simulator = Simulator(with_overrides(preset("open-sky-static"), duration_s=40.0))
    return simulator, simulator.satellites[0]


def gps_tow_of_bit(simulator, sat, k: int) -> float:
    """Transmit time of week of the k-th bit of `sat.bits` (bit index counted from the GPS epoch)."""
    return (sat.bits_first_index + k) * 0.02 - simulator.gps_week * 604800


@pytest.mark.parametrize("inverted", [False, True])
@pytest.mark.parametrize("offset", [0, 137])
def test_frames_are_found_at_any_offset_and_polarity(satellite, inverted, offset):
    simulator, sat = satellite
    bits = sat.bits[offset:].astype(float) * (-1.0 if inverted else 1.0)
    subframes = find_subframes(bits, first_index=offset)
    assert len(subframes) >= 5
    ids = [s.subframe_id for s in subframes]
    assert all((b - a) % 5 == 1 for a, b in zip(ids, ids[1:]))  # 1, 2, 3, 4, 5, 1, ...
    for s in subframes:
        assert s.inverted == inverted
        assert s.transmit_tow_s == pytest.approx(gps_tow_of_bit(simulator, sat, s.first_bit))
        assert s.transmit_tow_s % 6.0 == pytest.approx(0.0)


def test_streaming_decoder_gives_the_ephemeris_and_the_time_of_every_bit(satellite):
    simulator, sat = satellite
    rng = np.random.default_rng(3)
    soft = sat.bits.astype(float) * -1.0 + rng.normal(0.0, 0.3, sat.bits.size)  # inverted, noisy soft bits
    decoder = NavigationDecoder(sat.prn, simulator.gps_week)
    for start in range(0, soft.size, 77):  # arbitrary pieces
        decoder.add_bits(soft[start : start + 77])
    assert decoder.inverted is True
    assert decoder.ephemeris is not None
    for name in ("toe_s", "sqrt_a_sqrtm", "e", "i0_rad", "af0_s", "iodc"):
        assert getattr(decoder.ephemeris, name) == getattr(sat.ephemeris, name), name
    assert decoder.bit_time(1000) == pytest.approx(gps_tow_of_bit(simulator, sat, 1000))


def test_a_bit_error_costs_only_its_subframe(satellite):
    simulator, sat = satellite
    clean = find_subframes(sat.bits.astype(float))
    corrupted = sat.bits.astype(float).copy()
    corrupted[clean[1].first_bit + 100] *= -1  # one bit in word 4 of the second subframe
    found = find_subframes(corrupted)
    assert [s.first_bit for s in found] == [s.first_bit for s in clean if s.first_bit != clean[1].first_bit]
