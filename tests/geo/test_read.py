"""Reading fields: every bundled format, selection, and each bad file its own error."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import pytest
import shapely
from pyproj import CRS, Geod
from shapely.geometry import box, mapping

from agriplan.errors import CRSError, FieldFileError, InvalidFieldError
from agriplan.geo import FieldSelectionError, GeometryRepairWarning, read_field, read_fields

GEOD = Geod(ellps="WGS84")


def _geojson(path: Path, features: list[dict], crs: str | None = None) -> Path:
    doc: dict = {"type": "FeatureCollection", "features": features}
    if crs:
        doc["crs"] = {"type": "name", "properties": {"name": crs}}
    path.write_text(json.dumps(doc), encoding="utf-8")
    return path


def _feature(geometry, **props) -> dict:
    return {"type": "Feature", "properties": props, "geometry": mapping(geometry)}


def _geodesic_ha(field) -> float:
    lonlat = field.to_source(field.boundary, "EPSG:4326")
    return abs(GEOD.geometry_area_perimeter(lonlat)[0]) / 10_000


# --- the bundled examples: every reader has a fixture ---------------------------------------

EE_FILES = [
    "ee_field_130.wkt",
    "ee_field_130.kml",
    "ee_field_130.gpkg",
    "ee_field_130_shp.zip",
    "ee_field_130.csv",
    "ee_field_130_agopengps",
    "ee_field_130_agopengps/Boundary.txt",
]


@pytest.mark.parametrize("name", EE_FILES)
def test_every_format_of_ee_field_130_reads_the_same(examples: Path, name: str) -> None:
    reference = read_field(examples / "fields" / "ee_field_130.wkt")
    field = read_field(examples / "fields" / name)
    assert len(field.obstacles) == 3
    assert field.crs == reference.crs  # the same UTM zone (34N)
    assert field.crs.to_epsg() == 32634
    assert shapely.hausdorff_distance(field.boundary, reference.boundary) < 1e-3
    for got, want in zip(
        sorted(field.obstacles, key=lambda p: p.centroid.x),
        sorted(reference.obstacles, key=lambda p: p.centroid.x),
        strict=True,
    ):
        assert shapely.hausdorff_distance(got, want) < 1e-3
    assert field.area_ha == pytest.approx(_geodesic_ha(field), rel=1e-3)


def test_fields2cover_gml_area_matches_the_file(examples: Path) -> None:
    field = read_field(examples / "fields" / "f2c_parcel.xml")
    assert field.source_crs.to_epsg() == 4258
    # The file states its own area in hectares: an oracle written by someone else.
    assert _geodesic_ha(field) == pytest.approx(field.properties["area"], rel=2e-4)
    assert field.area_ha == pytest.approx(field.properties["area"], rel=1e-3)
    assert field.properties["n_edges"] > 0


@pytest.mark.parametrize(
    ("name", "epsg"),
    [("dk_parcels_epsg25832.geojson", 25832), ("at_parcels_epsg31287.geojson", 31287),
     ("nl_parcels_epsg28992.geojson", 28992)],
)  # fmt: skip
def test_national_grid_copies_agree_with_wgs84(examples: Path, name: str, epsg: int) -> None:
    grid = read_fields(examples / "fields" / name)
    wgs = read_fields(examples / "fields" / name.replace(f"_epsg{epsg}", ""))
    assert all(f.crs.to_epsg() == epsg and f.crs == f.source_crs for f in grid)
    assert [f.properties["src_index"] for f in grid] == [f.properties["src_index"] for f in wgs]
    for g, w in zip(grid, wgs, strict=True):
        assert len(g.obstacles) == len(w.obstacles) == g.properties["n_holes"]
        assert g.area_ha == pytest.approx(_geodesic_ha(w), rel=1e-3)
        assert w.area_ha == pytest.approx(_geodesic_ha(w), rel=1e-3)


# --- selection --------------------------------------------------------------------------------


def test_select_by_index_id_and_where(examples: Path) -> None:
    path = examples / "fields" / "dk_parcels.geojson"
    assert read_field(path, index=2).properties["src_index"] == 3
    assert read_field(path, id=4).name == "dk_parcels-4"
    assert read_field(path, id="dk_parcels-4").properties["src_index"] == 4
    assert read_field(path, where={"crop": "vinterraps"}).properties["src_index"] == 4
    assert read_field(path, where={"crop": "Poppel"}, index=2).properties["src_index"] == 3


def test_selection_errors_say_how_to_choose(examples: Path) -> None:
    path = examples / "fields" / "dk_parcels.geojson"
    with pytest.raises(
        FieldSelectionError, match=r"holds 8 fields: choose one with --index 0\.\.7"
    ):
        read_field(path)
    with pytest.raises(FieldSelectionError, match=r"2 fields of dk_parcels.geojson match"):
        read_field(path, where={"crop": "Poppel"})
    with pytest.raises(FieldSelectionError, match=r"no field .* has id '999'.*src_index"):
        read_field(path, id=999)
    with pytest.raises(FieldSelectionError, match=r"has crop='Rice': values there are"):
        read_field(path, where={"crop": "Rice"})
    with pytest.raises(FieldSelectionError, match=r"no field .* has a property 'colour'"):
        read_field(path, where={"colour": "red"})
    with pytest.raises(FieldSelectionError, match=r"index 8 is out of range"):
        read_field(path, index=8)


# --- GeoJSON structure: obstacle features, multipolygons, CRS ---------------------------------


def test_obstacle_features_join_the_field_they_lie_in(tmp_path: Path) -> None:
    path = _geojson(
        tmp_path / "two.geojson",
        [
            _feature(box(0, 0, 100, 100), id="a"),
            _feature(box(200, 0, 300, 100), id="b"),
            _feature(box(220, 20, 230, 30), role="obstacle"),
            _feature(box(10, 10, 20, 20), role="Obstacle"),
            _feature(box(40, 40, 50, 50), role="obstacle"),
        ],
        crs="urn:ogc:def:crs:EPSG::25832",
    )
    a, b = read_fields(path)
    assert (a.name, b.name) == ("two-a", "two-b")
    assert len(a.obstacles) == 2 and len(b.obstacles) == 1


def test_obstacle_feature_outside_every_field(tmp_path: Path) -> None:
    path = _geojson(
        tmp_path / "f.geojson",
        [_feature(box(0, 0, 100, 100)), _feature(box(500, 500, 510, 510), role="obstacle")],
        crs="EPSG:25832",
    )
    with pytest.raises(InvalidFieldError, match=r"obstacle feature 1 .* lies outside every field"):
        read_fields(path)


def test_obstacle_feature_crossing_the_boundary(tmp_path: Path) -> None:
    path = _geojson(
        tmp_path / "f.geojson",
        [_feature(box(0, 0, 100, 100)), _feature(box(90, 40, 110, 60), role="obstacle")],
        crs="EPSG:25832",
    )
    with pytest.raises(InvalidFieldError, match=r"crosses the field boundary at \(100, "):
        read_fields(path)


def test_multipolygon_parts_become_fields(tmp_path: Path) -> None:
    multi = shapely.MultiPolygon([box(0, 0, 10, 10), box(20, 0, 30, 10)])
    path = _geojson(tmp_path / "m.geojson", [_feature(multi, id=7)], crs="EPSG:25832")
    fields = read_fields(path)
    assert [f.name for f in fields] == ["m.0", "m.1"]
    assert [f.properties["part"] for f in fields] == [0, 1]


def test_bare_polygon_geojson(tmp_path: Path) -> None:
    path = tmp_path / "bare.geojson"
    path.write_text(json.dumps(mapping(box(9.5, 55.7, 9.501, 55.701))))
    field = read_field(path)
    assert field.crs.to_epsg() == 32632


# --- bad files, each its own error ------------------------------------------------------------


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(FieldFileError, match=r"does not exist"):
        read_fields(tmp_path / "nope.geojson")


def test_unknown_format_lists_the_known_ones(tmp_path: Path) -> None:
    path = tmp_path / "field.dxf"
    path.write_text("0\nSECTION\n")
    with pytest.raises(FieldFileError, match=r"unknown field file format '\.dxf'.*GeoPackage"):
        read_fields(path)


def test_truncated_geojson(tmp_path: Path, examples: Path) -> None:
    text = (examples / "fields" / "dk_parcels.geojson").read_text()
    path = tmp_path / "cut.geojson"
    path.write_text(text[: len(text) // 2])
    with pytest.raises(FieldFileError, match=r"cannot read .*cut.geojson.*truncated"):
        read_fields(path)


def test_truncated_zip(tmp_path: Path, examples: Path) -> None:
    data = (examples / "fields" / "ee_field_130_shp.zip").read_bytes()
    path = tmp_path / "cut.zip"
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(FieldFileError, match=r"not a readable zip archive.*truncated"):
        read_fields(path)


def test_zip_without_shapefile(tmp_path: Path) -> None:
    path = tmp_path / "notes.zip"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("notes.txt", "hello")
    with pytest.raises(FieldFileError, match=r"holds neither a Shapefile"):
        read_fields(path)


def test_truncated_gml(tmp_path: Path, examples: Path) -> None:
    text = (examples / "fields" / "f2c_parcel.xml").read_text()
    path = tmp_path / "cut.xml"
    path.write_text(text[:2000])
    with pytest.raises(FieldFileError, match=r"not well-formed XML.*truncated"):
        read_fields(path)


def test_truncated_wkt(tmp_path: Path, examples: Path) -> None:
    text = (examples / "fields" / "ee_field_130.wkt").read_text()
    path = tmp_path / "cut.wkt"
    path.write_text(text[:500])
    with pytest.raises(FieldFileError, match=r"not valid WKT.*truncated"):
        read_fields(path)


def test_truncated_agopengps_boundary(tmp_path: Path, examples: Path) -> None:
    source = examples / "fields" / "ee_field_130_agopengps"
    folder = tmp_path / "cut"
    folder.mkdir()
    (folder / "Field.txt").write_text((source / "Field.txt").read_text())
    lines = (source / "Boundary.txt").read_text().splitlines()
    (folder / "Boundary.txt").write_text("\n".join(lines[:40]) + "\n")
    with pytest.raises(FieldFileError, match=r"truncated: ring 0 announces 84 points but 37"):
        read_fields(folder)


def test_agopengps_without_field_txt(tmp_path: Path, examples: Path) -> None:
    folder = tmp_path / "nofield"
    folder.mkdir()
    source = examples / "fields" / "ee_field_130_agopengps" / "Boundary.txt"
    (folder / "Boundary.txt").write_text(source.read_text())
    with pytest.raises(FieldFileError, match=r"has no Field.txt"):
        read_fields(folder)


def test_no_polygon_in_file(tmp_path: Path) -> None:
    path = _geojson(tmp_path / "pts.geojson", [_feature(shapely.Point(9.5, 55.7))])
    with pytest.raises(FieldFileError, match=r"holds no polygon \(only Point geometries\)"):
        read_fields(path)


def test_projected_file_without_crs_asks_for_crs(tmp_path: Path) -> None:
    path = _geojson(
        tmp_path / "utm.geojson", [_feature(box(554_000, 6_258_000, 554_100, 6_258_100))]
    )
    with pytest.raises(FieldFileError, match=r"names no coordinate reference system.*--crs"):
        read_fields(path)
    field = read_field(path, crs="EPSG:25832")
    assert field.crs.to_epsg() == 25832 and field.area_m2 == pytest.approx(10_000)


def test_wkt_in_metres_without_prj_asks_for_crs(tmp_path: Path) -> None:
    path = tmp_path / "f.wkt"
    path.write_text(box(554_000, 6_258_000, 554_100, 6_258_100).wkt)
    with pytest.raises(FieldFileError, match=r"--crs"):
        read_fields(path)
    assert read_field(path, crs=25832).area_m2 == pytest.approx(10_000)


def test_swapped_lat_lon_file(tmp_path: Path) -> None:
    lat_lon = shapely.Polygon([(35.60, 139.70), (35.601, 139.70), (35.601, 139.701)])
    path = _geojson(tmp_path / "swapped.geojson", [_feature(lat_lon)])
    with pytest.raises(CRSError, match=r"swapped order"):
        read_fields(path)


def test_self_intersecting_file_and_repair(tmp_path: Path) -> None:
    bowtie = shapely.Polygon([(0, 0), (100, 100), (100, 0), (0, 100)])
    path = _geojson(tmp_path / "bow.geojson", [_feature(bowtie, id=1)], crs="EPSG:25832")
    with pytest.raises(InvalidFieldError, match=r"crosses itself at \(50, 50\)"):
        read_fields(path)
    with pytest.warns(GeometryRepairWarning, match=r"make_valid"):
        field = read_field(path, repair=True)
    assert field.boundary.is_valid and field.area_m2 == pytest.approx(2500)
    assert "Self-intersection" in field.properties["repair"]
    # make_valid splits the bow tie into two triangles of 2500 m² and keeps one
    assert "2500 m² dropped" in field.properties["repair"]
    assert "encloses 2500 m²" in field.properties["repair"]


def test_zero_area_and_two_point_files(tmp_path: Path) -> None:
    flat = {"type": "Polygon", "coordinates": [[[0, 0], [10, 0], [20, 0], [0, 0]]]}
    path = tmp_path / "flat.geojson"
    path.write_text(json.dumps({"type": "Feature", "properties": {}, "geometry": flat}))
    with pytest.raises(InvalidFieldError, match=r"zero area"):
        read_fields(path, crs=25832)
    two = {"type": "Polygon", "coordinates": [[[0, 0], [10, 0], [0, 0], [10, 0], [0, 0]]]}
    path.write_text(json.dumps({"type": "Feature", "properties": {}, "geometry": two}))
    with pytest.raises(InvalidFieldError, match=r"only 2 distinct points"):
        read_fields(path, crs=25832)


# --- the shared registers (skipped without ../shared/data) -------------------------------------


@pytest.mark.shared_data
def test_all_300_lpis_parcels_match_geodesic_areas(shared_data: Path) -> None:
    count = 0
    for name in ("dk_2026", "at_2025", "nl_brp_2023"):
        for field in read_fields(shared_data / "fields" / "lpis" / f"{name}_wgs84.geojson"):
            assert field.area_ha == pytest.approx(_geodesic_ha(field), rel=1e-3), field.name
            assert len(field.obstacles) == field.properties["n_holes"]
            count += 1
    assert count == 300


@pytest.mark.shared_data
@pytest.mark.parametrize(
    ("raw", "copy"),
    [
        ("raw/dk/Marker_2026.zip", "dk_2026_epsg25832.geojson"),
        ("raw/at/inspire_schlaege_2025-1_polygon.gpkg.zip", "at_2025_epsg31287.geojson"),
        ("raw/nl/brpgewaspercelen_definitief_2023.gpkg", "nl_brp_2023_epsg28992.geojson"),
    ],
)
def test_raw_register_files_agree_with_geojson_copies(
    shared_data: Path, raw: str, copy: str
) -> None:
    lpis = shared_data / "fields" / "lpis"
    raw_fields = read_fields(lpis / raw)
    copies = read_fields(lpis / copy)
    assert len(raw_fields) == len(copies) == 100
    for copied in copies:
        original = raw_fields[copied.properties["src_index"]]
        assert original.crs == copied.crs
        assert shapely.hausdorff_distance(original.boundary, copied.boundary) < 1e-3
        # the register's area_m2 is net of holes
        assert original.workable.area == pytest.approx(
            copied.properties["area_m2"], abs=0.01 + 1e-6 * copied.area_m2
        )


def test_geojson_feature_ids_select(tmp_path: Path) -> None:
    features = [
        {**_feature(box(0, 0, 10, 10)), "id": 17},
        {**_feature(box(20, 0, 30, 10)), "id": 42},
    ]
    path = _geojson(tmp_path / "ids.geojson", features, crs="EPSG:25832")
    assert read_field(path, id=42).boundary.bounds[0] == pytest.approx(20)
    assert [f.name for f in read_fields(path)] == ["ids-17", "ids-42"]


def test_shapefile_without_prj_asks_for_crs(tmp_path: Path, examples: Path) -> None:
    from agriplan.geo import write_field

    field = read_field(examples / "fields" / "dk_parcels_epsg25832.geojson", id=4)
    path = write_field(field, tmp_path / "p.shp")
    path.with_suffix(".prj").unlink()
    with pytest.raises(FieldFileError, match=r"names no coordinate reference system.*--crs"):
        read_fields(path)
    back = read_field(path, crs="EPSG:25832")
    assert shapely.hausdorff_distance(back.boundary, field.boundary) < 1e-3


def test_point_obstacle_is_refused_and_lines_are_ignored(tmp_path: Path) -> None:
    path = _geojson(
        tmp_path / "p.geojson",
        [_feature(box(0, 0, 100, 100)), _feature(shapely.Point(50, 50), role="obstacle")],
        crs="EPSG:25832",
    )
    with pytest.raises(InvalidFieldError, match=r"obstacle feature 1 .* is a Point, not a polygon"):
        read_fields(path)
    path = _geojson(
        tmp_path / "l.geojson",
        [_feature(box(0, 0, 100, 100)), _feature(shapely.LineString([(0, 0), (5, 5)]))],
        crs="EPSG:25832",
    )
    with pytest.warns(UserWarning, match=r"ignored 1 LineString feature"):
        assert len(read_fields(path)) == 1


def test_a_property_named_crs_does_not_name_the_crs(tmp_path: Path) -> None:
    feature = _feature(box(554_000, 6_258_000, 554_100, 6_258_100), crs="ours")
    path = _geojson(tmp_path / "prop.geojson", [feature])
    with pytest.raises(FieldFileError, match=r"names no coordinate reference system"):
        read_fields(path)
    assert read_field(path, crs=25832).crs.to_epsg() == 25832


def test_local_metres_with_crs_local(tmp_path: Path) -> None:
    ring = shapely.Polygon([(0, 0), (10, 0), (10, 10), (0, 10)], [[(1, 1), (9, 1), (9, 9), (1, 9)]])
    path = _geojson(tmp_path / "ring.geojson", [_feature(ring, Name="Ring")])
    with pytest.raises(CRSError, match=r"spans 10 x 10 degrees .*--crs local"):
        read_fields(path)  # 0..10 fits lon/lat, but as degrees it is a 1100 km "field"
    field = read_field(path, crs="local")
    assert field.crs is None and field.source_crs is None
    assert (field.area_m2, len(field.obstacles), field.workable.area) == (100.0, 1, 36.0)


@pytest.mark.parametrize(
    ("crs", "unit"),
    [(None, "m²"), (25832, "m²"), (4326, "square degrees"), (2263, "square US survey foot")],
)
def test_repair_notes_name_the_area_unit_of_the_file(crs, unit) -> None:
    from agriplan.geo.validate import area_unit

    assert area_unit(CRS.from_user_input(crs) if crs is not None else None) == unit


@pytest.fixture
def register_file(tmp_path: Path) -> Path:
    """Three parcels of a Danish-style register: field numbers repeat across farms."""
    feats = [
        _feature(box(554_000 + 200 * k, 6_258_000, 554_100 + 200 * k, 6_258_100), **props)
        for k, props in enumerate(
            [
                {"Marknr": "1-0", "Journalnr": "A", "Afgroede": "Vårbyg"},
                {"Marknr": "7-0", "Journalnr": "A", "Afgroede": "Vinterhvede"},
                {"Marknr": "1-0", "Journalnr": "B", "Afgroede": "Vårbyg"},
            ]
        )
    ]
    return _geojson(tmp_path / "Marker.geojson", feats, crs="EPSG:25832")


def test_register_field_numbers_select_but_do_not_name(register_file: Path) -> None:
    fields = read_fields(register_file)
    assert [f.name for f in fields] == ["Marker-0", "Marker-1", "Marker-2"]
    assert read_field(register_file, id="7-0").properties["Journalnr"] == "A"
    with pytest.raises(FieldSelectionError, match=r"2 fields of Marker.geojson match"):
        read_field(register_file, id="1-0")  # two farms have a field 1-0
    one = read_field(register_file, id="1-0", where={"journalnr": "b"})
    assert one.name == "Marker-2"


def test_where_keys_and_values_ignore_case(register_file: Path) -> None:
    from agriplan.geo.read import select_fields

    fields = read_fields(register_file)
    picked = select_fields(fields, where={"afgroede": "VÅRBYG"})
    assert [k for k, _ in picked] == [0, 2]
    with pytest.raises(FieldSelectionError, match=r"no field of the file has a property 'crop'"):
        select_fields(fields, where={"crop": "Vårbyg"})
    # what the reader adds (the feature's position in its file) can be selected on as well
    assert [k for k, _ in select_fields(fields, where={"feature_index": 1})] == [1]
