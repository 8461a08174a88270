"""The sharp-corner measure: sampled manoeuvres pass, corners they cannot drive do not."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString

from agriplan.coverage.drivable import DRIVE_TOLERANCE_M, sharp_corners
from agriplan.coverage.driving import curve_segments
from agriplan.coverage.transit import TransitGraph
from agriplan.coverage.turns import connect
from agriplan.coverage.types import Pose, Segment, SegmentKind
from agriplan.machine import Machine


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
    segs = curve_segments(curve, SegmentKind.TURN, step)
    assert sharp_corners(segs, radius) == []


def _work(xy: list[tuple[float, float]], heading: float, track: int) -> Segment:
    return Segment(SegmentKind.WORK, LineString(xy), heading, heading, True, False, track, "")


def _route_into_a_wall(region_x_max: float) -> tuple[list[Segment], object]:
    from shapely.geometry import box

    from agriplan.coverage.driving import transit_segments
    from agriplan.coverage.transit import transit_graph
    from agriplan.machine import Machine

    # two tracks 3 m apart worked right up to x = 50; the region ends 2 m beyond: no turn of
    # R = 5 m fits there, the transit between them turns on the spot
    region = box(-20, -12, region_x_max, 15)
    tg = transit_graph(region, 1.5)
    machine = Machine(3.0, 5.0)
    out, back = _work([(0, 0), (50, 0)], 0.0, 0), _work([(50, 3), (0, 3)], math.pi, 1)
    link = transit_segments(tg, out.end, back.start, machine, 0.5)
    return [out, *link, back], (tg, machine)


def _assert_joined_and_clear(
    route: list[Segment], tg: TransitGraph, start: tuple[float, float], end: tuple[float, float]
) -> None:
    """The route starts and ends where it did, its segments join, and every manoeuvre and
    transit stays in the transit graph's clear region."""
    assert math.dist(route[0].geometry.coords[0], start) < 1e-9
    assert math.dist(route[-1].geometry.coords[-1], end) < 1e-9
    for a, b in itertools.pairwise(route):
        assert math.dist(a.geometry.coords[-1], b.geometry.coords[0]) < 1e-6
    assert tg.clear is not None
    clear = tg.clear.buffer(1e-6)
    assert all(clear.covers(s.geometry) for s in route if s.kind is not SegmentKind.WORK)


def test_make_drivable_gives_up_a_little_work_for_a_turn_that_fits() -> None:
    from agriplan.coverage.driving import MAX_TRIM_M, make_drivable

    route, (tg, machine) = _route_into_a_wall(52.0)
    assert sharp_corners(route, 5.0)  # as planned: a heading jump against the wall
    fixed = make_drivable(route, tg, machine, 0.5)
    assert sharp_corners(fixed, 5.0) == []
    work = [s for s in fixed if s.kind is SegmentKind.WORK]
    assert [s.track for s in work] == [0, 1]
    given_up = 100.0 - sum(s.length_m for s in work)
    assert 0 < given_up <= 2 * MAX_TRIM_M
    _assert_joined_and_clear(fixed, tg, (0, 0), (0, 3))


def test_make_drivable_leaves_a_route_it_cannot_mend() -> None:
    from shapely.geometry import box

    from agriplan.coverage.driving import make_drivable
    from agriplan.coverage.transit import transit_graph

    route, (_, machine) = _route_into_a_wall(52.0)
    # the same tracks in a corridor too narrow for any turn along its whole length
    narrow = transit_graph(box(-20, -1.5, 52, 4.5), 1.5)
    fixed = make_drivable(route, narrow, machine, 0.5)
    assert [s.geometry.length for s in fixed if s.kind is SegmentKind.WORK] == [50.0, 50.0]


def _route_by_a_corridor(tracks: list[Segment]) -> tuple[list[Segment], TransitGraph, Machine]:
    """``tracks`` joined by transits in a 60 m x 40 m area with a 6 m wide dead-end corridor
    off it (x 60-100, y 17-23), for a forward-only machine of R = 5 m."""
    from shapely.geometry import box

    from agriplan.coverage.driving import transit_segments
    from agriplan.coverage.transit import transit_graph

    region = box(0, 0, 60, 40).union(box(60, 17, 100, 23))
    tg = transit_graph(region, 1.5)
    machine = Machine(3.0, 5.0)
    route = [tracks[0]]
    for a, b in itertools.pairwise(tracks):
        route += [*transit_segments(tg, a.end, b.start, machine, 0.5), b]
    return route, tg, machine


