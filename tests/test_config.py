"""Configuration records through TOML: every stage's record round trips (defaults and changed values,
from a dict and from a file), and unknown keys, wrong types and rejected values give a specific
ConfigurationError naming the file and the key."""

from __future__ import annotations

import dataclasses

import pytest

from indoorgnss.config import (
    defaults_toml,
    field_default,
    load_record,
    read_toml,
    record_to_dict,
    record_to_toml,
    stage_records,
)
from indoorgnss.errors import ConfigurationError, InputFileError
from indoorgnss.positioning.weighting import WeightingConfig, WeightingModel
from indoorgnss.positioning.wls import SolverConfig
from indoorgnss.receiver.acquisition import AcquisitionSettings
from indoorgnss.receiver.block_processing import BlockConfig
from indoorgnss.receiver.tracking import ReacquisitionPolicy, TrackingConfig
from indoorgnss.sim.presets import preset
from indoorgnss.sim.scenario import FrontEndConfig, OscillatorConfig, Scenario

CHANGED = [
    AcquisitionSettings(coherent_ms=4, noncoherent=3, doppler_step_hz=125.0, cross_correlation_gap_db=None),
    TrackingConfig(pll_bandwidth_hz=10.0, coherent_ms=10, costas=False, dll_discriminator="power"),
    ReacquisitionPolicy(enabled=False, interval_s=0.25, max_doppler_halfwidth_hz=1500.0, search_noncoherent=20),
    BlockConfig(coherent_s=0.2, subblock_ms=10, rate_hz=5.0),
    SolverConfig(
        weighting=WeightingConfig(WeightingModel.CN0, 3.0, 0.1, 45.0),
        cn0_mask_dbhz=None,
        exclude_outliers=True,
        max_iterations=20,
    ),
    WeightingConfig(WeightingModel.ELEVATION, sigma_pseudorange_m=7.5),
]


def _parsed(text: str, folder) -> dict:
    """The tables of TOML text, parsed as a file of it is."""
    path = folder / "record.toml"
    path.write_text(text)
    return read_toml(path)


@pytest.mark.parametrize("record_type", [*stage_records().values(), WeightingConfig], ids=lambda t: t.__name__)
def test_defaults_round_trip_through_toml(record_type, tmp_path):
    record = record_type()
    assert load_record(record_type, _parsed(record_to_toml(record), tmp_path)) == record


@pytest.mark.parametrize("record", CHANGED, ids=lambda r: type(r).__name__)
def test_changed_records_round_trip_through_a_file(record, tmp_path):
    path = tmp_path / "stage.toml"
    path.write_text(record_to_toml(record, section="receiver.stage"))
    back = load_record(type(record), path, section="receiver.stage")
    assert back == record
    assert type(back) is type(record)


def test_every_changed_record_differs_from_its_defaults():
    """So that the round trip above checks that values are read, not defaulted."""
    for record in CHANGED:
        assert record != type(record)()


@pytest.mark.parametrize(
    "model", [preset("wh-2"), Scenario(), FrontEndConfig(quantization="int8"), OscillatorConfig()], ids=repr
)
def test_pydantic_scenario_models_round_trip(model, tmp_path):
    assert load_record(type(model), _parsed(record_to_toml(model), tmp_path)) == model


def test_defaults_file_loads_back_stage_by_stage(tmp_path):
    path = tmp_path / "defaults.toml"
    path.write_text(defaults_toml())
    for section, record_type in stage_records().items():
        assert load_record(record_type, path, section=section) == record_type()


def test_a_partial_table_keeps_the_other_defaults():
    record = load_record(SolverConfig, {"elevation_mask_deg": 15, "weighting": {"model": "elevation"}})
    assert record == SolverConfig(elevation_mask_deg=15.0, weighting=WeightingConfig("elevation"))
    assert isinstance(record.elevation_mask_deg, float)


def test_unknown_key_names_file_key_and_the_fields(tmp_path):
    path = tmp_path / "track.toml"
    path.write_text("[tracking]\npll_bandwith_hz = 10.0\n")
    with pytest.raises(ConfigurationError) as error:
        load_record(TrackingConfig, path, section="tracking")
    message = str(error.value)
    assert str(path) in message
    assert "tracking.pll_bandwith_hz: unknown key of TrackingConfig; did you mean 'pll_bandwidth_hz'?" in message
    assert "(expected one of: fll_order, " in message


