"""The IF simulator: a scenario in, the reference and rover IF streams on one clock, their ION metadata
and the truth out.

Per run: the satellites above the mask at the start (broadcast ephemeris from the nav file, or the
nominal 24-slot constellation), both antennas' trajectories (`sim.motion`), one oscillator
(`sim.oscillator`) and the indoor channel of each (antenna, satellite) (`sim.channel`). Then, block by
block, for each antenna and satellite the signal parameters at the track rate (1 kHz):

- geometric range ρ from the satellite at transmit time (light-time iteration, Earth rotation during
  the flight) to the antenna; the satellite clock δt_s (with the relativistic term and TGD, as a
  receiver corrects it); the Klobuchar ionosphere I and the Saastamoinen troposphere T at the site
  (the same for both antennas); the receiver clock bias b (the same for both antennas);
- pseudorange P = ρ + c(b − δt_s) + I + T, carrier range L = ρ + c(b − δt_s) − I + T;
- code: the chip count received at receiver-clock time t is the chip transmitted at t − P/c, so
  `code_chips` = (t − P/c − T0)·1.023e6 with T0 a whole second before the start; the data bits are the
  LNAV bits of that transmit time (`gnss.lnav_encode.navigation_bits`);
- carrier: −L/λ cycles, plus the antenna's phase wind-up, plus the phase of the channel's complex gain;
- amplitude: the open-sky C/N0 of the elevation, less the environment's insertion loss, times the
  magnitude of the channel gain at the antenna's position;
- a secondary (NLOS) path where the channel has one: code and carrier delayed by its excess delay.

The Rust engine (`sim.paths`) turns the tracks into samples with thermal noise; each stream is quantized
with the front end's gain. Outputs in the folder: `reference.dat`, `rover.dat` (interleaved I/Q,
little-endian), `simulation.sdrx` (ION GNSS SDR metadata of both streams), `truth_observations.csv`
(one row per epoch, PRN and antenna), `truth_trajectory.csv` (both antennas at the truth rate),
`navigation.rnx` (RINEX 3.05 navigation file of the simulated satellites' broadcast ephemerides),
`scenario.toml` (the resolved scenario), `summary.json`. The same scenario and seed give the same bytes.
Interrupted, the run keeps the whole blocks it finished, with metadata and truth for them.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np
import pandas as pd
from scipy.interpolate import CubicHermiteSpline

from indoorgnss.errors import ConfigurationError
from indoorgnss.gnss.atmosphere import klobuchar_delay_m, troposphere_delay_m
from indoorgnss.gnss.constants import EARTH_ROTATION_RATE_RADPS, GPS_L1_WAVELENGTH_M, SPEED_OF_LIGHT_MPS
from indoorgnss.gnss.ephemeris import GpsEphemeris, select
from indoorgnss.gnss.frames import ecef_to_enu_matrix, ecef_to_geodetic, geodetic_to_ecef
from indoorgnss.gnss.lnav import LnavAssembler
from indoorgnss.gnss.lnav_encode import encode_subframe, navigation_bits
from indoorgnss.gnss.orbits import satellite_state
from indoorgnss.io.atomic import atomic_output, write_text_atomically
from indoorgnss.io.rinex_nav import write_rinex_nav
from indoorgnss.sim.channel import SatelliteChannel, make_channel, open_sky_cn0_dbhz, wind_up_cycles
from indoorgnss.sim.constellation import load_ephemerides, visible_satellites
from indoorgnss.sim.motion import Trajectory, simulate_motion
from indoorgnss.sim.oscillator import clock_errors
from indoorgnss.sim.paths import PathTrack, quantize, synthesize
from indoorgnss.sim.scenario import AntennaConfig, Scenario, StartConfig, scenario_to_toml

CHIP_RATE_CPS = 1.023e6
ANTENNAS = ("reference", "rover")
BLOCK_S = 1.0
"""Length of one synthesis block, s: the unit of progress and of what an interrupted run keeps."""
ORBIT_STEP_S = 0.1
"""Spacing of the exact orbit evaluations that the satellite splines pass through, s."""
ENVIRONMENT_BLEND_S = 1.0
"""Time over which the channel gain blends from one environment to the next as the antenna moves, s."""


@dataclass(frozen=True)
class Satellite:
    """A simulated satellite: its ephemeris, its direction from the site at the start and its data bits."""

    prn: int
    ephemeris: GpsEphemeris
    azimuth_deg: float
    elevation_deg: float
    bits: np.ndarray
    bits_first_index: int


@dataclass
class SimulationResult:
    """What a run wrote: the folder, its files and the run's extent."""

    out_dir: Path
    files: dict[str, Path]
    duration_s: float
    prns: list[int]
    completed: bool
    clipped_fraction: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class AntennaBlock:
    """One antenna over a block of track epochs (integer indices `epochs`, at `t_s` s of receiver-clock
    time from the start): its ENU and ECEF position, m; the receiver clock bias, s, and drift, s/s; the
    receiver-clock and true GPS seconds of week; the phase wind-up since the start, cycles; the name of
    the environment it is in and the weight (epochs, environments) of each of its environments."""

    epochs: np.ndarray
    t_s: np.ndarray
    position_enu_m: np.ndarray
    receiver_ecef_m: np.ndarray
    clock_bias_s: np.ndarray
    clock_drift_s_per_s: np.ndarray
    receive_clock_tow_s: np.ndarray
    true_tow_s: np.ndarray
    wind_up_cycles: np.ndarray
    environment_names: np.ndarray
    environment_weights: np.ndarray