def test_make_drivable_gives_up_the_work_that_leads_into_a_dead_end() -> None:
    from agriplan.coverage.driving import make_drivable

    # a forward-only machine of R = 5 m cannot turn in the corridor, so the two tracks into
    # and out of it cannot be driven; the tracks in the open area can
    route, tg, machine = _route_by_a_corridor(
        [
            _work([(5, 5), (50, 5)], 0.0, 0),
            _work([(62, 18.5), (98, 18.5)], 0.0, 1),
            _work([(98, 21.5), (62, 21.5)], math.pi, 2),
            _work([(50, 35), (5, 35)], math.pi, 3),
        ]
    )
    assert sharp_corners(route, 5.0)  # as planned: a turn on the spot at the corridor's end
    fixed = make_drivable(route, tg, machine, 0.5)
    assert sharp_corners(fixed, 5.0) == []
    assert [s.track for s in fixed if s.kind is SegmentKind.WORK] == [0, 3]
    _assert_joined_and_clear(fixed, tg, (5, 5), (5, 35))


@pytest.mark.parametrize("dead_end_first", [True, False])
def test_a_route_free_to_start_or_end_elsewhere_gives_up_the_work_in_a_dead_end_there(
    dead_end_first: bool,
) -> None:
    from agriplan.coverage.driving import make_drivable, reverse_segments

    # the route starts with a track into the dead-end corridor (or, driven the other way,
    # ends with one out of it): the turn at the corridor's end cannot be driven
    route, tg, machine = _route_by_a_corridor(
        [
            _work([(62, 18.5), (98, 18.5)], 0.0, 0),
            _work([(98, 21.5), (62, 21.5)], math.pi, 1),
            _work([(50, 35), (5, 35)], math.pi, 2),
        ]
    )
    free = (True, False)
    if not dead_end_first:
        route, free = list(reverse_segments(route)), (False, True)
    assert sharp_corners(route, 5.0)
    # bound to its start and end, the route can give up neither track beside the dead end
    assert sharp_corners(make_drivable(route, tg, machine, 0.5), 5.0)
    fixed = make_drivable(route, tg, machine, 0.5, free_ends=free)
    assert sharp_corners(fixed, 5.0) == []
    worked = [s.track for s in fixed if s.kind is SegmentKind.WORK]
    assert worked == ([1, 2] if dead_end_first else [2, 1])
    for a, b in itertools.pairwise(fixed):
        assert math.dist(a.geometry.coords[-1], b.geometry.coords[0]) < 1e-6


def test_a_narrow_neck_planned_across_is_planned_lengthwise_instead() -> None:
    from shapely.geometry import box

    from agriplan.coverage import cell_choice
    from agriplan.coverage.driving import make_drivable, repair_manoeuvres
    from agriplan.coverage.transit import transit_graph
    from agriplan.coverage.types import CoverageOptions
    from agriplan.machine import Machine

    # a 10 m neck between two wide parts: 10 m tracks across it leave no room for any turn of
    # R = 5 m; worked lengthwise it turns in the wide parts at both ends
    machine = Machine(3.0, 5.0)
    region = box(0, -50, 100, 0).union(box(45, 0, 55, 60)).union(box(0, 60, 100, 110))
    neck = box(45, 0, 55, 60)
    tg = transit_graph(region, 1.5)
    across = cell_choice.plan_once(neck, 0.0, machine, CoverageOptions(), region)
    assert across is not None and cell_choice.manoeuvres_leaving(across, region, 3.0)
    repaired = repair_manoeuvres(across, tg, region, machine, 0.5)[0]
    assert sharp_corners(make_drivable(repaired.segments, tg, machine, 0.5), 5.0)
    chosen = cell_choice.fewest_sharp(
        neck, across, None, machine, CoverageOptions(), region, tg, region, 0.5
    )
    assert sharp_corners(chosen.segments, 5.0) == []
    assert abs(math.cos(chosen.angle_rad)) < 1e-6  # along the neck
    assert cell_choice.covered_area([chosen], neck, 3.0) > 0.95 * neck.area


def test_a_direct_transit_is_one_manoeuvre_or_unreachable() -> None:
    from shapely.geometry import box

    from agriplan.coverage.driving import transit_segments
    from agriplan.coverage.transit import transit_graph
    from agriplan.coverage.types import Pose
    from agriplan.errors import UnreachableError
    from agriplan.machine import Machine

    machine = Machine(3.0, 5.0)
    # room beyond the track ends: a U-turn of R = 5 m fits, in one manoeuvre
    tg = transit_graph(box(-20, -12, 70, 15), 1.5)
    a, b = Pose(50.0, 0.0, 0.0), Pose(50.0, 10.0, math.pi)
    segs = transit_segments(tg, a, b, machine, 0.5, direct=True)
    assert {s.label for s in segs} == {"u"}
    assert math.dist(segs[-1].geometry.coords[-1], (50.0, 10.0)) < 1e-9
    assert sharp_corners(segs, 5.0) == []
    # a wall 2 m beyond the ends: no manoeuvre of the radius fits there
    tight = transit_graph(box(-20, -12, 52, 15), 1.5)
    with pytest.raises(UnreachableError):
        transit_segments(tight, a, b, machine, 0.5, direct=True)
    assert transit_segments(tight, a, b, machine, 0.5)  # the plain transit still goes
