"""Headland corners worked square by a machine that may reverse."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Polygon, box

from agriplan.coverage import CoverageOptions, plan_coverage
from agriplan.coverage.corners import square_corners
from agriplan.coverage.turns.curve import sample_primitives
from agriplan.coverage.types import Pose, SegmentKind
from agriplan.geo import Field
from agriplan.machine import Machine

from .checks import (
    assert_covers,
    assert_curvature,
    assert_path_continuous,
    assert_tracks_once,
)

W, R = 3.0, 5.0


def _ring(cell: Polygon, k: int, r: float = R) -> LineString:
    """Pass k of ``cell`` as the headland builder makes it: offset, corners rounded to r."""
    offset = (k + 0.5) * W
    core = cell.buffer(-(offset + r), join_style="mitre", mitre_limit=10.0)
    return LineString(core.buffer(r, quad_segs=8).exterior.coords)


def _convex(seed: int) -> Polygon:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-1, 1, (9, 2)) * rng.uniform(40, 90, 2)
    return shapely.convex_hull(shapely.MultiPoint(pts))


def _sweep(piece: LineString) -> Polygon:
    return piece.buffer(0.5 * W, cap_style="flat")


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(0, 2), st.sampled_from([R, 1.0]))
def test_squared_pass_stays_inside_joins_and_covers_more(seed: int, k: int, r: float) -> None:
    # r = 1 m < w/2: the rounded corner ends before the next strip could start
    cell = _convex(seed)
    line = _ring(cell, k, r)
    fill = square_corners(line, W, r, cell)
    if fill is None:  # no corner sharp enough to square
        return
    assert len(fill.works) == len(fill.turns) + 1
    for before, turn, after in zip(fill.works, fill.turns, fill.works[1:], strict=False):
        # the manoeuvre starts where a piece ends and ends where the next begins, headings too
        end = turn.end
        assert np.allclose(turn.start.xy, before.coords[-1], atol=1e-6)
        assert np.allclose(end.xy, after.coords[0], atol=1e-6)
        d0 = np.diff(np.asarray(after.coords)[:2], axis=0)[0]
        assert abs(math.remainder(end.heading - math.atan2(d0[1], d0[0]), math.tau)) < 1e-6
        assert turn.reverse_length_m > 0
        # every piece of the manoeuvre sweeps inside the field
        pose = turn.start
        for _, prims in turn.pieces():
            pts = sample_primitives(pose, prims, r, 0.05)
            pose = Pose(*map(float, pts[-1]))
            assert cell.buffer(1e-3).covers(_sweep(LineString(pts[:, :2])))
    worked = shapely.union_all([_sweep(p) for p in fill.works])
    assert cell.buffer(1e-3).covers(worked)
    assert worked.area >= _sweep(line).area - 1e-6


def test_rectangle_corners_are_worked_by_a_reversing_machine() -> None:
    field = Field(box(0, 0, 120, 80))
    rounded = plan_coverage(field, Machine(W, R))
    square = plan_coverage(field, Machine(W, R, can_reverse=True))
    off = plan_coverage(
        field, Machine(W, R, can_reverse=True), CoverageOptions(square_corners=False)
    )
    # a right-angled corner leaves (1 - pi/4)(R + w/2)^2 = 9.1 m2 unworked when rounded
    assert rounded.metrics.coverage_ratio < 0.997
    assert off.metrics.coverage_ratio < 0.997
    assert square.metrics.coverage_ratio > 0.9995
    assert square.metrics.outside_area_m2 < 0.05
    assert any(s.label == "square-corner" for s in square.segments)
    assert not any(s.label == "square-corner" for s in off.segments)
    assert_covers(square, ratio=0.999)
    assert_tracks_once(square)
    assert_path_continuous(square.segments)
    assert_curvature(square)
    turns = [s for s in square.segments if s.label == "square-corner"]
    assert all(s.kind is SegmentKind.TURN for s in turns)
    assert any(s.reverse for s in turns)


@pytest.mark.parametrize("turn_deg", [60, 75, 90, 120, 150])
@pytest.mark.parametrize("left", [True, False])
def test_a_squared_corner_leaves_less_unworked_beside_its_sides(turn_deg: int, left: bool) -> None:
    d = math.radians(turn_deg) * (1 if left else -1)
    u, v = np.array([1.0, 0.0]), np.array([math.cos(d), math.sin(d)])
    q = R * math.tan(abs(d) / 2)
    corner = np.array([50.0, 0.0])
    t1 = corner - q * u
    centre = t1 + R * np.array([-u[1], u[0]]) * (1 if left else -1)
    a0 = math.atan2(*(t1 - centre)[::-1])
    angles = a0 + np.linspace(0, d, 9)
    arc = list(centre + R * np.column_stack([np.cos(angles), np.sin(angles)]))
    line = LineString([corner - 50 * u, *arc, corner + 50 * v])
    sharp = LineString([corner - 50 * u, corner, corner + 50 * v])
    region = sharp.buffer(W / 2 + 0.5, cap_style="flat", join_style="mitre", mitre_limit=50)
    fill = square_corners(line, W, R, region)
    assert fill is not None and len(fill.turns) == 1
    worked = shapely.union_all([_sweep(p) for p in fill.works])
    # each side's own strip up to the corner point (the ground a sharp corner would work)
    sides = _sweep(LineString([corner - 50 * u, corner])).union(
        _sweep(LineString([corner, corner + 50 * v]))
    )
    # it leaves less of them unworked than rounding does, and nothing at a right angle (where
    # closing a gap would work more ground twice than it adds, the gap is left)
    missed = sides.difference(worked).area
    assert missed < sides.difference(_sweep(line)).area
    if turn_deg == 90:
        assert missed < 0.01
    assert worked.area > _sweep(line).area
