"""The tables of indoorgnss, one declaration each: columns in order, their type, unit and meaning, which
are required, which form the key, who produces the table and who reads it.

Every producer of a table passes it through ``check_table`` before returning or writing it, so that a
missing or mistyped column is caught where it is made, with the table and the columns named. The column
lists that other modules need (``OBSERVATIONS.required_names``, ``ROVER_OBSERVATIONS.names``, ...) come
from here. ``render_markdown`` writes docs/tables.md from these declarations.

Each table lists every column: the required ones (a table lacks none of them) and the optional ones
(present where known). Extra columns beyond these are allowed and kept after the declared ones. Types are
kinds: ``int``, ``float`` (integers accepted), ``bool``, ``str``; a table without rows passes any type.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import pandas as pd

from indoorgnss.errors import InputFileError


class TableSchemaError(InputFileError):
    """A table lacks required columns or has columns of the wrong type (read from a file, or made by a
    stage); the message names the table and the columns."""


@dataclass(frozen=True)
class Column:
    """One column: its name, kind (int, float, bool, str), unit ("" when it has none) and meaning."""

    name: str
    kind: str
    unit: str
    description: str
    required: bool = True

    @property
    def pandas_dtype(self) -> str:
        """The pandas dtype a producer casts the column to."""
        return {"int": "int64", "float": "float64", "bool": "bool", "str": "object"}[self.kind]


@dataclass(frozen=True)
class TableSchema:
    """A table: its name (as errors name it), a title and description, its columns in order, the columns
    that identify a row, and the modules that produce and read it."""

    name: str
    title: str
    description: str
    columns: tuple[Column, ...]
    key: tuple[str, ...]
    produced_by: tuple[str, ...] = ()
    read_by: tuple[str, ...] = ()
    proposal: bool = False
    """True for a table the next stages will use, declared ahead of them (no producer yet)."""

    @property
    def names(self) -> tuple[str, ...]:
        """Every declared column, in order."""
        return tuple(c.name for c in self.columns)

    @property
    def required_names(self) -> tuple[str, ...]:
        """The required columns, in order."""
        return tuple(c.name for c in self.columns if c.required)

    @property
    def optional_names(self) -> tuple[str, ...]:
        """The optional columns, in order."""
        return tuple(c.name for c in self.columns if not c.required)

    def column(self, name: str) -> Column:
        """The declaration of column ``name``."""
        for column in self.columns:
            if column.name == name:
                return column
        raise KeyError(f"the {self.name} table has no column {name!r}")

    def missing(self, frame: pd.DataFrame) -> list[str]:
        """The required columns that ``frame`` lacks, in order."""
        return [name for name in self.required_names if name not in frame.columns]

    def dtypes(self, names: tuple[str, ...] | None = None) -> dict[str, str]:
        """The pandas dtype of each column of ``names`` (default: the required columns)."""
        return {name: self.column(name).pandas_dtype for name in (names or self.required_names)}


def _kind_matches(series: pd.Series, kind: str) -> bool:
    """Whether a column's values are of the declared kind (any kind when it has no values)."""
    if len(series) == 0:
        return True
    dtype = series.dtype
    if kind == "bool":
        return pd.api.types.is_bool_dtype(dtype)
    if pd.api.types.is_bool_dtype(dtype):
        return False
    if kind == "int":
        return pd.api.types.is_integer_dtype(dtype)
    if kind == "float":
        return pd.api.types.is_float_dtype(dtype) or pd.api.types.is_integer_dtype(dtype)
    return pd.api.types.is_object_dtype(dtype) or pd.api.types.is_string_dtype(dtype)


