"""Simulator scenarios: typed, validated models of what to simulate, read from and written to TOML.

A scenario says where (``site``: the reference point, the origin of the local ENU frame in which the
antennas move), when (``start``, ``duration_s``), with which satellites (``nav_file`` or the built-in
nominal constellation), how the two antennas move and through which environment their signals pass
(``reference``, ``rover``), and how the shared front end and oscillator record them (``front_end``,
``oscillator``). Every field has a unit in its name or its description, and a default; a scenario file
needs only what differs from the defaults. See docs/simulator-scenarios.md for an annotated example.

The environment of an antenna may change with its location (a pedestrian walks from the backyard into a
house): ``AntennaConfig.zones`` lists ENU boxes, each with an environment name; at each sample the
antenna is in the environment of the first zone that contains its position, and in
``AntennaConfig.environment`` outside all zones (``AntennaConfig.environment_at``).

``load_scenario`` reads a TOML file (relative paths in it resolve against the file's folder);
``scenario_to_toml`` writes one that loads back to the same scenario; ``with_overrides`` changes the
duration or the seed.
"""

from __future__ import annotations

import datetime as _dt
import re
import types
import typing
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, ValidationInfo, field_validator, model_validator

from indoorgnss.errors import ConfigurationError, InputFileError
from indoorgnss.gnss.constants import CA_MAIN_LOBE_HZ, SECONDS_PER_DAY, SECONDS_PER_WEEK
from indoorgnss.gnss.time import gps_from_datetime
from indoorgnss.io.toml_file import read_toml
from indoorgnss.sim.channel import ENVIRONMENTS, OpenSkyCn0Model
from indoorgnss.sim.motion import MotionModel, StaticMotion

DEFAULT_START_GPST = _dt.datetime(2022, 1, 1, 0, 0, 0)
"""Start of a scenario without a nav file and without a start: 2022-01-01 00:00 GPST (GPS week 2190,
518 400 s), the day of ../shared/data/nav/brdc0010.22n."""


FULL_SCALE_LSB = {"int16": 32767, "int8": 127}
"""Largest sample magnitude of each quantization, LSB."""

DEFAULT_RMS_LSB = {"int16": 1000.0, "int8": 8.0}
"""Default RMS of the complex thermal noise, LSB (``FrontEndConfig.target_rms_lsb``; the same values as
``sim.paths.DEFAULT_TARGET_RMS``)."""


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SiteConfig(_Model):
    """The reference point: the origin of the local East-North-Up frame in which the antennas move."""

    lat_deg: float = Field(51.08, ge=-90.0, le=90.0, description="WGS-84 latitude, deg (default: Calgary)")
    lon_deg: float = Field(-114.13, ge=-180.0, le=180.0, description="WGS-84 longitude, deg (east positive)")
    height_m: float = Field(1100.0, ge=-500.0, le=10000.0, description="WGS-84 ellipsoidal height, m")


class StartConfig(_Model):
    """Start of the scenario in GPS time. Both fields or neither: without them the start is the nav file's
    first usable time (``constellation.load_ephemerides``) or, without a nav file, 2022-01-01 00:00 GPST."""

    gps_week: int | None = Field(None, ge=0, description="full GPS week number (not modulo 1024)")
    tow_s: float | None = Field(None, ge=0.0, lt=SECONDS_PER_WEEK, description="GPS seconds of week, s")

    @model_validator(mode="after")
    def _both_or_neither(self) -> StartConfig:
        if (self.gps_week is None) != (self.tow_s is None):
            raise ValueError("give both gps_week and tow_s, or neither")
        return self

    def resolved(self) -> tuple[int, float]:
        """(GPS week, seconds of week) of the start, the built-in default epoch when none is given (the
        nav file's first usable time is chosen by ``constellation.load_ephemerides``)."""
        if self.gps_week is not None and self.tow_s is not None:
            return self.gps_week, float(self.tow_s)
        week, tow = gps_from_datetime(DEFAULT_START_GPST)
        return week, float(tow)


