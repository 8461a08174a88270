"""Reading surveyed vineyards (the bundled Riseholme copy; the shared JoJo's files when present)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from pyproj import Geod

from agriplan.errors import CRSError
from agriplan.orchard import InvalidLayoutError, layout_costmap, read_layout, row_route

GEOD = Geod(ellps="WGS84")


def _riseholme(examples):
    return examples / "vineyards" / "riseholme"


def test_geojson_rows_and_poles(examples):
    lay = read_layout(_riseholme(examples) / "vineyard_poles_and_rows.geojson")
    assert lay.crs.to_epsg() == 32630  # UTM 30N for 0.52 W
    assert lay.source_crs.to_epsg() == 4326
    assert len(lay.rows) == 10
    assert len(lay.trees) == 40
    # Row lengths after projection agree with geodesic lengths of the lon/lat rows.
    import geopandas as gpd

    gdf = gpd.read_file(_riseholme(examples) / "vineyard_poles_and_rows.geojson")
    lines = [g for g in gdf.geometry if g.geom_type == "LineString"]
    geodesic = sorted(GEOD.geometry_length(g) for g in lines)
    projected = sorted(r.length for r in lay.rows)
    np.testing.assert_allclose(projected, geodesic, rtol=2e-3)
    assert 2.0 < lay.row_spacing_m < 3.0


def test_csv_vines_grouped_into_rows(examples):
    lay = read_layout(_riseholme(examples) / "riseholme_vines.csv")
    assert len(lay.rows) == 10
    assert len(lay.trees) == 120
    ref = read_layout(_riseholme(examples) / "vineyard_poles_and_rows.geojson")
    assert lay.row_spacing_m == pytest.approx(ref.row_spacing_m, rel=0.05)


def test_vineyard_route_lies_on_free_ground(examples):
    lay = read_layout(_riseholme(examples) / "vineyard_poles_and_rows.geojson")
    cm = layout_costmap(lay, 0.2, inflate_m=0.3)
    route = row_route(lay)
    for x, y in route.points_m:
        assert cm.passable(*cm.world_to_cell(x, y))


def test_csv_with_metres_and_row_column(tmp_path):
    p = tmp_path / "trees.csv"
    rows = ["x,y,row"] + [f"{4 * r},{t * 2},{r}" for r in range(3) for t in range(6)]
    p.write_text("\n".join(rows))
    lay = read_layout(p)
    assert lay.crs is None and len(lay.rows) == 3
    assert lay.row_spacing_m == pytest.approx(4.0)
    assert sorted(r.length for r in lay.rows) == pytest.approx([10.0] * 3)


def test_jojo_posts_from_shared_data(shared_data):
    p = (
        shared_data
        / "vineyards"
        / "lcas_vineyard_detection"
        / "data"
        / "jojo_rtk_gps_poles.geojson"
    )
    lay = read_layout(p)
    assert len(lay.rows) > 10
    assert lay.crs.to_epsg() == 32630


def test_bad_layout_files(tmp_path):
    with pytest.raises(InvalidLayoutError, match="does not exist"):
        read_layout(tmp_path / "nope.geojson")
    bad = tmp_path / "rows.txt"
    bad.write_text("x")
    with pytest.raises(InvalidLayoutError, match="unknown format"):
        read_layout(bad)
    nocoords = tmp_path / "a.csv"
    nocoords.write_text("a,b\n1,2\n")
    with pytest.raises(InvalidLayoutError, match="needs coordinate columns"):
        read_layout(nocoords)
    norow = tmp_path / "b.csv"
    norow.write_text("x,y\n1,2\n3,4\n")
    with pytest.raises(InvalidLayoutError, match="no row column"):
        read_layout(norow)
    pts = tmp_path / "p.geojson"
    pts.write_text(
        '{"type":"FeatureCollection","features":[{"type":"Feature","properties":{},'
        '"geometry":{"type":"Point","coordinates":[1,2]}}]}'
    )
    with pytest.raises(InvalidLayoutError, match="no row property"):
        read_layout(pts)


# --- which features are rows: a JoJo's-like survey with a drainage line and site points -------

UTM30 = "EPSG:32630"


def _jojo_like(tmp_path, *, labelled=True, n_rows=6):
    """Rows 2.4 m apart at 38.5 degrees, a drainage line across them, an entrance point."""
    from pyproj import Transformer

    to_lonlat = Transformer.from_crs(UTM30, "EPSG:4326", always_xy=True)
    a = np.radians(38.5)
    along, across = np.array([np.cos(a), np.sin(a)]), np.array([np.sin(a), -np.cos(a)])
    o = np.array([640020.0, 5718000.0])
    rows_utm = [[o + across * 2.4 * i, o + across * 2.4 * i + along * 40.0] for i in range(n_rows)]
    drain = [o + along * 20 - across * 3, o + along * 20 + across * (2.4 * n_rows + 3)]
    entrance = o - along * 5

    def ll(p):
        return list(to_lonlat.transform(*p))

    def feat(geom_type, coords, **props):
        return {
            "type": "Feature",
            "properties": props,
            "geometry": {"type": geom_type, "coordinates": coords},
        }

    label = {"name": "Row", "type": "row", "class": "row"} if labelled else {}
    features = [feat("LineString", [ll(p) for p in r], **label) for r in rows_utm]
    features.append(
        feat("LineString", [ll(p) for p in drain], name="Drainage Lines", type="line",
             **{"class": "drainage_line"})
    )  # fmt: skip
    features.append(
        feat("Point", ll(entrance), name="Entrance & Exit", type="point",
             **{"class": "entrance_exit"})
    )  # fmt: skip
    block = [ll(o - along - across), ll(o + along * 41 - across), ll(o + along * 41), ll(o)]
    features.append(feat("Polygon", [[*block, block[0]]], name="Pinot Noir", type="block"))
    path = tmp_path / "vineyard.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": features}))
    return path, rows_utm


def test_labelled_rows_leave_out_drainage_lines_and_site_points(tmp_path):
    path, rows_utm = _jojo_like(tmp_path)
    lay = read_layout(path)
    assert lay.crs.to_epsg() == 32630 and len(lay.rows) == len(rows_utm)
    assert lay.trees == ()  # the entrance is no post
    for row, (p, q) in zip(sorted(lay.rows, key=lambda r: -r.coords[0][1]), rows_utm, strict=True):
        np.testing.assert_allclose(np.asarray(row.coords), [p, q], atol=1e-3)
    assert sorted(lay.properties["left_out"]) == ["line drainage_line", "point entrance_exit"]


def test_a_jojo_like_vineyard_simulates_on_its_own_route(tmp_path):
    from agriplan.machine import Machine
    from agriplan.mission import Battery, MissionConfig, simulate_mission

    path, _ = _jojo_like(tmp_path)
    lay = read_layout(path)
    cm = layout_costmap(lay, 0.5, inflate_m=0.3)
    route = row_route(lay)
    robot = Machine(width_m=0.6, turn_radius_m=0.0, energy_wh_per_m=1.0, idle_power_w=0.0)
    result = simulate_mission(
        cm, route, robot, MissionConfig(Battery(2000.0)), dock_xy_m=lay.dock_xy_m
    )
    assert result.metrics.completed and result.metrics.points_visited == len(route)


def test_a_line_across_the_rows_is_named_not_routed_through(tmp_path):
    """Unlabelled, the drainage line is taken as a row; the route then says which line is wrong."""
    path, _ = _jojo_like(tmp_path, labelled=False)
    lay = read_layout(path)
    assert len(lay.rows) == 7
    with pytest.raises(InvalidLayoutError, match=r"row 6 .* runs at 129 degrees while the rows"):
        row_route(lay)


def test_only_mid_row_lines_are_refused_with_the_reason(tmp_path):
    lines = [
        {"type": "Feature", "properties": {"type": "mid_row_line", "vine_row_ids": [i, i + 1]},
         "geometry": {"type": "LineString",
                      "coordinates": [[-0.5245 + i * 4e-5, 53.268], [-0.5246 + i * 4e-5, 53.2682]]}}
        for i in range(3)
    ]  # fmt: skip
    p = tmp_path / "mid_row_lines.geojson"
    p.write_text(json.dumps({"type": "FeatureCollection", "features": lines}))
    with pytest.raises(InvalidLayoutError, match=r"only mid-row lines \(3 LineStrings"):
        read_layout(p)


def test_posts_grouped_by_row_numbers_in_their_ids(tmp_path):
    def lonlat(r, k):
        return [-0.5 + r * 4e-5, 53.268 + k * 4.5e-5]

    feats = [
        {"type": "Feature", "properties": {"Point": f"ROW{r:02d}POLE{k:02d}"},
         "geometry": {"type": "Point", "coordinates": lonlat(r, k)}}
        for r in (1, 2, 3) for k in (4, 1, 3, 2)
    ]  # fmt: skip
    p = tmp_path / "poles.geojson"
    p.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    lay = read_layout(p)
    assert len(lay.rows) == 3 and len(lay.trees) == 12
    geodesic = GEOD.line_length(*zip(*[lonlat(1, k) for k in (1, 2, 3, 4)], strict=True))
    np.testing.assert_allclose([r.length for r in lay.rows], [geodesic] * 3, rtol=2e-3)


def test_jojos_vineyard_from_shared_data_routes_on_free_ground(shared_data):
    lay = read_layout(shared_data / "vineyards" / "lcas_agrids" / "jojos_vineyard.geojson")
    assert len(lay.rows) == 92 and lay.trees == ()
    assert "line drainage_line" in lay.properties["left_out"]
    cm = layout_costmap(lay, 0.5, inflate_m=0.3)
    for x, y in row_route(lay).points_m:
        assert cm.passable(*cm.world_to_cell(x, y))


# --- the dock in the file's own CRS ----------------------------------------------------------


def test_dock_in_lonlat_is_projected_like_the_rows(examples):
    from pyproj import Transformer

    path = _riseholme(examples) / "vineyard_poles_and_rows.geojson"
    lay = read_layout(path, dock_xy=(-0.52448, 53.268))
    expected = Transformer.from_crs("EPSG:4326", lay.crs, always_xy=True).transform(
        -0.52448, 53.268
    )
    assert lay.dock_xy_m == pytest.approx(expected, abs=1e-6)


@pytest.mark.parametrize(
    ("dock", "error", "match"),
    [
        ((665085.0, 5904950.0), CRSError, r"no position in .*EPSG:4326 .*\(lon,lat degrees\)"),
        ((53.268, -0.52448), InvalidLayoutError, r"lies \d+ m from the rows, outside .*EPSG:4326"),
    ],
)  # fmt: skip
def test_dock_in_the_wrong_crs_or_far_away_says_so(examples, dock, error, match):
    path = _riseholme(examples) / "vineyard_poles_and_rows.geojson"
    with pytest.raises(error, match=match):
        read_layout(path, dock_xy=dock)


def test_dock_beyond_the_rows_but_near_widens_the_map(examples):
    path = _riseholme(examples) / "vineyard_poles_and_rows.geojson"
    ref = read_layout(path)
    x0, y0, _, _ = ref.bounds_m
    lay = read_layout(path, dock_xy_m=(x0 - 20.0, y0))
    assert lay.bounds_m[0] == pytest.approx(x0 - 20.0 - 3.0)
    with pytest.raises(InvalidLayoutError, match="give the dock once"):
        read_layout(path, dock_xy_m=(x0, y0), dock_xy=(0.0, 0.0))
