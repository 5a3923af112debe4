"""The standard receiver from IF samples to positions: acquisition, tracking, navigation message,
observables, PVT. Each stage is its own module (``receiver/``, ``positioning/``); this one strings them
together and writes what they produced."""

from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from indoorgnss.errors import InputFileError
from indoorgnss.gnss.ephemeris import GpsEphemeris, NavigationData
from indoorgnss.gnss.time import gps_from_datetime
from indoorgnss.io.atomic import atomic_output
from indoorgnss.io.ifdata import IfSource
from indoorgnss.io.rinex_obs import write_rinex_obs
from indoorgnss.io.trajectory import write_trajectory_csv
from indoorgnss.io.trajectory_formats import write_geojson, write_kml, write_nmea
from indoorgnss.positioning.epochs import solve_table
from indoorgnss.positioning.wls import SolverConfig
from indoorgnss.receiver.acquisition import AcquisitionResult, AcquisitionSettings, acquire_source
from indoorgnss.receiver.navigation import NavigationDecoder
from indoorgnss.receiver.observables import DEFAULT_OBSERVATION_RATE_HZ, channel_bits, observables
from indoorgnss.receiver.tracking import TrackingConfig, track
from indoorgnss.receiver.tracking_plot import plot_channel


@dataclass
class ReceiverRun:
    """What one run of the standard receiver produced."""

    acquisition: list[AcquisitionResult]
    tracks: dict[int, pd.DataFrame]
    navigation: NavigationData
    observations: pd.DataFrame
    pvt: pd.DataFrame
    decoded_prns: list[int] = field(default_factory=list)

    def write(self, out: Path, name: str, plots: bool = True) -> None:
        """The run's files in `out` (created if missing): acquisition.csv, observations.csv and .rnx,
        pvt.csv, .kml, .geojson, .nmea, and tracking_PRNnn.png per channel (each written atomically;
        `name`, the recording's, titles the plots and the KML)."""
        out.mkdir(parents=True, exist_ok=True)
        with atomic_output(out / "acquisition.csv") as temporary:
            pd.DataFrame([r.to_record() for r in self.acquisition]).to_csv(temporary, index=False)
        with atomic_output(out / "observations.csv") as temporary:
            self.observations.to_csv(temporary, index=False, float_format="%.12g")
        if not self.observations.empty:
            write_rinex_obs(self.observations, out / "observations.rnx")
        if not self.pvt.empty:
            write_trajectory_csv(self.pvt, out / "pvt.csv")
            write_kml(self.pvt, out / "pvt.kml", name=name)
            write_geojson(self.pvt, out / "pvt.geojson")
            write_nmea(self.pvt, out / "pvt.nmea")
        if plots:
            for prn, frame in self.tracks.items():
                plot_channel(frame, out / f"tracking_PRN{prn:02d}.png", title=f"{name}: PRN {prn}")


def current_gps_week() -> int:
    """Today's GPS week: the reference that resolves the broadcast 10-bit week (right for recordings made
    within 9.8 years of today)."""
    return gps_from_datetime(_dt.datetime.now(_dt.timezone.utc).replace(tzinfo=None))[0]


def decode_navigation(tracks: dict[int, pd.DataFrame], receiver_week: int) -> dict[int, GpsEphemeris]:
    """Ephemerides decoded from each channel's data bits (channels whose subframes 1-3 were received)."""
    decoded = {}
    for prn, frame in tracks.items():
        bits, _, first_key = channel_bits(frame)
        decoder = NavigationDecoder(prn, receiver_week)
        decoder.add_bits(bits, first_key)
        if decoder.ephemeris is not None:
            decoded[prn] = decoder.ephemeris
    return decoded


def run_receiver(
    source: IfSource,
    *,
    navigation: NavigationData | None = None,
    receiver_week: int | None = None,
    duration_s: float | None = None,
    acquisition: AcquisitionSettings = AcquisitionSettings(coherent_ms=4, noncoherent=10),
    tracking: TrackingConfig = TrackingConfig(),
    solver: SolverConfig = SolverConfig(),
    observation_rate_hz: float = DEFAULT_OBSERVATION_RATE_HZ,
    progress=None,
) -> ReceiverRun:
    """Acquire every PRN, track the detected ones, decode their navigation messages, form observables
    every 1/observation_rate_hz s and solve a position at each epoch. Ephemerides come from
    `navigation` (a RINEX file's) when given, else from the decoded messages (about 30 s of signal; the
    10-bit week is resolved against `receiver_week`, by default today's)."""
    found = acquire_source(source, range(1, 33), acquisition)
    tracks = track(source, None, None, found, duration_s, tracking, progress=progress)
    tracks = {prn: frame for prn, frame in tracks.items() if not frame.empty}
    if navigation is None or not navigation.ephemerides:
        decoded = decode_navigation(tracks, receiver_week if receiver_week is not None else current_gps_week())
        if not decoded:
            raise InputFileError(
                f"{source.path}: no ephemeris: give a navigation file "
                "(--nav), or track at least 30 s so that subframes 1-3 are received"
            )
        navigation = NavigationData(list(decoded.values()), None)
    week = receiver_week if receiver_week is not None else max(e.week for e in navigation.ephemerides)
    table = observables(tracks, week, observation_rate_hz)
    pvt = solve_table(table, navigation, solver, velocity=True) if not table.empty else pd.DataFrame()
    return ReceiverRun(
        found, tracks, navigation, table, pvt, sorted({e.prn for e in navigation.ephemerides} & set(tracks))
    )
