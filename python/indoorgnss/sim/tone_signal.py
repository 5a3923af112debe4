"""A minimal GPS L1 C/A signal generator for tests, benchmarks and the demo (Rust `synthesize_tone`):
satellites with constant Doppler, code delay and C/N0 in complex white Gaussian noise, with optional
LNAV-rate random data bits.

The noise has variance `noise_sigma`² per complex sample, so N0 = σ²/fs and each satellite's power is
C = 10^(C/N0/10)·N0. The same seed gives the same samples, and a signal made in pieces equals the
signal made at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from indoorgnss.errors import ConfigurationError
from indoorgnss.gnss.constants import CA_CODE_LENGTH_CHIPS


@dataclass(frozen=True)
class ToneSatellite:
    """One satellite of a tone signal."""

    prn: int
    doppler_hz: float
    code_phase_chips: float
    """Code delay at the first sample, chips (the code epoch begins this many chips later)."""
    cn0_dbhz: float
    carrier_phase_rad: float = 0.0
    with_data: bool = True


@dataclass(frozen=True)
class ToneSignalConfig:
    """Sampling and noise of a tone signal."""

    fs_hz: float = 5e6
    if_hz: float = 0.42e6
    noise_sigma: float = 1.0
    seed: int = 1


def synthesize_tone_signal(
    satellites: list[ToneSatellite],
    config: ToneSignalConfig = ToneSignalConfig(),
    duration_s: float = 0.01,
    *,
    first_sample: int = 0,
) -> np.ndarray:
    """Complex64 samples of `duration_s` seconds of the satellites in white noise, from `first_sample`."""
    from indoorgnss import _core

    if duration_s <= 0:
        raise ConfigurationError(f"the duration must be positive, not {duration_s} s")
    count = int(round(duration_s * config.fs_hz))
    return _core.synthesize_tone(
        {
            "prn": np.array([s.prn for s in satellites], dtype=np.uint8),
            "doppler_hz": np.array([s.doppler_hz for s in satellites], dtype=np.float64),
            "code_phase_chips": np.array([s.code_phase_chips for s in satellites], dtype=np.float64),
            "cn0_dbhz": np.array([s.cn0_dbhz for s in satellites], dtype=np.float64),
            "carrier_phase_rad": np.array([s.carrier_phase_rad for s in satellites], dtype=np.float64),
            "with_data": np.array([s.with_data for s in satellites], dtype=bool),
        },
        {
            "fs_hz": float(config.fs_hz),
            "if_hz": float(config.if_hz),
            "noise_sigma": float(config.noise_sigma),
            "seed": int(config.seed),
        },
        int(first_sample),
        count,
    )


def random_satellites(
    count: int, cn0_dbhz: float, seed: int, doppler_halfwidth_hz: float = 5000.0
) -> list[ToneSatellite]:
    """`count` distinct PRNs with uniformly random Doppler, code delay and carrier phase."""
    rng = np.random.default_rng(seed)
    prns = rng.choice(np.arange(1, 33), size=count, replace=False)
    return [
        ToneSatellite(
            prn=int(prn),
            doppler_hz=float(rng.uniform(-doppler_halfwidth_hz, doppler_halfwidth_hz)),
            code_phase_chips=float(rng.uniform(0, CA_CODE_LENGTH_CHIPS)),
            cn0_dbhz=cn0_dbhz,
            carrier_phase_rad=float(rng.uniform(0, 2 * np.pi)),
        )
        for prn in prns
    ]
