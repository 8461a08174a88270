"""Tests of agriplan.coverage.cells: plane sweep, concave splits, merging, decomposition."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, note, settings
from hypothesis import strategies as st
from shapely import affinity
from shapely.geometry import LineString, MultiPolygon, Polygon, box
from shapely.geometry.polygon import orient

from agriplan.coverage.cells import (
    DEFAULT_MIN_REFLEX_RAD,
    boustrophedon_cells,
    candidate_angles,
    crosses_in_one_piece,
    decompose,
    merge_cells,
    split_concave,
)
from agriplan.errors import InvalidFieldError


def _pieces_along(polygon: Polygon, angle: float, n: int = 200, min_len: float = 1e-6) -> list[int]:
    """Oracle: number of pieces each of ``n`` lines along ``angle`` cuts from ``polygon``."""
    rot = affinity.rotate(polygon, -angle, origin=(0, 0), use_radians=True)
    minx, miny, maxx, maxy = rot.bounds
    counts = []
    for y in np.linspace(miny, maxy, n + 2)[1:-1]:
        line = LineString([(minx - 1, y), (maxx + 1, y)])
        inter = rot.intersection(line)
        parts = [g for g in getattr(inter, "geoms", [inter]) if g.length > min_len]
        counts.append(len(parts))
    return counts


@st.composite
def fields_with_holes(draw, max_holes: int = 3):
    """A star-shaped (often non-convex) polygon with up to ``max_holes`` square holes."""
    n = draw(st.integers(5, 12))
    radii = draw(st.lists(st.floats(40.0, 100.0), min_size=n, max_size=n))
    jitter = draw(st.lists(st.floats(-0.25, 0.25), min_size=n, max_size=n))
    pts = []
    for k in range(n):
        t = 2 * math.pi * (k + 0.5 + jitter[k]) / n
        pts.append((radii[k] * math.cos(t), radii[k] * math.sin(t)))
    outer = Polygon(pts)
    if not outer.is_valid:
        outer = outer.convex_hull
    holes = []
    for _ in range(draw(st.integers(0, max_holes))):
        cx, cy = draw(st.floats(-40, 40)), draw(st.floats(-40, 40))
        size = draw(st.floats(6.0, 15.0))
        rot = draw(st.floats(0, math.pi))
        hole = affinity.rotate(
            box(cx - size, cy - size / 2, cx + size, cy + size / 2), rot, use_radians=True
        )
        if outer.buffer(-5).contains(hole) and all(hole.distance(h) > 5 for h in holes):
            holes.append(hole)
    region = outer
    for h in holes:
        region = region.difference(h)
    return region


def test_square_with_hole_sweeps_into_four_cells():
    ring = Polygon([(0, 0), (10, 0), (10, 10), (0, 10)], [[(4, 4), (6, 4), (6, 6), (4, 6)]])
    cells = boustrophedon_cells(ring, 0.0)
    assert len(cells) == 4
    assert sorted(round(c.area, 9) for c in cells) == [8.0, 8.0, 40.0, 40.0]
    for c in cells:
        assert max(_pieces_along(c, 0.0)) == 1


def test_sweep_of_a_convex_polygon_is_one_cell_in_any_direction():
    hexagon = Polygon([(math.cos(t) * 50, math.sin(t) * 30) for t in np.linspace(0, 6, 6)])
    for angle in (0.0, 0.3, 1.2, 2.5):
        assert len(boustrophedon_cells(hexagon, angle)) == 1


def test_u_shape_needs_three_cells_across_its_arms_and_one_along():
    u = Polygon([(0, 0), (30, 0), (30, 20), (20, 20), (20, 5), (10, 5), (10, 20), (0, 20)])
    # tracks horizontal: the two arms are cut apart above y = 5
    assert len(boustrophedon_cells(u, 0.0)) == 3
    # tracks vertical: every vertical line crosses the U in one piece
    assert len(boustrophedon_cells(u, math.pi / 2)) == 1
    assert crosses_in_one_piece(u, math.pi / 2)
    assert not crosses_in_one_piece(u, 0.0)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(fields_with_holes(), st.floats(0.0, math.pi))
def test_sweep_cells_partition_the_area_and_each_is_one_piece(region, angle):
    cells = boustrophedon_cells(region, angle)
    assert math.isclose(sum(c.area for c in cells), region.area, rel_tol=1e-7)
    assert shapely.union_all(cells).symmetric_difference(region).area < 1e-6 * region.area
    for i, a in enumerate(cells):
        assert not a.interiors
        for b in cells[i + 1 :]:
            assert a.intersection(b).area < 1e-6
        assert max(_pieces_along(a, angle, n=60)) == 1
        assert crosses_in_one_piece(a, angle)


@settings(max_examples=25, deadline=None)
@given(fields_with_holes(max_holes=0), st.floats(0.0, math.pi))
def test_crosses_in_one_piece_agrees_with_line_sampling(polygon, angle):
    if crosses_in_one_piece(polygon, angle):
        assert max(_pieces_along(polygon, angle)) == 1
    else:
        # the ring turns back across the tracks somewhere, so some line meets it twice
        assert max(_pieces_along(polygon, angle, n=4000, min_len=0.0)) >= 2


def test_split_concave_uses_the_shortest_cut_of_an_l_shape():
    ell = Polygon([(0, 0), (10, 0), (10, 3), (4, 3), (4, 10), (0, 10)])
    cells, cuts = split_concave(ell)
    assert len(cells) == 2 and len(cuts) == 1
    assert cuts[0].length == pytest.approx(3.0)  # down to (4, 0); across to (0, 3) is 4
    assert sum(c.area for c in cells) == pytest.approx(ell.area)
    for c in cells:
        assert c.area == pytest.approx(c.convex_hull.area)


@settings(max_examples=20, deadline=None)
@given(fields_with_holes(max_holes=0))
def test_split_concave_leaves_no_sharp_concave_vertex(polygon):
    """The documented property: no piece keeps a vertex turning inwards by more than
    DEFAULT_MIN_REFLEX_RAD (a piece may stay below convex through many shallow ones)."""
    note(polygon.wkt)
    cells, cuts = split_concave(polygon)
    assert math.isclose(sum(c.area for c in cells), polygon.area, rel_tol=1e-7)
    assert len(cuts) == len(cells) - 1
    for c in cells:
        assert _sharpest_inward_turn(c) <= DEFAULT_MIN_REFLEX_RAD + 1e-6


def _sharpest_inward_turn(poly: Polygon) -> float:
    """Oracle: the largest inward turn (radians) at a vertex of the exterior, walked CCW."""
    xy = np.asarray(orient(poly, 1.0).exterior.coords)[:-1]
    d = np.roll(xy, -1, axis=0) - xy
    d = d[np.hypot(d[:, 0], d[:, 1]) > 1e-9]
    h = np.arctan2(d[:, 1], d[:, 0])
    turn = np.remainder(np.roll(h, -1) - h + np.pi, 2 * np.pi) - np.pi
    return float(max(0.0, -turn.min()))


def test_split_concave_refuses_holes():
    ring = box(0, 0, 10, 10).difference(box(4, 4, 6, 6))
    with pytest.raises(InvalidFieldError, match="without holes"):
        split_concave(ring)


def test_merge_joins_a_t_shape_that_vertical_tracks_cross_in_one_piece():
    bar, stem = box(0, 6, 9, 8), box(4, 0, 5, 6)
    cells, angles = merge_cells((bar, stem), (0.0, 0.0))
    assert len(cells) == 1
    assert cells[0].area == pytest.approx(bar.area + stem.area)
    assert angles[0] is not None and max(_pieces_along(cells[0], angles[0])) == 1


def test_merge_keeps_cells_around_a_hole_apart_from_closing_it():
    ring = box(0, 0, 10, 10).difference(box(4, 4, 6, 6))
    cells, _ = merge_cells(boustrophedon_cells(ring, 0.0), (0.0,) * 4)
    assert len(cells) >= 2
    assert all(not c.interiors for c in cells)
    assert sum(c.area for c in cells) == pytest.approx(ring.area)


def test_candidate_angles_start_with_the_longest_edge():
    rect = affinity.rotate(box(0, 0, 100, 10), 30, origin=(0, 0))
    angles = candidate_angles(rect)
    assert angles[0] == pytest.approx(math.radians(30), abs=1e-6)
    assert any(abs(a - math.radians(120)) < 1e-6 for a in angles)


@settings(max_examples=15, deadline=None)
@given(fields_with_holes())
def test_decompose_partitions_the_area_into_hole_free_cells(region):
    note(region.wkt)
    d = decompose(region, width_m=3.0, turn_radius_m=5.0)
    assert d.n_cells == len(d.angles) >= 1
    assert math.isclose(sum(c.area for c in d.cells), region.area, rel_tol=1e-3)
    for i, a in enumerate(d.cells):
        assert not a.interiors
        for b in d.cells[i + 1 :]:
            assert a.intersection(b).area < 1e-4
    for cell, angle in zip(d.cells, d.angles, strict=True):
        if angle is not None:
            # the angle is a hint for the cell planner: slivers left by the simplification and
            # tiny cells absorbed into a neighbour may add notches, but nearly every line along
            # it crosses the cell in one piece
            counts = _pieces_along(cell, angle, n=100, min_len=0.5)
            assert sum(c <= 1 for c in counts) >= 0.85 * len(counts)


def test_decompose_keeps_a_rectangle_whole_and_cuts_around_a_hole():
    rect = box(0, 0, 200, 100)
    d = decompose(rect, width_m=3.0, turn_radius_m=5.0)
    assert d.n_cells == 1 and d.method == "single"
    holed = rect.difference(box(90, 40, 110, 60))
    d = decompose(holed, width_m=3.0, turn_radius_m=5.0)
    assert d.n_cells >= 2 and all(not c.interiors for c in d.cells)


def test_decompose_rejects_multi_part_areas():
    two = MultiPolygon([box(0, 0, 10, 10), box(20, 0, 30, 10)])
    with pytest.raises(InvalidFieldError, match="one polygon"):
        decompose(two, width_m=3.0)


def test_a_long_thin_tail_of_a_cell_goes_to_the_neighbour_whose_tracks_run_along_it() -> None:
    # the left cell's 4 m wide tail runs 40 m up beside the right cell, whose tracks run north:
    # the left cell's headland passes could not enter it, the right cell's first track can
    from agriplan.coverage.cells import _hand_over_thin

    left = shapely.union_all([box(0, 0, 50, 60), box(50, 0, 54, 100)])
    right = box(54, 0, 100, 100)
    cells = _hand_over_thin([left, right], [math.pi / 2, math.pi / 2], 3.0, 12.0)
    fillet = (1.0 - math.pi / 4.0) * 3.0**2  # the opening rounds the tail's foot by a width
    assert cells[0].symmetric_difference(box(0, 0, 54, 60)).area < fillet
    assert (
        cells[1].symmetric_difference(shapely.union_all([right, box(50, 60, 54, 100)])).area
        < fillet
    )
    assert cells[0].area + cells[1].area == pytest.approx(left.area + right.area)
    # a short tail (20 m, five times its width) stays: the cell's own passes work most of it
    left = shapely.union_all([box(0, 0, 50, 60), box(50, 0, 54, 80)])
    cells = _hand_over_thin([left, right], [math.pi / 2, math.pi / 2], 3.0, 12.0)
    assert cells[0].equals(left) and cells[1].equals(right)
    # nor does a tail go to a neighbour whose tracks would cross it in two pieces
    across = box(54, 0, 100, 100).difference(box(54, 30, 80, 70))
    left = shapely.union_all([box(0, 0, 50, 60), box(50, 0, 54, 100)])
    cells = _hand_over_thin([left, across], [0.0, 0.0], 3.0, 12.0)
    assert cells[0].equals(left)
