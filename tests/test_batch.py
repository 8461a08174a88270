"""Batch planning: one row per field, the same figures as planning each field alone."""

from __future__ import annotations

import csv
import json

import geopandas as gpd
import pytest
from shapely.geometry import box
from typer.testing import CliRunner

from agriplan import Field, Machine, plan_coverage
from agriplan.batch import PlanStatus, plan_many, write_rows_csv
from agriplan.cli.main import app
from agriplan.errors import AgriplanError, InvalidInputError

MACHINE = Machine(width_m=6.0, turn_radius_m=3.0)
FIELDS = [
    Field(boundary=box(0, 0, 120, 60), name="rectangle"),
    Field(boundary=box(0, 0, 4, 200), name="strip"),  # narrower than one working width
    Field(boundary=box(0, 0, 90, 90), name="square"),
]


@pytest.fixture(scope="module")
def rows():
    return plan_many(FIELDS, MACHINE)


def test_rows_follow_the_fields_and_match_planning_alone(rows):
    assert [r.field for r in rows] == ["rectangle", "strip", "square"]
    assert [r.index for r in rows] == [0, 1, 2]
    for row, fld in zip(rows, FIELDS, strict=True):
        try:
            alone = plan_coverage(fld, MACHINE)
        except AgriplanError as err:
            assert row.status is not PlanStatus.PLANNED
            assert row.reason == " ".join(str(err).split())
            assert row.metrics == {}
            continue
        assert row.status is PlanStatus.PLANNED
        assert row.metrics["coverage_ratio"] == pytest.approx(alone.metrics.coverage_ratio)
        assert row.metrics["total_length_m"] == pytest.approx(alone.metrics.total_length_m)
        assert row.metrics["cells"] == len(alone.cells)


def test_a_field_narrower_than_the_implement_is_a_row_not_a_crash(rows):
    strip = rows[1]
    assert strip.status in (PlanStatus.INVALID, PlanStatus.INFEASIBLE)
    assert "narrower" in strip.reason


def test_worker_processes_give_the_same_rows(rows):
    pooled = plan_many(FIELDS, MACHINE, workers=2)
    times = [r.seconds for r in pooled]
    assert all(t >= 0 for t in times)
    same = [(r.field, r.status, r.reason, r.metrics.get("coverage_ratio")) for r in pooled]
    assert same == [(r.field, r.status, r.reason, r.metrics.get("coverage_ratio")) for r in rows]


def test_pairs_keep_their_positions():
    got = plan_many([(7, FIELDS[1])], MACHINE)
    assert got[0].index == 7


@pytest.mark.parametrize("workers", [0, -1, 1.5, True])
def test_bad_worker_count(workers):
    with pytest.raises(InvalidInputError, match="workers must be a whole number"):
        plan_many(FIELDS, MACHINE, workers=workers)


def test_csv_holds_one_line_per_field_and_no_partial_file(rows, tmp_path):
    out = write_rows_csv(rows, tmp_path / "table.csv")
    with out.open(newline="") as fh:
        lines = list(csv.DictReader(fh))
    assert [line["field"] for line in lines] == ["rectangle", "strip", "square"]
    assert lines[0]["status"] == "planned"
    assert float(lines[0]["coverage_ratio"]) == pytest.approx(rows[0].metrics["coverage_ratio"])
    assert not list(tmp_path.glob("*.part"))


@pytest.fixture()
def register_file(tmp_path):
    path = tmp_path / "register.geojson"
    frame = gpd.GeoDataFrame(
        {"crop": ["wheat", "beet"]},
        geometry=[box(500000, 6200000, 500120, 6200060), box(500300, 6200000, 500390, 6200090)],
        crs="EPSG:25832",
    )
    frame.to_file(path, driver="GeoJSON")
    return path


def _batch_cover(register_file, *extra):
    """Run `agriplan batch cover` on the register with a 6 m implement and a 3 m radius."""
    args = ["batch", "cover", str(register_file), "--width", "6", "--turn-radius", "3", *extra]
    return CliRunner().invoke(app, args)


def test_cli_prints_one_row_per_parcel(register_file, tmp_path):
    table = tmp_path / "out" / "table.csv"
    result = _batch_cover(register_file, "--json", "-o", str(table))
    assert result.exit_code == 0, result.output
    rows = json.loads(result.stdout)
    assert [r["status"] for r in rows] == ["planned", "planned"]
    assert table.exists()


def test_cli_where_selects_parcels(register_file):
    result = _batch_cover(register_file, "--where", "crop=beet", "--json")
    assert result.exit_code == 0, result.output
    assert [r["index"] for r in json.loads(result.stdout)] == [1]