@dataclass(frozen=True)
class SatelliteRanges:
    """One satellite seen by an antenna over a block: geometric range ρ, m; satellite clock δt_s, s;
    ionosphere I and troposphere T, m; azimuth and elevation, deg; pseudorange P = ρ + c(b − δt_s) + I + T
    and carrier range L = ρ + c(b − δt_s) − I + T, m; open-sky C/N0 of the elevation, dB-Hz."""

    range_m: np.ndarray
    satellite_clock_s: np.ndarray
    iono_m: np.ndarray
    tropo_m: np.ndarray
    azimuth_deg: np.ndarray
    elevation_deg: np.ndarray
    pseudorange_m: np.ndarray
    carrier_range_m: np.ndarray
    open_sky_cn0_dbhz: np.ndarray


def as_broadcast(ephemeris: GpsEphemeris, gps_week: int, tow_s: float) -> GpsEphemeris:
    """The ephemeris as a receiver decodes it from the simulated message: subframes 1 to 3 encoded at the
    broadcast LSBs and decoded again, so that the simulator flies exactly the orbit it transmits."""
    assembler = LnavAssembler()
    first = 30.0 * math.floor(tow_s / 30.0)
    decoded = None
    for subframe in (1, 2, 3):
        words = encode_subframe(subframe, first + 6.0 * subframe, ephemeris)
        decoded = assembler.add_words30(ephemeris.prn, words, gps_week) or decoded
    if decoded is None:
        raise ConfigurationError(f"PRN {ephemeris.prn}: its ephemeris does not survive LNAV encoding")
    return decoded


def split_week(gps_week: int, tow_s):
    """(GPS week, seconds of week) with the seconds folded into [0, 604800) (arrays accepted)."""
    tow = np.asarray(tow_s, dtype=float)
    weeks = np.floor(tow / 604800.0).astype(np.int64)
    return gps_week + weeks, tow - weeks * 604800.0


class _SatelliteOrbit:
    """Cubic Hermite splines of a satellite's ECEF position and clock through exact broadcast-orbit
    evaluations every ORBIT_STEP_S over the run (GPS seconds of week)."""

    def __init__(self, ephemeris: GpsEphemeris, gps_week: int, tow_start_s: float, tow_end_s: float):
        times = np.arange(tow_start_s, tow_end_s + ORBIT_STEP_S, ORBIT_STEP_S)
        states = [satellite_state(ephemeris, gps_week, float(t)) for t in times]
        position = np.array([s.position_m for s in states])
        velocity = np.array([s.velocity_mps for s in states])
        self.position = CubicHermiteSpline(times, position, velocity, axis=0)
        self.clock = CubicHermiteSpline(
            times, np.array([s.clock_bias_s for s in states]), np.array([s.clock_drift_sps for s in states])
        )


def _receiver_ecef(site_ecef_m: np.ndarray, enu_to_ecef: np.ndarray, position_enu_m: np.ndarray) -> np.ndarray:
    """ECEF positions (n, 3) of local ENU positions (n, 3) about the site."""
    return site_ecef_m + position_enu_m @ enu_to_ecef.T


def _geometric_range(orbit: _SatelliteOrbit, receiver_ecef_m: np.ndarray, receive_tow_s: np.ndarray):
    """Range ρ (m) from the satellite at transmit time to the receiver at true receive time, with the
    Earth's rotation during the flight (Sagnac), and the transmit time (GPS seconds of week)."""
    flight_s = np.full(len(receive_tow_s), 0.075)
    for _ in range(3):
        transmit = receive_tow_s - flight_s
        satellite = orbit.position(transmit)
        angle = EARTH_ROTATION_RATE_RADPS * flight_s
        cos, sin = np.cos(angle), np.sin(angle)
        rotated = np.stack(
            [
                cos * satellite[:, 0] + sin * satellite[:, 1],
                -sin * satellite[:, 0] + cos * satellite[:, 1],
                satellite[:, 2],
            ],
            axis=1,
        )
        rho = np.linalg.norm(rotated - receiver_ecef_m, axis=1)
        flight_s = rho / SPEED_OF_LIGHT_MPS
    return rho, receive_tow_s - flight_s


