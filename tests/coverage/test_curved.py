"""Tests of agriplan.coverage.curved: tracks as offset curves of one smooth border (§3.4)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from shapely.geometry import Point, Polygon, box

from agriplan.coverage.curved import (
    curved_tracks,
    find_smooth_border,
    plan_cost,
    plan_curved_cell,
)
from agriplan.coverage.metrics import compute_metrics
from agriplan.coverage.multicell import plan_multicell
from agriplan.coverage.types import Objective
from agriplan.errors import InvalidInputError
from agriplan.geo.field import Field
from agriplan.machine import Machine

MACHINE = Machine(width_m=3.0, turn_radius_m=5.0)


def _arc_strip(r_out=200.0, r_in=160.0, a0=30.0, a1=150.0, n=60) -> Polygon:
    """A curved strip: an annulus sector, its outer arc smooth, its inner arc concave."""
    t = np.linspace(math.radians(a0), math.radians(a1), n)
    outer = np.column_stack([r_out * np.cos(t), r_out * np.sin(t)])
    inner = np.column_stack([r_in * np.cos(t[::-1]), r_in * np.sin(t[::-1])])
    return Polygon(np.vstack([outer, inner]))


def test_the_outer_arc_of_a_curved_strip_is_its_smooth_border():
    border = find_smooth_border(_arc_strip(), min_radius_m=5.0)
    assert border is not None
    # the longest smooth run is the outer arc: 120 degrees of a 200 m circle
    assert border.line.length == pytest.approx(200 * math.radians(120), rel=0.01)
    assert border.min_radius_m == pytest.approx(200.0, rel=0.01)
    assert math.degrees(border.total_turn_rad) == pytest.approx(120 * 58 / 59, rel=0.02)


def test_straight_or_round_fields_have_no_smooth_border():
    assert find_smooth_border(box(0, 0, 200, 100)) is None
    assert find_smooth_border(Point(0, 0).buffer(100, quad_segs=32)) is None
    # a border that turns faster than the machine can: refused for that radius
    assert find_smooth_border(_arc_strip(40, 25), min_radius_m=50.0) is None
    with pytest.raises(InvalidInputError, match="polygon"):
        find_smooth_border(None)


def test_curved_tracks_are_offsets_one_width_apart():
    strip = _arc_strip()
    border = find_smooth_border(strip)
    tracks = curved_tracks(strip, border.line, 3.0)
    assert len(tracks) == pytest.approx(40 / 3, abs=1)
    for k, track in enumerate(tracks):
        # every point of track k lies (k + 1/2) widths from the outer circle
        xy = np.asarray(track.coords)
        radius = np.hypot(xy[:, 0], xy[:, 1])
        assert np.allclose(radius, 200 - (k + 0.5) * 3.0, atol=0.05)
    with pytest.raises(InvalidInputError, match="width"):
        curved_tracks(strip, border.line, 0.0)


def test_a_curved_plan_is_drivable_and_stays_inside():
    strip = _arc_strip()
    border = find_smooth_border(strip, min_radius_m=5.0)
    plan = plan_curved_cell(strip, MACHINE, border)
    assert plan is not None
    for a, b in itertools.pairwise(plan.segments):
        assert math.dist(a.geometry.coords[-1], b.geometry.coords[0]) < 1e-6
    m = compute_metrics(Field(strip), MACHINE, plan.segments)
    assert m.outside_area_m2 < 0.5
    assert m.coverage_ratio > 0.95
    assert plan_cost(plan.segments, Objective.NONWORKING) == pytest.approx(m.nonworking_length_m)


def test_the_planner_keeps_curved_tracks_where_they_are_cheaper():
    # 30 m wide: the curved tracks cover about as much as any straight plan, for far less
    # driving (a wider strip is covered better by straight tracks inside headland passes)
    strip = Field(_arc_strip(r_in=170.0))
    plan = plan_multicell(strip, MACHINE)
    assert "curved" in plan.strategy
    assert plan.metrics.n_cells == 1


def test_the_planner_keeps_straight_tracks_where_they_are_cheaper():
    # a straight-sided field with a gently curved top: straight tracks need fewer turns
    t = np.linspace(math.radians(75), math.radians(105), 40)
    top = np.column_stack([300 * np.cos(t), 300 * np.sin(t) - 220])
    field = Field(Polygon([(top[-1][0], 0), (top[0][0], 0), *map(tuple, top)]))
    border = find_smooth_border(field.boundary, min_radius_m=5.0)
    assert border is not None  # a curved candidate exists ...
    plan = plan_multicell(field, MACHINE)
    assert "curved" not in plan.strategy  # ... but the objective prefers straight tracks
    curved = plan_curved_cell(field.boundary, MACHINE, border)
    assert plan_cost(plan.segments, Objective.NONWORKING) <= plan_cost(
        curved.segments, Objective.NONWORKING
    )
