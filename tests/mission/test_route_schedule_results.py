"""Route files, scheduled changes, and the event-log / metrics writers."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
from shapely.geometry import LineString

from agriplan.machine import Machine
from agriplan.mission import (
    Battery,
    InvalidRegionError,
    InvalidRouteError,
    MissionConfig,
    Route,
    read_changes,
    route_from_csv,
    route_from_geojson,
    simulate_mission,
    write_events_csv,
    write_events_json,
    write_metrics_json,
)
from agriplan.orchard import paper_layout, row_route
from agriplan.orchard.paper import paper_costmap


def test_route_from_csv(tmp_path):
    p = tmp_path / "r.csv"
    p.write_text("X,Y,working\n0,0,0\n10,0,1\n10,5,1\n")
    r = route_from_csv(p)
    assert r.points_m.tolist() == [[0, 0], [10, 0], [10, 5]]
    assert r.working.tolist() == [False, True]
    assert r.length_m == 15.0


def test_route_from_coverage_geojson(tmp_path):
    import geopandas as gpd

    gdf = gpd.GeoDataFrame(
        {"kind": ["segment", "turn", "segment"], "order": [2, 1, 0]},
        geometry=[
            LineString([(0, 10), (20, 10)]),
            LineString([(20, 0), (20, 10)]),
            LineString([(0, 0), (10, 0), (20, 0)]),
        ],
        crs="EPSG:25832",
    )
    p = tmp_path / "plan.geojson"
    gdf.to_file(p, driver="GeoJSON")
    r = route_from_geojson(p)
    assert r.crs.to_epsg() == 25832
    assert r.points_m.tolist() == [[0, 0], [10, 0], [20, 0], [0, 10], [20, 10]]
    assert r.working.tolist() == [True, True, False, True]


def test_route_from_a_written_plan_works_where_the_plan_works(tmp_path):
    """A plan written by plan_to_geojson (tool_on a JSON boolean, absent on its headland and
    track features) reads back with one working leg per vertex pair of its work segments."""
    from shapely.geometry import box

    from agriplan import Field, Machine, plan_coverage
    from agriplan.coverage.export import plan_to_geojson

    field = Field(box(500_000, 6_000_000, 500_120, 6_000_080), crs="EPSG:32632")
    plan = plan_coverage(field, Machine(width_m=4.0, turn_radius_m=5.0))
    route = route_from_geojson(plan_to_geojson(plan, tmp_path / "plan.geojson"))
    legs = np.diff(route.points_m, axis=0)
    worked = float(np.hypot(*legs[route.working].T).sum())
    assert worked == pytest.approx(plan.metrics.working_length_m, rel=1e-6)


def test_route_from_a_written_waypoint_csv_works_where_the_plan_works(tmp_path):
    """The waypoint CSV of a plan on a lon/lat field: x, y in degrees, tool_on per point."""
    from pyproj import CRS
    from shapely.geometry import box

    from agriplan import Field, Machine, plan_coverage
    from agriplan.coverage.export import plan_to_csv

    utm, wgs84 = CRS.from_epsg(32632), CRS.from_epsg(4326)
    field = Field(box(500_000, 6_000_000, 500_120, 6_000_080), crs=utm, source_crs=wgs84)
    plan = plan_coverage(field, Machine(width_m=4.0, turn_radius_m=5.0))
    path = plan_to_csv(plan, tmp_path / "wp.csv", spacing_m=1.0)
    route = route_from_csv(path, source_crs=wgs84, crs=utm)
    legs = np.hypot(*np.diff(route.points_m, axis=0).T)
    assert route.points_m[:, 0].min() == pytest.approx(500_000, abs=5.0)
    # a leg that starts at a point with the tool on is worked (within one waypoint a segment)
    assert legs[route.working].sum() == pytest.approx(plan.metrics.working_length_m, rel=0.02)
    with pytest.raises(InvalidRouteError, match="lon/lat degrees"):
        route_from_csv(path)


def test_route_errors(tmp_path):
    with pytest.raises(InvalidRouteError, match="does not exist"):
        route_from_csv(tmp_path / "none.csv")
    p = tmp_path / "bad.csv"
    p.write_text("a,b\n1,2\n")
    with pytest.raises(InvalidRouteError, match="needs columns x and y"):
        route_from_csv(p)
    g = tmp_path / "g.geojson"
    g.write_text(
        '{"type":"FeatureCollection","features":[{"type":"Feature","properties":'
        '{"name":"a"},"geometry":{"type":"LineString","coordinates":[[0,0],[1,1]]}}]}'
    )
    with pytest.raises(InvalidRouteError, match="not a coverage plan"):
        route_from_geojson(g)
    with pytest.raises(InvalidRouteError, match="one flag per leg"):
        Route(np.zeros((3, 2)), np.ones(1, dtype=bool))
    with pytest.raises(InvalidRouteError, match=r"\(n, 2\) array"):
        Route(np.zeros((3, 3)), np.ones(2, dtype=bool))


def test_read_changes_json_and_geojson(tmp_path):
    p = tmp_path / "e.json"
    p.write_text(
        json.dumps(
            [
                {"at_s": 600, "polygon": [[0, 0], [2, 0], [2, 2]], "add": 2},
                {"at_s": 300, "rect": [5, 5, 3, 3], "set": "inf", "name": "branch"},
            ]
        )
    )
    ch = read_changes(p)
    assert [c.at_s for c in ch] == [300.0, 600.0]
    assert ch[0].region.set_cost == math.inf and ch[0].region.name == "branch"
    assert ch[0].region.geometry.bounds == (3.0, 3.0, 5.0, 5.0)
    assert ch[1].region.add_cost == 2.0
    g = tmp_path / "e.geojson"
    g.write_text(
        json.dumps(
            {
                "type": "FeatureCollection",
                "features": [
                    {
                        "type": "Feature",
                        "properties": {"at_s": 10, "set": 4},
                        "geometry": {
                            "type": "Polygon",
                            "coordinates": [[[0, 0], [1, 0], [1, 1], [0, 0]]],
                        },
                    }
                ],
            }
        )
    )
    (only,) = read_changes(g)
    assert only.at_s == 10 and only.region.set_cost == 4.0


@pytest.mark.parametrize(
    ("content", "match"),
    [
        ("{", "not valid JSON"),
        ('[{"rect": [0, 0, 1, 1], "set": 2}]', "has no at_s"),
        ('[{"at_s": 1, "set": 2}]', "needs a rect, a polygon"),
        ('[{"at_s": 1, "rect": [0, 0, 1, 1]}]', "exactly one of set"),
        ('[{"at_s": -5, "rect": [0, 0, 1, 1], "add": 1}]', "at_s >= 0"),
        ('[{"at_s": 1, "rect": [0, 0, 1, 1], "set": "soft"}]', "must be a number or 'inf'"),
    ],
)
def test_bad_change_files(tmp_path, content, match):
    p = tmp_path / "e.json"
    p.write_text(content)
    with pytest.raises(InvalidRegionError, match=match):
        read_changes(p)


def test_writers_round_trip(tmp_path):
    lay = paper_layout()
    robot = Machine(width_m=0.5, turn_radius_m=0.0, energy_wh_per_m=1.0)
    res = simulate_mission(
        paper_costmap(),
        row_route(lay),
        robot,
        MissionConfig(Battery(300.0)),
        dock_xy_m=lay.dock_xy_m,
    )
    write_events_csv(res, tmp_path / "e.csv")
    write_events_json(res, tmp_path / "e.json")
    write_metrics_json(res, tmp_path / "m.json")
    with (tmp_path / "e.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    js = json.loads((tmp_path / "e.json").read_text())
    assert len(rows) == len(js) == len(res.events)
    assert [r["kind"] for r in rows] == [e["kind"] for e in js] == [str(e.kind) for e in res.events]
    for r, e in zip(rows, res.events, strict=True):
        assert float(r["t_s"]) == pytest.approx(e.t_s, abs=1e-3)
        assert float(r["battery_pct"]) == pytest.approx(e.battery_pct, abs=1e-3)
    metrics = json.loads((tmp_path / "m.json").read_text())
    assert metrics["dock_trips"] == res.metrics.dock_trips
    assert len(metrics["planning_s_per_leg"]) == len(res.route)
    assert metrics["stranded"] is False


def test_read_regions_needs_no_time(tmp_path):
    from agriplan.mission import read_regions

    p = tmp_path / "t.json"
    p.write_text(json.dumps([{"rect": [0, 0, 2, 2], "add": 1.5, "name": "slope"}]))
    (region,) = read_regions(p)
    assert region.add_cost == 1.5 and region.name == "slope"
