"""Configuration records from and to TOML.

Every stage takes its parameters as one typed record: a frozen dataclass (``AcquisitionSettings``,
``TrackingConfig``, ``ReacquisitionPolicy``, ``BlockConfig``, ``SolverConfig`` with its nested
``WeightingConfig``, ...) or a pydantic model (the simulator's ``Scenario`` and its parts). ``load_record``
builds any of them from a TOML table, checking every key and value against the record's fields;
``record_to_dict`` and ``record_to_toml`` write one back, so that a user can dump the defaults, edit them
and load them again.

TOML mapping of a dataclass record's fields: ``bool``, ``int``, ``float`` (an integer is accepted) and
``str`` as themselves; an ``Enum`` as its value (``model = "cn0"``); a nested record as a sub-table; a
field that may be None (``float | None``) takes the string ``"none"`` for None, since TOML has no null.
A key that is not a field, or a value of the wrong type, raises ConfigurationError naming the file, the
dotted key and what was expected; so does a value the record itself rejects.
"""

from __future__ import annotations

import dataclasses
import difflib
import enum
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from indoorgnss.errors import ConfigurationError
from indoorgnss.io.toml_file import read_toml

NONE_VALUE = "none"
"""The TOML value of a field that is None."""


def stage_records() -> dict[str, type]:
    """The configuration record of each stage, by the TOML section name a combined file gives it."""
    from indoorgnss.positioning.wls import SolverConfig
    from indoorgnss.receiver.acquisition import AcquisitionSettings
    from indoorgnss.receiver.block_processing import BlockConfig
    from indoorgnss.receiver.tracking import ReacquisitionPolicy, TrackingConfig

    return {
        "acquisition": AcquisitionSettings,
        "tracking": TrackingConfig,
        "reacquisition": ReacquisitionPolicy,
        "block": BlockConfig,
        "solver": SolverConfig,
    }


def field_default(record_type: type, name: str) -> Any:
    """The default value of field `name` of a dataclass record (a default factory is called), for a
    command-line option to show instead of retyping it."""
    for f in dataclasses.fields(record_type):
        if f.name == name:
            if f.default is not dataclasses.MISSING:
                return f.default
            if f.default_factory is not dataclasses.MISSING:
                return f.default_factory()
            raise ConfigurationError(f"{record_type.__name__}.{name} has no default")
    raise ConfigurationError(f"{record_type.__name__} has no field {name!r}")


def load_record(record_type: type, source: str | Path | Mapping, section: str | None = None):
    """A `record_type` (frozen dataclass or pydantic model) built from a TOML table: the whole of
    `source` (a TOML file's path, or a dict of its parsed content), or its table `section` (dotted for a
    nested table, e.g. "receiver.tracking"). Fields not given keep their defaults. Unknown keys, wrong
    types and values the record rejects raise ConfigurationError naming the file, the key and what was
    expected."""
    if isinstance(source, Mapping):
        name, data = "configuration", source
    else:
        name, data = str(source), read_toml(source)
    prefix = ""
    if section:
        for part in section.split("."):
            if not isinstance(data, Mapping) or part not in data:
                raise ConfigurationError(f"{name}: no table [{prefix}{part}] for {record_type.__name__}")
            data, prefix = data[part], f"{prefix}{part}."
    if not isinstance(data, Mapping):
        raise ConfigurationError(f"{name}: {prefix.rstrip('.')}: expected a table of {record_type.__name__} fields")
    return _build(record_type, data, name, prefix)


def record_to_dict(record) -> dict:
    """A record as TOML-ready values: the reverse of `load_record` (enums by value, None as "none", nested
    records as sub-tables; a pydantic model's unset optional fields left out)."""
    if isinstance(record, BaseModel):
        return record.model_dump(mode="json", exclude_none=True)
    if not dataclasses.is_dataclass(record) or isinstance(record, type):
        raise ConfigurationError(f"not a configuration record: {record!r}")
    return {f.name: _to_toml_value(getattr(record, f.name)) for f in dataclasses.fields(record)}


def record_to_toml(record, section: str | None = None) -> str:
    """A record as TOML text, in table `section` when given (dotted for a nested table)."""
    import tomli_w

    data: dict = record_to_dict(record)
    if section:
        for part in reversed(section.split(".")):
            data = {part: data}
    return tomli_w.dumps(data)


