"""Tests of agriplan.coverage.tracks: spacing, remainder, AB alignment, one-piece check."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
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
