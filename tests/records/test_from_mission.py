"""Records written by a mission: one per working stretch, adding up to the work driven."""

from __future__ import annotations

import itertools
from datetime import UTC, datetime, timedelta

import pytest
from typer.testing import CliRunner

from agriplan.cli.main import app
from agriplan.machine import Machine
from agriplan.mission import Battery, MissionConfig, simulate_mission
from agriplan.mission.results import SegmentKind
from agriplan.orchard import paper_layout, row_route
from agriplan.orchard.paper import paper_costmap
from agriplan.records import Source, default_catalog, open_store
from agriplan.records.from_mission import crop_from_properties, mission_records
from tests.lonlat_fields import write_lonlat_square

ROBOT = Machine(width_m=0.5, turn_radius_m=0.0, energy_wh_per_m=1.0, idle_power_w=0.0)
START = datetime(2026, 6, 1, 7, 0, tzinfo=UTC)


@pytest.fixture(scope="module")
def mission():
    lay = paper_layout()
    cm = paper_costmap()
    result = simulate_mission(
        cm, row_route(lay), ROBOT, MissionConfig(Battery(250.0), seed=1), dock_xy_m=lay.dock_xy_m
    )
    return result, cm


def _records(mission, width_m=1.2, water=300.0):
    result, cm = mission
    return mission_records(
        result,
        cm,
        product=default_catalog().product("Topas"),
        dose_per_ha=0.25,
        width_m=width_m,
        water_rate_l_per_ha=water,
        start=START,
        crs=None,
        field_id="paper",
        crop="grapes",
    )


def test_one_record_per_working_stretch(mission):
    result, _ = mission
    work = [s for s in result.segments if s.kind is SegmentKind.WORK and len(s.cells) > 1]
    records = _records(mission)
    assert len(records) == len(work) > 0
    for record, stretch in zip(records, work, strict=True):  # the store keeps milliseconds
        expected = START + timedelta(seconds=stretch.start_s)
        assert abs(record.time - expected) < timedelta(milliseconds=1)
    assert all(r.source is Source.MISSION for r in records)
    # the stretches were interrupted by returns: times run forward, never back
    assert all(a.time <= b.time for a, b in itertools.pairwise(records))


def test_sprayed_lines_add_up_to_the_working_distance(mission):
    result, _ = mission
    width, water = 1.2, 300.0
    records = _records(mission, width, water)
    length = sum(r.geometry.length for r in records)
    assert length == pytest.approx(result.metrics.distance_working_m)
    volume = sum(r.volume_l for r in records)
    assert volume == pytest.approx(water * length * width / 10_000.0)


def test_records_land_in_the_store(mission, tmp_path):
    records = _records(mission)
    with open_store(tmp_path / "r.gpkg") as store:
        ids = store.append(records)
        back = store.query(field="paper")
    assert len(ids) == len(back) == len(records)


def test_cli_writes_the_records_and_checks_the_product_first(tmp_path):
    db = tmp_path / "r.gpkg"
    base = ["orchard", "simulate", "--paper-map", "--battery-wh", "250", "--seed", "1"]
    bad = CliRunner().invoke(
        app,
        [
            *base,
            "--out",
            str(tmp_path / "bad"),
            "--db",
            str(db),
            "--product",
            "Nope",
            "--dose",
            "1",
        ],
    )
    assert bad.exit_code == 1 and "unknown product 'Nope'" in bad.output
    assert not (tmp_path / "bad").exists() and not db.exists()  # refused before the mission
    missing = CliRunner().invoke(app, [*base, "--out", str(tmp_path / "m"), "--db", str(db)])
    assert missing.exit_code == 1 and "--db needs --product and --dose" in missing.output
    ok = CliRunner().invoke(
        app,
        [
            *base,
            "--out",
            str(tmp_path / "ok"),
            "--db",
            str(db),
            "--product",
            "Topas",
            "--dose",
            "0.25",
            "--crop",
            "grapes",
            "--start",
            "2026-06-01T09:00:00+02:00",
        ],
    )
    assert ok.exit_code == 0, ok.output
    with open_store(db) as store:
        got = store.query(source="mission")
    assert got and min(r.time for r in got) >= START
    assert {r.crop for r in got} == {"grapes"}
    assert "stored in local metres (no CRS)" in ok.stderr