def check_table(
    frame: pd.DataFrame, schema: TableSchema, *, order: bool = False, types: bool = True, source: str | None = None
) -> pd.DataFrame:
    """``frame`` if it has every required column of ``schema`` and every declared column it has is of the
    declared kind (``types``), else TableSchemaError naming ``source`` (default the table's name), the
    table and the columns. With ``order``, the required columns come first in the schema's order, then
    the others as they were."""
    where = source or schema.name
    missing = schema.missing(frame)
    if missing:
        raise TableSchemaError(f"{where}: the {schema.name} table lacks the column(s) {', '.join(missing)}")
    if types:
        declared = {c.name: c for c in schema.columns}
        wrong = [
            f"{name} ({frame[name].dtype}, expected {declared[name].kind})"
            for name in frame.columns
            if name in declared and not _kind_matches(frame[name], declared[name].kind)
        ]
        if wrong:
            raise TableSchemaError(f"{where}: the {schema.name} table has mistyped column(s) {', '.join(wrong)}")
    if order:
        required = list(schema.required_names)
        frame = frame[required + [name for name in frame.columns if name not in required]]
    return frame


# ------------------------------------------------------------------------------------ shared columns

_CATALOGUE = {
    c.name: c
    for c in (
        Column("gps_week", "int", "week", "GPS week number (full, not modulo 1024)"),
        Column("tow_s", "float", "s", "GPS seconds of week of the epoch"),
        Column("prn", "int", "", "GPS PRN of the satellite"),
        Column("pseudorange_m", "float", "m", "pseudorange"),
        Column("doppler_hz", "float", "Hz", "Doppler, positive when the range shrinks"),
        Column("carrier_cycles", "float", "cycles", "carrier phase, RINEX sign (grows with the range)"),
        Column("cn0_dbhz", "float", "dB-Hz", "carrier-to-noise density ratio C/N0"),
        Column("lock", "bool", "", "carrier phase tracked continuously since the previous epoch (no loss of lock)"),
        Column("receiver_time_s", "float", "s", "the epoch on the receiver's sample clock, from the first sample"),
        Column("elevation_deg", "float", "deg", "elevation of the satellite"),
        Column("azimuth_deg", "float", "deg", "azimuth of the satellite, clockwise from north"),
        Column("lat_deg", "float", "deg", "geodetic latitude (WGS-84)"),
        Column("lon_deg", "float", "deg", "geodetic longitude (WGS-84)"),
        Column("height_m", "float", "m", "ellipsoidal height (WGS-84)"),
        Column("ve_mps", "float", "m/s", "east velocity"),
        Column("vn_mps", "float", "m/s", "north velocity"),
        Column("vu_mps", "float", "m/s", "up velocity"),
        Column("roll_deg", "float", "deg", "roll: positive right side (body x) down"),
        Column("pitch_deg", "float", "deg", "pitch: positive nose (body y) up"),
        Column("yaw_deg", "float", "deg", "yaw: azimuth of the body y axis, clockwise from north"),
        Column("clock_bias_m", "float", "m", "receiver clock bias times c"),
        Column("clock_drift_mps", "float", "m/s", "receiver clock drift times c"),
        Column("status", "str", "", "solution status: ok, or why the epoch failed"),
        Column("num_sats", "int", "", "satellites used in the solution"),
        Column("hdop", "float", "", "horizontal dilution of precision"),
        Column("antenna", "str", "", "the antenna: reference or rover"),
        Column("t_s", "float", "s", "time since the start of the run on the receiver clock"),
        Column("wx_radps", "float", "rad/s", "angular rate of the body relative to the local level, about body x"),
        Column("wy_radps", "float", "rad/s", "angular rate of the body relative to the local level, about body y"),
        Column("wz_radps", "float", "rad/s", "angular rate of the body relative to the local level, about body z"),
    )
}


def _column(name: str, required: bool = True, **override: str) -> Column:
    """The shared column ``name`` of ``_CATALOGUE``, with the fields in ``override`` replaced for one table."""
    return replace(_CATALOGUE[name], required=required, **override)


def _float(name: str, unit: str, description: str, required: bool = True) -> Column:
    """A column of floats that only one table has."""
    return Column(name, "float", unit, description, required)


_POSITION = tuple(_column(name) for name in ("gps_week", "tow_s", "lat_deg", "lon_deg", "height_m"))
_VELOCITY = tuple(_column(name) for name in ("ve_mps", "vn_mps", "vu_mps"))
_ATTITUDE = tuple(_column(name) for name in ("roll_deg", "pitch_deg", "yaw_deg"))
_OBSERVATION = (
    _column("gps_week"),
    _column("tow_s", description="receiver time of reception, GPS seconds of week (receiver clock)"),
    _column("prn"),
    _column("pseudorange_m"),
    _column("doppler_hz"),
    _column("carrier_cycles"),
    _column("cn0_dbhz"),
    _column("lock"),
)

