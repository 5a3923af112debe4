"""Trajectory exports for other tools: KML 2.2 (Google Earth), GeoJSON (RFC 7946), NMEA 0183 GGA.

All three take a trajectory table with DESIGN.md's columns (``io.schema.TRAJECTORY_EXPORT``: at least
``gps_week``, ``tow_s``, ``lat_deg``, ``lon_deg``, ``height_m``; optionally ``num_sats``, ``hdop``,
``status``) and write their file atomically (``indoorgnss.io.atomic``): it appears complete under its
name or not at all.

An epoch is *valid* when its latitude and longitude are finite and, where a ``status`` column exists,
its status is ``"ok"``. The KML and GeoJSON track (LineString) joins the valid epochs; their per-epoch
points are every epoch with finite coordinates (its status, where known, is a property, so failed but
located epochs stay visible). Heights are ellipsoidal (WGS-84); a non-finite height leaves the
coordinate two-dimensional. Longitudes outside [-180, 180] are wrapped into it.
"""

from __future__ import annotations

import json
import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from indoorgnss.gnss.constants import SECONDS_PER_DAY
from indoorgnss.gnss.time import utc_from_gps
from indoorgnss.io.atomic import atomic_output
from indoorgnss.io.schema import TRAJECTORY_EXPORT, check_table

KML_NAMESPACE = "http://www.opengis.net/kml/2.2"
MAX_KML_PLACEMARKS = 2000


# ----------------------------------------------------------------------------------------------- helpers


def _check_columns(trajectory: pd.DataFrame) -> None:
    check_table(trajectory, TRAJECTORY_EXPORT, types=False)


