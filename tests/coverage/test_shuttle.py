"""Shuttle coverage of a strip too narrow to turn in (a machine that may reverse)."""

from __future__ import annotations

import math
from collections import Counter

import pytest
from shapely.geometry import box

from agriplan.coverage import CoverageOptions, plan_coverage
from agriplan.coverage.metrics import compute_metrics, robust_union, swept_area
from agriplan.coverage.shuttle import plan_shuttle_cell
from agriplan.coverage.types import SegmentKind
from agriplan.errors import InvalidInputError
from agriplan.geo import Field
from agriplan.machine import Machine

from .checks import assert_path_continuous, max_curvature

REVERSING = Machine(width_m=3.0, turn_radius_m=5.0, can_reverse=True)
ARM = box(-60, 20, 0.5, 28.5)  # 8.5 m wide, 60 m deep: no turn of R = 5 m fits in it
FIELD = Field(box(0, 0, 120, 80).union(ARM))


def test_a_dead_end_strip_is_worked_in_and_back_out_from_its_mouth() -> None:
    plan = plan_shuttle_cell(ARM, REVERSING, FIELD.boundary, from_far_end=True)
    assert plan is not None
    work = [s for s in plan.segments if s.kind is SegmentKind.WORK]
    covered = robust_union(swept_area(work, 3.0)).intersection(ARM).area
    assert covered >= 0.999 * ARM.area
    assert Counter(s.track for s in work) == {k: 1 for k in range(len(plan.tracks))}
    backs = [s for s in plan.segments if s.label == "shuttle-back"]
    assert len(backs) == len(plan.tracks) and all(s.reverse and not s.tool_on for s in backs)
    assert_path_continuous(plan.segments)
    assert all(max_curvature(s) <= (1 + 1e-6) / 5.0 for s in plan.segments if s not in work)
    assert compute_metrics(FIELD, REVERSING, plan.segments).outside_area_m2 < 0.05
    # every track starts at the mouth (x = 0.5) and ends at the dead end
    assert all(abs(s.geometry.coords[0][0] - 0.5) < 1e-6 for s in work)


def test_no_shuttle_from_the_dead_end_or_for_a_forward_only_machine() -> None:
    # at the dead end there is no room to move over to the next track
    assert plan_shuttle_cell(ARM, REVERSING, FIELD.boundary, from_far_end=False) is None
    forward = Machine(width_m=3.0, turn_radius_m=5.0)
    assert plan_shuttle_cell(ARM, forward, FIELD.boundary, from_far_end=True) is None


def test_the_planner_shuttles_a_dead_end_arm_for_a_reversing_machine() -> None:
    plan = plan_coverage(FIELD, REVERSING)
    assert any(s.label == "shuttle-back" for s in plan.segments)
    assert plan.metrics.coverage_ratio > 0.999
    assert plan.metrics.outside_area_m2 < 0.05


def test_shuttle_is_not_a_track_order_a_user_can_force() -> None:
    with pytest.raises(InvalidInputError, match="shuttle"):
        CoverageOptions(ordering="shuttle")


@pytest.mark.parametrize(
    ("lane_m", "reverse", "sharp_left"), [(5, False, 1), (5, True, 0), (8, False, 0)]
)
def test_sharp_transit_corners_become_manoeuvres_where_one_fits(
    lane_m: float, reverse: bool, sharp_left: int
) -> None:
    import itertools
    import math

    import shapely
    from shapely.geometry import LineString

    from agriplan.coverage.drivable import sharp_corners
    from agriplan.coverage.driving import drive_along
    from agriplan.coverage.types import Pose, Segment, SegmentKind

    # an L-shaped lane: the path of a 3 m implement keeps 1.5 m from its sides; the arc of
    # R = 5 m tangent to both legs of the polyline does not fit in its corner
    lane = box(0, 0, 60, lane_m).union(box(60 - lane_m, 0, 60, 60))
    free = lane.buffer(-1.5, join_style="mitre")
    shapely.prepare(free)

    def fits(curve) -> bool:
        pts = curve.sample(0.1)
        return bool(shapely.contains_xy(free, pts[:, 0], pts[:, 1]).all())

    mid = lane_m / 2
    line = LineString([(2, mid), (60 - mid, mid), (60 - mid, 58)])
    as_driven = Segment(SegmentKind.TRANSIT, line, 0.0, math.pi / 2, False, False, None, "")
    assert len(sharp_corners([as_driven], 5.0)) == 1
    a, b = Pose(2, mid, 0.0), Pose(60 - mid, 58, math.pi / 2)
    segs = drive_along(line, a, b, 5.0, reverse, fits, 0.1)
    assert len(sharp_corners(segs, 5.0)) == sharp_left
    if sharp_left:
        return  # a forward-only machine cannot turn in a 5 m lane: the corner stays, counted
    assert any(s.reverse for s in segs) == reverse  # 5 m: a manoeuvre with reversing
    for a, b in itertools.pairwise(segs):
        assert math.dist(a.geometry.coords[-1], b.geometry.coords[0]) < 1e-6
        assert abs(math.remainder(a.end_heading - b.start_heading, math.tau)) < 1e-6
    assert all(max_curvature(s) <= (1 + 1e-6) / 5.0 for s in segs)
    assert all(free.buffer(1e-6).covers(s.geometry) for s in segs)
    assert math.dist(segs[0].geometry.coords[0], (2, mid)) < 1e-9
    assert math.dist(segs[-1].geometry.coords[-1], (60 - mid, 58)) < 1e-9


def test_the_second_way_of_a_shuttle_plan_keeps_its_mouth_and_mirrors_its_order() -> None:
    from agriplan.coverage.cell_choice import second_way

    first = plan_shuttle_cell(ARM, REVERSING, FIELD.boundary, from_far_end=True)
    assert first is not None
    second = second_way(first, REVERSING, CoverageOptions(), FIELD.boundary, None)
    assert second is not None
    n = len(first.tracks)
    assert [t.index for t in first.tracks] == list(range(n))
    assert [t.index for t in second.tracks] == list(range(n))[::-1]
    for plan in (first, second):  # both start at the mouth (x = 0.5) heading into the strip
        assert abs(plan.start.x - 0.5) < 1e-6 and math.cos(plan.start.heading) < 0