# ------------------------------------------------------------------------------------------ tables

OBSERVATIONS = TableSchema(
    name="observation",
    title="Observations",
    description="One row per (epoch, PRN), the same columns from every receiver and reader; missing values NaN.",
    columns=(
        *_OBSERVATION,
        _column("receiver_time_s", required=False),
        _column("elevation_deg", required=False),
        _column("azimuth_deg", required=False),
    ),
    key=("gps_week", "tow_s", "prn"),
    produced_by=(
        "receiver.observables.observables",
        "io.rinex_obs.read_rinex_obs",
        "io.ubx.read_ubx",
        "io.observations.observation_table",
    ),
    read_by=("positioning.epochs.solve_table", "io.rinex_obs.write_rinex_obs", "receiver.reference_rover"),
)

BLOCK_ESTIMATES = TableSchema(
    name="block",
    title="Block estimates (reference-rover receiver)",
    description="One row per (block, PRN) of the rover's differential estimates against the reference.",
    columns=(
        _column("prn"),
        _column("receiver_time_s", description="centre of the block on the receiver's sample clock"),
        Column("periods", "int", "", "code periods in the block"),
        _float("differential_doppler_hz", "Hz", "differential Doppler f_rr = f_rov - f_ref (Eq 4-1)"),
        _float("differential_code_chips", "chips", "differential code delay of the rover against the reference"),
        _float("differential_code_m", "m", "differential code delay in range"),
        _column("doppler_hz", description="the rover's absolute Doppler f_rov = f_rr + f_ref (Eq 4-12)"),
        _float("reference_doppler_hz", "Hz", "the reference's Doppler over the block"),
        _column("cn0_dbhz", description="the rover's C/N0, from the coherent peak against its noise correlators"),
        _float("reference_cn0_dbhz", "dB-Hz", "the reference's C/N0, from its mean prompt power"),
        Column("detected", "bool", "", "the rover signal is detected (statistic above threshold)"),
        _float("detection_statistic", "", "peak energy over the noise floor"),
        _float("threshold", "", "detection threshold of the statistic"),
        _float("rover_code_offset_chips", "chips", "the rover's code offset from the replica"),
        _float("reference_code_offset_chips", "chips", "the reference's code offset from the replica"),
        Column("peak_on_edge", "bool", "", "the grid maximum lies on the edge of the search grid"),
        Column("cross_correlation_prn", "int", "", "0, or the satellite whose C/A cross-correlation may bias it"),
    ),
    key=("prn", "receiver_time_s"),
    produced_by=("receiver.block_processing.blocks_frame",),
    read_by=("receiver.reference_rover.rover_observations", "receiver.reference_rover_plot"),
)

ROVER_OBSERVATIONS = TableSchema(
    name="rover observation",
    title="Rover observations (reference-rover receiver)",
    description=(
        "The observation columns with the rover's absolute values (carrier phase is not estimated: NaN; lock"
        " = detected; time and pseudorange from the reference, NaN where it has no observation), plus the"
        " differential estimates of the block table."
    ),
    columns=(
        _column("gps_week", kind="float", description="GPS week number (NaN where the reference has no epoch)"),
        _column("tow_s", description="receiver time of reception, GPS seconds of week (from the reference)"),
        _column("prn"),
        _column("pseudorange_m", description="the reference's pseudorange plus the rover's code offset"),
        _column("doppler_hz", description="the rover's absolute Doppler f_rov = f_rr + f_ref (Eq 4-12)"),
        _column("carrier_cycles", description="not estimated: NaN"),
        _column("cn0_dbhz", description="the rover's C/N0"),
        _column("lock", description="the rover signal is detected"),
        *(BLOCK_ESTIMATES.column(name) for name in ("receiver_time_s", "differential_doppler_hz")),
        *(BLOCK_ESTIMATES.column(name) for name in ("differential_code_chips", "differential_code_m")),
        *(BLOCK_ESTIMATES.column(name) for name in ("reference_doppler_hz", "reference_cn0_dbhz", "detected")),
        *(BLOCK_ESTIMATES.column(name) for name in ("detection_statistic", "threshold", "cross_correlation_prn")),
        _column("elevation_deg"),
        _column("azimuth_deg"),
    ),
    key=("receiver_time_s", "prn"),
    produced_by=("receiver.reference_rover.rover_observations",),
    read_by=("cli.rr (rover_observations.csv, RINEX)",),
)