def _status_text(value: Any) -> str | None:
    """The status as plain text (``Status.OK`` -> ``"ok"``); None when missing."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return None
    return str(getattr(value, "value", value))


def _located_mask(trajectory: pd.DataFrame) -> np.ndarray:
    lat = trajectory["lat_deg"].to_numpy(dtype=float)
    lon = trajectory["lon_deg"].to_numpy(dtype=float)
    return np.isfinite(lat) & np.isfinite(lon)


def valid_mask(trajectory: pd.DataFrame) -> np.ndarray:
    """Boolean array: finite latitude and longitude, and status ``"ok"`` where a status column exists."""
    ok = _located_mask(trajectory)
    if "status" in trajectory.columns:
        ok &= np.array([_status_text(s) == "ok" for s in trajectory["status"]], dtype=bool)
    return ok


def _wrap_longitude(lon: float) -> float:
    lon = float(lon)
    if -180.0 <= lon <= 180.0:
        return lon
    return (lon + 180.0) % 360.0 - 180.0


def _finite(value: Any) -> bool:
    try:
        return value is not None and math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


def _utc_iso(gps_week: Any, tow_s: Any, leap_seconds: int | None) -> str | None:
    if not (_finite(gps_week) and _finite(tow_s)):
        return None
    utc = utc_from_gps(int(gps_week), float(tow_s), leap_seconds)
    text = utc.isoformat(timespec="milliseconds" if utc.microsecond else "seconds")
    return text + "Z"


def _write_bytes_atomically(path: str | os.PathLike, data: bytes) -> None:
    with atomic_output(path) as temporary:
        temporary.write_bytes(data)


def _optional_columns(trajectory: pd.DataFrame) -> list[str]:
    return [name for name in TRAJECTORY_EXPORT.optional_names if name in trajectory.columns]


def _property(name: str, value: Any) -> Any:
    """A JSON-able value of a table cell: ints as int, NaN as None, status as text."""
    if name == "status":
        return _status_text(value)
    if not _finite(value):
        return None
    if name in ("gps_week", "num_sats"):
        return int(value)
    return float(value)


# -------------------------------------------------------------------------------------------------- KML


def _kml_coordinate(lat: float, lon: float, height: float) -> str:
    text = f"{_wrap_longitude(lon):.10f},{float(lat):.10f}"
    if _finite(height):
        text += f",{float(height):.4f}"
    return text


def _sub(parent: ET.Element, tag: str, text: str | None = None, **attributes: str) -> ET.Element:
    element = ET.SubElement(parent, f"{{{KML_NAMESPACE}}}{tag}", attributes)
    if text is not None:
        element.text = text
    return element


def _kml_style(document: ET.Element, style_id: str, color: str, *, line: bool) -> None:
    style = _sub(document, "Style", id=style_id)
    if line:
        line_style = _sub(style, "LineStyle")
        _sub(line_style, "color", color)
        _sub(line_style, "width", "2")
    else:
        icon_style = _sub(style, "IconStyle")
        _sub(icon_style, "color", color)
        _sub(icon_style, "scale", "0.5")
        icon = _sub(icon_style, "Icon")
        _sub(icon, "href", "http://maps.google.com/mapfiles/kml/shapes/shaded_dot.png")
        label_style = _sub(style, "LabelStyle")
        _sub(label_style, "scale", "0")


def format_kml(
    trajectory: pd.DataFrame,
    name: str = "indoorgnss",
    *,
    leap_seconds: int | None = None,
    max_placemarks: int = MAX_KML_PLACEMARKS,
) -> str:
    """KML 2.2 text of a trajectory (see ``write_kml``)."""
    _check_columns(trajectory)
    if max_placemarks < 1:
        raise ValueError(f"max_placemarks must be at least 1, got {max_placemarks}")
    ET.register_namespace("", KML_NAMESPACE)
    root = ET.Element(f"{{{KML_NAMESPACE}}}kml")
    document = _sub(root, "Document")
    _sub(document, "name", str(name))
    _kml_style(document, "track", "ff0000ff", line=True)
    _kml_style(document, "epoch", "ff00ff00", line=False)
    _kml_style(document, "epoch_not_ok", "ff0080ff", line=False)

    lat = trajectory["lat_deg"].to_numpy(dtype=float)
    lon = trajectory["lon_deg"].to_numpy(dtype=float)
    height = trajectory["height_m"].to_numpy(dtype=float)
    valid = valid_mask(trajectory)

    track_rows = np.flatnonzero(valid)
    if len(track_rows) >= 2:
        placemark = _sub(document, "Placemark")
        _sub(placemark, "name", f"{name} track")
        _sub(placemark, "styleUrl", "#track")
        line_string = _sub(placemark, "LineString")
        _sub(line_string, "tessellate", "0")
        _sub(line_string, "altitudeMode", "absolute")
        _sub(line_string, "coordinates", " ".join(_kml_coordinate(lat[i], lon[i], height[i]) for i in track_rows))

    located = np.flatnonzero(_located_mask(trajectory))
    step = max(1, math.ceil(len(located) / max_placemarks))
    if len(located):
        folder = _sub(document, "Folder")
        _sub(folder, "name", "epochs" if step == 1 else f"epochs (every {step}th)")
        optional = _optional_columns(trajectory)
        records = trajectory.iloc[located[::step]]
        for position, (_, row) in zip(located[::step], records.iterrows()):
            placemark = _sub(folder, "Placemark")
            _sub(placemark, "name", f"{int(row['gps_week'])} {float(row['tow_s']):.3f}")
            utc = _utc_iso(row["gps_week"], row["tow_s"], leap_seconds)
            if utc is not None:
                timestamp = _sub(placemark, "TimeStamp")
                _sub(timestamp, "when", utc)
            _sub(placemark, "styleUrl", "#epoch" if valid[position] else "#epoch_not_ok")
            extended = _sub(placemark, "ExtendedData")
            for column in ("gps_week", "tow_s", "height_m", *optional):
                value = _property(column, row[column])
                data = _sub(extended, "Data", name=column)
                _sub(data, "value", "" if value is None else str(value))
            point = _sub(placemark, "Point")
            _sub(point, "altitudeMode", "absolute")
            _sub(point, "coordinates", _kml_coordinate(lat[position], lon[position], height[position]))

    ET.indent(root, space=" ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write_kml(
    trajectory: pd.DataFrame,
    path: str | os.PathLike,
    name: str = "indoorgnss",
    *,
    leap_seconds: int | None = None,
    max_placemarks: int = MAX_KML_PLACEMARKS,
) -> None:
    """Write a KML 2.2 document (UTF-8, atomically): a LineString Placemark through the valid epochs
    (lon,lat,height, ``altitudeMode`` absolute, ellipsoidal height; omitted with fewer than two valid
    epochs) and a Folder of Point Placemarks, one per located epoch thinned to every k-th so that there are
    at most ``max_placemarks``. Each point carries a UTC ``TimeStamp`` (``leap_seconds`` = GPS - UTC
    overrides the built-in table), ExtendedData of gps_week, tow_s, height_m and whichever of num_sats,
    hdop, status exist, and the style ``#epoch`` (valid) or ``#epoch_not_ok``."""
    text = format_kml(trajectory, name, leap_seconds=leap_seconds, max_placemarks=max_placemarks)
    _write_bytes_atomically(path, text.encode("utf-8"))


