"""Tests of agriplan.coverage.bounds: upper bounds on coverage, against analytic areas and plans."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.affinity import rotate
from shapely.geometry import Polygon, box
from shapely.ops import unary_union

from agriplan.coverage import plan_coverage
from agriplan.coverage.bounds import corner_tips, coverage_bound, reachable_area
from agriplan.errors import InvalidInputError
from agriplan.geo.field import Field
from agriplan.machine import Machine

FWD = Machine(width_m=3.0, turn_radius_m=5.0)
REV = Machine(width_m=3.0, turn_radius_m=5.0, can_reverse=True)


def _tip_area(r: float, theta: float) -> float:
    """Area between a corner of interior angle theta and the circle of radius r tangent to
    both its sides."""
    return r * r * (1.0 / math.tan(theta / 2) - (math.pi - theta) / 2)


def test_square_loses_four_quarter_tips() -> None:
    field = Field(box(0, 0, 100, 100))
    expected = 4 * _tip_area(6.5, math.pi / 2)
    assert corner_tips(field, FWD) == pytest.approx(expected, rel=5e-3)
    # orientation of the ring does not matter
    cw = Field(Polygon(list(box(0, 0, 100, 100).exterior.coords)[::-1]))
    assert corner_tips(cw, FWD) == pytest.approx(expected, rel=5e-3)


def test_equilateral_triangle_tips() -> None:
    tri = Field(Polygon([(0, 0), (200, 0), (100, 100 * math.sqrt(3))]))
    expected = 3 * _tip_area(6.5, math.pi / 3)
    assert corner_tips(tri, FWD) == pytest.approx(expected, rel=5e-3)


def test_reversing_or_spot_turning_machine_has_no_tips() -> None:
    field = Field(box(0, 0, 100, 100))
    assert corner_tips(field, REV) == 0.0
    assert corner_tips(field, Machine(width_m=3.0, turn_radius_m=0.0)) == 0.0


def test_corner_with_short_side_is_left_out() -> None:
    # a 5 m side: shorter than the 6.5 m to the tangent point of a right-angled corner
    field = Field(box(0, 0, 100, 5))
    assert corner_tips(field, FWD) == 0.0


def test_reachable_area_leaves_out_corners_and_a_narrow_arm() -> None:
    square = box(0, 0, 100, 100)
    corners = 4 * _tip_area(1.5, math.pi / 2)
    assert reachable_area(Field(square), FWD) == pytest.approx(1e4 - corners, rel=1e-4)
    # an arm 2 m wide: narrower than the 3 m implement, no part of it is reachable
    arm = Field(unary_union([square, box(100, 49, 130, 51)]))
    assert reachable_area(arm, FWD) == pytest.approx(1e4 - corners, abs=1.0)
    bound = coverage_bound(arm, FWD)
    assert bound.workable_m2 == pytest.approx(1e4 + 60)
    assert bound.ratio < (1e4 - corners) / (1e4 + 60)


def test_bound_is_the_reachable_ground_less_the_tips() -> None:
    field = Field(box(0, 0, 100, 100))
    b = coverage_bound(field, FWD)
    # two of the four tips count (a route may start in one and end in another); the
    # opening's corners (radius 1.5) lie inside the tips (radius 6.5): not counted twice
    corners = 4 * _tip_area(1.5, math.pi / 2)
    assert b.tips_m2 == pytest.approx(4 * _tip_area(6.5, math.pi / 2), rel=5e-3)
    assert b.bound_m2 == pytest.approx(1e4 - b.tips_m2 / 2 - corners / 2, rel=1e-5)
    assert coverage_bound(field, REV).bound_m2 == pytest.approx(b.reachable_m2)


def test_bad_input_is_refused() -> None:
    with pytest.raises(InvalidInputError, match="Field"):
        coverage_bound(box(0, 0, 10, 10), FWD)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="Machine"):
        corner_tips(Field(box(0, 0, 10, 10)), "tractor")  # type: ignore[arg-type]


@settings(max_examples=8, deadline=None)
@given(
    st.floats(70, 160),
    st.floats(60, 120),
    st.floats(-25, 25),
    st.floats(0, 180),
)
def test_no_plan_works_more_than_the_bound(w: float, h: float, skew: float, turn: float) -> None:
    # a parallelogram: two acute and two obtuse corners
    dx = h * math.tan(math.radians(skew))
    poly = rotate(Polygon([(0, 0), (w, 0), (w + dx, h), (dx, h)]), turn)
    field = Field(poly)
    plan = plan_coverage(field, FWD)
    bound = coverage_bound(field, FWD)
    assert plan.metrics.coverage_ratio <= bound.ratio + 1e-3


@pytest.mark.parametrize("passes", [2, 3])
def test_layout_of_nested_rounded_passes_loses_the_tip_and_a_crescent_per_pass(passes) -> None:
    """A rectangle's corners with k passes rounded on R: at each, the tip beyond the outer
    pass, (R + w/2)^2 (1 - pi/4), and k - 1 crescents of 2Rw (1 - pi/4) between passes."""
    from agriplan.coverage import CoverageOptions
    from agriplan.coverage.bounds import layout_share

    w, r = 3.0, 5.0
    plan = plan_coverage(
        Field(box(0, 0, 120, 80)), Machine(width_m=w, turn_radius_m=r),
        CoverageOptions(headland_passes=passes, headland_all_around=True),
    )  # fmt: skip
    kappa = 1 - math.pi / 4
    expected = 4 * kappa * ((r + w / 2) ** 2 + (passes - 1) * 2 * r * w)
    lost = 9600 * (1 - layout_share(plan))
    assert lost == pytest.approx(expected, rel=0.03)
    assert plan.metrics.coverage_ratio <= layout_share(plan) + 1e-9
