"""Scenario files: typed models, TOML round trip, errors that name the file and field, presets."""

import math
from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError

from indoorgnss.errors import ConfigurationError, InputFileError
from indoorgnss.sim.channel import ENVIRONMENTS
from indoorgnss.sim.motion import PedestrianMotion, StaticMotion, TurntableMotion, simulate_motion
from indoorgnss.sim.paths import DEFAULT_TARGET_RMS, amplitude_for_cn0
from indoorgnss.sim.presets import PRESETS, TABLE_4_1, list_presets, preset, walk_schedule
from indoorgnss.sim.scenario import (
    AntennaConfig,
    EnvironmentZone,
    FrontEndConfig,
    Scenario,
    StartConfig,
    load_scenario,
    scenario_to_toml,
    with_overrides,
)


def _write(tmp_path: Path, text: str, name: str = "scenario.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("name", list(PRESETS))
def test_every_preset_validates_and_round_trips(name, tmp_path):
    scenario = preset(name)
    assert isinstance(scenario, Scenario) and scenario.name == name
    assert scenario.nav_file is None  # the built-in demo needs no external file
    path = _write(tmp_path, scenario_to_toml(scenario))
    loaded = load_scenario(path)
    assert loaded == scenario
    assert scenario_to_toml(loaded) == scenario_to_toml(scenario)
    for antenna in (scenario.reference, scenario.rover):
        assert set(antenna.environments) <= set(ENVIRONMENTS)
    assert scenario.reference.environment == "outdoor" and isinstance(scenario.reference.motion, StaticMotion)


def test_list_presets():
    names = [name for name, _ in list_presets()]
    assert names == list(PRESETS)
    assert {
        "wh-1",
        "wh-8",
        "navlab-static",
        "navlab-walk",
        "house-main-floor-walk",
        "house-basement-walk",
        "open-sky-static",
    } <= set(names)
    assert all(description for _, description in list_presets())


@pytest.mark.parametrize("name", [f"wh-{k}" for k in range(1, 9)])
def test_turntable_presets_match_table_4_1(name):
    """Thesis Table 4.1: radius (cm), rotation rate (turn/min), location; the linear speed 2 pi r rate
    agrees with the table's column to its 0.1 cm/s rounding."""
    location, radius_cm, rate, speed_cms = TABLE_4_1[name]
    scenario = preset(name)
    motion = scenario.rover.motion
    assert isinstance(motion, TurntableMotion)
    assert motion.radius_m == pytest.approx(radius_cm / 100.0)
    assert motion.rate_turns_per_min == rate
    assert scenario.rover.environment == ("basement" if location == "Basement" else "residential")
    assert 2 * math.pi * motion.radius_m * rate / 60.0 * 100.0 == pytest.approx(speed_cms, abs=0.06)
    # the reference stands a few metres away, outdoors
    assert 3.0 < np.linalg.norm(np.asarray(motion.center_enu_m)[:2]) < 20.0
    assert scenario.duration_s * rate / 60.0 >= 3.0  # at least three turns


def test_table_4_1_values():
    assert [TABLE_4_1[f"wh-{k}"][1] for k in range(1, 9)] == [36, 36, 36, 36, 51, 51, 51, 36]
    assert [TABLE_4_1[f"wh-{k}"][2] for k in range(1, 9)] == [1, 2, 3, 4, 4, 8, 15, 4]
    assert [TABLE_4_1[f"wh-{k}"][0] for k in range(1, 9)] == ["Main floor"] * 7 + ["Basement"]


@pytest.mark.parametrize(
    "name, inside, seconds, entry_s",
    [
        ("house-main-floor-walk", "residential", 300.0, 150.0),  # Section 5.2.3: ~5 min, 150 s < t < 450 s
        ("house-basement-walk", "basement", 180.0, 220.0),  # Section 5.2.4: ~3 min, t = 220 s to 400 s
    ],
)
def test_house_walks_go_in_and_out(name, inside, seconds, entry_s):
    scenario = preset(name)
    motion = scenario.rover.motion
    assert isinstance(motion, PedestrianMotion)
    trajectory = simulate_motion(motion, scenario.duration_s, 10.0)
    environment = scenario.rover.environment_at(trajectory.position_enu_m)
    assert environment[0] == "outdoor" and environment[-1] == "outdoor"
    assert np.all(trajectory.speed_mps[trajectory.t_s < 60.0] == 0.0)  # static initial alignment
    assert np.all(trajectory.speed_mps[trajectory.t_s > scenario.duration_s - 60.0] == 0.0)  # final alignment
    assert trajectory.speed_mps.max() <= 1.3  # walking pace
    t_inside = trajectory.t_s[environment == inside]
    assert len(t_inside) / 10.0 == pytest.approx(seconds, abs=15.0)
    assert t_inside[0] == pytest.approx(entry_s, abs=15.0)
    assert scenario.duration_s >= walk_schedule(motion)[-1][1]


def test_navlab_presets_are_concrete():
    for name in ("navlab-static", "navlab-walk"):
        scenario = preset(name)
        assert scenario.rover.environment == "concrete" and scenario.rover.zones == []
        assert scenario.reference.environment == "outdoor"
    walk = preset("navlab-walk").rover.motion
    assert isinstance(walk, PedestrianMotion)
    # stops (ZUPTs) about every 30 s
    stops = [arrival for arrival, departure in walk_schedule(walk) if departure - arrival >= 5.0]
    assert len(stops) >= 8
    assert np.diff(stops) == pytest.approx(np.full(len(stops) - 1, 30.0), abs=5.0)


def test_unknown_preset_lists_the_names():
    with pytest.raises(ConfigurationError) as error:
        preset("wh-9")
    assert "wh-9" in str(error.value) and "house-basement-walk" in str(error.value) and "wh-1" in str(error.value)


def test_minimal_file_gets_defaults(tmp_path):
    assert load_scenario(_write(tmp_path, "", "my-run.toml")).name == "my-run"  # the file's stem
    scenario = load_scenario(_write(tmp_path, 'name = "tiny"\n'))
    assert scenario.name == "tiny"
    assert scenario.duration_s == 60.0 and scenario.seed == 1
    assert scenario.front_end.fs_hz == 5e6 and scenario.front_end.if_hz == 0.42e6
    assert scenario.front_end.quantization == "int16" and scenario.front_end.target_rms_lsb == 1000.0
    assert scenario.site.lat_deg == pytest.approx(51.08) and scenario.site.height_m == 1100.0
    assert scenario.start.resolved() == (2190, 518400.0)  # 2022-01-01 00:00 GPST
    assert scenario.elevation_mask_deg == 10.0
    assert (scenario.track_rate_hz, scenario.truth_rate_hz, scenario.observation_rate_hz) == (1000.0, 100.0, 10.0)
    assert scenario.rover.environment == "outdoor" and isinstance(scenario.rover.motion, StaticMotion)


def test_annotated_example_of_the_docs_loads(tmp_path):
    """The example TOML of docs/simulator-scenarios.md loads (relative nav_file against its folder)."""
    docs = Path(__file__).resolve().parents[2] / "docs" / "simulator-scenarios.md"
    text = docs.read_text()
    example = text.split("```toml\n", 1)[1].split("```", 1)[0]
    (tmp_path / "nav").mkdir()
    (tmp_path / "nav" / "brdc0010.22n").write_text("placeholder\n")
    scenario = load_scenario(_write(tmp_path, example, "example.toml"))
    assert scenario.nav_file == tmp_path / "nav" / "brdc0010.22n"
    assert scenario.rover.zones and scenario.front_end.quantization == "int8"


def test_relative_paths_resolve_against_the_file(tmp_path):
    folder = tmp_path / "runs"
    folder.mkdir()
    (folder / "brdc.22n").write_text("placeholder\n")
    path = _write(folder, 'name = "x"\nnav_file = "brdc.22n"\n[rover.motion]\nkind = "file"\npath = "walk.csv"\n')
    scenario = load_scenario(path)
    assert scenario.nav_file == folder / "brdc.22n"
    assert scenario.rover.motion.path == folder / "walk.csv"
    # written back with absolute paths, it loads the same from anywhere
    assert load_scenario(_write(tmp_path, scenario_to_toml(scenario), "copy.toml")) == scenario


@pytest.mark.parametrize(
    "text, field, expected",
    [
        ('name = "x"\n[rover.motion]\nkind = "turntable"\nradius_m = "big"\n', "rover.motion.radius_m", "number"),
        (
            'name = "x"\n[rover.motion]\nkind = "turntable"\nradius_m = -1.0\n',
            "rover.motion.radius_m",
            "greater than or equal to 0",
        ),
        ('name = "x"\n[rover]\nenvironment = "cave"\n', "rover.environment", "residential"),
        ('name = "x"\n[front_end]\nsampling_hz = 4e6\n', "front_end.sampling_hz", "unknown field"),
        ('name = "x"\n[front_end]\nquantization = "int12"\n', "front_end.quantization", "int16"),
        ('name = "x"\n[front_end]\nfs_hz = 1e6\n', "front_end.fs_hz", "main lobe"),
        (
            'name = "x"\n[front_end]\nquantization = "int8"\ntarget_rms_lsb = 100.0\n',
            "front_end.target_rms_lsb",
            "full scale",
        ),
        ('name = "x"\n[front_end]\nif_hz = 3e6\n', "front_end.if_hz", "fs_hz / 2"),
        ('name = "x"\nduration_s = 0\n', "duration_s", "greater than 0"),
        ('name = "x"\n[start]\ngps_week = 2190\n', "start", "both"),
        ('name = "x"\n[rover.motion]\nkind = "helicopter"\n', "rover.motion", "static"),
        (
            'name = "x"\n[[rover.zones]]\nenvironment = "basement"\nup_min_m = 1.0\nup_max_m = -1.0\n',
            "rover.zones[0]",
            "up_min_m",
        ),
        (
            'name = "x"\n[rover.motion]\nkind = "pedestrian"\nwaypoints = [{east_m = 1.0, speed_mps = 0.0}]\n',
            "rover.motion.waypoints[0].speed_mps",
            "greater than 0",
        ),
        ('name = "a b"\n', "name", "pattern"),
        ('name = "x"\nseed = -1\n', "seed", "greater than or equal to 0"),
        ('name = "x"\nobservation_rate_hz = 3.0\n', "observation_rate_hz", "whole number"),
    ],
)
def test_bad_values_name_the_file_and_field(tmp_path, text, field, expected):
    path = _write(tmp_path, text)
    with pytest.raises(InputFileError) as error:
        load_scenario(path)
    message = str(error.value)
    assert str(path) in message
    assert f": {field}" in message
    assert expected in message


def test_syntax_error_and_missing_files(tmp_path):
    with pytest.raises(InputFileError, match=r"scenario.toml: not valid TOML.*line 2"):
        load_scenario(_write(tmp_path, 'name = "x"\nduration_s = = 3\n'))
    with pytest.raises(InputFileError, match="cannot read"):
        load_scenario(tmp_path / "absent.toml")
    with pytest.raises(InputFileError, match="nav_file: .*absent.22n does not exist"):
        load_scenario(_write(tmp_path, 'name = "x"\nnav_file = "absent.22n"\n'))


def test_overrides():
    scenario = preset("house-main-floor-walk")
    short = with_overrides(scenario, duration_s=10.0)
    assert short.duration_s == 10.0 and short.seed == scenario.seed
    assert short.rover == scenario.rover and scenario.duration_s > 10.0
    reseeded = with_overrides(scenario, seed=42)
    assert reseeded.seed == 42 and reseeded.duration_s == scenario.duration_s
    assert with_overrides(scenario) == scenario
    with pytest.raises(ConfigurationError, match="duration_s"):
        with_overrides(scenario, duration_s=-5.0)
    with pytest.raises(ConfigurationError, match="seed"):
        with_overrides(scenario, seed=-1)


def test_models_are_frozen_and_strict():
    scenario = preset("open-sky-static")
    with pytest.raises(ValidationError, match="frozen"):
        scenario.seed = 3  # type: ignore[misc]
    with pytest.raises(ValidationError, match="unknown_field"):
        Scenario(name="x", unknown_field=1)  # type: ignore[call-arg]


def test_front_end_gain_and_amplitude():
    # the same default gains as the IF engine's quantizer
    assert FrontEndConfig().target_rms_lsb == DEFAULT_TARGET_RMS[16]
    assert FrontEndConfig(quantization="int8").target_rms_lsb == DEFAULT_TARGET_RMS[8]
    assert FrontEndConfig(quantization="int8").target_rms_lsb == 8.0
    assert FrontEndConfig(quantization="int8", target_rms_lsb=5.0).target_rms_lsb == 5.0
    assert FrontEndConfig().bits == 16 and FrontEndConfig(quantization="int8").bits == 8
    front_end = FrontEndConfig()
    # N0 = rms^2 / fs; A^2 = C/N0 * N0 — the convention of sim.paths
    assert front_end.noise_density_lsb2_per_hz == pytest.approx(1000.0**2 / 5e6)
    assert front_end.carrier_amplitude_lsb(45.0) == pytest.approx(amplitude_for_cn0(45.0, 5e6, 1000.0))
    np.testing.assert_allclose(
        front_end.carrier_amplitude_lsb(np.array([30.0, 50.0])), amplitude_for_cn0(np.array([30.0, 50.0]), 5e6, 1000.0)
    )


def test_start_both_or_neither():
    assert StartConfig(gps_week=2200, tow_s=12.5).resolved() == (2200, 12.5)
    with pytest.raises(ValueError, match="both"):
        StartConfig(tow_s=3.0)


def test_environment_zones_first_match_wins():
    antenna = AntennaConfig(
        environment="outdoor",
        zones=[
            EnvironmentZone(environment="basement", east_min_m=0.0, east_max_m=10.0, up_max_m=-1.0),
            EnvironmentZone(environment="residential", east_min_m=0.0, east_max_m=10.0),
        ],
    )
    positions = np.array([[5.0, 3.0, -2.0], [5.0, 3.0, 0.0], [-1.0, 0.0, 0.0], [10.0, 0.0, 0.0]])
    assert list(antenna.environment_at(positions)) == ["basement", "residential", "outdoor", "outdoor"]
    assert antenna.environments == ["outdoor", "basement", "residential"]
    with pytest.raises(ValueError, match="unknown environment"):
        EnvironmentZone(environment="attic")