# ---------------------------------------------------------------------------------------------- GeoJSON


def _geojson_position(lat: float, lon: float, height: float) -> list[float]:
    position = [_wrap_longitude(lon), float(lat)]
    if _finite(height):
        position.append(float(height))
    return position


def geojson_feature_collection(trajectory: pd.DataFrame) -> dict:
    """The GeoJSON FeatureCollection of a trajectory as a dict (see ``write_geojson``)."""
    _check_columns(trajectory)
    lat = trajectory["lat_deg"].to_numpy(dtype=float)
    lon = trajectory["lon_deg"].to_numpy(dtype=float)
    height = trajectory["height_m"].to_numpy(dtype=float)
    valid = valid_mask(trajectory)
    track_rows = np.flatnonzero(valid)
    line = (
        {"type": "LineString", "coordinates": [_geojson_position(lat[i], lon[i], height[i]) for i in track_rows]}
        if len(track_rows) >= 2
        else None
    )
    features: list[dict] = [
        {"type": "Feature", "geometry": line, "properties": {"kind": "track", "num_epochs": int(len(track_rows))}}
    ]
    columns = ["gps_week", "tow_s", "height_m", *_optional_columns(trajectory)]
    located = np.flatnonzero(_located_mask(trajectory))
    for position, row in zip(located, trajectory.iloc[located][columns].to_dict("records")):
        properties = {
            "kind": "epoch",
            **{column: _property(column, row[column]) for column in columns},
            "valid": bool(valid[position]),
        }
        features.append(
            {
                "type": "Feature",
                "geometry": {
                    "type": "Point",
                    "coordinates": _geojson_position(lat[position], lon[position], height[position]),
                },
                "properties": properties,
            }
        )
    return {"type": "FeatureCollection", "features": features}


def write_geojson(trajectory: pd.DataFrame, path: str | os.PathLike) -> None:
    """Write a GeoJSON (RFC 7946) FeatureCollection, atomically: first one Feature whose geometry is the
    LineString through the valid epochs (null with fewer than two; properties kind "track" and
    num_epochs), then one Point Feature per located epoch with properties kind "epoch", gps_week, tow_s,
    height_m, whichever of num_sats, hdop, status exist (NaN as null) and valid. Positions are
    [longitude, latitude, ellipsoidal height] in WGS-84 degrees and metres."""
    text = json.dumps(geojson_feature_collection(trajectory), allow_nan=False, separators=(",", ":"))
    _write_bytes_atomically(path, (text + "\n").encode("utf-8"))


# ------------------------------------------------------------------------------------------------- NMEA


def nmea_checksum(body: str) -> str:
    """The NMEA 0183 checksum of a sentence body (the characters between ``$`` and ``*``): XOR of the
    bytes, as two upper-case hexadecimal digits."""
    value = 0
    for byte in body.encode("ascii"):
        value ^= byte
    return f"{value:02X}"


def _nmea_angle(angle_deg: float, degree_digits: int, positive: str, negative: str) -> tuple[str, str]:
    """``d..dmm.mmmmm`` and hemisphere letter; rounding in integer 1e-5 minutes so 59.999995' carries."""
    units = round(abs(float(angle_deg)) * 60.0 * 100000)
    degrees, rest = divmod(units, 60 * 100000)
    minutes, fraction = divmod(rest, 100000)
    return f"{degrees:0{degree_digits}d}{minutes:02d}.{fraction:05d}", (negative if angle_deg < 0 else positive)


