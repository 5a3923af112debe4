"""Trajectory exports: KML parsed back with xml.etree, GeoJSON with json, NMEA GGA with an independent
field parser and checksum (and pynmea2 where it is installed)."""

import datetime as dt
import json
import math
import os
import xml.etree.ElementTree as ET

import numpy as np
import pandas as pd
import pytest

from indoorgnss.gnss.time import datetime_from_gps
from indoorgnss.io import trajectory_formats as tf
from indoorgnss.io.trajectory_formats import nmea_gga, write_geojson, write_kml, write_nmea

K = "{http://www.opengis.net/kml/2.2}"
WEEK, TOW = 2190, 518400.0  # 2022-01-01 00:00:00 GPST = 2021-12-31 23:59:42 UTC (GPS - UTC = 18 s)


def _trajectory(n=6, status=True):
    rng = np.random.default_rng(7)
    table = pd.DataFrame(
        {
            "gps_week": np.full(n, WEEK, dtype="int64"),
            "tow_s": TOW + np.arange(n, dtype=float),
            # both hemispheres: S/N latitudes, W/E longitudes
            "lat_deg": np.array([-33.856784123456, 22.30412345678, -0.000001234, 51.4778912345, -89.9999999, 12.3])[:n]
            + rng.normal(0, 1e-7, n),
            "lon_deg": np.array([151.215297123456, 114.17765432198, -0.000004321, -122.419415678, -179.99999999, 0.5])[
                :n
            ],
            "height_m": np.array([25.123, 3.5, -12.25, 100.0, 2000.0, 7.0])[:n],
            "ve_mps": np.zeros(n),
            "vn_mps": np.zeros(n),
            "vu_mps": np.zeros(n),
            "num_sats": np.array([8, 12, 5, 3, 9, 10])[:n],
            "hdop": np.array([0.84, 1.25, 2.0, np.nan, 1.1, 0.9])[:n],
        }
    )
    if status:
        table["status"] = ["ok", "ok", "ok", "too_few_satellites", "ok", "ok"][:n]
    return table


# ------------------------------------------------------------------------------------------------ KML


def _kml_coordinates(text):
    return [tuple(float(v) for v in item.split(",")) for item in text.split()]


def test_kml_linestring_holds_valid_epochs_in_lon_lat_height_order(tmp_path):
    table = _trajectory()
    path = tmp_path / "out" / "track.kml"
    write_kml(table, path, name="run <1> & co")
    root = ET.parse(path).getroot()
    assert root.tag == K + "kml"
    document = root.find(K + "Document")
    assert document.find(K + "name").text == "run <1> & co"
    lines = root.findall(f".//{K}LineString")
    assert len(lines) == 1
    assert lines[0].find(K + "altitudeMode").text == "absolute"
    coordinates = _kml_coordinates(lines[0].find(K + "coordinates").text)
    valid = table[table["status"] == "ok"]
    assert len(coordinates) == len(valid) == 5
    for (lon, lat, height), (_, row) in zip(coordinates, valid.iterrows()):
        assert lon == pytest.approx(row["lon_deg"], abs=1e-9)
        assert lat == pytest.approx(row["lat_deg"], abs=1e-9)
        assert height == pytest.approx(row["height_m"], abs=1e-4)
    assert not list(tmp_path.glob("out/.*part*"))  # no temporary left behind


def test_kml_point_placemarks_carry_time_and_data(tmp_path):
    table = _trajectory()
    path = tmp_path / "track.kml"
    write_kml(table, path)
    points = [p for p in ET.parse(path).getroot().iter(K + "Placemark") if p.find(K + "Point") is not None]
    assert len(points) == len(table)  # all located epochs, the not-ok one styled differently
    first = points[0]
    assert first.find(f"{K}TimeStamp/{K}when").text == "2021-12-31T23:59:42Z"
    data = {d.get("name"): d.find(K + "value").text for d in first.iter(K + "Data")}
    assert data["gps_week"] == "2190" and float(data["tow_s"]) == TOW
    assert int(data["num_sats"]) == 8 and float(data["hdop"]) == 0.84 and data["status"] == "ok"
    assert points[3].find(K + "styleUrl").text == "#epoch_not_ok"
    assert points[3].find(f"{K}Point/{K}altitudeMode").text == "absolute"
    lon, lat, height = _kml_coordinates(points[2].find(f"{K}Point/{K}coordinates").text)[0]
    assert (lon, lat) == (pytest.approx(table["lon_deg"][2], abs=1e-9), pytest.approx(table["lat_deg"][2], abs=1e-9))


def test_kml_thins_placemarks_and_skips_non_finite_epochs(tmp_path):
    n = 5001
    table = pd.DataFrame(
        {
            "gps_week": WEEK,
            "tow_s": np.arange(n) * 0.1,
            "lat_deg": 10 + np.arange(n) * 1e-6,
            "lon_deg": -20.0 + np.zeros(n),
            "height_m": 5.0,
        }
    )
    table.loc[7, "lat_deg"] = np.nan
    path = tmp_path / "long.kml"
    write_kml(table, path)
    root = ET.parse(path).getroot()
    points = root.findall(f".//{K}Point")
    assert 1000 < len(points) <= 2000
    line = _kml_coordinates(root.find(f".//{K}LineString/{K}coordinates").text)
    assert len(line) == n - 1  # the track keeps every valid epoch


