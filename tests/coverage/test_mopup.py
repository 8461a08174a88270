"""Tests of agriplan.coverage.mopup: straight passes over the ground a route leaves unworked."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely import union_all
from shapely.affinity import rotate
from shapely.geometry import LineString, Polygon, box

from agriplan.coverage import CoverageOptions, plan_coverage
from agriplan.coverage.check import check_plan
from agriplan.coverage.drivable import sharp_corners
from agriplan.coverage.metrics import swept_area
from agriplan.coverage.mopup import _Driver, gap_passes, mop_up
from agriplan.coverage.transit import transit_graph
from agriplan.coverage.types import Pose, Segment, SegmentKind
from agriplan.errors import InvalidInputError
from agriplan.geo.field import Field
from agriplan.machine import Machine

from .checks import assert_path_continuous, covered_ratio

M = Machine(width_m=3.0, turn_radius_m=5.0)
# a field with a notch: its cells leave wedges by the notch a straight pass reaches
NOTCH = Field(Polygon([(0, 0), (140, 0), (140, 90), (80, 90), (70, 40), (60, 90), (0, 90)]))
PLAN = CoverageOptions(effort_s=None)


def test_a_strip_gets_one_pass_along_it() -> None:
    field = box(0, 0, 100, 60)
    free = transit_graph(field, 1.5).free
    gap = box(10, 20, 60, 22)
    (p,) = gap_passes(gap, free, 3.0, 4.5)
    assert abs(p.a[1] - 21.0) < 1e-6 and abs(p.b[1] - 21.0) < 1e-6
    assert abs(abs(p.b[0] - p.a[0]) - 50.0) < 0.5
    # sampled 15 times across the width: within a fifteenth of it (0.2 m) along the pass
    assert p.gain_m2 == pytest.approx(100.0, abs=0.2 * 50 + 0.5)


def test_a_small_gap_gets_no_pass() -> None:
    free = transit_graph(box(0, 0, 100, 60), 1.5).free
    assert gap_passes(box(30, 30, 32, 32), free, 3.0, 4.5) == []


def test_a_gap_beyond_the_implement_reach_gets_no_pass() -> None:
    # unworked ground 1 m from the border: no pass 3 m wide fits over it
    field = box(0, 0, 100, 60)
    free = transit_graph(field, 1.5).free
    assert gap_passes(box(10, 0, 60, 1), free, 3.0, 4.5) == []


@settings(max_examples=25, deadline=None)
@given(
    st.floats(40, 150),
    st.floats(30, 90),
    st.lists(
        st.tuples(st.floats(0, 1), st.floats(0, 1), st.floats(1, 30), st.floats(0.5, 8)),
        min_size=1,
        max_size=5,
    ),
    st.floats(0, math.pi),
)
def test_passes_stay_where_the_implement_fits(
    w: float, h: float, rects: list[tuple[float, float, float, float]], tilt: float
) -> None:
    field = rotate(box(0, 0, w, h), tilt, use_radians=True, origin=(0, 0))
    free = transit_graph(field, 1.5).free
    rects_union = union_all([box(fx * w, fy * h, fx * w + a, fy * h + b) for fx, fy, a, b in rects])
    gaps = field.intersection(rotate(rects_union, tilt, use_radians=True, origin=(0, 0)))
    for p in gap_passes(gaps, free, 3.0, 4.5):
        swept = p.driven(True).geometry.buffer(1.5, cap_style="flat")
        assert swept.difference(field).area < 1e-6
        length = float(math.dist(p.a, p.b))
        # sampled every 0.25 m along and 0.2 m across: within that of the exact area
        assert abs(p.gain_m2 - swept.intersection(gaps).area) <= 0.2 * length + 0.75 * 3.0


@pytest.fixture(scope="module")
def notch_plans():
    return (
        plan_coverage(NOTCH, M, CoverageOptions(effort_s=None, mop_up=False)),
        plan_coverage(NOTCH, M, PLAN),
    )


def test_mop_up_works_more_and_stays_safe(notch_plans) -> None:
    bare, mopped = notch_plans
    passes = [s for s in mopped.segments if s.label == "mop-up"]
    assert passes and all(s.tool_on for s in passes)
    assert mopped.metrics.mop_up_passes == len(passes)
    assert bare.metrics.mop_up_passes == 0
    # grid oracle, independent of the planner's metrics
    assert covered_ratio(mopped, step=0.5) > covered_ratio(bare, step=0.5) + 0.003
    assert mopped.metrics.coverage_ratio > bare.metrics.coverage_ratio + 0.003
    assert check_plan(NOTCH, M, mopped.segments).problems(NOTCH) == []
    assert mopped.metrics.outside_area_m2 < 1e-3
    assert len(sharp_corners(mopped.segments, M.turn_radius_m)) <= len(
        sharp_corners(bare.segments, M.turn_radius_m)
    )
    assert_path_continuous(mopped.segments, tol=1e-6)
    # the route before the passes is the plan without them
    head = mopped.segments[: len(bare.segments)]
    assert [s.geometry.coords[0] for s in head] == [s.geometry.coords[0] for s in bare.segments]


def test_mop_up_comes_back_to_the_exit() -> None:
    options = CoverageOptions(effort_s=None, exit=(135.0, 5.0))
    plan = plan_coverage(NOTCH, M, options)
    assert any(s.label == "mop-up" for s in plan.segments)
    x, y = plan.segments[-1].geometry.coords[-1]
    bare = plan_coverage(NOTCH, M, CoverageOptions(effort_s=None, exit=(135.0, 5.0), mop_up=False))
    assert (x, y) == pytest.approx(bare.segments[-1].geometry.coords[-1], abs=1e-6)
    assert_path_continuous(plan.segments, tol=1e-6)


def test_mop_up_must_be_a_boolean() -> None:
    with pytest.raises(InvalidInputError, match="mop_up"):
        CoverageOptions(mop_up="yes")  # type: ignore[arg-type]


def test_one_cell_plans_get_passes_only_when_asked() -> None:
    tri = Field(Polygon([(0, 0), (160, 0), (60, 90)]))
    default = plan_coverage(tri, M, PLAN)
    asked = plan_coverage(tri, M, CoverageOptions(effort_s=None, mop_up=True))
    assert len(default.cells) == 1
    assert not any(s.label == "mop-up" for s in default.segments)
    assert any(s.label == "mop-up" for s in asked.segments)
    assert covered_ratio(asked, step=0.5) > covered_ratio(default, step=0.5) + 0.002
    assert check_plan(tri, M, asked.segments).problems(tri) == []
    assert asked.metrics.sharp_corners == 0
    assert_path_continuous(asked.segments, tol=1e-6)


def _arm_field(arm_width_m: float) -> Polygon:
    """A 100 x 60 m field with an arm 60 m long off its east side."""
    half = 0.5 * arm_width_m
    return union_all([box(0, 0, 100, 60), box(99, 30 - half, 160, 30 + half)])


def _mopped_main_route(arm_width_m: float):
    """The plan of the field without its arm, mopped up over the field with it."""
    whole = _arm_field(arm_width_m)
    route = plan_coverage(Field(box(0, 0, 100, 60)), M, PLAN).segments
    tg = transit_graph(whole, 0.5 * M.width_m)
    return route, mop_up(route, whole, tg, M, back_to_end=False)


def _deepest_x(segments) -> float:
    return max(max(x for x, _ in s.geometry.coords) for s in segments)


def test_no_pass_leads_into_an_arm_too_narrow_to_turn_in() -> None:
    # 10 m wide: a forward machine with R 5 m and a 3 m implement needs 2R + w = 13 m to
    # turn round, so a pass deep into the arm would leave it facing the arm's end
    route, mopped = _mopped_main_route(10.0)
    added = mopped[len(route) :]
    assert added and all(s.kind.value != "work" or s.label == "mop-up" for s in added)
    assert _deepest_x(added) < 100 + 2 * M.turn_radius_m + M.width_m
    assert len(sharp_corners(mopped, M.turn_radius_m)) == len(sharp_corners(route, 5.0))


def test_an_arm_wide_enough_to_turn_in_is_mopped_up() -> None:
    # the control of the test above: 24 m leaves room to turn round at its end
    route, mopped = _mopped_main_route(24.0)
    added = mopped[len(route) :]
    assert any(s.label == "mop-up" and min(x for x, _ in s.geometry.coords) > 130 for s in added)
    assert sharp_corners(mopped, M.turn_radius_m) == sharp_corners(route, M.turn_radius_m)
    assert_path_continuous(mopped, tol=1e-6)


def test_a_sharp_corner_the_route_already_has_does_not_stop_mop_up() -> None:
    # the route's last segment turns sharply where it ends: the passes after it are new
    field = box(0, 0, 100, 60)
    tg = transit_graph(field, 1.5)
    kink = LineString([(10, 10), (50, 10), (50, 12)])
    route = [Segment(SegmentKind.WORK, kink, 0.0, math.pi / 2, True, False, None, "")]
    before = len(sharp_corners(route, M.turn_radius_m))
    mopped = mop_up(route, field, tg, M, back_to_end=False)
    assert before == 1
    assert sum(s.label == "mop-up" for s in mopped) >= 3
    # the corner is neither joined by another nor made sharper by what follows it
    (corner,) = sharp_corners(mopped, M.turn_radius_m)
    assert corner[2] < sharp_corners(route, M.turn_radius_m)[0][2] + 0.2


def test_a_pass_round_a_bend_is_reached_by_a_transit_without_deadlines() -> None:
    # from one arm of a U to the other: no single manoeuvre of the turning radius fits
    u = union_all([box(0, 0, 100, 24), box(0, 0, 24, 80), box(76, 0, 100, 80)])
    tg = transit_graph(u, 0.5 * M.width_m)
    here = Segment(
        SegmentKind.WORK,
        LineString([(12, 70), (12, 50)]),
        -math.pi / 2,
        -math.pi / 2,
        True,
        False,
        None,
        "",
    )
    goal = Pose(88.0, 50.0, math.pi / 2)
    assert _Driver(tg, M, 0.5, transits=False).drive(here, goal) is None
    segs = _Driver(tg, M, 0.5, transits=True).drive(here, goal)
    assert segs is not None
    assert sharp_corners([here, *segs], M.turn_radius_m) == []
    assert_path_continuous([here, *segs], tol=1e-6)
    assert segs[-1].geometry.coords[-1] == pytest.approx((88.0, 50.0))
    outside = sum(a.difference(u).area for a in swept_area(segs, M.width_m))
    assert outside < 1e-2