ROVER_FROM_REFERENCE = ("tow_s", "pseudorange_m", "elevation_deg", "azimuth_deg")
"""The rover observation columns interpolated from the reference's observations at each block's receiver
time (``gps_week`` is copied; the rover's code offset is added to the pseudorange)."""

TRUTH_OBSERVATIONS = TableSchema(
    name="truth observation",
    title="Simulator truth observations (truth_observations.csv)",
    description="One row per (epoch, PRN, antenna) of the direct path's true signal parameters.",
    columns=(
        _column("gps_week"),
        _column("tow_s", description="receiver-clock time of the epoch, GPS seconds of week"),
        _column("prn"),
        _column("antenna"),
        _column("pseudorange_m", description="true pseudorange rho + c(b - dt_s) + I + T"),
        _column("doppler_hz"),
        _column(
            "carrier_cycles",
            description="the signal's carrier phase -L/lambda plus the phase wind-up (opposite in sign to the"
            " RINEX carrier phase of the observation table)",
        ),
        _column("cn0_dbhz", description="C/N0 of the direct path at the antenna"),
        _column("lock", description="always true"),
        _float("open_sky_cn0_dbhz", "dB-Hz", "C/N0 the satellite would have in open sky at its elevation"),
        Column("line_of_sight", "bool", "", "the direct path is not blocked"),
        _float("excess_delay_m", "m", "power-weighted excess delay of the secondary (NLOS) paths, 0 without"),
        _float("nlos_cn0_dbhz", "dB-Hz", "C/N0 of the secondary paths together (NaN without)"),
        _float("wind_up_cycles", "cycles", "carrier phase wind-up of the antenna's rotation"),
        _float("range_m", "m", "geometric range from the satellite at transmit time"),
        _float("receiver_clock_bias_m", "m", "receiver clock bias times c"),
        _float("receiver_clock_drift_mps", "m/s", "receiver clock drift times c"),
        _float("satellite_clock_m", "m", "satellite clock offset times c (relativity and TGD included)"),
        _float("iono_m", "m", "Klobuchar ionospheric delay"),
        _float("tropo_m", "m", "Saastamoinen tropospheric delay"),
        _column("elevation_deg"),
        _column("azimuth_deg"),
        Column("environment", "str", "", "the channel environment of the antenna at the epoch"),
    ),
    key=("gps_week", "tow_s", "antenna", "prn"),
    produced_by=("sim.simulate.Simulator.block_tracks",),
    read_by=("tests and benchmarks (truth of the receivers)",),
)

TRUTH_TRAJECTORY = TableSchema(
    name="truth trajectory",
    title="Simulator truth trajectory (truth_trajectory.csv)",
    description="Both antennas at the truth rate: time, geodetic position, ENU velocity, attitude, rates.",
    columns=(
        _column("antenna"),
        _column("t_s", description="time since the start of the run"),
        *_POSITION,
        *_VELOCITY,
        *_ATTITUDE[:2],
        _column("yaw_deg", description="yaw, continuous (not wrapped: its change counts the turns)"),
        _column("wx_radps"),
        _column("wy_radps"),
        _column("wz_radps"),
        _float("east_m", "m", "east position about the site origin"),
        _float("north_m", "m", "north position about the site origin"),
        _float("up_m", "m", "up position about the site origin"),
    ),
    key=("antenna", "gps_week", "tow_s"),
    produced_by=("sim.simulate.trajectory_table",),
    read_by=("tests and benchmarks (truth of the positions)",),
)

