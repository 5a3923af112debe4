"""Acquisition of the real recordings in ../shared/data/if: every satellite its README lists is found,
at the Doppler and code delay listed there.

The README's values come from an independent quick-look acquisition with 100 to 500 Hz Doppler
resolution, so a match is within one of its Doppler bins (±500 Hz, or the README's spacing of the
24 MHz file's round 250 Hz values) and within one chip of code delay.
"""

from __future__ import annotations

import pytest

from conftest import shared_file
from indoorgnss.io.ifdata import open_if
from indoorgnss.receiver.acquisition import AcquisitionSettings, acquire_source

pytestmark = pytest.mark.real

POCKETSDR_12MHZ = {
    5: (100, 478.3),
    13: (-200, 511.8),
    20: (-1300, 696.7),
    15: (1700, 794.3),
    30: (-1900, 402.4),
    11: (-3300, 938.1),
    2: (-2700, 454.2),
    18: (3200, 560.9),
    29: (-2000, 773.6),
    28: (2300, 368.6),
}
POCKETSDR_24MHZ = {
    32: (2250, None),
    25: (250, None),
    12: (-1750, None),
    10: (-2000, None),
    29: (3250, None),
    31: (2500, None),
    23: (-3250, None),
    24: (-2500, None),
}
CODC = {
    27: (-850, 626.1),
    10: (800, 392.2),
    8: (1550, 312.6),
    4: (-1800, 666.0),
    11: (3950, 330.2),
    16: (-3000, 350.5),
    7: (-1300, 559.6),
    18: (-1200, 358.5),
    1: (4150, 742.5),
}
IFEN = {
    3: (-1500, 303.1),
    32: (1000, 970.9),
    1: (500, 118.9),
    23: (-4000, 385.9),
    17: (-2000, 39.2),
    19: (-1500, 478.7),
    11: (2000, 914.4),
    31: (-2000, 599.7),
}
CTTC_PRNS = (29, 25, 31, 12, 2)


def chip_distance(a: float, b: float) -> float:
    """Distance between two code delays on the 1023-chip circle."""
    return abs((a - b + 511.5) % 1023.0 - 511.5)


def check_listed(results, listed: dict, doppler_tolerance_hz: float = 500.0) -> None:
    by_prn = {r.prn: r for r in results}
    for prn, (doppler_hz, code_chips) in listed.items():
        r = by_prn[prn]
        assert r.detected, f"PRN {prn} not detected: metric {r.metric:.2f}, threshold {r.threshold:.2f}"
        assert abs(r.doppler_hz - doppler_hz) <= doppler_tolerance_hz, (
            f"PRN {prn}: {r.doppler_hz:.0f} Hz vs {doppler_hz}"
        )
        if code_chips is not None:
            assert chip_distance(r.code_phase_chips, code_chips) < 1.0, (
                f"PRN {prn}: {r.code_phase_chips:.2f} vs {code_chips}"
            )


def test_pocketsdr_12mhz(shared_data):
    path = shared_file(shared_data, "if/pocketsdr/L1_20211125_004000_12MHz_I.bin")
    source = open_if(path, fs_hz=12e6, if_hz=3e6, sample_format="int8")
    results = acquire_source(source, settings=AcquisitionSettings(coherent_ms=2, noncoherent=10))
    check_listed(results, POCKETSDR_12MHZ)


def test_pocketsdr_24mhz(shared_data):
    path = shared_file(shared_data, "if/pocketsdr/L1_20211201_054600_24MHz_I.bin")
    source = open_if(path, fs_hz=24e6, if_hz=6e6, sample_format="int8")
    results = acquire_source(source, settings=AcquisitionSettings(coherent_ms=2, noncoherent=10))
    check_listed(results, POCKETSDR_24MHZ)


def test_codc_bladerf_with_ion_metadata(shared_data):
    path = shared_file(shared_data, "if/ion-codc/20170911_1118Z.dat")
    metadata = shared_file(shared_data, "if/ion-codc/20170911_1118Z.sdrx")
    source = open_if(path, metadata=metadata)
    results = acquire_source(source, settings=AcquisitionSettings(coherent_ms=2, noncoherent=10))
    check_listed(results, CODC)


