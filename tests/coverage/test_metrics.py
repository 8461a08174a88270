"""Tests of agriplan.coverage.metrics against hand-computed areas and lengths."""

from __future__ import annotations

import math

import pytest
from shapely.geometry import LineString, Point, box

from agriplan.coverage.metrics import MIN_UNWORKED_M2, compute_metrics, count_turns, unworked_area
from agriplan.coverage.types import Segment, SegmentKind
from agriplan.geo.field import Field
from agriplan.machine import Machine

M = Machine(
    width_m=2.0, turn_radius_m=1.0, work_speed_mps=2.0, turn_speed_mps=1.0, transit_speed_mps=4.0
)


def _work(a: tuple[float, float], b: tuple[float, float]) -> Segment:
    h = math.atan2(b[1] - a[1], b[0] - a[0])
    return Segment(SegmentKind.WORK, LineString([a, b]), h, h, True)


def test_two_passes_cover_exactly_and_overlap_is_measured() -> None:
    field = Field(box(0, 0, 10, 4))
    # passes at y = 1 and y = 2.5: strips [0, 2] and [1.5, 3.5] overlap by 0.5 x 10
    segs = [
        _work((0, 1), (10, 1)),
        Segment(
            SegmentKind.TURN, LineString([(10, 1), (11, 1.75), (10, 2.5)]), 0.0, math.pi, False
        ),
        _work((10, 2.5), (0, 2.5)),
    ]
    m = compute_metrics(field, M, segs)
    assert m.field_area_m2 == pytest.approx(40.0)
    assert m.covered_area_m2 == pytest.approx(35.0)
    assert m.coverage_ratio == pytest.approx(35.0 / 40.0)
    assert m.overlap_area_m2 == pytest.approx(5.0)
    assert m.working_length_m == pytest.approx(20.0)
    turn_len = 2 * math.hypot(1, 0.75)
    assert m.nonworking_length_m == pytest.approx(turn_len)
    assert m.turns == 1
    assert m.estimated_time_s == pytest.approx(20.0 / 2.0 + turn_len / 1.0)
    # the turn leaves the field: its strip beyond x = 10
    assert m.outside_area_m2 > 0.5


def test_nothing_outside_for_inner_passes_and_obstacles_excluded() -> None:
    field = Field(box(0, 0, 10, 10), obstacles=(box(4, 4, 6, 6),))
    m = compute_metrics(field, M, [_work((0, 1), (10, 1))])
    assert m.outside_area_m2 == pytest.approx(0.0, abs=1e-9)
    assert m.field_area_m2 == pytest.approx(96.0)
    m = compute_metrics(field, M, [_work((0, 5), (10, 5))])
    assert m.outside_area_m2 == pytest.approx(4.0)  # the strip over the obstacle


def test_count_turns_counts_runs() -> None:
    t = Segment(SegmentKind.TURN, LineString([(0, 0), (1, 0)]), 0, 0, False)
    w = _work((1, 0), (2, 0))
    assert count_turns([w, t, t, w, t, w]) == 2


def test_the_unworked_parts_of_a_rectangle_are_its_corner_tips_and_crescents() -> None:
    from agriplan.coverage import plan_coverage

    # a forward-only machine rounds each right-angled corner of its three headland passes:
    # the outer pass leaves a tip (1 - pi/4)(R + w/2)^2, each inner one a crescent
    # 2 R w (1 - pi/4) (the arcs are sampled, so a little more)
    machine = Machine(3.0, 5.0)
    field = Field(box(0, 0, 100, 60))
    plan = plan_coverage(field, machine)
    parts = unworked_area(field, machine, plan.segments)
    m = plan.metrics
    assert sum(p.area for p in parts) == pytest.approx(m.field_area_m2 - m.covered_area_m2, abs=1.0)
    assert all(p.area >= MIN_UNWORKED_M2 for p in parts)
    assert [p.area for p in parts] == sorted((p.area for p in parts), reverse=True)
    tip = (1 - math.pi / 4) * (5.0 + 1.5) ** 2
    corners = [(0, 0), (100, 0), (0, 60), (100, 60)]
    tips = parts[:4]
    assert all(tip <= p.area <= 1.05 * tip for p in tips)
    assert sorted(min(corners, key=lambda c: p.distance(Point(c))) for p in tips) == sorted(corners)
    crescent = 2 * 5.0 * 3.0 * (1 - math.pi / 4)
    assert all(crescent <= p.area <= 1.05 * crescent for p in parts[4:12])