TRAJECTORY = TableSchema(
    name="trajectory",
    title="Trajectory",
    description="Positions and velocities over time (DESIGN.md), plus attitude where known.",
    columns=(*_POSITION, *_VELOCITY, *(replace(c, required=False) for c in _ATTITUDE)),
    key=("gps_week", "tow_s"),
    produced_by=("sim.motion.Trajectory.to_table", "io.trajectory.read_trajectory_csv"),
    read_by=("io.trajectory.write_trajectory_csv", "positioning.evaluate"),
)

SOLUTIONS = TableSchema(
    name="solution",
    title="Single-point solutions (pvt.csv)",
    description="The trajectory of epoch-by-epoch least squares, with clock, DOPs, counts and status; failed "
    "epochs keep their row with NaN coordinates.",
    columns=(
        *_POSITION,
        *_VELOCITY,
        _column("clock_bias_m"),
        _column("clock_drift_mps"),
        _float("gdop", "", "geometric dilution of precision"),
        _float("pdop", "", "position dilution of precision"),
        _column("hdop"),
        _float("vdop", "", "vertical dilution of precision"),
        _float("tdop", "", "time dilution of precision"),
        _column("num_sats"),
        Column("num_excluded", "int", "", "satellites the residual test excluded as outliers"),
        Column("num_flagged", "int", "", "satellites the residual test flags in the final solution"),
        _column(
            "status",
            description="ok, too_few_satellites, singular_geometry, not_converged or residual_test_failed",
        ),
        Column("velocity_status", "str", "", "velocity solution status (when velocity is solved)", False),
        Column("num_sats_doppler", "int", "", "satellites used in the velocity solution", False),
    ),
    key=("gps_week", "tow_s"),
    produced_by=("positioning.epochs.solve_table",),
    read_by=("io.trajectory.write_trajectory_csv", "io.trajectory_formats", "positioning.evaluate"),
)

REFERENCE_TRUTH = TableSchema(
    name="reference truth",
    title="Reference truth (ground-truth files)",
    description="A ground-truth trajectory read from a five-column file (as UrbanNav's groundTruth_TST.csv).",
    columns=_POSITION,
    key=("gps_week", "tow_s"),
    produced_by=("io.trajectory.read_truth",),
    read_by=("positioning.evaluate",),
)

TRAJECTORY_EXPORT = TableSchema(
    name="trajectory export",
    title="Trajectory exports (KML, GeoJSON, NMEA GGA)",
    description="What the exports read of a trajectory or solution table.",
    columns=(
        *_POSITION,
        _column("num_sats", required=False),
        _column("hdop", required=False),
        _column("status", required=False),
    ),
    key=("gps_week", "tow_s"),
    produced_by=("any trajectory or solution table",),
    read_by=("io.trajectory_formats",),
)

MOTION_FILE = TableSchema(
    name="motion file",
    title="Trajectory files of the simulator's file motion",
    description="A trajectory CSV that a scenario's file motion follows (spline through the rows).",
    columns=(*_POSITION, *(replace(c, required=False) for c in _ATTITUDE)),
    key=("gps_week", "tow_s"),
    produced_by=("a user, or any trajectory table",),
    read_by=("sim.motion (file motion)",),
)

# --------------------------------------------------------------------- proposals for the next stages

_IMU_TIME = (_column("gps_week"), _column("tow_s", description="end of the IMU interval, GPS seconds of week"))
_INCREMENTS = (
    _float("dvx_mps", "m/s", "velocity increment over the interval, body x (right)"),
    _float("dvy_mps", "m/s", "velocity increment over the interval, body y (forward)"),
    _float("dvz_mps", "m/s", "velocity increment over the interval, body z (up)"),
    _float("dthx_rad", "rad", "angle increment over the interval about body x"),
    _float("dthy_rad", "rad", "angle increment over the interval about body y"),
    _float("dthz_rad", "rad", "angle increment over the interval about body z"),
)