def defaults_toml() -> str:
    """Every stage's record at its defaults, one TOML table per stage (`stage_records`)."""
    import tomli_w

    return tomli_w.dumps({name: record_to_dict(record_type()) for name, record_type in stage_records().items()})


# ----------------------------------------------------------------------------------------- building


def _build(record_type: type, data: Mapping, source: str, prefix: str):
    """The record of a table, validated field by field (dataclass) or by pydantic (model)."""
    if isinstance(record_type, type) and issubclass(record_type, BaseModel):
        return _build_model(record_type, data, source, prefix)
    if not dataclasses.is_dataclass(record_type):
        raise ConfigurationError(f"{record_type!r} is not a configuration record")
    hints = typing.get_type_hints(record_type)
    fields = [f.name for f in dataclasses.fields(record_type) if f.init]
    unknown = [key for key in data if key not in fields]
    if unknown:
        close = difflib.get_close_matches(unknown[0], fields, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ConfigurationError(
            f"{source}: {prefix}{unknown[0]}: unknown key of {record_type.__name__}{hint} "
            f"(expected one of: {', '.join(fields)})"
        )
    values = {key: _convert(hints[key], value, source, f"{prefix}{key}") for key, value in data.items()}
    try:
        return record_type(**values)
    except ConfigurationError as error:
        where = f" [{prefix.rstrip('.')}]" if prefix else ""
        raise ConfigurationError(f"{source}{where}: {error}") from None


def _build_model(model_type: type[BaseModel], data: Mapping, source: str, prefix: str):
    """A pydantic model of a table, its validation errors named by file and dotted key."""
    from indoorgnss.sim.scenario import validation_message

    try:
        return model_type.model_validate(dict(data))
    except ValidationError as error:
        where = f"{source}: {prefix.rstrip('.')}" if prefix else source
        raise ConfigurationError(validation_message(where, error)) from None


def _optional_inner(annotation) -> tuple[Any, bool]:
    """(the type of X | None, True) for an optional annotation, else (annotation, False)."""
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        arguments = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(arguments) == 1 and len(typing.get_args(annotation)) == 2:
            return arguments[0], True
    return annotation, False


def _describe(annotation) -> str:
    """What a TOML value of a field of this type must be, in words."""
    inner, optional = _optional_inner(annotation)
    if isinstance(inner, type) and issubclass(inner, enum.Enum):
        text = "one of " + ", ".join(repr(m.value) for m in inner)
    elif inner is float:
        text = "a number"
    elif inner is int:
        text = "an integer"
    elif inner is bool:
        text = "true or false"
    elif inner is str:
        text = "a string"
    elif dataclasses.is_dataclass(inner):
        text = f"a table of {inner.__name__} fields"
    else:
        text = f"a {getattr(inner, '__name__', inner)}"
    return f'{text} or "{NONE_VALUE}"' if optional else text


def _convert(annotation, value, source: str, key: str):
    """A TOML value as the field's type (ConfigurationError naming the key and what was expected)."""
    inner, optional = _optional_inner(annotation)
    if optional and value == NONE_VALUE:
        return None

    def wrong():
        return ConfigurationError(f"{source}: {key}: expected {_describe(annotation)}, got {value!r}")

    if dataclasses.is_dataclass(inner):
        if not isinstance(value, Mapping):
            raise wrong()
        return _build(inner, value, source, f"{key}.")
    if isinstance(inner, type) and issubclass(inner, enum.Enum):
        try:
            return inner(value)
        except ValueError:
            raise wrong() from None
    if inner is bool:
        if not isinstance(value, bool):
            raise wrong()
        return value
    if inner is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise wrong()
        return value
    if inner is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise wrong()
        return float(value)
    if inner is str:
        if not isinstance(value, str):
            raise wrong()
        return value
    raise ConfigurationError(f"{source}: {key}: fields of type {annotation!r} cannot be read from TOML")


def _to_toml_value(value):
    """A field value as TOML writes it (see `record_to_dict`)."""
    if value is None:
        return NONE_VALUE
    if isinstance(value, enum.Enum):
        return value.value
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return record_to_dict(value)
    return value
