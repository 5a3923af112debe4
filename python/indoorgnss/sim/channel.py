"""The simulator's signal power and indoor channel: open-sky C/N0 versus elevation, environments
(insertion loss, Rician fading from a field of scatterers fixed in space, blocked direct paths and
non-line-of-sight secondary paths) and the carrier phase wind-up of a rotating antenna.

Gains are complex amplitude factors relative to the line-of-sight (LOS) signal *after* the satellite's
insertion loss, whose carrier phase already follows the geometric range to the antenna. A scattered
path arriving from unit direction u_i (ENU, pointing from the antenna towards where the path comes from)
differs from the LOS (direction u_s, towards the satellite) by the extra phase
2 pi / lambda (u_i - u_s) . r + phi_i at antenna position r; the path's carrier phase advances when the
antenna moves towards where it comes from, as DESIGN.md's "Doppler positive when the range shrinks".
So the fading is a deterministic function of where the antenna is: constant for a static antenna,
periodic for a turntable, and as fast as |u_i - u_s| v / lambda (at most 2 v / lambda relative to the
LOS; the scattered field's own Doppler spread about a static antenna is v / lambda) for speed v.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from indoorgnss.gnss.constants import GPS_L1_WAVELENGTH_M

# --------------------------------------------------------------------------------------------------
# Open-sky C/N0 versus elevation
# --------------------------------------------------------------------------------------------------


class OpenSkyCn0Model(BaseModel):
    """C/N0 of an outdoor antenna versus elevation:
    cn0 = zenith_cn0_dbhz - horizon_drop_db * (1 - sin(elevation)) ** drop_exponent,
    a smooth antenna-gain-like curve, flat near zenith and falling towards the horizon.

    The defaults are the least-squares fit to the reference-antenna columns of thesis Tables 5.5 and 5.9
    (17 satellites, elevations 14-83 deg; residual RMS 0.65 dB; ``tests/sim/test_channel.py`` refits).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)
    zenith_cn0_dbhz: float = Field(52.72, description="C/N0 at 90 deg elevation, dB-Hz")
    horizon_drop_db: float = Field(18.15, ge=0.0, description="C/N0 at zenith minus C/N0 at 0 deg elevation, dB")
    drop_exponent: float = Field(1.31, gt=0.0, description="exponent of (1 - sin elevation), dimensionless")
    minimum_elevation_deg: float = Field(0.0, description="elevations below this are evaluated at it, deg")


def open_sky_cn0_dbhz(elevation_deg, model: OpenSkyCn0Model | None = None):
    """Open-sky C/N0 (dB-Hz) at ``elevation_deg`` (scalar or array) under ``model`` (default fit)."""
    model = model or OpenSkyCn0Model()
    el = np.radians(np.clip(np.asarray(elevation_deg, dtype=float), model.minimum_elevation_deg, 90.0))
    value = model.zenith_cn0_dbhz - model.horizon_drop_db * (1.0 - np.sin(el)) ** model.drop_exponent
    return float(value) if np.ndim(value) == 0 else value


# --------------------------------------------------------------------------------------------------
# Environments
# --------------------------------------------------------------------------------------------------