IMU_INCREMENTS = TableSchema(
    name="IMU increment",
    title="IMU samples as increments",
    description="One row per IMU interval: velocity and angle increments in the body frame (x right, y forward, z up).",
    columns=(*_IMU_TIME, *_INCREMENTS),
    key=("gps_week", "tow_s"),
    produced_by=("ins IMU readers and the IMU synthesizer (to come)",),
    read_by=("ins mechanization (to come)",),
    proposal=True,
)

IMU_RATES = TableSchema(
    name="IMU rate",
    title="IMU samples as rates",
    description="One row per IMU sample: specific force and angular rate in the body frame.",
    columns=(
        *_IMU_TIME,
        _float("ax_mps2", "m/s^2", "specific force along body x"),
        _float("ay_mps2", "m/s^2", "specific force along body y"),
        _float("az_mps2", "m/s^2", "specific force along body z"),
        _float("wx_radps", "rad/s", "angular rate (gyro) about body x"),
        _float("wy_radps", "rad/s", "angular rate (gyro) about body y"),
        _float("wz_radps", "rad/s", "angular rate (gyro) about body z"),
    ),
    key=("gps_week", "tow_s"),
    produced_by=("ins IMU readers (to come)",),
    read_by=("ins mechanization (to come)",),
    proposal=True,
)

IMU_TRUTH = TableSchema(
    name="IMU truth",
    title="IMU truth (simulator)",
    description="The synthesized IMU increments with the biases applied to them.",
    columns=(
        *_IMU_TIME,
        *_INCREMENTS,
        _float("bax_mps2", "m/s^2", "accelerometer bias applied, body x"),
        _float("bay_mps2", "m/s^2", "accelerometer bias applied, body y"),
        _float("baz_mps2", "m/s^2", "accelerometer bias applied, body z"),
        _float("bgx_radps", "rad/s", "gyro bias applied, body x"),
        _float("bgy_radps", "rad/s", "gyro bias applied, body y"),
        _float("bgz_radps", "rad/s", "gyro bias applied, body z"),
    ),
    key=("gps_week", "tow_s"),
    produced_by=("sim IMU synthesis (to come)",),
    read_by=("ins characterization and tests (to come)",),
    proposal=True,
)

_SIGMAS = tuple(
    _float(f"{name}_sd_{unit}", unit.replace("mps", "m/s"), f"standard deviation of {what}")
    for name, unit, what in (
        ("east", "m", "the east position"),
        ("north", "m", "the north position"),
        ("up", "m", "the up position"),
        ("ve", "mps", "the east velocity"),
        ("vn", "mps", "the north velocity"),
        ("vu", "mps", "the up velocity"),
        ("roll", "deg", "roll"),
        ("pitch", "deg", "pitch"),
        ("yaw", "deg", "yaw"),
    )
)

FILTER_TRAJECTORY = TableSchema(
    name="filter trajectory",
    title="Filter trajectory (tightly coupled GPS/INS)",
    description="The filter's state at each output epoch with its standard deviations and measurement counts.",
    columns=(
        *_POSITION,
        *_VELOCITY,
        *_ATTITUDE,
        _column("clock_bias_m"),
        _column("clock_drift_mps"),
        *_SIGMAS,
        _column("num_sats", description="satellites whose measurements the update used"),
        Column("num_rejected", "int", "", "satellites whose measurements the innovation test rejected"),
        _column("status", description="filter status: aligning, navigating, coasting, ..."),
    ),
    key=("gps_week", "tow_s"),
    produced_by=("ins filter (to come)",),
    read_by=("io.trajectory.write_trajectory_csv", "positioning.evaluate"),
    proposal=True,
)

INNOVATIONS = TableSchema(
    name="innovation",
    title="Filter innovations",
    description="One row per measurement offered to a filter update.",
    columns=(
        _column("gps_week"),
        _column("tow_s"),
        _column("prn"),
        Column("kind", "str", "", "the measurement: pseudorange, doppler, ..."),
        _float("innovation", "m or Hz", "measurement minus prediction, in the unit of its kind"),
        _float("innovation_sd", "m or Hz", "predicted standard deviation of the innovation"),
        _float("normalized_innovation", "", "innovation over its predicted standard deviation"),
        Column("used", "bool", "", "the update used the measurement"),
    ),
    key=("gps_week", "tow_s", "prn", "kind"),
    produced_by=("ins filter (to come)",),
    read_by=("analysis and reports (to come)",),
    proposal=True,
)

