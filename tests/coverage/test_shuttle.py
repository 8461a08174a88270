"""Shuttle coverage of a strip too narrow to turn in (a machine that may reverse)."""

from __future__ import annotations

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
