"""The attitude convention of thesis Equations 2-11 to 2-14: axes, the product of elementary frame
rotations, the matrix-to-angles round trip and the Euler-rate/body-rate pair."""

from __future__ import annotations

import numpy as np

from indoorgnss.gnss.attitude import (
    attitude_from_matrix,
    body_rate_from_euler_rates,
    body_to_level_matrix,
    euler_rates_from_body_rate,
)


def test_attitude_convention_axes():
    # yaw 90 deg: forward (y body) points east; pitch up: forward has an up component; roll: right side down.
    r = body_to_level_matrix([0.0, 0.0, np.pi / 2])
    np.testing.assert_allclose(r[:, 1], [1, 0, 0], atol=1e-12)
    r = body_to_level_matrix([0.0, np.radians(10), 0.0])
    assert r[2, 1] > 0
    r = body_to_level_matrix([np.radians(10), 0.0, 0.0])
    assert r[2, 0] < 0  # the right (x) axis dips

    # R3(yaw) R1(-pitch) R2(-roll) with frame rotations, multiplied by hand here.
    def r1(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[1, 0, 0], [0, c, s], [0, -s, c]])

    def r2(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])

    def r3(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])

    roll, pitch, yaw = 0.2, -0.3, 2.5
    np.testing.assert_allclose(body_to_level_matrix([roll, pitch, yaw]), r3(yaw) @ r1(-pitch) @ r2(-roll), atol=1e-12)


def test_attitude_round_trip_and_rates():
    rng = np.random.default_rng(1)
    att = np.column_stack([rng.uniform(-1, 1, 50), rng.uniform(-1.2, 1.2, 50), rng.uniform(-3, 3, 50)])
    np.testing.assert_allclose(attitude_from_matrix(body_to_level_matrix(att)), att, atol=1e-12)
    rates = rng.normal(size=(50, 3))
    np.testing.assert_allclose(
        euler_rates_from_body_rate(att, body_rate_from_euler_rates(att, rates)), rates, atol=1e-10
    )
