"""Writing fields: round trips between every pair of formats keep the geometry to < 1 mm."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pyproj import CRS
from shapely.geometry import box

from agriplan.errors import CRSError, FieldFileError, InvalidInputError
from agriplan.geo import (
    field_from_polygon,
    read_field,
    read_fields,
    write_features,
    write_field,
    write_fields,
    write_geojson,
)

SUFFIXES = ["geojson", "gpkg", "shp", "zip", "kml", "wkt", "csv", "gml", "aog"]
TOLERANCE_M = 1e-3


def _path(folder: Path, stem: str, suffix: str) -> Path:
    return folder / (stem if suffix == "aog" else f"{stem}.{suffix}")


def _assert_same(a, b) -> None:
    assert a.crs == b.crs
    assert shapely.hausdorff_distance(a.boundary, b.boundary) < TOLERANCE_M
    assert len(a.obstacles) == len(b.obstacles)
    key = lambda p: (round(p.centroid.x, 2), round(p.centroid.y, 2))  # noqa: E731
    for x, y in zip(sorted(a.obstacles, key=key), sorted(b.obstacles, key=key), strict=True):
        assert shapely.hausdorff_distance(x, y) < TOLERANCE_M


@pytest.fixture(scope="module")
def ee_field(examples: Path):
    return read_field(examples / "fields" / "ee_field_130.wkt")


@pytest.mark.parametrize(("first", "second"), list(itertools.product(SUFFIXES, SUFFIXES)))
def test_round_trip_every_pair(tmp_path: Path, ee_field, first: str, second: str) -> None:
    a = _path(tmp_path, "a", first)
    write_field(ee_field, a)
    middle = read_field(a)
    b = _path(tmp_path, "b", second)
    write_field(middle, b)
    _assert_same(ee_field, read_field(b))


@pytest.mark.parametrize("suffix", [s for s in SUFFIXES if s not in ("kml", "aog")])
def test_round_trip_through_another_crs(tmp_path: Path, ee_field, suffix: str) -> None:
    # Written in the Estonian national grid and read back: reprojection both ways.
    path = _path(tmp_path, "grid", suffix)
    write_field(ee_field, path, crs="EPSG:3301")
    back = read_field(path)
    assert back.source_crs.to_epsg() == 3301 and back.crs.to_epsg() == 3301
    lonlat = field_from_polygon(back.to_source(back.boundary, "EPSG:4326"), crs=4326, name="x")
    assert shapely.hausdorff_distance(lonlat.boundary, ee_field.boundary) < TOLERANCE_M
    again = tmp_path / f"again.{'geojson' if suffix != 'geojson' else 'gpkg'}"
    write_field(back, again, crs="EPSG:4326")
    _assert_same(ee_field, read_field(again))


def test_geojson_in_a_national_grid_names_its_crs(tmp_path: Path, examples: Path) -> None:
    fields = read_fields(examples / "fields" / "dk_parcels_epsg25832.geojson")
    path = write_fields(fields, tmp_path / "dk.geojson")
    doc = json.loads(path.read_text())
    assert "25832" in doc["crs"]["properties"]["name"]
    assert len(doc["features"]) == len(fields)
    wgs = write_fields(fields, tmp_path / "dk_wgs.geojson", crs="EPSG:4326")
    named = json.loads(wgs.read_text()).get("crs", {}).get("properties", {}).get("name", "CRS84")
    assert named.endswith("CRS84")  # WGS84 lon/lat, as RFC 7946 assumes
    for f, g in zip(fields, read_fields(wgs), strict=True):
        assert g.source_crs.to_epsg() == 4326
        assert f.area_ha == pytest.approx(g.area_ha, rel=1e-3)


def test_obstacles_that_touch_are_written_as_features(tmp_path: Path) -> None:
    field = field_from_polygon(
        box(0, 0, 100, 100), crs=25832, obstacles=[box(10, 10, 20, 20), box(20, 10, 30, 20)]
    )
    path = write_field(field, tmp_path / "touch.geojson")
    roles = [f["properties"]["role"] for f in json.loads(path.read_text())["features"]]
    assert roles == ["boundary", "obstacle", "obstacle"]
    assert len(read_field(path).obstacles) == 2


def test_write_features_transforms_from_the_planning_crs(tmp_path: Path, ee_field) -> None:
    line = shapely.LineString(list(ee_field.boundary.exterior.coords)[:5])
    path = write_geojson(
        [(line, {"kind": "track"})], tmp_path / "t.geojson",
        crs=ee_field.source_crs, from_crs=ee_field.crs,
    )  # fmt: skip
    doc = json.loads(path.read_text())
    x, y = doc["features"][0]["geometry"]["coordinates"][0]
    assert (x, y) == pytest.approx(ee_field.to_source(line).coords[0], abs=1e-9)
    assert doc["features"][0]["properties"] == {"kind": "track"}


def test_write_features_refuses_metres_as_degrees(tmp_path: Path, ee_field) -> None:
    with pytest.raises(InvalidInputError, match=r"pass from_crs=field.crs"):
        write_features([ee_field.boundary], tmp_path / "bad.geojson", crs="EPSG:4326")


def test_write_features_accepts_a_geodataframe(tmp_path: Path, ee_field) -> None:
    import geopandas as gpd

    frame = gpd.GeoDataFrame({"n": [1]}, geometry=[ee_field.boundary], crs=ee_field.crs)
    path = write_features(frame, tmp_path / "frame.gpkg", crs=CRS.from_epsg(4326))
    back = read_field(path)
    assert shapely.hausdorff_distance(back.boundary, ee_field.boundary) < TOLERANCE_M


def test_write_errors(tmp_path: Path, ee_field) -> None:
    with pytest.raises(FieldFileError, match=r"unknown field file format '.dxf'"):
        write_field(ee_field, tmp_path / "f.dxf")
    with pytest.raises(FieldFileError, match=r"does not exist"):
        write_field(ee_field, tmp_path / "missing" / "f.geojson")
    with pytest.raises(CRSError, match=r"KML is always WGS84"):
        write_field(ee_field, tmp_path / "f.kml", crs="EPSG:3301")
    with pytest.raises(FieldFileError, match=r"write_geojson needs a .geojson"):
        write_geojson([ee_field.boundary], tmp_path / "f.gpkg", crs=ee_field.crs)


def test_agopengps_folder_holds_one_field(tmp_path: Path, examples: Path) -> None:
    fields = read_fields(examples / "fields" / "dk_parcels.geojson")
    with pytest.raises(FieldFileError, match=r"holds one field, got 8"):
        write_fields(fields, tmp_path / "aog")


def test_overwrite_replaces_the_file(tmp_path: Path, examples: Path, ee_field) -> None:
    path = tmp_path / "f.gpkg"
    write_fields(read_fields(examples / "fields" / "dk_parcels.geojson"), path)
    write_field(ee_field, path)
    assert len(read_fields(path)) == 1


_WRITERS = {"wkt": "write_wkt", "csv": "write_csv", "gml": "write_gml"}


@pytest.mark.parametrize("suffix", ["geojson", "gpkg", "zip", "kml", "shp", "wkt", "csv", "gml"])
def test_a_failed_write_leaves_the_old_file(
    tmp_path: Path, examples: Path, ee_field, monkeypatch, suffix: str
) -> None:
    import pyogrio

    from agriplan.geo import gml, text

    path = tmp_path / f"f.{suffix}"
    write_field(ee_field, path)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}

    def dies_midway(items_or_frame, target, *args, **kwargs):
        Path(target).write_bytes(b"half a file")
        raise OSError("disk full")

    if suffix in _WRITERS:
        monkeypatch.setattr(gml if suffix == "gml" else text, _WRITERS[suffix], dies_midway)
    else:
        monkeypatch.setattr(pyogrio, "write_dataframe", dies_midway)
    with pytest.raises(FieldFileError, match="disk full"):
        write_fields(read_fields(examples / "fields" / "dk_parcels.geojson"), path)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
    assert read_field(path).crs == ee_field.crs


@settings(
    max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    lon=st.floats(-179.0, 179.0),
    lat=st.floats(-75.0, 75.0),
    size_m=st.floats(30.0, 2000.0),
    suffix=st.sampled_from(["geojson", "gpkg", "kml", "csv", "gml", "aog"]),
)
def test_round_trip_anywhere(
    tmp_path: Path, lon: float, lat: float, size_m: float, suffix: str
) -> None:
    # A field with a hole, anywhere on Earth, keeps its geometry to < 1 mm through a file.
    dlat = size_m / 111_000
    dlon = dlat / max(np.cos(np.radians(lat)), 0.2)
    shell = [
        (lon, lat),
        (lon + dlon, lat),
        (lon + dlon, lat + dlat),
        (lon + 0.4 * dlon, lat + 0.6 * dlat),
        (lon, lat + dlat),
    ]
    hole = box(lon + 0.6 * dlon, lat + 0.2 * dlat, lon + 0.8 * dlon, lat + 0.4 * dlat)
    field = field_from_polygon(shapely.Polygon(shell, [hole.exterior.coords]), crs=4326)
    path = _path(tmp_path, f"any-{suffix}", suffix)
    write_field(field, path)
    _assert_same(field, read_field(path))


def test_local_fields_write_without_crs(tmp_path: Path) -> None:
    field = field_from_polygon(box(0, 0, 30, 20), obstacles=[box(5, 5, 10, 10)])
    path = write_field(field, tmp_path / "local.gpkg")
    back = read_field(path, crs="local")
    assert back.crs is None and back.area_m2 == 600.0 and len(back.obstacles) == 1
    with pytest.raises(CRSError, match=r"local metres \(no CRS\), so it cannot be written"):
        write_field(field, tmp_path / "local.kml")
    with pytest.raises(CRSError, match=r"cannot be written in EPSG:4326"):
        write_field(field, tmp_path / "local.geojson", crs="EPSG:4326")


def test_integers_beyond_64_bits_are_written_as_text(tmp_path: Path) -> None:
    from shapely.geometry import Point

    path = tmp_path / "big.geojson"
    write_features(
        [(Point(0, 0), {"n": 2**70, "m": 1}), (Point(1, 1), {"m": None})], path, crs=32632
    )
    props = [f["properties"] for f in json.loads(path.read_text())["features"]]
    assert props[0] == {"n": str(2**70), "m": 1} and props[1]["m"] is None