def test_unknown_nested_key():
    with pytest.raises(ConfigurationError, match=r"configuration: weighting\.sigma_pr: unknown key of WeightingConfig"):
        load_record(SolverConfig, {"weighting": {"sigma_pr": 3.0}})


@pytest.mark.parametrize(
    ("record_type", "table", "expected"),
    [
        (TrackingConfig, {"pll_bandwidth_hz": "fast"}, "pll_bandwidth_hz: expected a number, got 'fast'"),
        (TrackingConfig, {"pll_order": 2.5}, "pll_order: expected an integer, got 2.5"),
        (TrackingConfig, {"costas": 1}, "costas: expected true or false, got 1"),
        (ReacquisitionPolicy, {"interval_s": True}, "interval_s: expected a number, got True"),
        (
            AcquisitionSettings,
            {"doppler_step_hz": "auto"},
            "doppler_step_hz: expected a number or \"none\", got 'auto'",
        ),
        (
            SolverConfig,
            {"weighting": {"model": "snr"}},
            "weighting.model: expected one of 'identical', 'elevation', 'cn0', got 'snr'",
        ),
        (SolverConfig, {"weighting": 5.0}, "weighting: expected a table of WeightingConfig fields, got 5.0"),
    ],
)
def test_wrong_type_names_key_and_expectation(record_type, table, expected):
    with pytest.raises(ConfigurationError) as error:
        load_record(record_type, {"stage": table}, section="stage")
    assert str(error.value) == f"configuration: stage.{expected}"


def test_wrong_type_in_a_file_names_the_file(tmp_path):
    path = tmp_path / "acq.toml"
    path.write_text('coherent_ms = "one"\n')
    with pytest.raises(ConfigurationError, match=rf"^{path}: coherent_ms: expected an integer, got 'one'$"):
        load_record(AcquisitionSettings, path)


def test_a_value_the_record_rejects_names_the_file_and_table(tmp_path):
    path = tmp_path / "track.toml"
    path.write_text("[tracking]\ncoherent_ms = 3\n")
    with pytest.raises(ConfigurationError, match=rf"^{path} \[tracking\]: coherent_ms must divide 20"):
        load_record(TrackingConfig, path, section="tracking")


def test_pydantic_errors_name_the_file_and_the_field(tmp_path):
    path = tmp_path / "scenario.toml"
    path.write_text("[sim]\nduration_s = -1.0\ncolour = 'red'\n")
    with pytest.raises(ConfigurationError) as error:
        load_record(Scenario, path, section="sim")
    assert f"{path}: sim: duration_s:" in str(error.value)
    assert f"{path}: sim: colour:" in str(error.value)


def test_missing_section_and_unreadable_files(tmp_path):
    with pytest.raises(ConfigurationError, match=r"configuration: no table \[receiver.tracking\] for TrackingConfig"):
        load_record(TrackingConfig, {"receiver": {}}, section="receiver.tracking")
    with pytest.raises(ConfigurationError, match=r"configuration: tracking: expected a table of TrackingConfig"):
        load_record(TrackingConfig, {"tracking": 3}, section="tracking")
    with pytest.raises(InputFileError, match="cannot read the configuration file"):
        load_record(TrackingConfig, tmp_path / "missing.toml")
    broken = tmp_path / "broken.toml"
    broken.write_text("coherent_ms = \n")
    with pytest.raises(InputFileError, match=rf"^{broken}: not valid TOML"):
        load_record(TrackingConfig, broken)


def test_record_to_dict_writes_enums_by_value_and_none_as_the_string_none():
    data = record_to_dict(SolverConfig(cn0_mask_dbhz=None))
    assert data["cn0_mask_dbhz"] == "none"
    assert data["weighting"] == {
        "model": "identical",
        "sigma_pseudorange_m": 5.0,
        "sigma_doppler_hz": 0.2,
        "cn0_zenith_dbhz": 50.0,
    }
    with pytest.raises(ConfigurationError, match="not a configuration record"):
        record_to_dict(SolverConfig)


def test_field_default_reads_defaults_and_factories():
    assert field_default(AcquisitionSettings, "noncoherent") == 10
    assert field_default(SolverConfig, "weighting") == WeightingConfig()
    assert field_default(WeightingConfig, "sigma_doppler_hz") == 0.2
    with pytest.raises(ConfigurationError, match="has no field 'sigma'"):
        field_default(WeightingConfig, "sigma")
    assert {f.name for f in dataclasses.fields(ReacquisitionPolicy)} <= set(record_to_dict(ReacquisitionPolicy()))