def test_kml_without_status_and_with_too_few_valid_epochs(tmp_path):
    table = _trajectory(status=False).iloc[:1]
    path = tmp_path / "one.kml"
    write_kml(table, path)
    root = ET.parse(path).getroot()
    assert root.find(f".//{K}LineString") is None
    assert len(root.findall(f".//{K}Point")) == 1


# -------------------------------------------------------------------------------------------- GeoJSON


def test_geojson_structure_and_coordinate_order(tmp_path):
    table = _trajectory()
    path = tmp_path / "track.geojson"
    write_geojson(table, path)
    collection = json.loads(path.read_text())
    assert collection["type"] == "FeatureCollection"
    features = collection["features"]
    lines = [f for f in features if f["geometry"] and f["geometry"]["type"] == "LineString"]
    points = [f for f in features if f["geometry"] and f["geometry"]["type"] == "Point"]
    assert len(lines) == 1 and len(points) == len(table) and len(features) == 1 + len(table)
    valid = table[table["status"] == "ok"]
    line = lines[0]["geometry"]["coordinates"]
    assert len(line) == len(valid)
    for position, (_, row) in zip(line, valid.iterrows()):
        assert position == [row["lon_deg"], row["lat_deg"], row["height_m"]]  # [lon, lat, h], exactly
    for point, (_, row) in zip(points, table.iterrows()):
        assert point["type"] == "Feature"
        assert point["geometry"]["coordinates"] == [row["lon_deg"], row["lat_deg"], row["height_m"]]
        properties = point["properties"]
        assert properties["gps_week"] == WEEK and isinstance(properties["gps_week"], int)
        assert properties["tow_s"] == row["tow_s"] and properties["height_m"] == row["height_m"]
        assert properties["num_sats"] == row["num_sats"] and properties["status"] == row["status"]
    assert points[3]["properties"]["hdop"] is None  # NaN becomes null (strict JSON)
    assert points[3]["properties"]["valid"] is False
    assert "NaN" not in path.read_text()


def test_geojson_only_present_optional_columns_and_no_track(tmp_path):
    table = _trajectory(status=False).drop(columns=["hdop"]).iloc[:1]
    path = tmp_path / "one.geojson"
    write_geojson(table, path)
    features = json.loads(path.read_text())["features"]
    assert features[0]["geometry"] is None  # a LineString needs two positions
    properties = features[1]["properties"]
    assert {"gps_week", "tow_s", "height_m", "num_sats"} <= set(properties)
    assert "hdop" not in properties and "status" not in properties


# ----------------------------------------------------------------------------------------------- NMEA


def _checksum(body):
    value = 0
    for char in body:
        value ^= ord(char)
    return value


def _parse_gga(sentence):
    """An independent GGA parser: checks the checksum, returns the fields."""
    assert sentence.startswith("$") and sentence[-3] == "*"
    body, checksum = sentence[1:-3], sentence[-2:]
    assert int(checksum, 16) == _checksum(body) and checksum == checksum.upper()
    fields = body.split(",")
    assert fields[0] == "GPGGA" and len(fields) == 15
    return fields


def _angle(text, hemisphere, degree_digits):
    value = int(text[:degree_digits]) + float(text[degree_digits:]) / 60
    return -value if hemisphere in "SW" else value


def test_gga_time_of_day_from_gps_week_and_tow():
    assert datetime_from_gps(WEEK, TOW) == dt.datetime(2022, 1, 1)
    row = _trajectory().iloc[0]
    assert _parse_gga(nmea_gga(row))[1] == "235942.00"
    assert _parse_gga(nmea_gga(row, leap_seconds=17))[1] == "235943.00"
    later = row.copy()
    later["tow_s"] = TOW + 3600 + 61.256
    assert _parse_gga(nmea_gga(later))[1] == "010043.26"
    last = row.copy()
    last["tow_s"] = TOW + 17.996  # 23:59:59.996 UTC rounds to midnight, not to 24:00:00
    assert _parse_gga(nmea_gga(last))[1] == "000000.00"


def test_gga_fields_parse_back_in_all_hemispheres():
    table = _trajectory()
    for _, row in table.iterrows():
        fields = _parse_gga(nmea_gga(row))
        if row["status"] != "ok":
            continue
        assert len(fields[2].split(".")[0]) == 4 and len(fields[2].split(".")[1]) == 5
        assert len(fields[4].split(".")[0]) == 5 and len(fields[4].split(".")[1]) == 5
        assert fields[3] == ("S" if row["lat_deg"] < 0 else "N")
        assert fields[5] == ("W" if row["lon_deg"] < 0 else "E")
        assert _angle(fields[2], fields[3], 2) == pytest.approx(row["lat_deg"], abs=1e-6)
        assert _angle(fields[4], fields[5], 3) == pytest.approx(row["lon_deg"], abs=1e-6)
        assert fields[6] == "1"
        assert int(fields[7]) == row["num_sats"]
        assert float(fields[8]) == pytest.approx(row["hdop"], abs=0.005)
        assert float(fields[9]) == pytest.approx(row["height_m"], abs=0.005) and fields[10] == "M"
        assert fields[11:] == ["0.0", "M", "", ""]