class Simulator:
    """One run of a scenario: the precomputed geometry and channels, and block-by-block synthesis."""

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        ephemerides, self.iono, self.gps_week, self.tow0_s = load_ephemerides(scenario)
        site = scenario.site
        self.site_lat_rad, self.site_lon_rad = math.radians(site.lat_deg), math.radians(site.lon_deg)
        self.site_height_m = site.height_m
        self.site_ecef_m = geodetic_to_ecef(self.site_lat_rad, self.site_lon_rad, site.height_m)
        self.enu_to_ecef = ecef_to_enu_matrix(self.site_lat_rad, self.site_lon_rad).T
        self.duration_s = scenario.duration_s
        self.track_dt_s = 1.0 / scenario.track_rate_hz
        origin = (site.lat_deg, site.lon_deg, site.height_m)
        self.trajectories: dict[str, Trajectory] = {
            name: simulate_motion(self._antenna(name).motion, self.duration_s + 1.0, scenario.truth_rate_hz, origin)
            for name in ANTENNAS
        }
        # Code chips count from a whole second before the start, so that chip 0 is a code epoch and
        # the bit index is a whole multiple of 50 bits per second from the GPS epoch.
        self.chip_origin_tow_s = math.floor(self.tow0_s) - 1.0
        self.bit_origin_index = int(round((self.gps_week * 604800 + self.chip_origin_tow_s) * 50))
        visible = visible_satellites(
            ephemerides, self.site_ecef_m, self.gps_week, self.tow0_s, scenario.elevation_mask_deg
        )
        if scenario.satellites is not None:
            visible = [v for v in visible if v[0] in set(scenario.satellites)]
        if not visible:
            raise ConfigurationError(
                f"scenario {scenario.name}: no satellite (of those asked for) above the "
                f"{scenario.elevation_mask_deg} deg mask at the start"
            )
        self.satellites: list[Satellite] = []
        for prn, azimuth_deg, elevation_deg in visible:
            candidates = [e for e in ephemerides if e.prn == prn]
            ephemeris = as_broadcast(
                select(candidates, self.gps_week, self.tow0_s) or candidates[0], self.gps_week, self.tow0_s
            )
            bits, first = navigation_bits(
                ephemeris, self.iono, self.gps_week, self.chip_origin_tow_s, self.duration_s + 3.0
            )
            self.satellites.append(Satellite(prn, ephemeris, azimuth_deg, elevation_deg, bits, first))
        self.orbits = {
            s.prn: _SatelliteOrbit(s.ephemeris, self.gps_week, self.tow0_s - 1.0, self.tow0_s + self.duration_s + 1.0)
            for s in self.satellites
        }
        self.channels: dict[tuple[str, int, str], SatelliteChannel] = {
            (antenna, s.prn, environment): make_channel(
                environment, s.prn, s.azimuth_deg, s.elevation_deg, seed=scenario.seed, antenna_id=antenna
            )
            for antenna in ANTENNAS
            for s in self.satellites
            for environment in self._antenna(antenna).environments
        }
        self._last_gain_phase: dict[tuple[str, int, str], float] = {}

    def _antenna(self, name: str) -> AntennaConfig:
        return self.scenario.reference if name == "reference" else self.scenario.rover

    # ------------------------------------------------------------------ signal parameters of a block

    def atmosphere_m(self, prn: int, tow_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Ionosphere and troposphere delays (m) and azimuth, elevation (deg) of a satellite from the site,
        evaluated every ORBIT_STEP_S and interpolated (the same for both antennas)."""
        coarse = np.arange(tow_s[0] - ORBIT_STEP_S, tow_s[-1] + 2 * ORBIT_STEP_S, ORBIT_STEP_S)
        satellite = self.orbits[prn].position(coarse)
        line = satellite - self.site_ecef_m
        enu = line @ self.enu_to_ecef
        azimuth = np.arctan2(enu[:, 0], enu[:, 1]) % (2 * np.pi)
        elevation = np.arctan2(enu[:, 2], np.hypot(enu[:, 0], enu[:, 1]))
        iono = np.array(
            [
                klobuchar_delay_m(self.iono, self.site_lat_rad, self.site_lon_rad, a, e, t % 604800)
                for a, e, t in zip(azimuth, elevation, coarse)
            ]
        )
        tropo = np.array([troposphere_delay_m(self.site_lat_rad, self.site_height_m, e) for e in elevation])
        return (
            np.interp(tow_s, coarse, iono),
            np.interp(tow_s, coarse, tropo),
            np.degrees(np.interp(tow_s, coarse, np.unwrap(azimuth))) % 360.0,
            np.degrees(np.interp(tow_s, coarse, elevation)),
        )

    def block_tracks(self, antenna: str, epochs: np.ndarray) -> tuple[list[PathTrack], pd.DataFrame]:
        """The path tracks of one antenna at the track epochs of integer index `epochs` (epoch k is at
        receiver-clock time k/track_rate from the start), and the truth of every epoch and satellite
        (direct path) as a long table."""
        block = self.antenna_block(antenna, epochs)
        tracks: list[PathTrack] = []
        rows = []
        for sat in self.satellites:
            ranges = self.satellite_ranges(sat, block)
            direct, secondary = self.channel_gains(antenna, sat.prn, block)
            satellite_tracks, truth_carrier_cycles = self.satellite_tracks(
                antenna, sat, block, ranges, direct, secondary
            )
            tracks.extend(satellite_tracks)
            rows.append(self.truth_rows(antenna, sat, block, ranges, direct, secondary, truth_carrier_cycles))
        return tracks, pd.concat(rows, ignore_index=True)

    def antenna_block(self, antenna: str, epochs: np.ndarray) -> AntennaBlock:
        """Where the antenna is, what its clock reads and which environments it is in at the track epochs
        of integer index `epochs`."""
        scenario = self.scenario
        t_s = epochs * self.track_dt_s
        trajectory = self.trajectories[antenna].interpolate(np.clip(t_s, 0.0, self.trajectories[antenna].t_s[-1]))
        receiver = _receiver_ecef(self.site_ecef_m, self.enu_to_ecef, trajectory.position_enu_m)
        clock = clock_errors(np.maximum(t_s, 0.0), scenario.oscillator, scenario.seed)
        # The epoch before the start (a spline tangent) extrapolates the clock linearly.
        clock_bias_s = clock.bias_s + clock.drift_s_per_s * np.minimum(t_s, 0.0)
        receive_clock_tow = self.tow0_s + t_s
        true_tow = receive_clock_tow - clock_bias_s
        wind_up = (
            wind_up_cycles(trajectory.attitude_rad[:, 2])
            - wind_up_cycles(self.trajectories[antenna].attitude_rad[:1, 2])[0]
        )
        config = self._antenna(antenna)
        names = config.environment_at(trajectory.position_enu_m)
        weights = self._environment_weights(antenna, t_s)
        return AntennaBlock(
            epochs=epochs,
            t_s=t_s,
            position_enu_m=trajectory.position_enu_m,
            receiver_ecef_m=receiver,
            clock_bias_s=clock_bias_s,
            clock_drift_s_per_s=clock.drift_s_per_s,
            receive_clock_tow_s=receive_clock_tow,
            true_tow_s=true_tow,
            wind_up_cycles=wind_up,
            environment_names=names,
            environment_weights=weights,
        )

    def satellite_ranges(self, sat: Satellite, block: AntennaBlock) -> SatelliteRanges:
        """Range, clocks, atmosphere, pseudorange and carrier range of one satellite over an antenna's
        block (see the module docstring), and its direction and open-sky C/N0."""
        rho, transmit_tow = _geometric_range(self.orbits[sat.prn], block.receiver_ecef_m, block.true_tow_s)
        satellite_clock_s = self.orbits[sat.prn].clock(transmit_tow)
        iono, tropo, azimuth_deg, elevation_deg = self.atmosphere_m(sat.prn, block.true_tow_s)
        clock_m = SPEED_OF_LIGHT_MPS * (block.clock_bias_s - satellite_clock_s)
        return SatelliteRanges(
            range_m=rho,
            satellite_clock_s=satellite_clock_s,
            iono_m=iono,
            tropo_m=tropo,
            azimuth_deg=azimuth_deg,
            elevation_deg=elevation_deg,
            pseudorange_m=rho + clock_m + iono + tropo,
            carrier_range_m=rho + clock_m - iono + tropo,
            open_sky_cn0_dbhz=open_sky_cn0_dbhz(elevation_deg, self.scenario.cn0_model),
        )

    def channel_gains(self, antenna: str, prn: int, block: AntennaBlock) -> tuple[np.ndarray, list]:
        """The complex gain of the direct path of one satellite at the antenna over the block (the
        antenna's environments blended by their weights, less its extra loss), and of each secondary
        path: (environment, complex gain, excess delay m)."""
        config = self._antenna(antenna)
        direct = np.zeros(len(block.t_s), dtype=complex)
        secondary = []  # (environment, complex gain, excess delay m) of each secondary path
        for j, environment in enumerate(config.environments):
            channel = self.channels[(antenna, prn, environment)]
            w = block.environment_weights[:, j]
            if not np.any(w > 0):
                continue
            direct += w * channel.amplitude_scale * channel.direct_gain(block.position_enu_m)
            if channel.has_nlos:
                secondary.append(
                    (
                        environment,
                        w * channel.amplitude_scale * channel.nlos_gain(block.position_enu_m),
                        channel.nlos_excess_delay_m,
                    )
                )
        if config.extra_loss_db:
            attenuation = 10.0 ** (-config.extra_loss_db / 20.0)
            direct = direct * attenuation
            secondary = [(environment, gain * attenuation, delay_m) for environment, gain, delay_m in secondary]
        return direct, secondary

    def satellite_tracks(
        self,
        antenna: str,
        sat: Satellite,
        block: AntennaBlock,
        ranges: SatelliteRanges,
        direct: np.ndarray,
        secondary: list,
    ) -> tuple[list[PathTrack], np.ndarray]:
        """The path tracks of one satellite at the antenna (the direct path, then each secondary path),
        and the carrier cycles of the truth (without the phase of the channel gain)."""
        t_s = block.t_s
        amplitude_open = self.scenario.front_end.carrier_amplitude_lsb(ranges.open_sky_cn0_dbhz)
        gain_phase = self._continuous_phase((antenna, sat.prn, "direct"), block.epochs, direct)
        # The chip count from the chip origin, with the large seconds of week cancelled first (f64).
        code_chips = (
            (self.tow0_s - self.chip_origin_tow_s) + t_s - ranges.pseudorange_m / SPEED_OF_LIGHT_MPS
        ) * CHIP_RATE_CPS
        carrier_cycles = -ranges.carrier_range_m / GPS_L1_WAVELENGTH_M + block.wind_up_cycles + gain_phase
        common = dict(
            prn=sat.prn,
            t0_s=float(t_s[0]),
            dt_s=self.track_dt_s,
            bits=sat.bits,
            bits_first_index=sat.bits_first_index - self.bit_origin_index,
        )
        tracks = [
            PathTrack(
                code_chips=code_chips,
                carrier_cycles=carrier_cycles,
                amplitude=amplitude_open * np.abs(direct),
                **common,
            )
        ]
        # Each environment's secondary path keeps its own fixed excess delay; only its gain blends.
        for environment, gain, delay_m in secondary:
            phase = self._continuous_phase((antenna, sat.prn, "nlos", environment), block.epochs, gain)
            tracks.append(
                PathTrack(
                    code_chips=code_chips - delay_m / SPEED_OF_LIGHT_MPS * CHIP_RATE_CPS,
                    # Its carrier phase offset is inside the secondary field's random phases.
                    carrier_cycles=carrier_cycles - gain_phase + phase,
                    amplitude=amplitude_open * np.abs(gain),
                    **common,
                )
            )
        return tracks, carrier_cycles - gain_phase

    def truth_rows(
        self,
        antenna: str,
        sat: Satellite,
        block: AntennaBlock,
        ranges: SatelliteRanges,
        direct: np.ndarray,
        secondary: list,
        carrier_cycles: np.ndarray,
    ) -> pd.DataFrame:
        """The truth of one satellite at the antenna over the block, one row per epoch: observations of
        the direct path, the secondary paths' power-weighted excess delay and C/N0, the error terms."""
        t_s = block.t_s
        open_sky = ranges.open_sky_cn0_dbhz
        nlos_power = np.zeros(len(t_s))
        nlos_delay = np.zeros(len(t_s))
        for _, gain, delay_m in secondary:
            nlos_power += np.abs(gain) ** 2
            nlos_delay += np.abs(gain) ** 2 * delay_m
        has_nlos = bool(secondary)
        nlos_delay = np.divide(nlos_delay, nlos_power, out=np.zeros(len(t_s)), where=nlos_power > 0)
        doppler = -np.gradient(ranges.carrier_range_m, t_s) / GPS_L1_WAVELENGTH_M + np.gradient(
            block.wind_up_cycles, t_s
        )
        with np.errstate(divide="ignore"):
            cn0 = open_sky + 20.0 * np.log10(np.maximum(np.abs(direct), 1e-12))
            nlos_cn0 = open_sky + 10.0 * np.log10(np.maximum(nlos_power, 1e-24))
        blocked = np.zeros(len(t_s), dtype=bool)
        for j, environment in enumerate(self._antenna(antenna).environments):
            blocked |= (block.environment_weights[:, j] > 0.5) & self.channels[(antenna, sat.prn, environment)].blocked
        week, tow = split_week(self.gps_week, block.receive_clock_tow_s)
        return pd.DataFrame(
            {
                "t_s": t_s,
                "gps_week": week,
                "tow_s": tow,
                "prn": sat.prn,
                "antenna": antenna,
                "pseudorange_m": ranges.pseudorange_m,
                "doppler_hz": doppler,
                "carrier_cycles": carrier_cycles,
                "cn0_dbhz": cn0,
                "lock": True,
                "open_sky_cn0_dbhz": open_sky,
                "line_of_sight": ~blocked,
                "excess_delay_m": np.where(has_nlos, nlos_delay, 0.0),
                "nlos_cn0_dbhz": np.where(has_nlos, nlos_cn0, np.nan),
                "wind_up_cycles": block.wind_up_cycles,
                "range_m": ranges.range_m,
                "receiver_clock_bias_m": SPEED_OF_LIGHT_MPS * block.clock_bias_s,
                "receiver_clock_drift_mps": SPEED_OF_LIGHT_MPS * block.clock_drift_s_per_s,
                "satellite_clock_m": SPEED_OF_LIGHT_MPS * ranges.satellite_clock_s,
                "iono_m": ranges.iono_m,
                "tropo_m": ranges.tropo_m,
                "elevation_deg": ranges.elevation_deg,
                "azimuth_deg": ranges.azimuth_deg,
                "environment": block.environment_names,
            }
        )

    def _environment_weights(self, antenna: str, t_s: np.ndarray) -> np.ndarray:
        """Weights (n, environments) of the antenna's environments at track epochs `t_s`: zone membership
        smoothed by a centred moving average over ENVIRONMENT_BLEND_S, evaluated on epochs extended by
        half the window on both sides so that blocks join exactly."""
        config = self._antenna(antenna)
        if len(config.environments) == 1:
            return np.ones((len(t_s), 1))
        window = int(round(ENVIRONMENT_BLEND_S / self.track_dt_s))
        half = window // 2
        extended = t_s[0] + (np.arange(-half, len(t_s) + window - half - 1)) * self.track_dt_s
        trajectory = self.trajectories[antenna]
        positions = trajectory.interpolate(np.clip(extended, 0.0, trajectory.t_s[-1])).position_enu_m
        names = config.environment_at(positions)
        kernel = np.ones(window) / window
        return np.stack(
            [np.convolve((names == name).astype(float), kernel, mode="valid") for name in config.environments], axis=1
        )

    def _continuous_phase(self, key, epochs: np.ndarray, gain: np.ndarray) -> np.ndarray:
        """The phase of a complex gain in cycles at the track epochs (integer indices), unwrapped and
        continuous with the previous block at their common epoch."""
        phase = np.unwrap(np.angle(gain)) / (2 * np.pi)
        previous = self._last_gain_phase.get(key)
        if previous is not None:
            common = np.flatnonzero(previous[0] == epochs[0])
            if common.size:
                phase += np.round(previous[1][common[0]] - phase[0])
        self._last_gain_phase[key] = (epochs[-8:], phase[-8:])
        return phase


# ------------------------------------------------------------------------------------------- outputs


def ion_metadata_xml(scenario: Scenario, files: dict[str, str]) -> str:
    """ION GNSS SDR metadata (XML) of the two streams: one lane and one file per antenna, complex I/Q
    interleaved, little-endian two's complement of the front end's bits."""
    front_end = scenario.front_end
    bits = front_end.bits
    word_bytes = bits // 8
    lanes = []
    for antenna in ANTENNAS:
        lanes.append(f"""  <lane id="{antenna}">
    <bandsrc idband="L1" idsrc="{antenna}-antenna"/>
    <system id="indoorgnss-sim"/>
    <block>
      <cycles>0</cycles>
      <sizeheader>0</sizeheader>
      <sizefooter>0</sizefooter>
      <chunk>
        <sizeword>{word_bytes}</sizeword>
        <countwords>2</countwords>
        <endian>Little</endian>
        <lump>
          <stream id="{antenna}">
            <ratefactor>1</ratefactor>
            <quantization>{bits}</quantization>
            <packedbits>{2 * bits}</packedbits>
            <format>IQ</format>
            <encoding>TC</encoding>
            <band id="L1"/>
          </stream>
        </lump>
      </chunk>
    </block>
  </lane>""")
    file_elements = "\n".join(
        f"""  <file>
    <url>{escape(files[antenna])}</url>
    <lane id="{antenna}"/>
  </file>"""
        for antenna in ANTENNAS
    )
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<metadata xmlns="http://www.ion.org/standards/sdrwg/schema/metadata.xsd">
  <comment format="text">indoorgnss simulation {escape(scenario.name)}: reference and rover on one oscillator</comment>
{chr(10).join(lanes)}
  <system id="indoorgnss-sim">
    <freqbase format="Hz">{front_end.fs_hz!r}</freqbase>
    <equipment>indoorgnss simulator</equipment>
    <source id="reference-antenna"><type>Patch</type><polarization>RHCP</polarization></source>
    <source id="rover-antenna"><type>Patch</type><polarization>RHCP</polarization></source>
  </system>
  <band id="L1">
    <centerfreq format="Hz">1575420000.0</centerfreq>
    <translatedfreq format="Hz">{front_end.if_hz!r}</translatedfreq>
    <delaybias format="sec">0.0</delaybias>
  </band>
{file_elements}
</metadata>
"""


def trajectory_table(simulator: Simulator, antenna: str, duration_s: float) -> pd.DataFrame:
    """The truth trajectory of an antenna at the truth rate over the finished duration: GPS time, geodetic
    position, ENU velocity, attitude, angular rate and local ENU position. (The signals are made with
    the antenna where the trajectory puts it at receiver-clock time; the receiver clock leads GPS time
    by its bias, 100 µs by default, which moves a walking antenna by 0.1 mm.)"""
    trajectory = simulator.trajectories[antenna]
    keep = trajectory.t_s <= duration_s + 1e-9
    t = trajectory.t_s[keep]
    ecef = _receiver_ecef(simulator.site_ecef_m, simulator.enu_to_ecef, trajectory.position_enu_m[keep])
    lat, lon, height = ecef_to_geodetic(ecef)
    attitude = np.degrees(trajectory.attitude_rad[keep])
    rate = trajectory.angular_rate_body_radps[keep]
    velocity = trajectory.velocity_enu_mps[keep]
    position = trajectory.position_enu_m[keep]
    week, tow = split_week(simulator.gps_week, simulator.tow0_s + t)
    return pd.DataFrame(
        {
            "antenna": antenna,
            "t_s": t,
            "gps_week": week,
            "tow_s": tow,
            "lat_deg": np.degrees(lat),
            "lon_deg": np.degrees(lon),
            "height_m": height,
            "ve_mps": velocity[:, 0],
            "vn_mps": velocity[:, 1],
            "vu_mps": velocity[:, 2],
            "roll_deg": attitude[:, 0],
            "pitch_deg": attitude[:, 1],
            "yaw_deg": attitude[:, 2],
            "wx_radps": rate[:, 0],
            "wy_radps": rate[:, 1],
            "wz_radps": rate[:, 2],
            "east_m": position[:, 0],
            "north_m": position[:, 1],
            "up_m": position[:, 2],
        }
    )


def resolved_scenario(simulator: Simulator, duration_s: float) -> Scenario:
    """The scenario with its start time and duration made explicit."""
    return simulator.scenario.model_copy(
        update={"start": StartConfig(gps_week=simulator.gps_week, tow_s=simulator.tow0_s), "duration_s": duration_s}
    )


def simulate(
    scenario: Scenario,
    out_dir: str | os.PathLike,
    progress: Callable[[float, float], None] | None = None,
) -> SimulationResult:
    """Run `scenario` and write its IF streams, ION metadata and truth into `out_dir`.

    `progress(done_s, total_s)` is called after every block. On KeyboardInterrupt the whole blocks done so
    far are kept (files, metadata and truth describe them) and the interrupt is raised again.
    """
    simulator = Simulator(scenario)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    front_end = scenario.front_end
    names = {antenna: f"{antenna}.dat" for antenna in ANTENNAS}
    partial = {antenna: out / f".{names[antenna]}.part" for antenna in ANTENNAS}
    handles = {antenna: open(partial[antenna], "wb") for antenna in ANTENNAS}
    fs = front_end.fs_hz
    total_samples = int(round(scenario.duration_s * fs))
    block_samples = int(round(BLOCK_S * fs))
    truth_every = int(round(scenario.track_rate_hz / scenario.observation_rate_hz))
    truth_blocks: list[pd.DataFrame] = []
    clipped = {antenna: 0.0 for antenna in ANTENNAS}
    done_samples = 0
    completed = False
    try:
        while done_samples < total_samples:
            count = min(block_samples, total_samples - done_samples)
            t_first = done_samples / fs
            t_last = (done_samples + count) / fs
            # Track epochs covering the block with one epoch before and two after (spline tangents).
            k0 = int(math.floor(t_first / simulator.track_dt_s + 1e-9)) - 1
            k1 = int(math.ceil(t_last / simulator.track_dt_s - 1e-9)) + 2
            epochs = np.arange(k0, k1 + 1)
            for stream_id, antenna in enumerate(ANTENNAS, start=1):
                tracks, truth = simulator.block_tracks(antenna, epochs)
                samples = synthesize(
                    tracks,
                    fs,
                    front_end.if_hz,
                    front_end.target_rms_lsb,
                    scenario.seed,
                    stream_id=stream_id,
                    first_sample=done_samples,
                    count=count,
                )
                quantized, fraction = quantize(samples, front_end.bits, gain=1.0)
                handles[antenna].write(
                    np.ascontiguousarray(quantized, dtype="<i2" if front_end.bits == 16 else "i1").data
                )
                clipped[antenna] += fraction * count
                epoch_index = np.tile(epochs, len(simulator.satellites))
                keep = (
                    (truth["t_s"].to_numpy() >= t_first - 1e-12)
                    & (truth["t_s"].to_numpy() < t_last - 1e-12)
                    & (epoch_index % truth_every == 0)
                )
                truth_blocks.append(truth[keep])
            done_samples += count
            if progress is not None:
                progress(done_samples / fs, total_samples / fs)
        completed = True
    finally:
        for handle in handles.values():
            handle.close()
        duration_done = done_samples / fs
        files = {}
        if done_samples > 0:
            for antenna in ANTENNAS:
                expected = done_samples * 2 * front_end.bits // 8
                with open(partial[antenna], "r+b") as handle:
                    handle.truncate(expected)
                os.replace(partial[antenna], out / names[antenna])
                files[antenna] = out / names[antenna]
            files.update(
                _write_truth(simulator, out, names, truth_blocks, duration_done, clipped, done_samples, completed)
            )
        else:
            for path in partial.values():
                path.unlink(missing_ok=True)
    return SimulationResult(
        out,
        files,
        duration_done,
        [s.prn for s in simulator.satellites],
        completed,
        {a: clipped[a] / max(done_samples, 1) for a in ANTENNAS},
    )


def _write_truth(
    simulator: Simulator,
    out: Path,
    names: dict[str, str],
    truth_blocks: list[pd.DataFrame],
    duration_s: float,
    clipped: dict[str, float],
    samples: int,
    completed: bool,
) -> dict[str, Path]:
    """Write the metadata, truth tables, resolved scenario and summary of the finished duration."""
    scenario = simulator.scenario
    files = {
        "metadata": out / "simulation.sdrx",
        "navigation": out / "navigation.rnx",
        "truth_observations": out / "truth_observations.csv",
        "truth_trajectory": out / "truth_trajectory.csv",
        "scenario": out / "scenario.toml",
        "summary": out / "summary.json",
    }
    write_text_atomically(files["metadata"], ion_metadata_xml(scenario, names))
    write_rinex_nav([s.ephemeris for s in simulator.satellites], files["navigation"], simulator.iono)
    observations = pd.concat(truth_blocks, ignore_index=True).sort_values(["t_s", "antenna", "prn"], kind="stable")
    with atomic_output(files["truth_observations"]) as temporary:
        observations.drop(columns=["t_s"]).to_csv(temporary, index=False, float_format="%.12g")
    trajectories = pd.concat([trajectory_table(simulator, a, duration_s) for a in ANTENNAS], ignore_index=True)
    with atomic_output(files["truth_trajectory"]) as temporary:
        trajectories.to_csv(temporary, index=False, float_format="%.12g")
    write_text_atomically(files["scenario"], scenario_to_toml(resolved_scenario(simulator, duration_s)))
    summary = {
        "scenario": scenario.name,
        "completed": completed,
        "duration_s": duration_s,
        "samples_per_stream": samples,
        "fs_hz": scenario.front_end.fs_hz,
        "if_hz": scenario.front_end.if_hz,
        "quantization": scenario.front_end.quantization,
        "gps_week": simulator.gps_week,
        "start_tow_s": simulator.tow0_s,
        "satellites": [
            {"prn": s.prn, "azimuth_deg": round(s.azimuth_deg, 2), "elevation_deg": round(s.elevation_deg, 2)}
            for s in simulator.satellites
        ],
        "clipped_fraction": {a: clipped[a] / max(samples, 1) for a in ANTENNAS},
    }
    write_text_atomically(files["summary"], json.dumps(summary, indent=1) + "\n")
    return files
