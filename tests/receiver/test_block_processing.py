"""Reference-assisted block processing: the correlator comb against direct numpy correlation,
the configuration, block placement, and estimates on test signals with known differential Doppler,
code delay and C/N0."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from indoorgnss import _core
from indoorgnss.errors import ConfigurationError
from indoorgnss.io.sources import SampleSource
from indoorgnss.receiver.block_processing import (
    BlockConfig,
    block_spans,
    correlate_segments,
    correlate_stream,
    estimate_blocks,
    grid_false_alarm_threshold,
    replica_open_loop,
)
from indoorgnss.sim.tone_signal import ToneSatellite, ToneSignalConfig, synthesize_tone_signal
from oracles.acquisition_reference import ca_code

FS = 5e6
IF = 0.42e6


def read(x):
    """A reader (first, count) -> samples over the array x."""
    return lambda first, count: x[first : first + count]


def test_defaults_are_table_5_2_and_bad_values_are_refused():
    config = BlockConfig()
    assert (
        config.coherent_s,
        config.doppler_span_hz,
        config.doppler_step_hz,
        config.code_span_chips,
        config.code_step_chips,
    ) == (0.1, 10.0, 0.2, 0.24, 0.02)
    assert len(config.doppler_offsets_hz) == 101 and config.doppler_offsets_hz[0] == pytest.approx(-10.0)
    # 5-ms sub-blocks lose sinc²(10 Hz · 5 ms) = 0.036 dB at the grid's edge; 6 ms would lose 0.052 dB.
    assert config.subblock_periods == 5
    assert 10.5 < config.threshold() < 11.5
    for bad in [
        dict(coherent_s=0.01),
        dict(coherent_s=0.6),
        dict(code_span_chips=1.0),
        dict(doppler_step_hz=0),
        dict(rate_hz=0),
        dict(false_alarm_probability=1.0),
    ]:
        with pytest.raises(ConfigurationError):
            BlockConfig(**bad)


def _signal(satellites, seconds, noise_seed, noise_sigma=1.0):
    """Satellites (bits fixed by seed 1) plus independent complex white noise of the given seed."""
    clean = synthesize_tone_signal(satellites, ToneSignalConfig(fs_hz=FS, if_hz=IF, noise_sigma=0.0, seed=1), seconds)
    rng = np.random.default_rng(noise_seed)
    noise = (rng.standard_normal(clean.size) + 1j * rng.standard_normal(clean.size)) * (noise_sigma / math.sqrt(2))
    return (clean + noise).astype(np.complex64)


def test_comb_equals_direct_numpy_correlation():
    """The bank against numpy on its definition: the IF mixing at each sample times the replica's residual
    carrier (its frequency less the IF) at the centre of the sample's chip (the two-stage wipe-off whose
    loss against the exact carrier the Rust tests check against theory)."""
    x = _signal([ToneSatellite(9, 800.0, 200.3, 45.0)], 0.004, noise_seed=3)
    replica = replica_open_loop(9, 790.0, 200.1, FS, IF, x.size)
    config = BlockConfig(code_span_chips=0.1, code_step_chips=0.05)
    (out,) = correlate_segments([x], 0, replica, 0, len(replica.start_sample), FS, config)
    code = np.array(ca_code(9), dtype=np.float64)
    step = replica.code_rate_cps[0] / FS
    start = int(replica.start_sample[0])
    for k, epoch in enumerate(out.epoch_sample):
        n = np.arange(math.ceil(epoch), math.ceil(epoch) + out.samples[k])
        centre = epoch + (np.floor((n - epoch) * step) + 0.5) / step
        cycles = (
            (IF * n + (replica.carrier_freq_hz[0] - IF) * (centre - start)) / FS
            + replica.carrier_cycles[0]
            - IF * start / FS
        )
        wiped = x[n].astype(np.complex128) * np.exp(-2j * np.pi * cycles)
        for j, delta in enumerate(out.offsets_chips):
            chips = np.floor((n - epoch) * step - delta).astype(int) % 1023
            direct = np.sum(wiped * code[chips])
            assert abs(out.values[k, j] - direct) < 0.05 + 1e-4 * abs(direct), (k, delta)
        for j, shift in enumerate(_core.block_quiet_shifts(9)):
            chips = (np.floor((n - epoch) * step).astype(int) + shift) % 1023
            assert abs(out.noise[k, j] - np.sum(wiped * code[chips])) < 0.05


def test_open_loop_segments_start_at_code_epochs():
    replica = replica_open_loop(5, -1234.0, 345.6, FS, IF, int(2.5 * FS), segment_s=1.0)
    step = replica.code_rate_cps[0] / FS
    assert len(replica.start_sample) == 3
    assert np.all((replica.code_phase_chips >= 0) & (replica.code_phase_chips < step))
    # The epoch of code period k lies 345.6 chips (at the code rate) plus k periods after sample 0.
    epoch0 = replica.start_sample[0] - replica.code_phase_chips[0] / step
    assert epoch0 == pytest.approx(345.6 / step, abs=1e-6)


def test_blocks_sit_on_the_epoch_grid_and_skip_unusable_periods():
    mid = (np.arange(2000) + 0.5) * 1e-3 + 0.0123
    usable = np.ones(2000, bool)
    usable[1000] = False
    spans = block_spans(mid, usable, BlockConfig())
    assert np.allclose(
        spans.time_s, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9]
    )
    assert set(spans.periods) == {100}
    start = block_spans(mid, usable, BlockConfig(coherent_s=0.04, rate_hz=25), from_start=True)
    assert start.first_period.iloc[0] == 0 and start.time_s.iloc[0] == pytest.approx(0.0123 + 0.02)


@pytest.fixture(scope="module")
def tone_blocks():
    """2 s of one satellite at the reference (50 dB-Hz) and at the rover (2.3 Hz higher, 0.07 chip later,
    `cn0` dB-Hz), independent noise; the replica is open loop and 4 Hz off the true Doppler."""
    doppler, delay = 1500.0, 123.4
    seconds = 2.0
    reference = _signal([ToneSatellite(12, doppler, delay, 50.0, 0.5)], seconds, noise_seed=11)
    results = {}
    for cn0 in (40.0, 30.0, -100.0):
        rover = _signal([ToneSatellite(12, doppler + 2.3, delay + 0.07, cn0, -1.0)], seconds, noise_seed=12)
        replica = replica_open_loop(12, doppler - 4.0, delay, FS, IF, reference.size)
        config = BlockConfig(false_alarm_probability=1e-3)
        ref_table = correlate_stream(read(reference), replica, FS, config)
        rov_table = correlate_stream(read(rover), replica, FS, config)
        results[cn0] = estimate_blocks(rov_table, ref_table, replica, FS, config)
    return results


def test_blocks_recover_the_differential_doppler_code_delay_and_cn0(tone_blocks):
    blocks = tone_blocks[40.0]
    assert len(blocks) == 19 and blocks.detected.all()
    # Eq 3-7 at 40 dB-Hz over 100 ms: 0.123 Hz; the mean of 19 blocks is within 4 sigma of 2.3 Hz.
    sigma = math.sqrt(6 / (0.1**3 * 1e4)) / (2 * math.pi)
    assert abs(blocks.differential_doppler_hz.mean() - 2.3) < 4 * sigma / math.sqrt(len(blocks))
    assert blocks.differential_doppler_hz.std() < 1.5 * sigma
    assert abs(blocks.differential_code_chips.mean() - 0.07) < 0.005
    assert abs(blocks.cn0_dbhz.mean() - 40.0) < 0.5
    assert abs(blocks.reference_cn0_dbhz.mean() - 50.0) < 0.5
    # The rover's absolute Doppler is the reference's plus f_rr; the reference's here is the replica's.
    assert np.allclose(blocks.doppler_hz, blocks.reference_doppler_hz + blocks.differential_doppler_hz)
    assert np.allclose(blocks.reference_doppler_hz, 1496.0)


def test_weak_rover_is_still_detected_and_noise_is_not(tone_blocks):
    assert tone_blocks[30.0].detected.mean() == 1.0
    assert abs(tone_blocks[30.0].cn0_dbhz.mean() - 30.0) < 1.0
    noise = tone_blocks[-100.0]
    assert noise.detected.sum() <= 1  # pfa 1e-3 over 19 blocks: P(≥ 2) < 2e-4


@pytest.mark.parametrize(
    "coherent_s, code_step, pfa", [(0.1, 0.02, 0.01), (0.05, 0.05, 0.01), (0.2, 0.02, 0.01), (0.1, 0.02, 0.001)]
)
def test_the_closed_form_threshold_matches_a_monte_carlo_of_the_grid(coherent_s, code_step, pfa):
    """The Rice/Pickands closed form against max(4000, 10/P_fa) noise blocks through the search (fitted
    tail, at least 10 exceedances at P_fa): within 0.3 of a level, i.e. a false-alarm probability within a
    factor e^0.3 = 1.35."""
    config = BlockConfig(coherent_s=coherent_s, code_step_chips=code_step, false_alarm_probability=pfa)
    simulated = grid_false_alarm_threshold(
        coherent_s,
        config.doppler_span_hz,
        config.doppler_step_hz,
        config.code_span_chips,
        code_step,
        config.subblock_periods,
        pfa,
        trials=max(4000, int(10 / pfa)),
    )
    assert abs(config.threshold() - simulated) < 0.3, (config.threshold(), simulated)


class _ArraySource(SampleSource):
    """An in-memory stream: the SampleSource that process_rover reads."""

    def __init__(self, samples):
        self.samples, self.fs_hz, self.if_hz, self.sample_count = samples, FS, IF, samples.size

    def read_samples(self, first, count):
        return self.samples[first : first + count]


def test_streamed_processing_equals_processing_at_once():
    """process_rover reads both streams a window at a time for every satellite and keeps only the periods
    its next blocks need; the blocks are those of correlating each satellite's whole recording at once.
    The bank's f32 sums of the mixed-down samples run from the start of each stretch it reads, so the two
    round differently (1e-6 of the sums): the estimates agree to 1e-4 of their values or 1e-3 in their
    units (Hz, chips, dB-Hz), below 1% of their standard deviations here; everything else exactly."""
    from indoorgnss.receiver.block_processing import correlate_streams, flag_cross_correlation, process_rover

    sats = [ToneSatellite(12, 1500.0, 123.4, 50.0, 0.5), ToneSatellite(5, -800.0, 700.1, 48.0, 1.0)]
    reference = _signal(sats, 2.5, noise_seed=21)
    rover = _signal([ToneSatellite(12, 1502.0, 123.5, 35.0), ToneSatellite(5, -801.0, 700.0, 30.0)], 2.5, noise_seed=22)
    replicas = {
        s.prn: replica_open_loop(s.prn, s.doppler_hz + 3.0, s.code_phase_chips, FS, IF, reference.size) for s in sats
    }
    config = BlockConfig(chunk_s=0.07, rate_hz=20.0)
    streamed = process_rover(_ArraySource(reference), _ArraySource(rover), replicas, config)
    at_once = []
    for replica in replicas.values():
        ref_table, rov_table = correlate_streams([read(reference), read(rover)], replica, FS, config)
        at_once.append(estimate_blocks(rov_table, ref_table, replica, FS, config))
    at_once = flag_cross_correlation(pd.concat(at_once, ignore_index=True), config)
    assert len(streamed) == len(at_once) == 2 * 47  # blocks every 50 ms, 100 ms long, in 2.5 s
    pd.testing.assert_frame_equal(
        streamed.reset_index(drop=True),
        at_once.sort_values(["prn", "receiver_time_s"]).reset_index(drop=True),
        check_exact=False,
        rtol=1e-4,
        atol=1e-3,
    )


def test_cross_correlation_flag_names_the_strongest_audible_satellite_within_reach():
    """Per epoch, a block is flagged with the strongest other satellite whose Doppler difference modulo 1 kHz
    is within the reach (span + max(5/T_c, 60 Hz)) and whose C/N0 less 23.9 dB over T_c reaches 0 dB; checked
    against a direct loop over the epochs on random blocks (uneven epochs, missing C/N0)."""
    from indoorgnss.receiver.block_processing import GOLD_CROSS_CORRELATION_DB, flag_cross_correlation

    rng = np.random.default_rng(4)
    config = BlockConfig()
    rows = []
    for epoch in range(40):
        for prn in rng.choice(np.arange(1, 33), size=rng.integers(1, 10), replace=False):
            rows.append(
                {
                    "prn": int(prn),
                    "receiver_time_s": 0.1 * epoch,
                    "reference_doppler_hz": rng.uniform(-4000, 4000),
                    "cn0_dbhz": np.nan if rng.random() < 0.1 else rng.uniform(10, 50),
                }
            )
    blocks = pd.DataFrame(rows).sample(frac=1.0, random_state=1).reset_index(drop=True)
    # Put some lines within reach: copy Dopplers across satellites of an epoch, shifted by whole kHz.
    for _, group in blocks.groupby("receiver_time_s"):
        if len(group) > 2:
            blocks.loc[group.index[1], "reference_doppler_hz"] = (
                blocks.loc[group.index[0], "reference_doppler_hz"] + 1000 + 30
            )
    flagged = flag_cross_correlation(blocks, config)
    reach = config.doppler_span_hz + max(5 / config.coherent_s, 60)
    floor = GOLD_CROSS_CORRELATION_DB - 10 * np.log10(config.coherent_s)
    expected = []
    for i, row in blocks.iterrows():
        best, best_cn0 = 0, -np.inf
        for j, other in blocks[blocks.receiver_time_s == row.receiver_time_s].iterrows():
            beat = abs((row.reference_doppler_hz - other.reference_doppler_hz + 500) % 1000 - 500)
            if j != i and beat <= reach and other.cn0_dbhz >= floor and other.cn0_dbhz > best_cn0:
                best, best_cn0 = other.prn, other.cn0_dbhz
        expected.append(best)
    assert (flagged.cross_correlation_prn.to_numpy() == np.array(expected)).all()
    assert (flagged.cross_correlation_prn > 0).sum() >= 10
