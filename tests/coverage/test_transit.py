"""Tests of agriplan.coverage.transit: visibility-graph transit inside the workable area."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon, box
from skimage.graph import MCP_Geometric

from agriplan.coverage.transit import (
    fillet_corners,
    shortest_transit,
    transit_graph,
    transit_lengths,
)
from agriplan.errors import InvalidInputError, UnreachableError


@st.composite
def regions(draw):
    """A star-shaped polygon with up to three rotated rectangular holes."""
    n = draw(st.integers(5, 10))
    radii = draw(st.lists(st.floats(40.0, 90.0), min_size=n, max_size=n))
    outer = Polygon(
        [
            (r * math.cos(2 * math.pi * k / n), r * math.sin(2 * math.pi * k / n))
            for k, r in enumerate(radii)
        ]
    )
    holes = []
    for _ in range(draw(st.integers(0, 3))):
        cx, cy = draw(st.floats(-30, 30)), draw(st.floats(-30, 30))
        w, h = draw(st.floats(4, 15)), draw(st.floats(4, 15))
        hole = affinity.rotate(box(cx - w, cy - h, cx + w, cy + h), draw(st.floats(0, 180)))
        if outer.buffer(-6).contains(hole) and all(hole.distance(o) > 6 for o in holes):
            holes.append(hole)
    region = outer
    for h in holes:
        region = region.difference(h)
    return region


def _grid_length(free, a, b, cell=0.5):
    """Oracle: 8-connected shortest path on a raster of the free region (scikit-image MCP)."""
    minx, miny, maxx, maxy = free.bounds
    xs = np.arange(minx, maxx + cell, cell)
    ys = np.arange(miny, maxy + cell, cell)
    gx, gy = np.meshgrid(xs, ys)
    import shapely

    inside = shapely.contains_xy(free, gx, gy)
    cost = np.where(inside, 1.0, np.inf)
    ia = (round((a[1] - miny) / cell), round((a[0] - minx) / cell))
    ib = (round((b[1] - miny) / cell), round((b[0] - minx) / cell))
    if not (inside[ia] and inside[ib]):
        return None
    mcp = MCP_Geometric(cost, fully_connected=True)
    dist, _ = mcp.find_costs([ia], [ib])
    return float(dist[ib]) * cell


def test_shortest_path_round_a_square_obstacle_has_the_known_length():
    region = box(0, 0, 100, 100).difference(box(40, 40, 60, 60))
    tg = transit_graph(region, 0.0, margin_m=0.0)
    path = shortest_transit(tg, (10, 50), (90, 50))
    assert path.length == pytest.approx(2 * math.hypot(30, 10) + 20, rel=1e-9)
    assert path.coords[0] == (10, 50) and path.coords[-1] == (90, 50)
    assert not path.crosses(box(40, 40, 60, 60).buffer(-1e-9))


def test_clearance_keeps_the_path_half_a_width_off_the_obstacle():
    obstacle = box(40, 40, 60, 60)
    region = box(0, 0, 100, 100).difference(obstacle)
    tg = transit_graph(region, 1.5)
    path = shortest_transit(tg, (10, 50), (90, 50))
    assert path.distance(obstacle) >= 1.5 - 1e-6
    assert path.buffer(1.5).difference(box(0, 0, 100, 100)).area < 1e-6
    assert path.length > 2 * math.hypot(30, 10) + 20


def test_a_neck_narrower_than_the_width_is_unreachable():
    two_rooms = box(0, 0, 40, 40).union(box(40, 19, 50, 21)).union(box(50, 0, 90, 40))
    tg = transit_graph(two_rooms, 1.5)
    with pytest.raises(UnreachableError, match="narrower than the working width"):
        shortest_transit(tg, (20, 20), (70, 20))
    assert np.isinf(transit_lengths(tg, [(20, 20)], [(70, 20)])[0, 0])


def test_bad_inputs_are_refused():
    with pytest.raises(InvalidInputError, match="polygon to drive in"):
        transit_graph(LineString([(0, 0), (1, 1)]), 1.0)
    with pytest.raises(InvalidInputError, match="clearance"):
        transit_graph(box(0, 0, 10, 10), -1.0)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(regions(), st.data())
def test_paths_stay_inside_and_match_a_grid_oracle(region, data):
    tg = transit_graph(region, 1.5)
    free = tg.free
    pts = [free.representative_point()]
    minx, miny, maxx, maxy = free.bounds
    for _ in range(2):
        x = data.draw(st.floats(minx, maxx))
        y = data.draw(st.floats(miny, maxy))
        if free.buffer(-1.0).contains(Point(x, y)):
            pts.append(Point(x, y))
    if len(pts) < 2:
        pts.append(free.buffer(-1.0).representative_point())
    a, b = (pts[0].x, pts[0].y), (pts[-1].x, pts[-1].y)
    path = shortest_transit(tg, a, b)
    assert free.buffer(1e-6).covers(path)
    assert path.buffer(1.5 - 1e-6).difference(region).area < 1e-3
    assert path.length >= math.dist(a, b) - 1e-9
    if free.covers(LineString([a, b])):
        assert path.length == pytest.approx(math.dist(a, b), abs=1e-6)
    grid = _grid_length(free, a, b)
    if grid is not None:
        # the 8-connected grid path is at most ~8 % longer than the true one, plus raster error
        assert path.length <= grid + 2.0
        assert path.length >= grid / 1.09 - 2.0
    m = transit_lengths(tg, [a], [b])
    assert m[0, 0] == pytest.approx(path.length, rel=1e-9, abs=1e-9)


def test_fillet_rounds_a_right_angle_with_the_turning_radius():
    free = box(-50, -50, 50, 50)
    path = LineString([(0, -40), (0, 0), (40, 0)])
    smooth = fillet_corners(path, free, 5.0)
    assert smooth.coords[0] == (0, -40) and smooth.coords[-1] == (40, 0)
    # a quarter circle of radius 5 replaces two 5 m legs: 10 - 2.5 pi shorter
    assert smooth.length == pytest.approx(path.length - (10 - 2.5 * math.pi), abs=0.05)
    arc = np.asarray(smooth.coords)[1:-1]
    assert np.allclose(np.hypot(arc[:, 0] - 5, arc[:, 1] + 5), 5.0)


def test_fillet_keeps_the_corner_when_the_arc_would_leave_the_free_region():
    free = box(-1, -40, 1, 1).union(box(-1, -1, 40, 1))
    path = LineString([(0, -39), (0, 0), (39, 0)])
    assert fillet_corners(path, free, 5.0).equals(path)


def test_manoeuvres_may_reach_the_clearance_the_polyline_keeps_a_margin_from() -> None:
    # a headland pass runs exactly half a width from the boundary: a manoeuvre must be able to
    # end there, while the visibility graph keeps its margin for simplification
    field = box(0, 0, 100, 60).difference(box(40, 20, 60, 40))
    tg = transit_graph(field, 1.5)
    on_pass = [Point(50, 1.5), Point(1.5, 30), Point(50, 18.5)]  # 1.5 m from an edge
    assert all(tg.clear.covers(p) and not tg.free.covers(p) for p in on_pass)
    assert not tg.clear.covers(Point(50, 1.45))  # nearer than the clearance less 1 cm
    assert tg.clear.covers(tg.free)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(regions(), st.data())
def test_many_to_many_lengths_match_dijkstra_on_the_whole_visibility_graph(region, data):
    # oracle: every query point joined to the corners and query points it sees, networkx Dijkstra
    import networkx as nx

    tg = transit_graph(region, 1.5)
    inner = tg.free.buffer(-0.5)
    minx, miny, maxx, maxy = inner.bounds
    pts = []
    for _ in range(6):
        p = Point(data.draw(st.floats(minx, maxx)), data.draw(st.floats(miny, maxy)))
        if inner.contains(p):
            pts.append((p.x, p.y))
    if len(pts) < 2:
        return
    sources, targets = pts[: len(pts) // 2], pts[len(pts) // 2 :]
    g = tg.graph.copy()
    every = [
        *(("s", k, xy) for k, xy in enumerate(sources)),
        *(("t", k, xy) for k, xy in enumerate(targets)),
    ]
    for kind, k, xy in every:
        for n, corner in enumerate(tg.nodes):
            if tg.free.covers(LineString([xy, corner])):
                g.add_edge((kind, k), n, weight=math.dist(xy, corner))
    for (ka, a, pa), (kb, b, pb) in itertools.combinations(every, 2):
        if tg.free.covers(LineString([pa, pb])):
            g.add_edge((ka, a), (kb, b), weight=math.dist(pa, pb))
    got = transit_lengths(tg, sources, targets)
    for a in range(len(sources)):
        dist = nx.single_source_dijkstra_path_length(g, ("s", a)) if ("s", a) in g else {}
        for b in range(len(targets)):
            want = dist.get(("t", b), math.inf)
            assert got[a, b] == pytest.approx(want, rel=1e-9, abs=1e-9)