class Environment(BaseModel):
    """Statistics of an antenna's surroundings, from which each satellite's channel is drawn.

    Insertion loss: per satellite, normal with mean ``insertion_loss_db`` and standard deviation
    ``insertion_loss_spread_db`` (clipped at 0 dB); it is the loss of the *mean* power, the fading has
    unit mean power on top of it. Fading: Rician with factor ``rician_k_db`` (LOS power over scattered
    power), the scattered power spread over ``scatterer_count`` plane waves fixed in space, a fraction
    ``satellite_cluster_fraction`` arriving near the satellite's direction and the rest near the horizon
    (walls, windows, furniture). A satellite's direct path is blocked with ``blocked_probability``: the
    direct gain is then ``blocked_extra_loss_db`` weaker and the satellite always has a secondary path.
    Otherwise a secondary (NLOS) path exists with ``nlos_probability``; its excess delay is uniform in
    ``nlos_excess_delay_m`` and its mean power ``nlos_relative_power_db`` relative to the unblocked
    direct path, Rayleigh-faded by its own ``nlos_scatterer_count`` waves clustered around a random
    horizontal direction (the reflecting wall).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)
    name: str = Field("outdoor", description="name of the environment")
    insertion_loss_db: float = Field(0.0, ge=0.0, description="mean insertion loss over satellites, dB")
    insertion_loss_spread_db: float = Field(
        0.0, ge=0.0, description="standard deviation of the insertion loss between satellites, dB"
    )
    rician_k_db: float = Field(25.0, description="Rician K-factor, LOS over scattered power, dB")
    scatterer_count: int = Field(8, ge=1, description="number of scattered plane waves (count)")
    satellite_cluster_fraction: float = Field(
        0.3, ge=0.0, le=1.0, description="fraction of scatterers near the satellite's direction (fraction)"
    )
    satellite_cluster_spread_deg: float = Field(20.0, ge=0.0, description="angular spread of that cluster, deg")
    horizon_elevation_spread_deg: float = Field(
        15.0, ge=0.0, description="elevation spread of the horizon scatterers, deg"
    )
    blocked_probability: float = Field(
        0.0, ge=0.0, le=1.0, description="probability that a satellite's direct path is blocked (probability)"
    )
    blocked_extra_loss_db: float = Field(15.0, ge=0.0, description="extra loss of a blocked direct path, dB")
    nlos_probability: float = Field(
        0.0, ge=0.0, le=1.0, description="probability that an unblocked satellite has a secondary path (probability)"
    )
    nlos_excess_delay_m: tuple[float, float] = Field(
        (2.0, 15.0), description="range (min, max) of the secondary path's excess delay, m"
    )
    nlos_relative_power_db: float = Field(
        -6.0, description="mean power of the secondary path relative to the unblocked direct path, dB"
    )
    nlos_scatterer_count: int = Field(
        8, ge=1, description="number of plane waves of the secondary path's field (count)"
    )
    nlos_cluster_spread_deg: float = Field(
        15.0, ge=0.0, description="angular spread of the secondary path's waves, deg"
    )


ENVIRONMENTS: dict[str, Environment] = {
    # Open sky: no loss; a weak ground/nearby-object multipath (K = 25 dB: +-0.5 dB), no NLOS.
    "outdoor": Environment(name="outdoor"),
    # An ideal line of sight: no loss, no fading, no secondary path (the reference-rover Cramér-Rao tests).
    "line-of-sight": Environment(name="line-of-sight", rician_k_db=float("inf")),
    # Wooden-frame house, main floor: thesis Table 5.5 gives a mean reference-minus-rover C/N0 of 7 dB
    # (per-satellite values 6.0-8.0 dB, standard deviation 0.7 dB of time-averaged values; 1 dB allows
    # for the averaging). Light construction keeps a dominant direct path: K = 6 dB. Reflections
    # (appliances, walls) are short: 2-15 m excess delay; blocked direct paths are rare.
    "residential": Environment(
        name="residential",
        insertion_loss_db=7.0,
        insertion_loss_spread_db=1.0,
        rician_k_db=6.0,
        scatterer_count=24,
        blocked_probability=0.05,
        nlos_probability=0.3,
        nlos_excess_delay_m=(2.0, 15.0),
        nlos_relative_power_db=-6.0,
    ),
    # Basement of that house: Table 5.9, 15.3 dB mean difference (the thesis quotes 16), standard
    # deviation 0.9 dB; signals enter through the floor above and basement windows, so the direct path
    # is weaker relative to the scattered field (K = 3 dB) and more often blocked.
    "basement": Environment(
        name="basement",
        insertion_loss_db=16.0,
        insertion_loss_spread_db=1.5,
        rician_k_db=3.0,
        scatterer_count=32,
        blocked_probability=0.15,
        nlos_probability=0.5,
        nlos_excess_delay_m=(3.0, 25.0),
        nlos_relative_power_db=-4.0,
    ),
    # Concrete office building with metal-coated windows (the thesis' NavLab, Section 4.3.1): about
    # 25 dB insertion loss (Figure 4-4); a harsh multipath environment, near-Rayleigh (K = 0 dB), wide
    # spread between satellites (some come through windows), many blocked direct paths and long
    # reflections (5-60 m) off neighbouring structures.
    "concrete": Environment(
        name="concrete",
        insertion_loss_db=25.0,
        insertion_loss_spread_db=3.0,
        rician_k_db=0.0,
        scatterer_count=48,
        blocked_probability=0.3,
        nlos_probability=0.7,
        nlos_excess_delay_m=(5.0, 60.0),
        nlos_relative_power_db=-3.0,
    ),
}


# --------------------------------------------------------------------------------------------------
# Per-satellite channel
# --------------------------------------------------------------------------------------------------


def unit_vector_enu(azimuth_rad, elevation_rad) -> np.ndarray:
    """ENU unit vectors (..., 3) towards azimuth (clockwise from north) and elevation, radians."""
    az, el = np.asarray(azimuth_rad, float), np.asarray(elevation_rad, float)
    return np.stack([np.cos(el) * np.sin(az), np.cos(el) * np.cos(az), np.sin(el)], axis=-1)


def _field(position_enu_m, directions, amplitudes, phases, reference_direction, chunk: int = 65536) -> np.ndarray:
    """sum_i a_i exp(j (2 pi / lambda (u_i - u_s) . r + phi_i)) at positions (n, 3)."""
    r = np.atleast_2d(np.asarray(position_enu_m, dtype=float))
    k = 2 * np.pi / GPS_L1_WAVELENGTH_M
    rel = (directions - reference_direction).T * k  # (3, N)
    out = np.empty(len(r), dtype=complex)
    for start in range(0, len(r), chunk):
        block = r[start : start + chunk] @ rel + phases
        out[start : start + chunk] = np.exp(1j * block) @ amplitudes
    return out


@dataclass(frozen=True)
class SatelliteChannel:
    """The channel of one (antenna, PRN): built by ``make_channel``.

    insertion_loss_db: this satellite's loss of mean power (not included in the gains);
    amplitude_scale: 10 ** (-insertion_loss_db / 20), the factor that takes the open-sky amplitude to
    the indoor one; rician_k: linear K; satellite_direction_enu (3,); scatterer_directions_enu (N, 3),
    scatterer_amplitudes (N,) with sum of squares 1, scatterer_phases_rad (N,); blocked; blocked_gain
    (linear amplitude factor of the direct path, 1 when not blocked); nlos_excess_delay_m (None: no
    secondary path), nlos_amplitude (linear, relative to the unblocked direct path), and the secondary
    field's nlos_directions_enu, nlos_amplitudes, nlos_phases_rad.
    """

    environment: str
    prn: int
    antenna_id: int | str
    insertion_loss_db: float
    rician_k: float
    satellite_direction_enu: np.ndarray
    scatterer_directions_enu: np.ndarray
    scatterer_amplitudes: np.ndarray
    scatterer_phases_rad: np.ndarray
    blocked: bool
    blocked_gain: float
    nlos_excess_delay_m: float | None
    nlos_amplitude: float
    nlos_directions_enu: np.ndarray
    nlos_amplitudes: np.ndarray
    nlos_phases_rad: np.ndarray

    @property
    def amplitude_scale(self) -> float:
        """10 ** (-insertion_loss_db / 20): open-sky amplitude to mean indoor amplitude."""
        return float(10 ** (-self.insertion_loss_db / 20))

    @property
    def has_nlos(self) -> bool:
        return self.nlos_excess_delay_m is not None

    def diffuse_field(self, position_enu_m) -> np.ndarray:
        """The scattered part alone, sum a_i exp(j(...)), unit mean power (n,)."""
        return _field(
            position_enu_m,
            self.scatterer_directions_enu,
            self.scatterer_amplitudes,
            self.scatterer_phases_rad,
            self.satellite_direction_enu,
        )

    def direct_gain(self, position_enu_m) -> np.ndarray:
        """Complex gain (n,) of the direct signal at antenna positions (n, 3) ENU m:
        blocked_gain * (sqrt(K/(K+1)) + sqrt(1/(K+1)) * diffuse_field), mean power blocked_gain**2."""
        k = self.rician_k
        los = np.sqrt(k / (k + 1.0)) if np.isfinite(k) else 1.0
        diffuse = np.sqrt(1.0 / (k + 1.0)) if np.isfinite(k) else 0.0
        return self.blocked_gain * (los + diffuse * self.diffuse_field(position_enu_m))

    def nlos_gain(self, position_enu_m) -> np.ndarray | None:
        """Complex gain (n,) of the secondary path relative to the unblocked direct path (its carrier
        phase offset is inside the random phases: delay only the code and data by nlos_excess_delay_m),
        or None when the satellite has no secondary path."""
        if self.nlos_excess_delay_m is None:
            return None
        return self.nlos_amplitude * _field(
            position_enu_m,
            self.nlos_directions_enu,
            self.nlos_amplitudes,
            self.nlos_phases_rad,
            self.satellite_direction_enu,
        )

    def direct_cn0_dbhz(self, open_sky_cn0_dbhz, position_enu_m) -> np.ndarray:
        """C/N0 (dB-Hz) of the direct signal at the positions: open sky - insertion loss + 20 log10 |gain|."""
        gain = np.abs(self.direct_gain(position_enu_m))
        with np.errstate(divide="ignore"):
            return np.asarray(open_sky_cn0_dbhz) - self.insertion_loss_db + 20 * np.log10(gain)


def _seed_words(environment: Environment, prn: int, seed: int, antenna_id) -> list[int]:
    ident = antenna_id if isinstance(antenna_id, int) else zlib.crc32(str(antenna_id).encode())
    return [int(seed) & 0xFFFFFFFF, int(prn), int(ident) & 0xFFFFFFFF, zlib.crc32(environment.name.encode())]


def _cluster(rng, count, azimuth_rad, elevation_rad, spread_rad):
    az = azimuth_rad + spread_rad * rng.standard_normal(count)
    el = np.clip(elevation_rad + 0.5 * spread_rad * rng.standard_normal(count), -np.pi / 2, np.pi / 2)
    return unit_vector_enu(az, el)


def _amplitudes(rng, count):
    power = rng.exponential(1.0, count)
    return np.sqrt(power / power.sum())


def make_channel(
    environment: Environment | str,
    prn: int,
    azimuth_deg: float,
    elevation_deg: float,
    seed: int = 0,
    antenna_id: int | str = 1,
) -> SatelliteChannel:
    """Draw the channel of satellite ``prn`` (at azimuth/elevation, deg) for one antenna in ``environment``
    (an ``Environment`` or a key of ``ENVIRONMENTS``). Deterministic for its arguments: the same
    (environment name, prn, seed, antenna_id) give the same draws; azimuth and elevation only orient them."""
    env = ENVIRONMENTS[environment] if isinstance(environment, str) else environment
    rng = np.random.default_rng(np.random.SeedSequence(_seed_words(env, prn, seed, antenna_id)))
    # Draw every random number in a fixed order, whatever the settings, so one change does not reshuffle the rest.
    loss = max(0.0, env.insertion_loss_db + env.insertion_loss_spread_db * rng.standard_normal())
    sat_az, sat_el = np.radians(azimuth_deg), np.radians(elevation_deg)
    u_s = unit_vector_enu(sat_az, sat_el)
    n = env.scatterer_count
    near_sat = rng.random(n) < env.satellite_cluster_fraction
    around_sat = _cluster(rng, n, sat_az, sat_el, np.radians(env.satellite_cluster_spread_deg))
    horizon = unit_vector_enu(
        rng.uniform(0, 2 * np.pi, n),
        np.clip(np.radians(env.horizon_elevation_spread_deg) * rng.standard_normal(n), -np.pi / 2, np.pi / 2),
    )
    directions = np.where(near_sat[:, None], around_sat, horizon)
    amplitudes = _amplitudes(rng, n)
    phases = rng.uniform(0, 2 * np.pi, n)
    blocked = bool(rng.random() < env.blocked_probability)
    has_nlos = blocked or bool(rng.random() < env.nlos_probability)
    lo, hi = sorted(env.nlos_excess_delay_m)
    delay = float(rng.uniform(lo, hi))
    m = env.nlos_scatterer_count
    wall_az = rng.uniform(0, 2 * np.pi)
    wall_el = np.radians(env.horizon_elevation_spread_deg) * rng.standard_normal()
    nlos_dirs = _cluster(rng, m, wall_az, wall_el, np.radians(env.nlos_cluster_spread_deg))
    nlos_amps = _amplitudes(rng, m)
    nlos_phases = rng.uniform(0, 2 * np.pi, m)
    k = 10 ** (env.rician_k_db / 10)
    return SatelliteChannel(
        environment=env.name,
        prn=int(prn),
        antenna_id=antenna_id,
        insertion_loss_db=float(loss),
        rician_k=float(k),
        satellite_direction_enu=u_s,
        scatterer_directions_enu=directions,
        scatterer_amplitudes=amplitudes,
        scatterer_phases_rad=phases,
        blocked=blocked,
        blocked_gain=float(10 ** (-env.blocked_extra_loss_db / 20)) if blocked else 1.0,
        nlos_excess_delay_m=delay if has_nlos else None,
        nlos_amplitude=float(10 ** (env.nlos_relative_power_db / 20)),
        nlos_directions_enu=nlos_dirs,
        nlos_amplitudes=nlos_amps,
        nlos_phases_rad=nlos_phases,
    )


# --------------------------------------------------------------------------------------------------
# Phase wind-up and Doppler spread
# --------------------------------------------------------------------------------------------------


def wind_up_cycles(yaw_rad) -> np.ndarray:
    """Carrier phase wind-up (cycles) of a right-hand circularly polarized antenna turning about its
    vertical boresight, for a yaw history (rad, sampled densely enough to unwrap: < half a turn a sample).

    wind_up = -unwrap(yaw) / (2 pi). The RHCP field of a satellite rotates clockwise seen from above (IEEE:
    clockwise seen looking along the propagation, which is downwards), i.e. in the sense of increasing
    yaw (azimuth clockwise from north); the measured phase is the field's angle relative to the antenna,
    so turning the antenna with the field (yaw increasing) retards the phase by one cycle per turn.
    Add it to the carrier phase in DESIGN.md's sense (carrier_cycles grows with Doppler, Doppler positive
    when the range shrinks): the Doppler bias is d(wind_up)/dt = -yaw_rate / (2 pi) Hz, the same for all
    satellites (thesis Section 4.3.2.3; Tetewsky & Mullen 1997), e.g. -R Hz for a clockwise turntable
    at R turns/s and +R Hz for a counterclockwise one; the pseudorange rate from it is +lambda yaw_rate/(2 pi).
    (Rotation about the vertical: for satellites far from zenith the instantaneous rate departs from
    this, but every full turn still adds exactly one cycle.)
    """
    yaw = np.asarray(yaw_rad, dtype=float)
    return -np.unwrap(yaw) / (2 * np.pi)


def doppler_spread_hz(speed_mps) -> np.ndarray:
    """Maximum Doppler shift v / lambda (Hz) of a scattered L1 path at antenna speed ``speed_mps``; the
    fading relative to the line of sight spans up to twice this."""
    return np.asarray(speed_mps, dtype=float) / GPS_L1_WAVELENGTH_M
