"""Tests of agriplan.coverage.tracks: spacing, remainder, AB alignment, one-piece check."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import example, given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon, box

from agriplan.coverage.tracks import crosses_in_one_piece, layout_tracks, track_offsets
from agriplan.coverage.types import Remainder


@settings(max_examples=50, deadline=None)
@given(st.floats(3.0, 300.0), st.floats(0.5, 12.0), st.sampled_from(list(Remainder)))
def test_offsets_leave_no_strip_uncovered(height: float, width: float, rem: Remainder) -> None:
    ys = track_offsets(0.0, height, width, rem)
    assert len(ys) == max(1, int(np.ceil(height / width - 1e-9)))
    lo, hi = ys - width / 2, ys + width / 2
    if height >= width:
        assert lo[0] == pytest.approx(0.0) and hi[-1] == pytest.approx(height)
        assert (lo >= -1e-9).all() and (hi <= height + 1e-9).all()
    assert (lo[1:] <= hi[:-1] + 1e-9).all()  # consecutive strips touch or overlap
    if rem is Remainder.SPREAD and len(ys) > 2:
        assert np.ptp(np.diff(ys)) < 1e-9
    if rem is Remainder.SHIFT and len(ys) > 2:
        assert np.allclose(np.diff(ys)[:-1], width)


def test_ab_line_alignment() -> None:
    ys = track_offsets(0.0, 30.0, 3.0, Remainder.SHIFT, anchor=1.0)
    inner = ys[1:-1]
    assert np.allclose((inner - 1.0) / 3.0, np.round((inner - 1.0) / 3.0))
    assert ys[0] >= 1.5 - 1e-9 and ys[-1] <= 28.5 + 1e-9


def test_tracks_stay_inside_the_cell() -> None:
    cell = Polygon([(0, 0), (100, 0), (120, 50), (-20, 50)])
    lay = layout_tracks(cell, cell, 3.0, Remainder.SPREAD)
    assert lay.single_piece
    for line in lay.lines:
        assert line.buffer(1.5, cap_style="flat").difference(cell).area < 1e-6


@settings(max_examples=40, deadline=None)
@given(
    st.floats(40.0, 120.0),
    st.floats(8.0, 20.0),
    st.floats(0.3, 4.0),
    st.sampled_from(list(Remainder)),
)
def test_a_side_oblique_to_the_tracks_loses_only_its_wedge(
    length: float, height: float, tilt_deg: float, rem: Remainder
) -> None:
    # the lower side rises by dy along the tracks: what no strip inside the cell can cover is
    # the wedge under its high end (0.5 * length * dy), plus a quarter width of a moved track
    dy = length * math.tan(math.radians(tilt_deg))
    cell = Polygon([(0, 0), (length, dy), (length, height), (0, height)])
    lay = layout_tracks(cell, cell, 3.0, rem)
    strips = shapely.union_all([line.buffer(1.5, cap_style="flat") for line in lay.lines])
    assert strips.difference(cell).area < 1e-6
    wedge = 0.5 * length * dy
    assert cell.difference(strips).area <= wedge + 0.25 * 3.0 * length + 1e-6


@settings(max_examples=60, deadline=None)
@given(
    st.floats(2.0, 10.0),
    st.floats(1.0, 6.0),
    st.floats(-3.0, 3.0),
    st.floats(-3.0, 3.0),
    st.sampled_from(list(Remainder)),
)
@example(5.0, 1.0, 2.0, 2.0, Remainder.SPREAD)  # two tracks, both moved: onto each other
def test_moved_tracks_keep_their_order(
    width: float, rows: float, drop_low: float, drop_high: float, rem: Remainder
) -> None:
    # both long sides oblique, the cell a few widths high: a moved outermost track must stay
    # on its side of its neighbour (the orderings walk the tracks bottom to top)
    height = rows * width + 3.0
    cell = Polygon([(0, 0), (100, drop_low), (100, height + drop_high), (0, height)])
    lay = layout_tracks(cell, cell, width, rem)
    assert np.all(np.diff(lay.offsets) > 1e-9)
    for line in lay.lines:
        assert line.buffer(0.5 * width, cap_style="flat").difference(cell).area < 1e-6


def test_one_piece_check() -> None:
    assert crosses_in_one_piece(box(0, 0, 100, 50), 3.0)
    u_shape = Polygon(
        [(0, 0), (100, 0), (100, 50), (70, 50), (70, 20), (30, 20), (30, 50), (0, 50)]
    )
    assert not crosses_in_one_piece(u_shape, 3.0)
    # a slightly bent edge is not a split
    bent = Polygon([(0, 0), (50, 0.4), (100, 0), (100, 50), (0, 50)])
    assert crosses_in_one_piece(bent, 3.0)


def _trapezium(slope_deg: float) -> Polygon:
    """60 m high W-area whose right end leans by ``slope_deg`` from the vertical."""
    t = math.tan(math.radians(slope_deg))
    return Polygon([(0, 0), (200, 0), (200 + 60 * t, 60), (0, 60)])


@pytest.mark.parametrize("share", [1.0, 0.75, 0.5, 0.25, 0.0])
def test_end_overlap_sets_the_overlap_and_gap_at_an_oblique_end(share: float) -> None:
    width, slope = 3.0, 30.0
    w_area = _trapezium(slope)
    cell = w_area.buffer(20.0, join_style="mitre")
    tracks = layout_tracks(w_area, cell, width, Remainder.SHIFT, end_overlap=share)
    t = math.tan(math.radians(slope))
    # a straight end leaning by the slope: the overlap past it and the gap before it are the
    # triangles either side of where the track's end crosses it
    overlap_oracle = 0.5 * (share * width) ** 2 * t
    gap_oracle = 0.5 * ((1.0 - share) * width) ** 2 * t
    # the extents come from a strip a centimetre narrower each side (slivers along its edges)
    tol = width * 0.01 * t
    for line, y in zip(tracks.lines, tracks.offsets, strict=True):
        x0, x1 = line.coords[0][0], line.coords[-1][0]
        assert x0 == pytest.approx(0.0)
        strip = box(x0, y - width / 2, x1, y + width / 2)
        right = box(150, y - width / 2, 300, y + width / 2)  # the oblique end only
        band = w_area.intersection(right)
        assert strip.intersection(right).difference(w_area).area == pytest.approx(
            overlap_oracle, abs=tol
        )
        assert band.difference(strip).area == pytest.approx(gap_oracle, abs=tol)


def test_line_extents_match_shapely() -> None:
    from agriplan.coverage.tracks import _line_extents

    ring = Polygon(
        [(0, 0), (50, -5), (80, 20), (60, 25), (70, 45), (10, 40), (20, 20)],
        holes=[[(30, 10), (40, 10), (40, 15), (30, 15)]],
    )
    ys = np.linspace(-8.0, 48.0, 113)
    first, last = _line_extents(ys, ring)
    for y, a, b in zip(ys, first, last, strict=True):
        piece = ring.intersection(shapely.LineString([(-100, y), (200, y)]))
        if piece.is_empty:
            assert a == math.inf and b == -math.inf
        else:
            bx0, _, bx1, _ = piece.bounds
            assert (a, b) == pytest.approx((bx0, bx1), abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(-60, 60), st.floats(-60, 60)), min_size=5, max_size=12, unique=True
    ),
    st.floats(0.0, 1.0),
    st.floats(0.0, 1.0),
)
def test_less_end_overlap_only_shortens_tracks(points, s1: float, s2: float) -> None:
    w_area = shapely.MultiPoint(points).convex_hull
    if w_area.geom_type != "Polygon" or w_area.area < 200:
        return
    cell = w_area.buffer(10.0)
    low, high = sorted((s1, s2))
    short = layout_tracks(w_area, cell, 3.0, Remainder.SHIFT, end_overlap=low)
    long = layout_tracks(w_area, cell, 3.0, Remainder.SHIFT, end_overlap=high)
    # only an outermost track may move (or go, where a pointed tip leaves it no length)
    assert len(set(short.offsets) ^ set(long.offsets)) <= 4
    spans = {y: line.coords for y, line in zip(long.offsets, long.lines, strict=True)}
    common = [(y, line) for y, line in zip(short.offsets, short.lines, strict=True) if y in spans]
    assert len(common) >= len(long.offsets) - 2
    for y, line in common:
        (a0, _), (a1, _) = line.coords
        (b0, _), (b1, _) = spans[y]
        assert b0 - 1e-9 <= a0 < a1 <= b1 + 1e-9


def test_a_sliver_along_a_strip_edge_does_not_stretch_its_track() -> None:
    # a pass a few millimetres off its offset leaves a sliver of W-area along the edge of the
    # next strip; joined to a bump the strip does cover, it must not carry the track along
    w_area = shapely.union_all([box(0, 0, 100, 30), box(0, 30, 80, 30.004), box(80, 30, 100, 36)])
    cell = w_area.buffer(10.0, join_style="mitre")
    tracks = layout_tracks(w_area, cell, 3.0, Remainder.SHIFT)
    spans = {round(y, 6): line.coords for y, line in zip(tracks.offsets, tracks.lines, strict=True)}
    (x0, _), (x1, _) = spans[31.5]
    assert x0 == pytest.approx(80.0) and x1 == pytest.approx(100.0)
    (x0, _), (x1, _) = spans[1.5]
    assert x0 == pytest.approx(0.0) and x1 == pytest.approx(100.0)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 100_000))
def test_line_extents_match_shapely_on_random_polygons(seed: int) -> None:
    from agriplan.coverage.tracks import _line_extents

    rng = np.random.default_rng(seed)
    angles = np.sort(rng.uniform(0, 2 * np.pi, 12))
    radii = rng.uniform(20, 60, 12)
    poly = Polygon(np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]))
    hole = shapely.Point(rng.uniform(-5, 5, 2)).buffer(rng.uniform(1, 8))
    if not poly.is_valid or not poly.buffer(-1).contains(hole):
        return
    poly = poly.difference(hole)
    ys = rng.uniform(-65, 65, 50)
    first, last = _line_extents(ys, poly)
    for y, a, b in zip(ys, first, last, strict=True):
        piece = poly.intersection(shapely.LineString([(-100, y), (100, y)]))
        if piece.is_empty or piece.length == 0:
            continue
        bx0, _, bx1, _ = piece.bounds
        assert (a, b) == pytest.approx((bx0, bx1), abs=1e-7)
