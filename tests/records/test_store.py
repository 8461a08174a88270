"""RecordStore: round trips, corrections, queries against brute force, second readers, bad input."""

from __future__ import annotations

import random
import sqlite3
import struct
from dataclasses import replace
from datetime import date, timedelta
from pathlib import Path

import geopandas as gpd
import pyogrio
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from pyproj import Transformer
from shapely.geometry import LineString, MultiLineString, MultiPolygon, box

from agriplan.errors import CRSError, InvalidRecordError, StoreError
from agriplan.records import RecordStore, Source, Weather, gpkg, open_store

from ._builders import CRS, MIX, SOLO, T0, make_record


def _stored(rec, rid):  # the record as the store gives it back
    return replace(rec, id=rid)


def test_round_trip_of_every_geometry_kind(store: RecordStore) -> None:
    recs = [
        make_record(weather=Weather(temperature_c=18.5, wind_speed_mps=2.0, humidity_pct=60)),
        make_record(
            geometry=MultiPolygon([box(0, 0, 10, 10), box(20, 0, 30, 10)]),
            product=SOLO,
            dose_per_ha=1.0,
        ),
        make_record(
            geometry=LineString([(0, 5), (50, 5), (50, 60)]),
            width_m=2.5,
            source=Source.SIMULATION,
            note="row 1",
        ),
        make_record(
            geometry=MultiLineString([[(0, 1), (9, 1)], [(0, 3), (9, 3)]]),
            width_m=1.0,
            crop_stage="BBCH 75",
            time=T0 + timedelta(hours=1, microseconds=5000),
        ),
    ]
    ids = store.append(recs)
    assert ids == [1, 2, 3, 4]
    for rec, rid in zip(recs, ids, strict=True):
        assert store.get(rid) == _stored(rec, rid)
    assert store.query() == [_stored(r, i) for r, i in zip(recs, ids, strict=True)]


def test_ids_continue_across_batches_and_stores(tmp_path: Path) -> None:
    path = tmp_path / "s.gpkg"
    with open_store(path) as s:
        assert s.append([make_record(), make_record()]) == [1, 2]
    with open_store(path, create=False) as s:
        assert s.append([make_record()]) == [3]
        assert len(s) == 3


def test_correction_supersedes_and_keeps_the_original(store: RecordStore) -> None:
    (rid,) = store.append([make_record(dose_per_ha=2.0)])
    new = store.correct(rid, make_record(dose_per_ha=1.5, note="dose was 1.5"))
    assert [r.id for r in store.query()] == [new]
    assert store.get(new).replaces == rid and store.get(new).dose_per_ha == 1.5
    assert [r.id for r in store.query(include_superseded=True)] == [rid, new]
    assert store.count(include_superseded=True) == 2 and len(store) == 1
    with pytest.raises(InvalidRecordError, match=f"already corrected by record {new}"):
        store.correct(rid, make_record())
    with pytest.raises(InvalidRecordError, match="there is no record with that id"):
        store.correct(99, make_record())
    assert store.count(include_superseded=True) == 2


def test_a_failing_batch_writes_nothing(store: RecordStore) -> None:
    store.append([make_record()])
    before = store.query(include_superseded=True)
    batch = [make_record(field_id=f"N{i}") for i in range(50)] + [make_record(replaces=77)]
    with pytest.raises(InvalidRecordError, match="cannot correct record 77"):
        store.append(batch)
    assert store.query(include_superseded=True) == before
    with pytest.raises(InvalidRecordError, match="already has id 1: it is stored"):
        store.append([store.get(1)])
    with pytest.raises(InvalidRecordError, match="not an ApplicationRecord"):
        store.append([make_record(), "a row"])  # type: ignore[list-item]
    assert store.query(include_superseded=True) == before


def _random_records(n: int, seed: int) -> list:
    rng = random.Random(seed)
    out = []
    for _ in range(n):
        x, y = rng.uniform(0, 900), rng.uniform(0, 900)
        out.append(
            make_record(
                time=T0 + timedelta(days=rng.uniform(0, 500)),
                field_id=rng.choice(["F1", "F2", "F3"]),
                plot_id=rng.choice(["", "A", "B"]),
                crop=rng.choice(["grapes", "apples"]),
                product=rng.choice([MIX, SOLO]),
                dose_per_ha=rng.uniform(0.1, 4.0),
                geometry=box(x, y, x + rng.uniform(5, 100), y + rng.uniform(5, 100)),
                source=rng.choice(list(Source)),
                machine=rng.choice(["robot-1", "robot-2"]),
            )
        )
    return out