def test_gga_minutes_round_up_into_the_next_degree():
    row = {"gps_week": WEEK, "tow_s": TOW, "lat_deg": -12.9999999999, "lon_deg": 7.99999999999, "height_m": 1.0}
    fields = _parse_gga(nmea_gga(row))
    assert fields[2:6] == ["1300.00000", "S", "00800.00000", "E"]


def test_gga_invalid_epochs_and_missing_columns():
    table = _trajectory()
    fields = _parse_gga(nmea_gga(table.iloc[3]))  # status too_few_satellites
    assert fields[6] == "0" and fields[2:6] == ["", "", "", ""] and fields[9] == ""
    assert fields[7] == "03" and fields[8] == ""  # satellites still reported, HDOP NaN is empty
    row = {"gps_week": WEEK, "tow_s": TOW, "lat_deg": float("nan"), "lon_deg": 1.0, "height_m": 1.0}
    fields = _parse_gga(nmea_gga(row))
    assert fields[1] == "235942.00" and fields[6] == "0" and fields[7] == "" and fields[8] == ""
    row = {"gps_week": WEEK, "tow_s": TOW, "lat_deg": 1.0, "lon_deg": 2.0, "height_m": 3.0}
    fields = _parse_gga(nmea_gga(row))  # no status, num_sats, hdop columns: valid, empty fields
    assert fields[6] == "1" and fields[7] == "" and fields[8] == ""


def test_write_nmea_one_sentence_per_line_with_crlf(tmp_path):
    table = _trajectory()
    path = tmp_path / "track.nmea"
    write_nmea(table, path)
    data = path.read_bytes()
    assert data.endswith(b"\r\n") and data.count(b"\r\n") == len(table) == data.count(b"\n")
    sentences = data.decode("ascii").split("\r\n")[:-1]
    assert [s == nmea_gga(row) for s, (_, row) in zip(sentences, table.iterrows())] == [True] * len(table)
    assert all(len(s) + 2 <= 82 for s in sentences)
    assert [_parse_gga(s)[6] for s in sentences] == ["1", "1", "1", "0", "1", "1"]


def test_gga_with_pynmea2():
    pynmea2 = pytest.importorskip("pynmea2")
    table = _trajectory()
    for _, row in table.iterrows():
        message = pynmea2.parse(nmea_gga(row), check=True)
        assert message.sentence_type == "GGA"
        assert message.timestamp.replace(tzinfo=None) == dt.time(23, 59, 42 + int(row["tow_s"] - TOW))
        if row["status"] != "ok":
            assert int(message.gps_qual) == 0
            continue
        assert int(message.gps_qual) == 1
        assert message.latitude == pytest.approx(row["lat_deg"], abs=1e-6)
        assert message.longitude == pytest.approx(row["lon_deg"], abs=1e-6)
        assert message.altitude == pytest.approx(row["height_m"], abs=0.005)
        assert int(message.num_sats) == row["num_sats"]
        assert float(message.geo_sep) == 0.0


def test_writers_leave_no_partial_file_on_error(tmp_path):
    path = tmp_path / "bad.kml"
    with pytest.raises(ValueError, match="lat_deg"):
        write_kml(pd.DataFrame({"gps_week": [WEEK], "tow_s": [TOW]}), path)
    assert not os.listdir(tmp_path)
    with pytest.raises(ValueError, match="height_m"):
        write_nmea(
            pd.DataFrame({"gps_week": [WEEK], "tow_s": [TOW], "lat_deg": [1.0], "lon_deg": [2.0]}),
            tmp_path / "bad.nmea",
        )
    assert not os.listdir(tmp_path)


def test_longitude_beyond_180_is_wrapped():
    assert tf._wrap_longitude(190.0) == pytest.approx(-170.0)
    assert tf._wrap_longitude(-180.0) == -180.0
    assert math.isclose(tf._wrap_longitude(359.5), -0.5)


def test_status_enum_values_count_as_ok():
    from indoorgnss.positioning.wls import Status

    table = _trajectory()
    table["status"] = [Status.OK, Status.OK, Status.NOT_CONVERGED, Status.OK, Status.OK, Status.OK]
    assert tf.valid_mask(table).tolist() == [True, True, False, True, True, True]
    assert _parse_gga(nmea_gga(table.iloc[2]))[6] == "0"
    collection = tf.geojson_feature_collection(table)
    assert collection["features"][3]["properties"]["status"] == "not_converged"
