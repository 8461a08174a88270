"""The sharp-corner measure: sampled manoeuvres pass, corners they cannot drive do not."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString

from agriplan.coverage.drivable import DRIVE_TOLERANCE_M, sharp_corners
from agriplan.coverage.multicell import _curve_segments
from agriplan.coverage.turns import connect
from agriplan.coverage.types import Pose, Segment, SegmentKind


def _line(xy: list[tuple[float, float]], reverse: bool = False) -> Segment:
    return Segment(SegmentKind.TRANSIT, LineString(xy), 0.0, 0.0, False, reverse, None, "")


def _arc(radius: float, sweep: float, step: float) -> Segment:
    n = max(2, math.ceil(radius * sweep / step) + 1)
    t = np.linspace(0.0, sweep, n)
    return _line(list(zip(radius * np.sin(t), radius * (1 - np.cos(t)), strict=True)))


def test_an_arc_of_the_radius_is_drivable_and_a_tighter_one_is_not() -> None:
    assert sharp_corners([_arc(5.0, math.pi, 0.5)], 5.0) == []
    assert sharp_corners([_arc(5.0, math.pi, 0.05)], 5.0) == []
    assert len(sharp_corners([_arc(2.5, math.pi, 0.05)], 5.0)) == 1  # one run, one corner


def test_a_right_angle_between_long_legs_is_one_sharp_corner() -> None:
    got = sharp_corners([_line([(0, 0), (50, 0), (50, 50)])], 5.0)
    assert len(got) == 1
    x, y, excess = got[0]
    assert math.dist((x, y), (50, 0)) < 0.5
    assert math.isclose(excess, math.pi / 2, abs_tol=0.15)
    # the same corner met at the join of two segments
    assert len(sharp_corners([_line([(0, 0), (50, 0)]), _line([(50, 0), (50, 50)])], 5.0)) == 1


def test_a_kink_is_sharp_only_where_cutting_it_passes_farther_than_the_tolerance() -> None:
    def kink(deg: float) -> list[tuple[float, float, float]]:
        a = math.radians(deg)
        return sharp_corners(
            [_line([(0, 0), (30, 0), (30 + 30 * math.cos(a), 30 * math.sin(a))])], 5.0
        )

    limit = math.degrees(2 * math.acos(5.0 / (5.0 + DRIVE_TOLERANCE_M)))  # about 16 degrees
    assert kink(0.8 * limit) == []
    assert len(kink(1.6 * limit)) == 1  # the allowance of its 0.5 m pieces comes off


def test_a_cusp_between_forward_and_reverse_is_not_a_corner() -> None:
    ahead = _line([(0, 0), (10, 0)])
    back = _line([(10, 0), (4, 0)], reverse=True)  # backing out, still facing +x
    assert sharp_corners([ahead, back], 5.0) == []
    turned = _line([(10, 0), (4, 0)])  # driving back forwards: a U-turn on the spot
    assert len(sharp_corners([ahead, turned], 5.0)) == 1


def test_a_machine_that_turns_on_the_spot_has_no_sharp_corners() -> None:
    assert sharp_corners([_line([(0, 0), (50, 0), (50, 50)])], 0.0) == []


@settings(max_examples=60, deadline=None)
@given(
    st.floats(-40, 40),
    st.floats(-40, 40),
    st.floats(-math.pi, math.pi),
    st.floats(-math.pi, math.pi),
    st.booleans(),
    st.sampled_from([1.0, 5.0, 12.0]),
)
def test_every_dubins_and_reeds_shepp_manoeuvre_is_drivable(
    x: float, y: float, h0: float, h1: float, reverse: bool, radius: float
) -> None:
    curve, _ = connect(Pose(0, 0, h0), Pose(x, y, h1), radius, reverse, lambda c: True)
    step = max(0.05, min(0.5, 0.25 * radius))
    segs = _curve_segments(curve, SegmentKind.TURN, step)
    assert sharp_corners(segs, radius) == []