DOPPLER_ERRORS = TableSchema(
    name="Doppler error",
    title="Doppler errors (characterization)",
    description="Measured Doppler against the truth, keyed like the observations.",
    columns=(
        _column("gps_week"),
        _column("tow_s"),
        _column("prn"),
        _column("doppler_hz", description="measured Doppler"),
        _float("true_doppler_hz", "Hz", "true Doppler of the direct path"),
        _float("doppler_error_hz", "Hz", "measured minus true Doppler"),
        _float("error_bound_hz", "Hz", "the theoretical bound of the error (its standard deviation)"),
        _float("speed_mps", "m/s", "the antenna's speed"),
        _column("cn0_dbhz", required=False),
    ),
    key=("gps_week", "tow_s", "prn"),
    produced_by=("analysis Doppler characterization (to come)",),
    read_by=("analysis statistics and reports (to come)",),
    proposal=True,
)

TABLES = (
    OBSERVATIONS,
    ROVER_OBSERVATIONS,
    BLOCK_ESTIMATES,
    TRUTH_OBSERVATIONS,
    TRUTH_TRAJECTORY,
    TRAJECTORY,
    SOLUTIONS,
    REFERENCE_TRUTH,
    TRAJECTORY_EXPORT,
    MOTION_FILE,
    IMU_INCREMENTS,
    IMU_RATES,
    IMU_TRUTH,
    FILTER_TRAJECTORY,
    INNOVATIONS,
    DOPPLER_ERRORS,
)
"""Every table, in the order docs/tables.md lists them."""


# --------------------------------------------------------------------------------------------- docs


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def render_table(schema: TableSchema) -> str:
    """The Markdown section of one table: description, key, producers, readers and a column table."""
    lines = [f"## {schema.title}", ""]
    if schema.proposal:
        lines += ["*Proposal for the next stages; no code produces it yet.*", ""]
    lines += [
        schema.description,
        "",
        f"- Name in errors: `{schema.name}`",
        f"- Key: {', '.join(f'`{k}`' for k in schema.key)}",
        f"- Produced by: {', '.join(schema.produced_by)}",
        f"- Read by: {', '.join(schema.read_by)}",
        "",
        "| column | type | unit | required | meaning |",
        "|---|---|---|---|---|",
    ]
    for c in schema.columns:
        required = "yes" if c.required else "optional"
        lines.append(f"| `{c.name}` | {c.kind} | {_cell(c.unit)} | {required} | {_cell(c.description)} |")
    return "\n".join(lines) + "\n"


def render_markdown() -> str:
    """docs/tables.md: every table of ``TABLES`` (``render_table``) under a short introduction."""
    intro = (
        "# Tables\n\n"
        "Every table indoorgnss produces or reads, with its columns in order. This page is generated from\n"
        "`python/indoorgnss/io/schema.py` by `indoorgnss.io.schema.render_markdown()` (a test checks that it\n"
        "matches); edit the schema, then regenerate the page:\n\n"
        "    python -c \"from indoorgnss.io.schema import render_markdown; print(render_markdown(), end='')\""
        " > docs/tables.md\n\n"
        "Every producer passes its table through `check_table`, which names the table and the columns that\n"
        "are missing or mistyped. Required columns are always present; optional ones where known; extra\n"
        "columns may follow the declared ones. Types: `int`, `float` (integers accepted), `bool`, `str`.\n"
        "Missing values are NaN. Units are SI unless the unit column says otherwise.\n"
    )
    contents = "\n".join(f"- [{t.title}](#{_anchor(t.title)})" for t in TABLES)
    return intro + "\n" + contents + "\n\n" + "\n".join(render_table(t) for t in TABLES)


def _anchor(title: str) -> str:
    """The GitHub anchor of a Markdown heading."""
    text = "".join(ch for ch in title.lower() if ch.isalnum() or ch in " -_")
    return text.replace(" ", "-")
