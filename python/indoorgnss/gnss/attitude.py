"""Attitude: the body-to-local-level rotation R_b^l and roll, pitch, yaw (thesis Section 2.2.1 and
Equations 2-11 to 2-14), and the relation between Euler-angle rates and the body angular rate.

Conventions (DESIGN.md):

- the local-level frame l is East-North-Up; the body frame b is x right, y forward, z up;
- ``R_b^l = R3(yaw) R1(-pitch) R2(-roll)`` (Equation 2-11) with the *frame* (passive) elementary
  rotations ``R1(a) = [[1,0,0],[0,c,s],[0,-s,c]]``, ``R2(a) = [[c,0,-s],[0,1,0],[s,0,c]]``,
  ``R3(a) = [[c,s,0],[-s,c,0],[0,0,1]]``. Then ``roll = -atan(R31/R33)`` (Equation 2-12) and
  ``yaw = atan2(R12, R22)`` (Equation 2-14) hold exactly, and ``pitch = +asin(R32)``: the printed
  Equation 2-13 has a minus sign that contradicts Equation 2-11 (see ``attitude_from_matrix``).
- So: **yaw** is the azimuth of the forward (y) axis, clockwise from north seen from above (north 0,
  east +pi/2); **pitch** is positive nose (y axis) up; **roll** is positive right side (x axis) down.
- The body rate here is omega_lb^b, the body's rate relative to the l-frame in body axes
  (``dR_b^l/dt = R_b^l [omega x]``); an IMU measures omega_ib^b, which adds the Earth and transport
  rates (``indoorgnss.gnss.earth``).

Angles are radians; arrays carry roll, pitch, yaw (or the three rate components) in the last axis.
"""

from __future__ import annotations

import numpy as np


def body_to_level_matrix(attitude_rad) -> np.ndarray:
    """R_b^l (..., 3, 3) of roll, pitch, yaw (rad) in the last axis (thesis Equation 2-11)."""
    att = np.asarray(attitude_rad, dtype=float)
    roll, pitch, yaw = att[..., 0], att[..., 1], att[..., 2]
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    r = np.empty(att.shape[:-1] + (3, 3))
    # R3(yaw) R1(-pitch) R2(-roll), passive elementary rotations, multiplied out.
    r[..., 0, 0] = cy * cr + sy * sp * sr
    r[..., 0, 1] = sy * cp
    r[..., 0, 2] = cy * sr - sy * sp * cr
    r[..., 1, 0] = -sy * cr + cy * sp * sr
    r[..., 1, 1] = cy * cp
    r[..., 1, 2] = -sy * sr - cy * sp * cr
    r[..., 2, 0] = -cp * sr
    r[..., 2, 1] = sp
    r[..., 2, 2] = cp * cr
    return r


def attitude_from_matrix(r_b_l) -> np.ndarray:
    """Roll, pitch, yaw (rad; yaw wrapped to (-pi, pi]) of R_b^l (..., 3, 3).

    roll = -atan2(R31, R33) (Equation 2-12), yaw = atan2(R12, R22) (Equation 2-14) and
    pitch = asin(R32): the thesis prints Equation 2-13 as -asin(R32), which would invert the pitch of
    its own Equation 2-11; the sign here is the one that makes 2-11 and 2-12..2-14 a consistent pair.
    """
    r = np.asarray(r_b_l, dtype=float)
    roll = -np.arctan2(r[..., 2, 0], r[..., 2, 2])
    pitch = np.arcsin(np.clip(r[..., 2, 1], -1.0, 1.0))
    yaw = np.arctan2(r[..., 0, 1], r[..., 1, 1])
    return np.stack([roll, pitch, yaw], axis=-1)


def body_rate_from_euler_rates(attitude_rad, euler_rates_radps) -> np.ndarray:
    """omega_lb^b (..., 3) in body axes from roll, pitch, yaw (rad) and their time derivatives (rad/s)."""
    att = np.asarray(attitude_rad, dtype=float)
    d = np.asarray(euler_rates_radps, dtype=float)
    roll, pitch = att[..., 0], att[..., 1]
    droll, dpitch, dyaw = d[..., 0], d[..., 1], d[..., 2]
    cr, sr, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch)
    wx = cr * dpitch + sr * cp * dyaw
    wy = droll - sp * dyaw
    wz = sr * dpitch - cr * cp * dyaw
    return np.stack([wx, wy, wz], axis=-1)


def euler_rates_from_body_rate(attitude_rad, body_rate_radps) -> np.ndarray:
    """Inverse of ``body_rate_from_euler_rates`` (singular at pitch = +-90 deg)."""
    att = np.asarray(attitude_rad, dtype=float)
    w = np.asarray(body_rate_radps, dtype=float)
    roll, pitch = att[..., 0], att[..., 1]
    cr, sr, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch)
    wx, wy, wz = w[..., 0], w[..., 1], w[..., 2]
    dpitch = cr * wx + sr * wz
    dyaw = (sr * wx - cr * wz) / cp
    droll = wy + sp * dyaw
    return np.stack([droll, dpitch, dyaw], axis=-1)