def test_queries_match_brute_force(store: RecordStore) -> None:
    recs = _random_records(80, seed=3)
    ids = store.append(recs)
    stored = [_stored(r, i) for r, i in zip(recs, ids, strict=True)]
    area = box(300, 300, 500, 450)
    cases = [
        ({"field": "F2"}, lambda r: r.field_id == "F2"),
        ({"field": "F1", "plot": "A"}, lambda r: r.field_id == "F1" and r.plot_id == "A"),
        ({"crop": "Apples"}, lambda r: r.crop == "apples"),
        ({"product": "solo wg"}, lambda r: r.product == SOLO),
        ({"product": "XX-0001"}, lambda r: r.product == MIX),
        ({"ingredient": "beta"}, lambda r: "beta" in r.rates_g_per_ha()),
        ({"ingredient": "alpha"}, lambda r: True),
        ({"source": "mission"}, lambda r: r.source is Source.MISSION),
        ({"machine": "robot-2"}, lambda r: r.machine == "robot-2"),
        ({"start": date(2024, 9, 1)}, lambda r: r.time.date() >= date(2024, 9, 1)),
        ({"end": date(2024, 9, 1)}, lambda r: r.time.date() <= date(2024, 9, 1)),
        (
            {"start": T0 + timedelta(days=100), "end": T0 + timedelta(days=200), "crop": "grapes"},
            lambda r: (
                T0 + timedelta(days=100) <= r.time <= T0 + timedelta(days=200)
                and r.crop == "grapes"
            ),
        ),
        ({"touching": area}, lambda r: r.geometry.intersects(area)),
    ]
    for filters, keep in cases:
        want = sorted((r for r in stored if keep(r)), key=lambda r: (r.time, r.id))
        assert store.query(**filters) == want, filters
        frame = store.frame(**filters)
        assert frame["fid"].tolist() == [r.id for r in want], filters
    assert store.query(ingredient="gamma") == []
    assert store.distinct("ingredient") == ["alpha", "beta"]
    assert store.distinct("field") == sorted({r.field_id for r in recs})
    with pytest.raises(InvalidRecordError, match="cannot list distinct 'colour'"):
        store.distinct("colour")


def test_query_rejects_naive_bounds_and_unknown_filters(store: RecordStore) -> None:
    from datetime import datetime

    with pytest.raises(InvalidRecordError, match="has no time zone"):
        store.query(start=datetime(2024, 1, 1))
    with pytest.raises(InvalidRecordError, match="unknown record filter"):
        store.frame(feild="F1")


def test_second_readers_see_the_same_records(store: RecordStore) -> None:
    recs = _random_records(20, seed=5)
    recs.append(make_record(geometry=LineString([(0, 0), (30, 40)]), width_m=3.0))
    ids = store.append(recs)
    store.correct(ids[0], make_record(dose_per_ha=0.5))

    con = sqlite3.connect(store.path)  # an independent reader: plain sqlite3, no agriplan code
    rows = con.execute(
        "SELECT fid, field_id, dose_per_ha, area_m2, geom, time_utc FROM applications ORDER BY fid"
    ).fetchall()
    (app_id,) = con.execute("PRAGMA application_id").fetchone()
    documented = {
        c
        for (c,) in con.execute(
            "SELECT column_name FROM gpkg_data_columns WHERE table_name = 'applications'"
        )
    }
    layer_cols = {r[1] for r in con.execute("PRAGMA table_info(applications)")} - {"fid", "geom"}
    assert documented == layer_cols  # every column has a title with its unit
    (srs_id,) = con.execute(
        "SELECT srs_id FROM gpkg_geometry_columns WHERE table_name='applications'"
    ).fetchone()
    con.close()
    assert app_id == 0x47504B47 and srs_id == 25832
    everything = [replace(r, id=i) for r, i in zip(recs, ids, strict=True)]
    everything.append(store.get(ids[-1] + 1))
    assert [r[0] for r in rows] == [r.id for r in everything]
    for row, rec in zip(rows, everything, strict=True):
        _fid, field_id, dose, area_m2, blob, time_utc = row
        assert (field_id, dose) == (rec.field_id, rec.dose_per_ha)
        assert (
            time_utc
            == rec.time.strftime("%Y-%m-%dT%H:%M:%S.") + f"{rec.time.microsecond // 1000:03d}Z"
        )
        magic, version, flags, srs = struct.unpack("<2sBBi", blob[:8])
        assert (magic, version, srs) == (b"GP", 0, 25832) and flags & 1
        minx, maxx, miny, maxy = struct.unpack("<4d", blob[8:40])
        geom = shapely.from_wkb(bytes(blob[40:]))
        assert (minx, miny, maxx, maxy) == pytest.approx(geom.bounds)
        assert geom.equals(rec.sprayed_area) and area_m2 == pytest.approx(rec.area_m2)

    gdf = pyogrio.read_dataframe(store.path, layer="applications", fid_as_index=True)
    assert gdf.crs.to_epsg() == 25832
    assert gdf.index.tolist() == [r.id for r in everything]
    assert gdf["field_id"].tolist() == [r.field_id for r in everything]
    assert gdf["dose_per_ha"].tolist() == [r.dose_per_ha for r in everything]
    for geom, rec in zip(gdf.geometry, everything, strict=True):
        assert geom.equals(rec.sprayed_area)
    ours = store.to_geodataframe()
    assert ours.index.tolist() == [r.id for r in store.query()]
    # the view of current records, a layer of its own for QGIS: the correction replaces record 1
    current = pyogrio.read_dataframe(store.path, layer="applications_current", fid_as_index=True)
    assert (
        sorted(current.index) == sorted(r.id for r in store.query()) and ids[0] not in current.index
    )
    assert current.crs.to_epsg() == 25832