def _nmea_time(gps_week: Any, tow_s: Any, leap_seconds: int | None) -> str:
    if not (_finite(gps_week) and _finite(tow_s)):
        return ""
    utc = utc_from_gps(int(gps_week), float(tow_s), leap_seconds)
    centiseconds = round((utc.hour * 3600 + utc.minute * 60 + utc.second + utc.microsecond * 1e-6) * 100)
    centiseconds %= SECONDS_PER_DAY * 100  # 23:59:59.996 rounds to 00:00:00.00 (GGA carries no date)
    seconds, hundredths = divmod(centiseconds, 100)
    hours, seconds = divmod(seconds, 3600)
    minutes, seconds = divmod(seconds, 60)
    return f"{hours:02d}{minutes:02d}{seconds:02d}.{hundredths:02d}"


def nmea_gga(row: Mapping[str, Any] | pd.Series, leap_seconds: int | None = None) -> str:
    """One ``$GPGGA`` sentence (without line ending) of one trajectory row (a Series or mapping).

    Fields: UTC time ``hhmmss.ss`` from gps_week/tow_s (``leap_seconds`` = GPS - UTC overrides the
    built-in table of ``indoorgnss.gnss.time``); latitude ``ddmm.mmmmm`` N/S and longitude
    ``dddmm.mmmmm`` E/W; fix quality 1 for a valid epoch (finite lat/lon and status "ok" where the row has
    a status) and 0 otherwise, in which case the position and altitude fields are empty; the number of
    satellites from num_sats (empty when absent); HDOP from hdop (empty when absent); altitude in metres.

    The GGA altitude field is meant to be the orthometric height (above the geoid) and the geoid
    separation field the geoid height. The trajectory has only the ellipsoidal height, so the altitude
    field holds the **ellipsoidal height** and the geoid separation is written as 0.0: the sum
    altitude + separation is the ellipsoidal height, as the standard defines it.
    """
    get = row.get
    lat, lon, height = get("lat_deg"), get("lon_deg"), get("height_m")
    valid = _finite(lat) and _finite(lon)
    if "status" in row:
        valid = valid and _status_text(get("status")) == "ok"
    lat_text = lat_hemisphere = lon_text = lon_hemisphere = altitude = ""
    if valid:
        lat_text, lat_hemisphere = _nmea_angle(float(lat), 2, "N", "S")
        lon_text, lon_hemisphere = _nmea_angle(_wrap_longitude(float(lon)), 3, "E", "W")
        if _finite(height):
            altitude = f"{float(height):.2f}"
    num_sats = get("num_sats")
    satellites = f"{int(num_sats):02d}" if _finite(num_sats) else ""
    hdop = get("hdop")
    hdop_text = f"{float(hdop):.2f}" if _finite(hdop) else ""
    fields = [
        "GPGGA",
        _nmea_time(get("gps_week"), get("tow_s"), leap_seconds),
        lat_text,
        lat_hemisphere,
        lon_text,
        lon_hemisphere,
        "1" if valid else "0",
        satellites,
        hdop_text,
        altitude,
        "M",
        "0.0",
        "M",
        "",
        "",
    ]
    body = ",".join(fields)
    return f"${body}*{nmea_checksum(body)}"


def format_nmea(trajectory: pd.DataFrame, leap_seconds: int | None = None) -> str:
    """NMEA text of a trajectory: one ``$GPGGA`` sentence per row, each ended by CRLF."""
    _check_columns(trajectory)
    return "".join(nmea_gga(row, leap_seconds) + "\r\n" for row in trajectory.to_dict("records"))


def write_nmea(trajectory: pd.DataFrame, path: str | os.PathLike, leap_seconds: int | None = None) -> None:
    """Write one ``$GPGGA`` sentence per epoch (see ``nmea_gga``; altitude = ellipsoidal height with geoid
    separation 0), CRLF line endings, ASCII, atomically."""
    _write_bytes_atomically(path, format_nmea(trajectory, leap_seconds).encode("ascii"))
