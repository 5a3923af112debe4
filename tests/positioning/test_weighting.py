"""The thesis' weighting models (Equations 5-2, 5-4, 5-6; Table 5.3)."""

import numpy as np
import pytest

from indoorgnss.errors import ConfigurationError
from indoorgnss.positioning.weighting import (
    WeightingConfig,
    WeightingModel,
    cofactor,
    doppler_variance_hz2,
    pseudorange_variance_m2,
)


def test_defaults_are_table_5_3():
    config = WeightingConfig()
    assert (config.sigma_pseudorange_m, config.sigma_doppler_hz, config.cn0_zenith_dbhz) == (5.0, 0.2, 50.0)
    assert config.model is WeightingModel.IDENTICAL


def test_cofactors():
    elevation = np.radians([90.0, 30.0, 10.0])
    cn0 = np.array([50.0, 40.0, 30.0])
    np.testing.assert_allclose(cofactor("identical", elevation, cn0), 1.0)
    np.testing.assert_allclose(cofactor("elevation", elevation, cn0), 1 / np.sin(elevation) ** 2)  # 1, 4, 33.2
    np.testing.assert_allclose(cofactor("cn0", elevation, cn0), [1.0, 10.0, 100.0])  # 10 dB less is 10x the variance


def test_variances_scale_with_sigma():
    config = WeightingConfig("elevation", sigma_pseudorange_m=3.0, sigma_doppler_hz=0.5)
    assert pseudorange_variance_m2(config, np.radians(30.0), 45.0) == pytest.approx(9.0 * 4.0)
    assert doppler_variance_hz2(config, np.radians(30.0), 45.0) == pytest.approx(0.25 * 4.0)


def test_bad_configuration():
    with pytest.raises(ConfigurationError, match="weighting model"):
        WeightingConfig("snr")
    with pytest.raises(ConfigurationError):
        WeightingConfig(sigma_pseudorange_m=0.0)
