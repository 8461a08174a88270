"""Tests of agriplan.coverage.obstacles: small obstacles bypassed by drivable side-steps."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, box

from agriplan.coverage.obstacles import (
    DETOUR_MARGIN_M,
    bypass_small_obstacles,
    detour_around,
    obstacle_size,
    split_by_size,
)
from agriplan.coverage.types import CellPlan, Pose, Segment, SegmentKind, Strategy
from agriplan.errors import InvalidInputError
from agriplan.machine import Machine


def _radii(line: LineString) -> np.ndarray:
    """Oracle: radius of the circle through each three consecutive points of the path."""
    xy = np.asarray(line.coords)
    a, b, c = xy[:-2], xy[1:-1], xy[2:]
    ab, bc, ca = (np.hypot(*(b - a).T), np.hypot(*(c - b).T), np.hypot(*(a - c).T))
    cross = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    with np.errstate(divide="ignore"):
        return np.where(cross > 1e-12, ab * bc * ca / (2 * cross), np.inf)


_PASS_PAST_OBSTACLE = (
    st.floats(0.2, 3.0),  # obstacle radius
    st.floats(-2.5, 2.5),  # obstacle offset from the pass, across
    st.floats(1.0, 12.0),  # width
    st.floats(1.0, 10.0),  # turning radius
)


@settings(max_examples=20, deadline=None)
@given(*_PASS_PAST_OBSTACLE)
def test_detour_clears_the_obstacle_and_respects_the_turning_radius(rho, offset, width, radius):
    machine = Machine(width_m=width, turn_radius_m=radius)
    obstacle = Point(200.0, offset).buffer(rho, quad_segs=16)
    line = LineString([(0, 0), (400, 0)])
    d = detour_around(line, obstacle, machine)
    if abs(offset) >= rho + width / 2 + DETOUR_MARGIN_M:
        assert d is None  # the implement does not touch it: nothing to bypass
        return
    assert d is not None
    assert d.line.coords[0] == pytest.approx((0, 0))
    assert d.line.coords[-1] == pytest.approx((400, 0))
    # the implement's whole strip stays clear of the obstacle
    assert d.line.distance(obstacle) >= width / 2 + DETOUR_MARGIN_M - 0.02 * rho - 1e-6
    # curvature at most 1/R (sampled arcs: three-point circles)
    assert _radii(d.line).min() >= radius * (1 - 1e-6)
    # it leaves and rejoins its line tangentially
    xy = np.asarray(d.line.coords)
    assert abs(xy[1, 1] - xy[0, 1]) < 1e-9 * max(1.0, abs(xy[1, 0]))
    assert abs(xy[-1, 1] - xy[-2, 1]) < 1e-9 * max(1.0, abs(xy[-1, 0]))
    # the side-step goes to the side away from the obstacle's centre
    if abs(offset) > 1e-6:
        assert np.sign(d.shift_m) == (-1.0 if offset > 0 else 1.0)


@settings(max_examples=30, deadline=None)
@given(*_PASS_PAST_OBSTACLE)
def test_detour_hugs_the_obstacle(rho, offset, width, radius):
    machine = Machine(width_m=width, turn_radius_m=radius)
    obstacle = Point(200.0, offset).buffer(rho, quad_segs=64)
    d = detour_around(LineString([(0, 0), (400, 0)]), obstacle, machine)
    clear = rho + width / 2 + DETOUR_MARGIN_M
    if d is None:
        return
    # oracle 1: the path comes back to the clearance circle (no wider than it must)
    centre = Point(200.0, offset)
    assert d.line.distance(centre) == pytest.approx(clear, abs=0.03 * clear)
    # oracle 2: it bends off its line later (and rejoins it sooner), by at least half the
    # clearance radius, than the plainest detour: a side-step of two arcs of radius R
    # reaching the full shift where the clearance circle begins
    shift = abs(d.shift_m)
    theta = math.acos(1 - shift / (2 * radius)) if shift <= 2 * radius else math.pi / 2
    run = 2 * radius * math.sin(theta) + max(shift - 2 * radius, 0.0)
    xy = np.asarray(d.line.coords)
    off = xy[np.abs(xy[:, 1]) > 1e-9]
    assert off[:, 0].min() >= 200.0 - 0.49 * clear - run
    assert off[:, 0].max() <= 200.0 + 0.49 * clear + run
    # and never further aside than the shift
    assert np.abs(xy[:, 1]).max() <= shift + 1e-9
    # round the far side: the other way, further aside, just as clear
    far = detour_around(LineString([(0, 0), (400, 0)]), obstacle, machine, far_side=True)
    if far is not None:
        assert np.sign(far.shift_m) == -np.sign(d.shift_m)
        assert abs(far.shift_m) >= shift - 1e-9
        assert far.line.distance(centre) == pytest.approx(clear, abs=0.03 * clear)


def test_a_pylon_costs_less_unworked_ground_than_its_footprint():
    from agriplan.coverage.metrics import unworked_area
    from agriplan.coverage.planner import plan_coverage
    from agriplan.coverage.types import CoverageOptions
    from agriplan.geo.field import Field

    machine = Machine(width_m=3.0, turn_radius_m=5.0)
    pylon = Point(80, 50.5).buffer(2.5)  # 5 m across: between two passes, small (<= 2 widths)
    field = Field(box(0, 0, 160, 100), obstacles=(pylon,))
    plan = plan_coverage(field, machine, CoverageOptions(effort_s=None))
    assert any(s.label == "detour" for s in plan.segments)
    near = sum(
        g.area for g in unworked_area(field, machine, plan.segments) if g.distance(pylon) < 20
    )
    assert near < pylon.area  # 19.6 m2; side-steps with a straight run past it left 58 m2


def test_a_bent_pass_is_bent_round_a_pylon_on_its_straight_run():
    # an L-shaped pass (a headland pass round a corner): the bend goes into its straight run
    machine = Machine(width_m=3.0, turn_radius_m=5.0)
    line = LineString([(0, 1.5), (100, 1.5), (110, 11.5), (110, 60)])
    seg = Segment(SegmentKind.WORK, line, 0.0, math.pi / 2, True, track=0)
    pylon = Point(50, 2.0).buffer(0.8)
    out = bypass_small_obstacles(
        _plan_of(box(0, 0, 120, 70), (seg,)), [pylon], machine, box(-5, -10, 125, 75)
    )
    (bent,) = out.segments
    assert bent.label == "detour"
    assert bent.geometry.distance(pylon) >= 1.5 + DETOUR_MARGIN_M - 0.05
    xy = np.asarray(bent.geometry.coords)
    assert tuple(xy[0]) == (0, 1.5) and tuple(xy[-1]) == (110, 60)
    for corner in ((100, 1.5), (110, 11.5)):  # the rest of the pass is kept as it was
        assert np.hypot(*(xy - corner).T).min() < 1e-9
    corner = int(np.argmin(np.hypot(*(xy - (100, 1.5)).T)))
    assert _radii(LineString(xy[: corner + 1])).min() >= 5.0 * (1 - 1e-6)  # the bend: R


def test_a_pass_bends_round_two_pylons_in_turn():
    machine, seg, _ = _one_pass(200.0)
    pylons = [Point(140, 2.5).buffer(0.6), Point(60, 0.8).buffer(0.9)]  # either side of it
    region = box(-5, -10, 205, 15)
    out = bypass_small_obstacles(_plan_of(region, (seg,)), pylons, machine, region)
    (bent,) = out.segments
    assert bent.label == "detour"
    xy = np.asarray(bent.geometry.coords)
    assert tuple(xy[0]) == (0, 1.5) and tuple(xy[-1]) == (200, 1.5)
    for pylon in pylons:
        assert bent.geometry.distance(pylon) >= 1.5 + DETOUR_MARGIN_M - 0.02
    assert _radii(bent.geometry).min() >= 5.0 * (1 - 1e-6)
    # back on its line between them, and each bend away from its pylon's centre
    mid = bent.geometry.intersection(LineString([(100, -10), (100, 15)]))
    assert mid.y == pytest.approx(1.5, abs=1e-9)
    assert xy[np.abs(xy[:, 0] - 140).argmin(), 1] < 1.5 < xy[np.abs(xy[:, 0] - 60).argmin(), 1]


def test_a_headland_pass_bends_round_a_pylon_instead_of_being_cut():
    from agriplan.coverage.metrics import unworked_area
    from agriplan.coverage.planner import plan_coverage
    from agriplan.coverage.types import CoverageOptions
    from agriplan.geo.field import Field

    machine = Machine(width_m=3.0, turn_radius_m=5.0)
    pylon = Point(80, 4.5).buffer(1.0)  # on the second headland pass along the bottom edge
    field = Field(box(0, 0, 160, 100), obstacles=(pylon,))
    plan = plan_coverage(field, machine, CoverageOptions(effort_s=None))
    assert any(s.label == "detour" for s in plan.segments)
    assert not any(
        s.kind is SegmentKind.TRANSIT and s.geometry.distance(pylon) < 5 for s in plan.segments
    )
    near = sum(
        g.area for g in unworked_area(field, machine, plan.segments) if g.distance(pylon) < 20
    )
    # cutting the pass where its flat-ended implement touches the pylon loses at least its
    # diameter and half a width times sqrt 2 each side, one width wide
    assert near < (2.0 + 2 * 1.5 * math.sqrt(2)) * 3.0


def test_detour_needs_room_on_the_pass():
    machine = Machine(width_m=3.0, turn_radius_m=5.0)
    assert detour_around(LineString([(0, 0), (8, 0)]), Point(4, 0).buffer(1), machine) is None


def test_split_by_size_uses_the_larger_side():
    pylon, pond = box(0, 0, 2, 1), box(10, 10, 40, 12)
    assert obstacle_size(pond) == pytest.approx(30.0)
    small, large = split_by_size([pylon, pond], 6.0)
    assert small == (pylon,) and large == (pond,)
    with pytest.raises(InvalidInputError, match="small-obstacle size"):
        split_by_size([pylon], -1.0)


def _plan_of(cell, segments) -> CellPlan:
    """A cell plan made of ``segments`` alone."""
    return CellPlan(
        cell=cell,
        headlands=(),
        tracks=(),
        segments=tuple(segments),
        start=segments[0].start,
        end=segments[-1].end,
        strategy=Strategy.GEOMETRIC,
        cost=0.0,
        angle_rad=0.0,
        headland_passes=0,
    )


def _one_pass(length_m: float, room_m: float = 0.0) -> tuple[Machine, Segment, CellPlan]:
    """A 3 m machine and the plan of one pass along y = 1.5 from x = 0 to ``length_m``, in a
    strip 3 m wide reaching ``room_m`` beyond the pass's end."""
    machine = Machine(width_m=3.0, turn_radius_m=5.0)
    line = LineString([(0, 1.5), (length_m, 1.5)])
    seg = Segment(SegmentKind.WORK, line, 0.0, 0.0, True, track=0)
    return machine, seg, _plan_of(box(0, 0, length_m + room_m, 3), (seg,))


