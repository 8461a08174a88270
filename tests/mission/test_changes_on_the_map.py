"""Scheduled changes: read in the layout's CRS, placed on the map, and never dropped unreported."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from pyproj import CRS, Transformer
from shapely.geometry import box

from agriplan.errors import CRSError
from agriplan.grid import CostMap
from agriplan.machine import Machine
from agriplan.mission import (
    Battery,
    CostRegion,
    EventKind,
    InvalidRegionError,
    MissionConfig,
    Route,
    ScheduledChange,
    check_on_map,
    read_changes,
    read_regions,
    simulate_mission,
    write_metrics_json,
)

ROBOT = Machine(width_m=0.5, turn_radius_m=0.0, energy_wh_per_m=1.0, idle_power_w=0.0)
UTM30 = CRS.from_epsg(32630)
WGS84 = CRS.from_epsg(4326)
TO_UTM = Transformer.from_crs(WGS84, UTM30, always_xy=True)


def _lonlat_box(tmp_path, lon0, lat0, d, extra=None):
    ring = [[lon0, lat0], [lon0 + d, lat0], [lon0 + d, lat0 + d], [lon0, lat0 + d], [lon0, lat0]]
    doc = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {"at_s": 5, "set": "inf", "name": "branch"},
                "geometry": {"type": "Polygon", "coordinates": [ring]},
            }
        ],
        **(extra or {}),
    }
    path = tmp_path / "e.geojson"
    path.write_text(json.dumps(doc))
    return path, ring


def test_lonlat_events_are_projected_vertex_by_vertex(tmp_path):
    path, ring = _lonlat_box(tmp_path, -0.5244, 53.2681, 2e-5)
    (change,) = read_changes(path, source_crs=WGS84, to_crs=UTM30)
    got = np.asarray(change.region.geometry.exterior.coords)
    expected = np.column_stack(TO_UTM.transform(*np.asarray(ring).T))
    np.testing.assert_allclose(got, expected, atol=1e-6)
    assert 600_000 < got[:, 0].min() and 5_900_000 < got[:, 1].min()  # metres, not degrees


def test_without_crs_the_coordinates_stay_the_maps_metres(tmp_path):
    path, ring = _lonlat_box(tmp_path, 3.0, 4.0, 2.0)
    (change,) = read_changes(path)
    np.testing.assert_allclose(np.asarray(change.region.geometry.exterior.coords), ring)


def test_a_declared_crs_overrides_the_layouts(tmp_path):
    x0, y0 = 665090.0, 5904953.0
    path = tmp_path / "e.geojson"
    path.write_text(
        json.dumps(
            {
                "type": "FeatureCollection",
                "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32630"}},
                "features": [
                    {
                        "type": "Feature",
                        "properties": {"add": 2},
                        "geometry": {"type": "Point", "coordinates": [x0, y0]},
                    }
                ],
            }
        )
    )
    (region,) = read_regions(path, source_crs=WGS84, to_crs=UTM30)
    assert (region.geometry.x, region.geometry.y) == pytest.approx((x0, y0), abs=1e-6)
    with pytest.raises(CRSError, match="local metres"):
        read_regions(path, to_crs=None)


def test_metres_given_for_a_lonlat_layout_name_the_crs_expected(tmp_path):
    p = tmp_path / "e.json"
    p.write_text(json.dumps([{"at_s": 1, "rect": [665090, 5904953, 665091, 5904955], "set": 9}]))
    with pytest.raises(CRSError, match=r"no lon/lat degrees.*EPSG:4326.*EPSG:32630"):
        read_changes(p, source_crs=WGS84, to_crs=UTM30)


MAP = CostMap(
    np.ones((10, 20)), origin_xy_m=(100.0, 200.0), cell_size_m=0.5
)  # x 100-110, y 200-205


def _any_cell_box_intersects(costmap: CostMap, geometry) -> bool:
    h, w = costmap.cost.shape
    ox, oy = costmap.origin_xy_m
    cs = costmap.cell_size_m
    xs, ys = np.meshgrid(np.arange(w), np.arange(h))
    boxes = shapely.box(ox + xs * cs, oy + ys * cs, ox + (xs + 1) * cs, oy + (ys + 1) * cs)
    return bool(shapely.intersects(boxes.ravel(), geometry).any())


@settings(max_examples=150, deadline=None)
@given(
    x=st.floats(90.0, 120.0),
    y=st.floats(190.0, 215.0),
    w=st.floats(0.01, 6.0),
    h=st.floats(0.01, 6.0),
)
def test_check_on_map_refuses_exactly_the_regions_touching_no_cell(x, y, w, h):
    region = CostRegion(box(x, y, x + w, y + h), set_cost=math.inf, name="branch")
    if _any_cell_box_intersects(MAP, region.geometry):
        check_on_map(MAP, [region])
    else:
        with pytest.raises(InvalidRegionError, match="covers no cell of the map"):
            check_on_map(MAP, [region])


def test_outside_message_gives_both_extents_in_fixed_decimals():
    far = CostRegion(box(665090.0, 5904953.0, 665091.0, 5904955.0), add_cost=1.0, name="mud")
    with pytest.raises(InvalidRegionError) as err:
        check_on_map(MAP, [far], "terrain region", hint="read in EPSG:4326")
    text = str(err.value)
    assert "x 665090.00..665091.00, y 5904953.00..5904955.00 m" in text
    assert "the map x 100.00..110.00, y 200.00..205.00 m (read in EPSG:4326)" in text


def _mission(changes):
    route = Route.from_points([(101.25, 201.25), (108.75, 201.25), (108.75, 203.75)])
    config = MissionConfig(Battery(500.0), changes=tuple(changes))
    return simulate_mission(MAP, route, ROBOT, config)


def test_a_change_after_the_end_is_logged_and_counted(tmp_path):
    early = ScheduledChange(0.0, CostRegion(box(104, 203, 105, 204), add_cost=1.0, name="mud"))
    late = ScheduledChange(1e6, CostRegion(box(104, 201, 105, 202), set_cost=9.0, name="late"))
    result = _mission([early, late])
    kinds = [e.kind for e in result.events]
    assert kinds[-1] is EventKind.MISSION_END  # the log still ends with the end
    after = [e for e in result.events if e.kind is EventKind.CHANGE_AFTER_END]
    assert len(after) == 1 and after[0].detail.startswith("late at 1000000.0 s never happened")
    assert after[0].t_s == pytest.approx(result.metrics.time_total_s)
    assert result.metrics.changes_applied == 1 and result.metrics.changes_after_end == 1
    metrics = json.loads(write_metrics_json(result, tmp_path / "m.json").read_text())
    assert metrics["changes_after_end"] == 1


def test_a_change_outside_the_map_is_refused_before_the_start():
    away = ScheduledChange(1.0, CostRegion(box(0, 0, 1, 1), set_cost=math.inf, name="branch"))
    with pytest.raises(InvalidRegionError, match="scheduled change 'branch' covers no cell"):
        _mission([away])