def test_cli_bad_min_area_is_one_line(register_file):
    result = _batch_cover(register_file, "--min-area", "50")
    assert result.exit_code == 1
    assert "lower --min-area" in result.output
    assert "Traceback" not in result.output


def test_cli_reverse_plans_a_reversing_machine(register_file):
    forward = json.loads(_batch_cover(register_file, "--json").stdout)
    result = _batch_cover(register_file, "--reverse", "--json")
    assert result.exit_code == 0, result.output
    reverse = json.loads(result.stdout)
    # rectangles: a machine that may reverse works the headland corners square
    for f, r in zip(forward, reverse, strict=True):
        assert r["coverage_ratio"] > f["coverage_ratio"]
        assert r["coverage_ratio"] > 0.999


@pytest.fixture
def seen_options(monkeypatch):
    """The options every plan of the batch is made with."""
    import agriplan.coverage as coverage

    seen = []
    original = coverage.plan_coverage

    def spy(field, machine, options=None):
        seen.append(options)
        return original(field, machine, options)

    monkeypatch.setattr(coverage, "plan_coverage", spy)
    return seen


def test_cli_reproducible_plans_without_deadlines(register_file, seen_options):
    result = _batch_cover(register_file, "--reproducible", "--json")
    assert result.exit_code == 0, result.output
    assert [r["status"] for r in json.loads(result.stdout)] == ["planned", "planned"]
    assert len(seen_options) == 2
    assert all(o is not None and o.effort_s is None for o in seen_options)


def test_cli_end_overlap_reaches_every_plan(register_file, seen_options):
    result = _batch_cover(register_file, "--end-overlap", "0.5", "--json")
    assert result.exit_code == 0, result.output
    assert [r["status"] for r in json.loads(result.stdout)] == ["planned", "planned"]
    assert [o.end_overlap for o in seen_options] == [0.5, 0.5]
    assert all(o.effort_s is not None for o in seen_options)
    assert all(o.mop_up is None for o in seen_options)


def test_cli_no_mop_up_reaches_every_plan(register_file, seen_options):
    result = _batch_cover(register_file, "--no-mop-up", "--json")
    assert result.exit_code == 0, result.output
    assert [o.mop_up for o in seen_options] == [False, False]


def test_cli_options_reach_worker_processes(register_file):
    result = _batch_cover(register_file, "--end-overlap", "0.5", "--workers", "2", "--json")
    assert result.exit_code == 0, result.output
    assert [r["status"] for r in json.loads(result.stdout)] == ["planned", "planned"]


def test_fields_below_the_minimum_area_are_skipped_rows_in_place():
    # rectangle 0.72 ha, strip 0.08 ha, square 0.81 ha
    got = plan_many(FIELDS, MACHINE, min_area_ha=0.75, workers=2)
    assert [(r.field, r.status) for r in got] == [
        ("rectangle", PlanStatus.SKIPPED),
        ("strip", PlanStatus.SKIPPED),
        ("square", PlanStatus.PLANNED),
    ]
    assert "0.75 ha" in got[0].reason and got[0].metrics == {}
    with pytest.raises(InvalidInputError, match="min_area_ha"):
        plan_many(FIELDS, MACHINE, min_area_ha=-1.0)


def test_rows_carry_the_register_id_and_crop():
    fld = Field(box(0, 0, 120, 60), name="f", properties={"MARKNR": "7-0", "Afgroede": "Vårbyg"})
    (row,) = plan_many([fld], MACHINE)
    assert (row.parcel_id, row.crop) == ("7-0", "Vårbyg")
    assert row.as_flat_dict()["crop"] == "Vårbyg"


def test_cli_lists_skipped_parcels_and_warns_as_cover_does(register_file, monkeypatch):
    from agriplan import batch

    original = batch.plan_one

    def with_sharp_corners(item, machine, options=None):
        row = original(item, machine, options)
        return batch.BatchRow(**{**row.__dict__, "metrics": {**row.metrics, "sharp_corners": 3}})

    monkeypatch.setattr(batch, "plan_one", with_sharp_corners)
    # wheat 0.72 ha, beet 0.81 ha
    result = _batch_cover(register_file, "--min-area", "0.75", "--headland-passes", "2")
    assert result.exit_code == 0, result.output
    assert (
        "skipped" in result.stdout and "smaller than the minimum area of 0.75 ha" in result.stdout
    )
    assert "3 sharp corner(s)" in result.stdout
    assert "1 planned, 1 skipped" in result.stdout


def test_cli_headland_passes_reach_every_plan(register_file, seen_options):
    result = _batch_cover(register_file, "--headland-passes", "2", "--json")
    assert result.exit_code == 0, result.output
    assert [o.headland_passes for o in seen_options] == [2, 2]