class FrontEndConfig(_Model):
    """The front end that records both antennas (thesis Table 5.4, NI PXI-5661): complex I/Q samples at
    ``fs_hz``, the L1 signal at ``if_hz``, quantized to int16 or int8.

    Thermal noise is complex, white over fs_hz, and sets the scale: ``target_rms_lsb`` is the RMS of the
    complex noise samples, sqrt(mean(I^2 + Q^2)), after the gain (the convention of ``sim.paths``). Its
    density is then N0 = target_rms_lsb^2 / fs_hz (LSB^2/Hz), and a satellite at C/N0 gets the carrier
    amplitude A with A^2 = 10^(C/N0 / 10) N0 (``carrier_amplitude_lsb``; ``sim.paths.amplitude_for_cn0``):
    the noise is a normalization and C/N0 sets each signal's amplitude.

    The default gain, 1000 LSB RMS for int16, is what a 16-bit digitizer fed by a noise-dominated GNSS
    band gets from its gain control: each of I and Q carries 707 LSB RMS, 33 dB below full scale
    (32767 LSB, 46 sigma), leaving room for strong interference before clipping, while the quantization
    noise (1/12 LSB^2 a component) is 67 dB below the thermal noise, so 16 bits lose nothing. For int8 the
    default is 8 LSB RMS (5.7 a component): the quantization noise is 26 dB below the thermal noise (a
    0.01 dB loss) and clipping at 127 LSB is 22 sigma away.
    """

    fs_hz: float = Field(5.0e6, gt=0.0, description="complex sampling rate, Hz (Table 5.4: 5 MHz)")
    if_hz: float = Field(0.42e6, description="intermediate frequency of L1, Hz (Table 5.4: 0.42 MHz)")
    quantization: Literal["int16", "int8"] = Field("int16", description="sample type of I and Q (Table 5.4: 16 bits)")
    target_rms_lsb: float = Field(
        None,
        gt=0.0,  # type: ignore[arg-type]  # filled by _default_gain
        description="RMS of the complex thermal noise sqrt(mean(I^2 + Q^2)), LSB (default 1000 for int16, 8 for int8)",
    )

    @model_validator(mode="before")
    @classmethod
    def _default_gain(cls, data: Any) -> Any:
        if isinstance(data, dict) and data.get("target_rms_lsb") is None:
            quantization = data.get("quantization", "int16")
            if quantization in DEFAULT_RMS_LSB:
                data = {**data, "target_rms_lsb": DEFAULT_RMS_LSB[quantization]}
        return data

    @field_validator("fs_hz")
    @classmethod
    def _main_lobe(cls, fs_hz: float) -> float:
        if fs_hz < CA_MAIN_LOBE_HZ:
            raise ValueError(f"{fs_hz:g} Hz is below the C/A main lobe ({CA_MAIN_LOBE_HZ:g} Hz)")
        return fs_hz

    @field_validator("if_hz")
    @classmethod
    def _inside_band(cls, if_hz: float, info: ValidationInfo) -> float:
        fs_hz = info.data.get("fs_hz")
        if fs_hz is not None and abs(if_hz) > fs_hz / 2:
            raise ValueError(f"|if_hz| = {abs(if_hz):g} Hz exceeds fs_hz / 2 = {fs_hz / 2:g} Hz")
        return if_hz

    @field_validator("target_rms_lsb")
    @classmethod
    def _headroom(cls, rms: float, info: ValidationInfo) -> float:
        quantization = info.data.get("quantization")
        if quantization in FULL_SCALE_LSB and rms > FULL_SCALE_LSB[quantization] / 4.0:
            raise ValueError(
                f"{rms:g} LSB leaves less than 4 RMS before {quantization} full scale "
                f"(at most {FULL_SCALE_LSB[quantization] / 4.0:g} LSB)"
            )
        return rms

    @property
    def bits(self) -> int:
        """Bits of I and of Q: 16 or 8 (the ``bits`` argument of ``sim.paths.quantize``)."""
        return 16 if self.quantization == "int16" else 8

    @property
    def full_scale_lsb(self) -> int:
        """Largest representable sample magnitude of I or Q, LSB."""
        return FULL_SCALE_LSB[self.quantization]

    @property
    def noise_density_lsb2_per_hz(self) -> float:
        """N0 of the complex thermal noise, LSB^2/Hz: target_rms_lsb^2 / fs_hz."""
        return self.target_rms_lsb**2 / self.fs_hz

    def carrier_amplitude_lsb(self, cn0_dbhz):
        """Amplitude A (LSB) of the complex carrier A exp(j phi) of a signal at C/N0 (dB-Hz):
        A^2 = 10^(C/N0 / 10) N0. Arrays accepted."""
        return np.sqrt(10.0 ** (np.asarray(cn0_dbhz, dtype=float) / 10.0) * self.noise_density_lsb2_per_hz)