# The IFEN metadata's shift="Right" puts each byte's first sample in its least significant bits (the
# reading of the ION standard's reference converter; only in that order are neighbouring samples
# equally correlated at every position in the byte, tests/io/test_ifdata.py). The data README's
# quick-look read the bytes most significant first, which at IF ≈ fs/4 mirrors the spectrum about
# fs/4: its Dopplers D appear here at 2·(fs/4 − IF) − D = −891.8 Hz − D.
IFEN_MIRROR_HZ = 2.0 * (20e6 / 4.0 - 5000445.88565834)


def test_ifen_dual_streams_have_the_same_code_phases(shared_data):
    metadata = shared_file(shared_data, "if/ion-ifen-dual/SX3_AltBOC_DualRF.smfx")
    settings = AcquisitionSettings(coherent_ms=4, noncoherent=10)
    expected = {prn: (IFEN_MIRROR_HZ - doppler, chips) for prn, (doppler, chips) in IFEN.items()}
    streams = {}
    for stream in ("ANT0-E1L1", "ANT1-E1L1"):
        source = open_if(metadata, stream=stream)
        streams[stream] = {r.prn: r for r in acquire_source(source, list(IFEN), settings)}
        check_listed(streams[stream].values(), expected)
    for prn in IFEN:
        a, b = streams["ANT0-E1L1"][prn], streams["ANT1-E1L1"][prn]
        # One clock, one antenna through a splitter: the same delay within the refinement noise
        # (a tenth of a chip at 44 dB-Hz and more) and the same Doppler within a fifth of a bin.
        assert chip_distance(a.code_phase_chips, b.code_phase_chips) < 0.1, (
            prn,
            a.code_phase_chips,
            b.code_phase_chips,
        )
        assert abs(a.doppler_hz - b.doppler_hz) < 25.0, (prn, a.doppler_hz, b.doppler_hz)


def test_ifen_read_most_significant_first_gives_the_readme_dopplers(shared_data):
    """The README's own reading (the named 2bit format) reproduces its Dopplers, with weaker peaks."""
    metadata = shared_file(shared_data, "if/ion-ifen-dual/SX3_AltBOC_DualRF.smfx")
    data = shared_file(shared_data, "if/ion-ifen-dual/SX3_AltBOC_DualRF_Band1_FE0_ANT0_f1575420000.stream")
    settings = AcquisitionSettings(coherent_ms=4, noncoherent=10)
    msb_first = acquire_source(
        open_if(data, fs_hz=20e6, if_hz=5000445.88565834, sample_format="2bit"), list(IFEN), settings
    )
    check_listed(msb_first, IFEN)
    by_prn = {r.prn: r for r in acquire_source(open_if(metadata, stream="ANT0-E1L1"), list(IFEN), settings)}
    assert all(by_prn[r.prn].metric > r.metric for r in msb_first)


def test_cttc_usrp_with_local_oscillator_offset(shared_data):
    path = shared_file(shared_data, "if/gnss-sdr-cttc/GSoC_CTTC_capture_2012_07_26_4Msps_4ms.dat")
    source = open_if(path, fs_hz=4e6, if_hz=0.0, sample_format="float32-iq")
    settings = AcquisitionSettings(coherent_ms=1, noncoherent=4, doppler_halfwidth_hz=20_000.0)
    results = {r.prn: r for r in acquire_source(source, settings=settings)}
    for prn in CTTC_PRNS:
        assert results[prn].detected, f"PRN {prn}: metric {results[prn].metric:.2f} < {results[prn].threshold:.2f}"
    # All Dopplers carry the same front-end LO offset of about +9 kHz: satellites' own Dopplers lie
    # within ±5 kHz, so every one sits 4 to 14 kHz above zero.
    assert all(4_000 < results[prn].doppler_hz < 14_000 for prn in CTTC_PRNS)