def test_records_are_append_only_in_the_file(store: RecordStore) -> None:
    store.append([make_record()])
    con = sqlite3.connect(store.path)
    gpkg.register_functions(con)  # as GDAL / QGIS have them
    with pytest.raises(sqlite3.DatabaseError, match="append-only"):
        con.execute("UPDATE applications SET dose_per_ha = 9 WHERE fid = 1")
    with pytest.raises(sqlite3.DatabaseError, match="append-only"):
        con.execute("DELETE FROM application_ingredients")
    con.close()
    assert store.get(1).dose_per_ha == 2.0


def test_not_a_geopackage(tmp_path: Path) -> None:
    text = tmp_path / "notes.gpkg"
    text.write_text("field notes\n")
    with pytest.raises(StoreError, match="not a GeoPackage \\(not an SQLite file\\)"):
        RecordStore(text)
    assert text.read_text() == "field notes\n"
    plain = tmp_path / "plain.sqlite"
    con = sqlite3.connect(plain)
    con.execute("CREATE TABLE t (x)")
    con.commit()
    con.close()
    with pytest.raises(StoreError, match="SQLite database but not a GeoPackage"):
        RecordStore(plain)
    with pytest.raises(StoreError, match="no record store at"):
        RecordStore(tmp_path / "missing.gpkg", create=False)
    with pytest.raises(StoreError, match=r"folder .* does not exist"):
        RecordStore(tmp_path / "nowhere" / "s.gpkg")


def test_a_geopackage_of_other_layers_gets_a_records_layer(tmp_path: Path) -> None:
    path = tmp_path / "farm.gpkg"
    fields = gpd.GeoDataFrame({"name": ["F1"]}, geometry=[box(0, 0, 100, 100)], crs=CRS)
    fields.to_file(path, layer="fields", driver="GPKG")
    with pytest.raises(StoreError, match="has no 'applications' layer"):
        RecordStore(path, create=False)
    with RecordStore(path, crs=CRS) as s:
        s.append([make_record()])
    assert set(pyogrio.list_layers(path)[:, 0]) >= {"fields", "applications"}
    assert pyogrio.read_dataframe(path, layer="fields")["name"].tolist() == ["F1"]


def test_locked_store_refuses_writes_but_serves_reads(store: RecordStore) -> None:
    store.append([make_record()])
    before = store.query()
    other = sqlite3.connect(store.path, isolation_level=None)
    other.execute("BEGIN IMMEDIATE")  # another writer holds the write lock
    other.execute("INSERT INTO agriplan_meta VALUES ('note', 'held')")
    try:
        blocked = RecordStore(store.path, timeout_s=0.2)
        with pytest.raises(StoreError, match="locked by another writer"):
            blocked.append([make_record(field_id="F9")])
        assert blocked.query() == before  # reading works while the other writer writes
        blocked.close()
    finally:
        other.execute("ROLLBACK")
        other.close()
    assert store.query() == before


def test_outside_its_field(store: RecordStore) -> None:
    fields = {"F1": box(0, 0, 100, 100), "F2": box(200, 0, 300, 100)}
    store.append([make_record(geometry=box(0, 0, 100.5, 100))], boundaries=fields)
    with pytest.raises(
        InvalidRecordError,
        match=r"item 1 of the batch \(.*\) has 1000\.0 m² outside the field boundary, reaching "
        r"more than 1 m",
    ):
        store.append(
            [make_record(geometry=box(0, 0, 50, 50)), make_record(geometry=box(50, 0, 110, 100))],
            boundaries=fields,
        )
    with pytest.raises(InvalidRecordError, match="names field 'F7', which has no boundary"):
        store.append([make_record(field_id="F7")], boundaries=fields)
    assert len(store) == 1