class OscillatorConfig(_Model):
    """The one oscillator that drives both front ends (thesis Section 5.2.1): both streams share its
    clock bias and drift (``oscillator.clock_errors``). Drift = fractional frequency error (s/s)."""

    frequency_offset_ppm: float = Field(
        0.5,
        ge=-100.0,
        le=100.0,
        description="constant fractional frequency offset, ppm (0.5 ppm = 788 Hz at L1); positive = runs fast",
    )
    random_walk_ppb_per_sqrt_s: float = Field(
        0.1,
        ge=0.0,
        le=100.0,
        description="frequency random walk: the drift's increments over tau have RMS this * sqrt(tau / 1 s), ppb",
    )
    initial_clock_bias_s: float = Field(
        1.0e-4, ge=-1.0, le=1.0, description="receiver clock minus GPS time at the start, s"
    )


class EnvironmentZone(_Model):
    """A box of the local ENU frame (relative to the site) in which an antenna's signals pass through
    ``environment``; an unset bound is open."""

    environment: str = Field(description="a name of sim.channel.ENVIRONMENTS")
    east_min_m: float | None = Field(None, description="west edge, m east of the site")
    east_max_m: float | None = Field(None, description="east edge, m east of the site")
    north_min_m: float | None = Field(None, description="south edge, m north of the site")
    north_max_m: float | None = Field(None, description="north edge, m north of the site")
    up_min_m: float | None = Field(None, description="bottom, m above the site")
    up_max_m: float | None = Field(None, description="top, m above the site")

    @field_validator("environment")
    @classmethod
    def _known(cls, name: str) -> str:
        return _check_environment(name)

    @model_validator(mode="after")
    def _ordered(self) -> EnvironmentZone:
        for axis in ("east", "north", "up"):
            low, high = getattr(self, f"{axis}_min_m"), getattr(self, f"{axis}_max_m")
            if low is not None and high is not None and low >= high:
                raise ValueError(f"{axis}_min_m = {low:g} m must be below {axis}_max_m = {high:g} m")
        return self

    def contains(self, enu_m) -> np.ndarray:
        """True for each ENU position (N, 3), m, inside the box."""
        enu = np.atleast_2d(np.asarray(enu_m, dtype=float))
        inside = np.ones(len(enu), dtype=bool)
        for column, axis in enumerate(("east", "north", "up")):
            low, high = getattr(self, f"{axis}_min_m"), getattr(self, f"{axis}_max_m")
            if low is not None:
                inside &= enu[:, column] >= low
            if high is not None:
                inside &= enu[:, column] < high
        return inside


def _check_environment(name: str) -> str:
    if name not in ENVIRONMENTS:
        raise ValueError(f"unknown environment {name!r}; expected one of {', '.join(sorted(ENVIRONMENTS))}")
    return name


class AntennaConfig(_Model):
    """One antenna: how it moves (a ``sim.motion`` model, chosen by ``kind``) and the environment its
    signals pass through, which may depend on where it is (``zones``)."""

    motion: MotionModel = Field(
        default_factory=StaticMotion, description="trajectory model (kind = static, turntable, pedestrian, file)"
    )
    environment: str = Field(
        "outdoor", description="environment outside every zone: a name of sim.channel.ENVIRONMENTS"
    )
    zones: list[EnvironmentZone] = Field(
        default_factory=list, description="ENU boxes with their own environment; the first containing the antenna wins"
    )
    extra_loss_db: float = Field(
        0.0,
        ge=0.0,
        le=60.0,
        description="loss on every satellite's signal on top of the environment, without fading (an attenuator), dB",
    )

    @field_validator("environment")
    @classmethod
    def _known(cls, name: str) -> str:
        return _check_environment(name)

    def environment_at(self, enu_m) -> np.ndarray:
        """The environment name (array of str, one per position) at ENU positions (N, 3), m."""
        enu = np.atleast_2d(np.asarray(enu_m, dtype=float))
        names = np.full(len(enu), self.environment, dtype=object)
        assigned = np.zeros(len(enu), dtype=bool)
        for zone in self.zones:
            inside = zone.contains(enu) & ~assigned
            names[inside] = zone.environment
            assigned |= inside
        return names

    @property
    def environments(self) -> list[str]:
        """Every environment this antenna can be in (the default first)."""
        names = [self.environment]
        for zone in self.zones:
            if zone.environment not in names:
                names.append(zone.environment)
        return names


_NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$"