def _straight_link(a: Pose, b: Pose) -> list[Segment]:
    """A stand-in transit: straight from a to b, tool off."""
    return [Segment(SegmentKind.TRANSIT, LineString([(a.x, a.y), (b.x, b.y)]), 0.0, 0.0, False)]


def test_bypass_rewrites_only_the_passes_that_hit_the_obstacle():
    machine = Machine(width_m=3.0, turn_radius_m=5.0)
    lines = [LineString([(0, y), (200, y)]) for y in (1.5, 4.5, 7.5, 10.5)]
    segs = tuple(
        Segment(SegmentKind.WORK, ln, 0.0, 0.0, True, track=i) for i, ln in enumerate(lines)
    )
    plan = _plan_of(box(0, 0, 200, 12), segs)
    obstacle = Point(100, 6.0).buffer(0.8)
    out = bypass_small_obstacles(plan, [obstacle], machine, box(-50, -50, 250, 60))
    changed = [s.track for s in out.segments if s.label == "detour"]
    assert changed == [1, 2]  # the passes at 4.5 and 7.5 touch it
    for s in out.segments:
        assert s.geometry.distance(obstacle) >= 1.5 - 1e-6
        assert s.geometry.coords[0] == segs[s.track].geometry.coords[0]
        assert s.geometry.coords[-1] == segs[s.track].geometry.coords[-1]
    # the strips that hug the obstacle are worked: what is left round it is small
    swept = shapely.union_all([s.geometry.buffer(1.5, cap_style="flat") for s in out.segments])
    ring = obstacle.buffer(3.0).difference(obstacle)
    assert ring.difference(swept).area < 0.5 * ring.area
    assert math.isclose(out.segments[0].geometry.length, 200.0)


