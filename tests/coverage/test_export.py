"""Tests of agriplan.coverage.export and the plan figure."""

from __future__ import annotations

import csv
import math

import geopandas as gpd
import numpy as np
import pytest
from PIL import Image
from pyproj import CRS
from shapely.geometry import box

from agriplan.coverage import plan_coverage
from agriplan.coverage.export import plan_to_csv, plan_to_geojson, waypoints
from agriplan.errors import InvalidInputError
from agriplan.geo.field import Field
from agriplan.machine import Machine
from agriplan.viz.coverage import plot_plan

UTM = CRS.from_epsg(32632)


@pytest.fixture(scope="module")
def plan():
    # a field in UTM 32N read from WGS84: outputs go back to lon/lat
    origin = (550_000.0, 6_200_000.0)
    field = Field(
        box(origin[0], origin[1], origin[0] + 160, origin[1] + 100),
        crs=UTM,
        source_crs=CRS.from_epsg(4326),
        name="utm",
    )
    return plan_coverage(field, Machine(width_m=4.0, turn_radius_m=5.0))


def test_geojson_kinds_and_crs(plan, tmp_path) -> None:
    path = plan_to_geojson(plan, tmp_path / "plan.geojson")
    df = gpd.read_file(path)
    assert df.crs.to_epsg() == 4326
    assert set(df["kind"]) == {"headland", "track", "segment", "unworked"}
    seg = df[df["kind"] == "segment"].sort_values("order")
    assert list(seg["order"]) == list(range(len(plan.segments)))
    assert set(seg["type"]) <= {"work", "turn", "transit"}
    # lon/lat of the field near 9.78 E, 55.9 N
    x0, y0, x1, y1 = df.total_bounds
    assert 9 < x0 < x1 < 11 and 55 < y0 < y1 < 57
    utm = gpd.read_file(plan_to_geojson(plan, tmp_path / "utm.geojson", crs=UTM))
    assert utm.crs.to_epsg() == 32632
    work = utm[(utm["kind"] == "segment") & (utm["type"] == "work")]
    assert work.length.sum() == pytest.approx(plan.metrics.working_length_m, rel=1e-6)
    # what the route leaves unworked is the field less what the metrics count as covered
    left = utm[utm["kind"] == "unworked"]
    m = plan.metrics
    assert left.area.sum() == pytest.approx(m.field_area_m2 - m.covered_area_m2, abs=1.0)
    assert list(left["index"]) == list(range(len(left)))


def test_geojson_properties_keep_their_json_types(plan, tmp_path) -> None:
    """Booleans stay JSON booleans and counters integers (a GIS rule like "tool_on" = true)."""
    import json

    data = json.loads(plan_to_geojson(plan, tmp_path / "plan.geojson").read_text())
    segments = [f["properties"] for f in data["features"] if f["properties"]["kind"] == "segment"]
    assert [p["order"] for p in segments] == list(range(len(plan.segments)))
    assert all(type(p["order"]) is int for p in segments)
    assert [p["tool_on"] for p in segments] == [s.tool_on for s in plan.segments]
    assert all(type(p["tool_on"]) is bool and type(p["reverse"]) is bool for p in segments)
    tracks = [f["properties"] for f in data["features"] if f["properties"]["kind"] == "track"]
    assert all(type(p["index"]) is int and type(p["track"]) is int for p in tracks)


def test_waypoint_csv_is_written_whole_or_not_at_all(plan, tmp_path, monkeypatch) -> None:
    from agriplan.coverage import export

    with pytest.raises(InvalidInputError, match=r"must end in .csv"):
        plan_to_csv(plan, tmp_path / "wp.geojson")
    path = plan_to_csv(plan, tmp_path / "wp.csv", spacing_m=5.0)
    before = path.read_bytes()
    monkeypatch.setattr(export, "_KMH_PER_MPS", None)  # fails on the first row, after the header
    with pytest.raises(TypeError):
        plan_to_csv(plan, path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["wp.csv"]


def test_waypoints_spacing_and_columns(plan, tmp_path) -> None:
    pts = waypoints(plan, 2.0)
    steps = np.hypot(*np.diff(pts[:, :2], axis=0).T)
    assert steps.max() <= 2.0 + 1e-6
    assert set(np.unique(pts[:, 4])) == {0.0, 1.0}
    path = plan_to_csv(plan, tmp_path / "wp.csv", spacing_m=2.0, crs=UTM)
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["x", "y", "heading_deg", "speed", "tool_on"]
    assert len(rows) == len(pts)
    work_kmh = plan.machine.work_speed_mps * 3.6
    on = [r for r in rows if r["tool_on"] == "1"]
    assert all(float(r["speed"]) == pytest.approx(work_kmh, abs=0.01) for r in on)
    assert all(0 <= float(r["heading_deg"]) < 360 for r in rows)
    assert float(rows[0]["x"]) == pytest.approx(pts[0, 0], abs=1e-3)
    first = plan.segments[0]
    assert float(rows[0]["heading_deg"]) == pytest.approx(
        math.degrees(first.start_heading) % 360, abs=0.01
    )
    with pytest.raises(InvalidInputError, match="spacing must be a number > 0"):
        waypoints(plan, 0.0)


def test_plot_writes_a_png(plan, tmp_path) -> None:
    path = plot_plan(plan, tmp_path / "plan.png")
    with Image.open(path) as img:
        assert img.format == "PNG" and img.size[0] > 400


def test_plot_legend_names_the_headland_shading(plan, tmp_path, monkeypatch) -> None:
    from matplotlib.figure import Figure

    legends: list[list[str]] = []
    save = Figure.savefig

    def spy(fig, *args, **kwargs):
        legends.append([t.get_text() for t in fig.axes[0].get_legend().get_texts()])
        return save(fig, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", spy)
    plot_plan(plan, tmp_path / "plan.png")
    (labels,) = legends
    assert sum(label.startswith("headland") for label in labels) == 1
    assert {"work", "turn", "start", "end"} <= set(labels)


def test_waypoint_headings_as_compass_bearings(plan, tmp_path) -> None:
    ccw = plan_to_csv(plan, tmp_path / "ccw.csv", spacing_m=5.0, crs=UTM)
    bearing = plan_to_csv(plan, tmp_path / "compass.csv", spacing_m=5.0, crs=UTM, compass=True)
    with ccw.open() as a, bearing.open() as b:
        rows = list(zip(csv.DictReader(a), csv.DictReader(b), strict=True))
    # east (0 ccw) is a bearing of 90, north (90 ccw) one of 0
    for r_ccw, r_compass in rows:
        expected = (90.0 - float(r_ccw["heading_deg"])) % 360.0
        got = float(r_compass["heading_deg"])
        assert min(abs(got - expected), 360.0 - abs(got - expected)) < 0.011
    # the 160 m x 100 m field's tracks run east-west: most worked points head east or west
    worked = [float(b["heading_deg"]) for a, b in rows if a["tool_on"] == "1"]
    east_west = [h for h in worked if min(abs(h - 90.0), abs(h - 270.0)) < 0.5]
    assert len(east_west) > 0.6 * len(worked)