class Scenario(_Model):
    """Everything the simulator needs to produce the reference and rover IF streams, IMU and truth."""

    name: str = Field(
        "scenario",
        min_length=1,
        max_length=80,
        pattern=_NAME_PATTERN,
        description="identifier: letters, digits, '-', '_', '.' (a file without one: its stem)",
    )
    description: str = Field("", description="free text")
    start: StartConfig = Field(default_factory=StartConfig, description="GPS start time")
    duration_s: float = Field(60.0, gt=0.0, le=float(SECONDS_PER_DAY), description="length of the simulated run, s")
    nav_file: Path | None = Field(None, description="RINEX navigation file; none = built-in nominal constellation")
    site: SiteConfig = Field(default_factory=SiteConfig, description="origin of the local ENU frame")
    reference: AntennaConfig = Field(default_factory=AntennaConfig, description="outdoor reference antenna")
    rover: AntennaConfig = Field(default_factory=AntennaConfig, description="rover antenna")
    front_end: FrontEndConfig = Field(default_factory=FrontEndConfig, description="shared front end (Table 5.4)")
    oscillator: OscillatorConfig = Field(default_factory=OscillatorConfig, description="shared oscillator")
    satellites: list[int] | None = Field(
        None, description="PRNs to simulate (those of them above the mask); none = every satellite above the mask"
    )
    elevation_mask_deg: float = Field(10.0, ge=-5.0, le=60.0, description="satellites below are not simulated, deg")
    cn0_model: OpenSkyCn0Model = Field(default_factory=OpenSkyCn0Model, description="open-sky C/N0 versus elevation")
    seed: int = Field(1, ge=0, le=2**63 - 1, description="random seed of noise, fading and oscillator")
    track_rate_hz: float = Field(
        1000.0, gt=0.0, le=1.0e5, description="rate of the signal-parameter truth (code, carrier), Hz"
    )
    truth_rate_hz: float = Field(100.0, gt=0.0, le=1.0e4, description="rate of the trajectory and IMU truth, Hz")
    observation_rate_hz: float = Field(10.0, gt=0.0, le=1.0e3, description="rate of the observation truth, Hz")

    @field_validator("observation_rate_hz")
    @classmethod
    def _rates(cls, rate_hz: float, info: ValidationInfo) -> float:
        track_hz = info.data.get("track_rate_hz")
        if track_hz is not None:
            ratio = track_hz / rate_hz
            if ratio < 1.0 or abs(ratio - round(ratio)) > 1e-9 * ratio:
                raise ValueError(f"{rate_hz:g} Hz must divide track_rate_hz ({track_hz:g} Hz) a whole number of times")
        duration_s = info.data.get("duration_s")
        if duration_s is not None and duration_s * rate_hz < 1.0:
            raise ValueError(
                f"duration_s = {duration_s:g} s is shorter than one observation interval (1 / {rate_hz:g} Hz)"
            )
        return rate_hz


# ---------------------------------------------------------------------------------------------- TOML

_PATH_KIND = "file"  # motion kind whose ``path`` is a file


def _resolve_paths(data: dict, folder: Path) -> dict:
    """Relative ``nav_file`` and trajectory-file paths of a raw scenario dict made absolute against the
    folder of the TOML file (the dict is copied, not changed)."""

    def resolve(value):
        if isinstance(value, str) and value:
            path = Path(value).expanduser()
            return str(path if path.is_absolute() else (folder / path))
        return value

    data = dict(data)
    if "nav_file" in data:
        data["nav_file"] = resolve(data["nav_file"])
    for antenna in ("reference", "rover"):
        section = data.get(antenna)
        if isinstance(section, dict) and isinstance(section.get("motion"), dict):
            motion = dict(section["motion"])
            if motion.get("kind") == _PATH_KIND and "path" in motion:
                motion["path"] = resolve(motion["path"])
            data[antenna] = {**section, "motion": motion}
    return data


_UNION_TAGS = {"static", "turntable", "pedestrian", "file"}


def _dotted(loc: tuple) -> str:
    """A pydantic error location as 'rover.motion.waypoints[2].speed_mps' (union tags dropped)."""
    text = ""
    previous = None
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
        elif previous == "motion" and part in _UNION_TAGS:
            pass  # the discriminated union's tag: the kind was given in the file
        else:
            text += ("." if text else "") + str(part)
        previous = part
    return text or "(top level)"


