"""Named scenarios: the thesis' experiments, ready to simulate by name.

- ``wh-1`` .. ``wh-8``: the residential-house turntable tests of thesis Table 4.1 (radius and rotation
  rate; WH-1 to WH-7 on the main floor, environment "residential"; WH-8 in the basement, "basement").
- ``navlab-static``, ``navlab-walk``: the NavLab tests of Section 4.3.1 (third floor of the CCIT
  building, concrete walls and metal-coated windows, environment "concrete"; reference antenna on the
  roof).
- ``house-main-floor-walk``, ``house-basement-walk``: the pedestrian tests of Section 5.2 (static initial
  alignment in the backyard, a walk in, about five minutes on the main floor or three in the basement,
  a walk out and a final alignment). The rover's environment follows its position: the house's
  footprint is an ``EnvironmentZone`` ("residential" above, "basement" below -1.25 m), outdoors elsewhere.
- ``open-sky-static``: both antennas static outdoors.

Geometry (local ENU of the site, which is the outdoor reference antenna, m): the reference stands in the
backyard at the origin, north of the house (Section 5.2.3: "the rover started from an open sky area in
the backyard (north of the house)"); the house occupies east -7..7, north -16..-4, with its back door at
(0, -4) and its front door at (0, -16); the main floor is at up 0, the basement floor at up -2.5. The
turntable stands in the middle of the house, 8 m from the reference.

All presets use the built-in nominal constellation and the default start (2022-01-01 00:00 GPST), so they
need no external file; durations fit the experiment and ``with_overrides`` (the CLI's ``--duration``)
shortens them.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from indoorgnss.errors import ConfigurationError
from indoorgnss.sim.motion import PedestrianMotion, StaticMotion, TurntableMotion, Waypoint
from indoorgnss.sim.scenario import AntennaConfig, EnvironmentZone, Scenario, SiteConfig

# Thesis Table 4.1: test ID -> (location, turntable radius cm, rotation rate turn/min, linear speed cm/s).
TABLE_4_1: dict[str, tuple[str, float, float, float]] = {
    "wh-1": ("Main floor", 36.0, 1.0, 3.8),
    "wh-2": ("Main floor", 36.0, 2.0, 7.5),
    "wh-3": ("Main floor", 36.0, 3.0, 11.3),
    "wh-4": ("Main floor", 36.0, 4.0, 15.1),
    "wh-5": ("Main floor", 51.0, 4.0, 21.4),
    "wh-6": ("Main floor", 51.0, 8.0, 42.7),
    "wh-7": ("Main floor", 51.0, 15.0, 80.1),
    "wh-8": ("Basement", 36.0, 4.0, 15.1),
}

HOUSE_EAST_M = (-7.0, 7.0)
HOUSE_NORTH_M = (-16.0, -4.0)
BASEMENT_FLOOR_UP_M = -2.5
BASEMENT_BOUNDARY_UP_M = -1.25  # halfway down the stairs
TURNTABLE_CENTER_ENU_M = (0.0, -8.0, 0.0)
NAVLAB_SITE = SiteConfig(lat_deg=51.0802, lon_deg=-114.1328, height_m=1115.0)  # CCIT roof, U of Calgary (approx.)
NAVLAB_ROVER_ENU_M = (10.0, -6.0, -6.0)  # third floor, under the roof antenna's edge of the building

WH_DURATION_S = 180.0
"""Turntable runs: 3 minutes, at least three turns at the slowest rate (WH-1, 1 turn/min)."""


def house_zones() -> list[EnvironmentZone]:
    """The house: its main floor ("residential") and basement ("basement")."""
    footprint = dict(
        east_min_m=HOUSE_EAST_M[0],
        east_max_m=HOUSE_EAST_M[1],
        north_min_m=HOUSE_NORTH_M[0],
        north_max_m=HOUSE_NORTH_M[1],
    )
    return [
        EnvironmentZone(environment="basement", up_max_m=BASEMENT_BOUNDARY_UP_M, **footprint),
        EnvironmentZone(environment="residential", up_min_m=BASEMENT_BOUNDARY_UP_M, **footprint),
    ]


def _outdoor_reference() -> AntennaConfig:
    return AntennaConfig(motion=StaticMotion(offset_enu_m=(0.0, 0.0, 0.0)), environment="outdoor")


def walk_schedule(motion: PedestrianMotion) -> list[tuple[float, float]]:
    """(arrival s, departure s) at each waypoint of a pedestrian path, by the schedule that
    ``sim.motion.PedestrianMotion`` documents (leg length / speed, then the pause)."""
    here = np.asarray(motion.start_enu_m, dtype=float)
    clock = motion.initial_pause_s
    times = []
    for wp in motion.waypoints:
        target = np.array([wp.east_m, wp.north_m, wp.up_m])
        clock += float(np.linalg.norm(target - here)) / wp.speed_mps
        times.append((clock, clock + wp.pause_s))
        clock += wp.pause_s
        here = target
    return times


def _turntable(name: str) -> Scenario:
    location, radius_cm, rate, speed_cms = TABLE_4_1[name]
    basement = location == "Basement"
    center = (TURNTABLE_CENTER_ENU_M[0], TURNTABLE_CENTER_ENU_M[1], BASEMENT_FLOOR_UP_M if basement else 0.0)
    return Scenario(
        name=name,
        description=(
            f"Thesis Table 4.1 test {name.upper()}: turntable in the residential house ({location.lower()}), "
            f"radius {radius_cm:g} cm, {rate:g} turn/min ({speed_cms:g} cm/s); reference antenna "
            f"static outdoors in the backyard, 8 m away."
        ),
        duration_s=WH_DURATION_S,
        reference=_outdoor_reference(),
        rover=AntennaConfig(
            motion=TurntableMotion(radius_m=radius_cm / 100.0, rate_turns_per_min=rate, center_enu_m=center),
            environment="basement" if basement else "residential",
        ),
    )


def _navlab_static() -> Scenario:
    return Scenario(
        name="navlab-static",
        description=(
            "Thesis Section 4.3.1, static test: rover antenna static in the NavLab (third floor of the CCIT "
            "building, concrete walls, metal-coated windows, ~25 dB insertion loss); reference antenna on "
            "the roof."
        ),
        duration_s=300.0,
        site=NAVLAB_SITE,
        reference=_outdoor_reference(),
        rover=AntennaConfig(motion=StaticMotion(offset_enu_m=NAVLAB_ROVER_ENU_M), environment="concrete"),
    )


def navlab_walk_motion() -> PedestrianMotion:
    """Back and forth along a 10 m straight line in the lab at 0.8 m/s (2 s to turn at the far end),
    standing 5 s (a ZUPT) at the start end: a stop every 32 s (Section 4.3.1: ZUPTs every 30 s); ten
    round trips after a 30-s start."""
    east, north, up = NAVLAB_ROVER_ENU_M
    waypoints = []
    for _ in range(10):
        waypoints.append(Waypoint(east_m=east + 10.0, north_m=north, up_m=up, speed_mps=0.8, pause_s=2.0))
        waypoints.append(Waypoint(east_m=east, north_m=north, up_m=up, speed_mps=0.8, pause_s=5.0))
    return PedestrianMotion(start_enu_m=NAVLAB_ROVER_ENU_M, initial_pause_s=30.0, waypoints=waypoints)


def _navlab_walk() -> Scenario:
    motion = navlab_walk_motion()
    end = walk_schedule(motion)[-1][1]
    return Scenario(
        name="navlab-walk",
        description=(
            "Thesis Section 4.3.1, dynamic tests: a pedestrian walks the rover antenna back and forth along "
            "straight lines in the NavLab (concrete building) with a stop every 30 s; reference on the roof."
        ),
        duration_s=float(np.ceil(end)),
        site=NAVLAB_SITE,
        reference=_outdoor_reference(),
        rover=AntennaConfig(motion=motion, environment="concrete"),
    )


BACKYARD_START_ENU_M = (3.0, -1.0, 0.0)
MAIN_FLOOR_ALIGNMENT_S = 145.0  # indoors from t ~ 150 s, as in thesis Figure 5-7 (150 s < t < 450 s)
BASEMENT_ALIGNMENT_S = 195.0  # in the basement from t ~ 220 s, as in Section 5.2.4 (t = 220 s to 400 s)
FINAL_ALIGNMENT_S = 90.0


def main_floor_walk_motion() -> PedestrianMotion:
    """Backyard alignment (145 s), in by the back door, five rooms of the main floor with 53-s stops,
    about five minutes indoors, out by the back door, final alignment (90 s)."""
    w = Waypoint
    rooms = [(-4.0, -7.0), (-4.5, -12.5), (3.5, -13.0), (4.5, -7.5), (0.0, -10.0)]
    waypoints = [w(east_m=0.0, north_m=-2.5, speed_mps=1.0), w(east_m=0.0, north_m=-5.5, speed_mps=0.8)]
    for e, n in rooms:
        waypoints.append(w(east_m=e, north_m=n, speed_mps=1.0, pause_s=53.0))
    waypoints += [
        w(east_m=0.0, north_m=-5.5, speed_mps=1.0),
        w(east_m=0.0, north_m=-2.5, speed_mps=0.8),
        w(east_m=BACKYARD_START_ENU_M[0], north_m=BACKYARD_START_ENU_M[1], speed_mps=1.0, pause_s=FINAL_ALIGNMENT_S),
    ]
    return PedestrianMotion(
        start_enu_m=BACKYARD_START_ENU_M, initial_pause_s=MAIN_FLOOR_ALIGNMENT_S, waypoints=waypoints
    )


def basement_walk_motion() -> PedestrianMotion:
    """Backyard alignment (195 s), in by the back door, down the stairs, three 47-s stops in the basement
    (about three minutes below), up the stairs, out by the front door and around the house to the
    backyard (Section 5.2.4), final alignment (90 s)."""
    w = Waypoint
    down = BASEMENT_FLOOR_UP_M
    waypoints = [
        w(east_m=0.0, north_m=-2.5, speed_mps=1.0),
        w(east_m=0.0, north_m=-5.5, speed_mps=0.8),
        w(east_m=-3.0, north_m=-7.0, speed_mps=1.0),
        w(east_m=-3.0, north_m=-10.5, up_m=down, speed_mps=0.4),  # stairs down
        w(east_m=-5.0, north_m=-13.0, up_m=down, speed_mps=0.8, pause_s=47.0),
        w(east_m=3.0, north_m=-13.5, up_m=down, speed_mps=0.8, pause_s=47.0),
        w(east_m=2.5, north_m=-8.0, up_m=down, speed_mps=0.8, pause_s=47.0),
        w(east_m=-3.0, north_m=-10.5, up_m=down, speed_mps=0.8),
        w(east_m=-3.0, north_m=-7.0, speed_mps=0.4),  # stairs up
        w(east_m=0.0, north_m=-15.0, speed_mps=1.0),
        w(east_m=0.0, north_m=-18.5, speed_mps=0.8),  # front door
        w(east_m=9.5, north_m=-18.5, speed_mps=1.2),
        w(east_m=9.5, north_m=-1.0, speed_mps=1.2),  # around the house
        w(east_m=BACKYARD_START_ENU_M[0], north_m=BACKYARD_START_ENU_M[1], speed_mps=1.0, pause_s=FINAL_ALIGNMENT_S),
    ]
    return PedestrianMotion(start_enu_m=BACKYARD_START_ENU_M, initial_pause_s=BASEMENT_ALIGNMENT_S, waypoints=waypoints)


def _walk_scenario(name: str, description: str, motion: PedestrianMotion) -> Scenario:
    end = walk_schedule(motion)[-1][1]
    return Scenario(
        name=name,
        description=description,
        duration_s=float(np.ceil(end)),
        reference=_outdoor_reference(),
        rover=AntennaConfig(motion=motion, environment="outdoor", zones=house_zones()),
    )


def _house_main_floor_walk() -> Scenario:
    return _walk_scenario(
        "house-main-floor-walk",
        (
            "Thesis Section 5.2.3: a pedestrian carries the rover antenna (and IMU) from a static initial alignment in "
            "the backyard into the residential house, about five minutes on the main floor (~7 dB insertion loss), "
            "out again and a final alignment; reference antenna static in the backyard."
        ),
        main_floor_walk_motion(),
    )


def _house_basement_walk() -> Scenario:
    return _walk_scenario(
        "house-basement-walk",
        (
            "Thesis Section 5.2.4: as the main-floor walk, but down the stairs for about three minutes in the basement "
            "(~16 dB insertion loss), then out by the front door and around the house to the backyard."
        ),
        basement_walk_motion(),
    )


def _open_sky_static() -> Scenario:
    return Scenario(
        name="open-sky-static",
        description="Both antennas static outdoors under open sky, 5 m apart: the baseline of every comparison.",
        duration_s=120.0,
        reference=_outdoor_reference(),
        rover=AntennaConfig(motion=StaticMotion(offset_enu_m=(5.0, 0.0, 0.0)), environment="outdoor"),
    )


def _wh(name: str) -> Callable[[], Scenario]:
    return lambda: _turntable(name)


PRESETS: dict[str, tuple[str, Callable[[], Scenario]]] = {
    **{
        name: (f"Table 4.1 {name.upper()}: turntable {radius:g} cm, {rate:g} turn/min, {location.lower()}", _wh(name))
        for name, (location, radius, rate, _speed) in TABLE_4_1.items()
    },
    "navlab-static": ("NavLab (concrete building), rover static", _navlab_static),
    "navlab-walk": ("NavLab (concrete building), pedestrian back and forth with stops", _navlab_walk),
    "house-main-floor-walk": (
        "Section 5.2.3: pedestrian, alignment outdoors, ~5 min on the main floor, out",
        _house_main_floor_walk,
    ),
    "house-basement-walk": (
        "Section 5.2.4: pedestrian, alignment outdoors, ~3 min in the basement, out",
        _house_basement_walk,
    ),
    "open-sky-static": ("both antennas static outdoors", _open_sky_static),
}
"""Preset name -> (one-line description, factory returning the Scenario)."""


def preset(name: str) -> Scenario:
    """The scenario of a preset name (``PRESETS``); an unknown name raises ConfigurationError listing them."""
    try:
        _description, factory = PRESETS[name]
    except KeyError:
        raise ConfigurationError(f"unknown scenario preset {name!r}; presets are: {', '.join(PRESETS)}") from None
    return factory()


def list_presets() -> list[tuple[str, str]]:
    """(name, one-line description) of every preset, in a stable order."""
    return [(name, description) for name, (description, _factory) in PRESETS.items()]