def test_a_layout_names_no_crop_so_db_needs_the_option(tmp_path):
    db = tmp_path / "r.gpkg"
    args = [
        "orchard",
        "simulate",
        "--paper-map",
        "--battery-wh",
        "250",
        "--out",
        str(tmp_path / "o"),
    ]
    res = CliRunner().invoke(app, [*args, "--db", str(db), "--product", "Topas", "--dose", "0.25"])
    assert res.exit_code == 1
    assert res.stderr.strip().splitlines() == [
        "error: --db needs the crop sprayed: the layout 'seed (C) map' names no crop; give "
        "--crop, e.g. --crop grapes"
    ]
    assert not (tmp_path / "o").exists() and not db.exists()  # refused before the mission


@pytest.mark.parametrize(
    ("properties", "expected"),
    [
        ({"crop": "Vårbyg"}, ("Vårbyg", "crop")),
        ({"Marknr": "7-0", "Afgroede": "Vårbyg"}, ("Vårbyg", "Afgroede")),
        ({"GEWAS": "Grasland, blijvend"}, ("Grasland, blijvend", "GEWAS")),
        ({"SNAR_BEZEICHNUNG": "WINTERWEICHWEIZEN"}, ("WINTERWEICHWEIZEN", "SNAR_BEZEICHNUNG")),
        ({"crop": None, "gewas": "Mais"}, ("Mais", "gewas")),
        ({"crop": "", "name": "x"}, None),
        ({}, None),
    ],
)
def test_crop_from_properties(properties, expected):
    assert crop_from_properties(properties) == expected


def _dk_field_and_route(tmp_path, properties):
    """A lon/lat field in Denmark and a two-point route across it, in its planning metres."""
    from pyproj import Transformer

    from agriplan.geo import read_field

    lon0, lat0, d = 11.80, 55.60, 0.0005
    field = write_lonlat_square(tmp_path / "f.geojson", lon0, lat0, d, properties)
    planning = read_field(field).crs
    to_plan = Transformer.from_crs("EPSG:4326", planning, always_xy=True)
    route = tmp_path / "route.csv"
    xy = [to_plan.transform(lon0 + f * d, lat0 + 0.5 * d) for f in (0.2, 0.8)]
    route.write_text("x,y\n" + "".join(f"{x},{y}\n" for x, y in xy))
    return field, route, planning


def _spray_field(tmp_path, field, route, db, *extra):
    return CliRunner().invoke(
        app,
        ["orchard", "simulate", "--route", str(route), "--field", str(field),
         "--battery-wh", "500", "--out", str(tmp_path / "o"), "--db", str(db),
         "--product", "Topas", "--dose", "0.25", *extra],
    )  # fmt: skip


def test_field_records_carry_the_fields_crop_and_say_their_crs(tmp_path):
    field, route, planning = _dk_field_and_route(tmp_path, {"Afgroede": "Vårbyg"})
    db = tmp_path / "r.gpkg"
    res = _spray_field(tmp_path, field, route, db)
    assert res.exit_code == 0, res.output
    with open_store(db) as store:
        got = store.query(source="mission")
        assert store.crs.equals(planning)
    assert got and {r.crop for r in got} == {"vårbyg"}
    assert f"stored in {planning.to_authority()[0]}:{planning.to_authority()[1]}" in res.stderr
    assert "warning" not in res.stderr
    wrong = _spray_field(tmp_path, field, route, tmp_path / "w.gpkg", "--crop", "grapes")
    with open_store(tmp_path / "w.gpkg") as store:
        assert {r.crop for r in store.query()} == {"grapes"}  # the option wins
    assert wrong.exit_code == 0


def test_field_without_a_crop_needs_the_option(tmp_path):
    field, route, _ = _dk_field_and_route(tmp_path, {"name": "north"})
    res = _spray_field(tmp_path, field, route, tmp_path / "r.gpkg")
    assert res.exit_code == 1
    assert "has no crop property" in res.stderr and "give --crop" in res.stderr


def test_records_put_into_a_foreign_crs_are_reported(tmp_path):
    field, route, planning = _dk_field_and_route(tmp_path, {"crop": "Vårbyg"})
    db = tmp_path / "uk.gpkg"
    open_store(db, crs="EPSG:27700").close()  # a British store
    res = _spray_field(tmp_path, field, route, db)
    assert res.exit_code == 0, res.output
    text = " ".join(res.stderr.split())
    assert (
        "stored in EPSG:27700" in text and f"the mission ran in EPSG:{planning.to_epsg()}" in text
    )
    assert "warning: the records lie at lon 11.80" in text and "outside the area of use" in text
