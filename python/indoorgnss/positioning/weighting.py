"""The three observation weighting models of the thesis (Section 3.4 and 5.1.2, Table 5.3).

The variance of an observation is sigma^2 * Q, with sigma the standard deviation at the zenith (Table 5.3:
5 m for pseudoranges, 0.2 Hz for Doppler) and the cofactor Q of one model:

- identical (Equation 5-2): Q = 1;
- elevation (Equation 5-4): Q = 1 / sin^2(E);
- C/N0, power dependent (Equation 5-6): Q = (C/N0)_zenith / (C/N0), C/N0 as a linear ratio (Hz), so that
  the variance is inversely proportional to the signal power as in Equations 3-7 and 4-11;
  (C/N0)_zenith = 50 dB-Hz.

Elevations below 1 degree are taken as 1 degree in the elevation model, to keep Q finite.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from indoorgnss.errors import ConfigurationError


class WeightingModel(str, Enum):
    """Which cofactor model weights the observations (thesis Equations 5-2, 5-4, 5-6)."""

    IDENTICAL = "identical"
    ELEVATION = "elevation"
    CN0 = "cn0"


@dataclass(frozen=True)
class WeightingConfig:
    """Weighting model and its parameters; defaults are the thesis' Table 5.3 and Section 5.1.2."""

    model: WeightingModel = WeightingModel.IDENTICAL
    sigma_pseudorange_m: float = 5.0
    sigma_doppler_hz: float = 0.2
    cn0_zenith_dbhz: float = 50.0

    def __post_init__(self):
        object.__setattr__(self, "model", parse_model(self.model))
        if self.sigma_pseudorange_m <= 0 or self.sigma_doppler_hz <= 0:
            raise ConfigurationError("the zenith standard deviations must be positive (m, Hz)")


def parse_model(name) -> WeightingModel:
    """The WeightingModel of a name ('identical', 'elevation', 'cn0') or of a WeightingModel."""
    try:
        return WeightingModel(name)
    except ValueError:
        raise ConfigurationError(f"unknown weighting model {name!r}: expected identical, elevation or cn0") from None


def cofactor(model, elevation_rad, cn0_dbhz, cn0_zenith_dbhz: float = 50.0) -> np.ndarray:
    """Cofactors Q of observations under a model: 1 (Eq 5-2), 1/sin^2 E (Eq 5-4) or
    (C/N0)_zenith / (C/N0) with linear C/N0 (Eq 5-6). Arrays of elevations (rad) and C/N0 (dB-Hz)."""
    model = parse_model(model)
    elevation = np.asarray(elevation_rad, dtype=float)
    cn0 = np.asarray(cn0_dbhz, dtype=float)
    shape = np.broadcast(elevation, cn0).shape
    if model is WeightingModel.IDENTICAL:
        return np.ones(shape)
    if model is WeightingModel.ELEVATION:
        return np.broadcast_to(1.0 / np.sin(np.clip(elevation, np.radians(1.0), None)) ** 2, shape).copy()
    return np.broadcast_to(10.0 ** ((cn0_zenith_dbhz - cn0) / 10.0), shape).copy()


def pseudorange_variance_m2(config: WeightingConfig, elevation_rad, cn0_dbhz) -> np.ndarray:
    """Pseudorange variances sigma^2 Q (m^2) of thesis Equations 5-1, 5-3, 5-5."""
    return config.sigma_pseudorange_m**2 * cofactor(config.model, elevation_rad, cn0_dbhz, config.cn0_zenith_dbhz)


def doppler_variance_hz2(config: WeightingConfig, elevation_rad, cn0_dbhz) -> np.ndarray:
    """Doppler variances sigma^2 Q (Hz^2) of thesis Equations 5-1, 5-3, 5-5."""
    return config.sigma_doppler_hz**2 * cofactor(config.model, elevation_rad, cn0_dbhz, config.cn0_zenith_dbhz)