def _model_at(loc: tuple):
    """The model class of the section holding the field at ``loc``, or None where it cannot be told."""
    current: Any = Scenario
    previous = None
    try:
        for part in loc[:-1]:
            if isinstance(part, int):
                current = typing.get_args(current)[0]
            elif previous == "motion" and part in _UNION_TAGS:
                current = next(m for m in typing.get_args(current) if m.model_fields["kind"].default == part)
            else:
                current = current.model_fields[part].annotation
            while typing.get_origin(current) is typing.Annotated:
                current = typing.get_args(current)[0]
            members = [a for a in typing.get_args(current) if a is not type(None)]
            if typing.get_origin(current) in (typing.Union, types.UnionType) and len(members) == 1:
                current = members[0]
            previous = part
    except (AttributeError, KeyError, IndexError, StopIteration, TypeError):
        return None
    return current if isinstance(current, type) and issubclass(current, BaseModel) else None


def _describe(error: dict) -> str:
    kind = error.get("type", "")
    message = error.get("msg", "invalid")
    message = message.removeprefix("Value error, ")
    if kind == "extra_forbidden":
        model = _model_at(tuple(error.get("loc", ())))
        if model is not None:
            return f"unknown field; this section has {', '.join(model.model_fields)}"
        return "unknown field (misspelt, or not part of this section)"
    if kind == "missing":
        return "required field is missing"
    given = error.get("input")
    if kind == "union_tag_invalid" or kind == "union_tag_not_found":
        return f"{message}"
    if isinstance(given, (dict, list)):
        return message
    return f"{message} (got {given!r})"


def validation_message(source: str, error: ValidationError) -> str:
    """A readable message for a pydantic ValidationError: one line per problem, naming the source
    (file), the dotted field path and what was expected."""
    lines = [f"{source}: {_dotted(tuple(e['loc']))}: {_describe(e)}" for e in error.errors()]
    return "\n".join(lines)


def scenario_from_dict(data: dict, source: str = "scenario") -> Scenario:
    """A Scenario validated from a plain dict; problems raise ConfigurationError naming ``source``."""
    try:
        return Scenario.model_validate(data)
    except ValidationError as error:
        raise ConfigurationError(validation_message(source, error)) from None


def load_scenario(path: str | Path) -> Scenario:
    """The scenario of a TOML file. Relative ``nav_file`` and trajectory-file paths resolve against the
    file's folder. A missing or unparsable file, a field of the wrong type or outside its range, an
    unknown field or a missing nav file raises InputFileError naming the file and the field."""
    path = Path(path)
    data = read_toml(path, kind="scenario file")
    data = _resolve_paths(data, path.resolve().parent)
    if "name" not in data and re.match(_NAME_PATTERN, path.stem):
        data["name"] = path.stem[:80]
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as error:
        raise InputFileError(validation_message(str(path), error)) from None
    if scenario.nav_file is not None and not scenario.nav_file.is_file():
        raise InputFileError(f"{path}: nav_file: {scenario.nav_file} does not exist")
    return scenario


def scenario_to_dict(scenario: Scenario) -> dict:
    """The scenario as plain TOML-ready values (unset optional fields left out)."""
    return scenario.model_dump(mode="json", exclude_none=True)


_NUMBER_ARRAY = re.compile(r"\[\n((?:[ \t]+[-+0-9.eEinfa]+,\n)+)\]")


def scenario_to_toml(scenario: Scenario) -> str:
    """The scenario as TOML text that ``load_scenario`` reads back to an equal scenario (paths are
    written as they are held: absolute after ``load_scenario``)."""
    import tomli_w

    text = tomli_w.dumps(scenario_to_dict(scenario))
    # short number arrays (ENU vectors) on one line: [1.0, 2.0, 3.0]
    text = _NUMBER_ARRAY.sub(
        lambda m: "[" + ", ".join(v.strip().rstrip(",") for v in m.group(1).splitlines()) + "]", text
    )
    header = (
        f"# indoorgnss simulator scenario {scenario.name!r} (format: docs/simulator-scenarios.md)\n"
        "# Units are in the field names: _m metres, _s seconds, _hz hertz, _deg degrees, _ppm, _lsb ...\n\n"
    )
    return header + text


def with_overrides(scenario: Scenario, duration_s: float | None = None, seed: int | None = None) -> Scenario:
    """A copy of the scenario with another duration (s) and/or seed, validated again (a bad value raises
    ConfigurationError)."""
    data = scenario.model_dump()
    if duration_s is not None:
        data["duration_s"] = duration_s
    if seed is not None:
        data["seed"] = seed
    return scenario_from_dict(data, source=f"scenario {scenario.name!r}")