def test_crs_rules(tmp_path: Path) -> None:
    s = RecordStore(tmp_path / "s.gpkg")
    assert s.crs is None
    s.append([make_record()])  # the empty store takes the first batch's CRS
    assert s.crs.to_epsg() == 25832
    assert pyogrio.read_info(s.path, layer="applications")["crs"] == "EPSG:25832"
    with pytest.raises(CRSError, match="geographic"):
        s.append([make_record(crs="EPSG:4326", geometry=box(9, 50, 9.001, 50.001))])
    with pytest.raises(CRSError, match="local metres"):
        s.append([make_record(crs=None)])
    # a record in the neighbouring UTM zone is brought into the store's CRS
    to33 = Transformer.from_crs(CRS, "EPSG:25833", always_xy=True)
    here = box(700_000, 5_600_000, 700_100, 5_600_100)
    there = shapely.transform(
        here, lambda xy: __import__("numpy").column_stack(to33.transform(xy[:, 0], xy[:, 1]))
    )
    (rid,) = s.append([make_record(crs="EPSG:25833", geometry=there)])
    back = s.get(rid)
    assert back.crs == "EPSG:25832"
    assert back.geometry.symmetric_difference(here).area < 1e-3
    s.close()
    with pytest.raises(CRSError, match="holds records in EPSG:25832, not EPSG:32632"):
        RecordStore(tmp_path / "s.gpkg", crs="EPSG:32632")


def test_boundaries_as_fields(store: RecordStore) -> None:
    from pyproj import CRS as PyCRS

    from agriplan.geo.field import Field

    field = Field(box(0, 0, 100, 100), crs=PyCRS.from_user_input(CRS), name="F1")
    store.append([make_record()], boundaries={"F1": field})
    other = Field(box(0, 0, 100, 100), crs=PyCRS.from_epsg(32632), name="F1")
    with pytest.raises(CRSError, match="is in EPSG:25832 but field 'F1' is in EPSG:32632"):
        store.append([make_record()], boundaries={"F1": other})
    assert len(store) == 1


def test_a_crs_without_an_epsg_code_survives_reopening(tmp_path: Path) -> None:
    local = "+proj=tmerc +lat_0=0 +lon_0=9.2 +k=1 +x_0=500000 +y_0=0 +ellps=GRS80 +units=m +no_defs"
    path = tmp_path / "local.gpkg"
    with RecordStore(path, crs=local) as s:
        s.append([make_record(crs=local)])
    with RecordStore(path, create=False) as s:
        assert s.crs is not None and s.crs.equals(local)
        assert s.get(1).geometry.equals(box(0, 0, 100, 100))


@pytest.fixture(scope="module")
def shared_store(tmp_path_factory):
    with RecordStore(tmp_path_factory.mktemp("shared") / "r.gpkg") as s:
        yield s


_geometry = st.one_of(
    st.builds(
        lambda x, y, w, h: box(x, y, x + w, y + h),
        *[st.floats(0, 1e4)] * 2,
        *[st.floats(0.5, 500)] * 2,
    ).map(lambda g: (g, None)),
    st.tuples(
        st.lists(
            st.tuples(st.floats(0, 1e4), st.floats(0, 1e4)), min_size=2, max_size=6, unique=True
        ),
        st.floats(0.1, 30),
    )
    .filter(lambda t: LineString(t[0]).length > 0)
    .map(lambda t: (LineString(t[0]), t[1])),
)


@settings(max_examples=25, deadline=None)
@given(
    geometry=_geometry,
    minutes=st.integers(0, 2 * 365 * 24 * 60),
    dose=st.floats(0.001, 5.0),
    product=st.sampled_from([MIX, SOLO]),
    source=st.sampled_from(list(Source)),
    weather=st.one_of(
        st.none(),
        st.builds(
            Weather,
            temperature_c=st.floats(-10, 40),
            humidity_pct=st.one_of(st.none(), st.floats(0, 100)),
        ),
    ),
    text=st.text(max_size=20),
)
def test_any_record_round_trips(
    shared_store, geometry, minutes, dose, product, source, weather, text
) -> None:
    geom, width = geometry
    rec = make_record(
        geometry=geom,
        width_m=width,
        time=T0 + timedelta(minutes=minutes),
        dose_per_ha=dose,
        product=product,
        source=source,
        weather=weather,
        note=text,
        operator=text,
    )
    (rid,) = shared_store.append([rec])
    assert shared_store.get(rid) == replace(rec, id=rid)
    area = shared_store.frame(start=rec.time, end=rec.time)
    assert area.loc[area.fid == rid, "area_m2"].item() == pytest.approx(rec.area_m2)