def test_a_pass_with_no_room_for_a_detour_is_cut_round_the_obstacle_and_joined():
    # the region ends 3 m beside the pass: no side-step fits, so the pass is cut where its
    # implement would touch the obstacle and the pieces are joined by the transit given
    machine, seg, plan = _one_pass(200.0)
    obstacle = Point(100, 1.5).buffer(0.5)
    region = plan.cell
    assert bypass_small_obstacles(plan, [obstacle], machine, region).segments == (seg,)

    out = bypass_small_obstacles(plan, [obstacle], machine, region, _straight_link)
    kinds = [s.kind for s in out.segments]
    assert kinds == [SegmentKind.WORK, SegmentKind.TRANSIT, SegmentKind.WORK]
    for a, b in zip(out.segments[:-1], out.segments[1:], strict=True):
        assert a.geometry.coords[-1] == pytest.approx(b.geometry.coords[0])
    work = [s for s in out.segments if s.kind is SegmentKind.WORK]
    for s in work:  # the flat-ended strips keep off the obstacle
        assert s.geometry.buffer(1.5, cap_style="flat").intersection(obstacle).area == 0.0
        assert s.track == 0
    assert out.start == plan.start and out.end == plan.end
    # only the stretch round the obstacle is lost: about its width plus 1.5 sqrt 2 a side
    assert 190.0 < sum(s.geometry.length for s in work) < 199.0


def test_a_pass_that_ends_beside_the_obstacle_still_reaches_its_end():
    # the obstacle sits at the pass's end: the pass is cut short, and the transit given
    # drives on to where the pass ended, so the path after it still joins
    machine, _, plan = _one_pass(100.0, room_m=10.0)
    obstacle = Point(101, 1.5).buffer(0.5)
    out = bypass_small_obstacles(plan, [obstacle], machine, plan.cell, _straight_link)
    assert [s.kind for s in out.segments] == [SegmentKind.WORK, SegmentKind.TRANSIT]
    assert out.segments[-1].geometry.coords[-1] == pytest.approx((100.0, 1.5))
    assert out.segments[0].geometry.coords[-1] == pytest.approx(out.segments[1].geometry.coords[0])
    work = out.segments[0]
    assert work.geometry.buffer(1.5, cap_style="flat").intersection(obstacle).area == 0.0
