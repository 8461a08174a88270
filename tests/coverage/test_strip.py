"""A narrow strip worked along its length (agriplan.coverage.strip)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon, box

from agriplan.coverage.cell_choice import second_way
from agriplan.coverage.drivable import sharp_corners
from agriplan.coverage.metrics import robust_union, swept_area
from agriplan.coverage.multicell import plan_multicell
from agriplan.coverage.strip import long_sides, plan_strip_cell, strip_tracks
from agriplan.coverage.types import CoverageOptions, Segment, SegmentKind, Strategy
from agriplan.errors import InvalidInputError
from agriplan.geo import Field
from agriplan.machine import Machine

from .checks import assert_path_continuous, max_curvature

FORWARD = Machine(width_m=3.0, turn_radius_m=5.0)


def _bent_strip(headings_deg: list[float], widths: list[float], edge_m: float) -> Polygon:
    """A strip along a polyline of the given edge headings, as wide as ``widths`` at its
    vertices (half each side)."""
    return _strip_and_axis(headings_deg, widths, edge_m)[0]


def _strip_and_axis(
    headings_deg: list[float], widths: list[float], edge_m: float
) -> tuple[Polygon, np.ndarray]:
    t = np.radians(headings_deg)
    steps = edge_m * np.column_stack([np.cos(t), np.sin(t)])
    mid = np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])
    # the normal at each vertex: mean of the normals of the edges meeting there
    h = np.concatenate([[t[0]], 0.5 * (t[:-1] + t[1:]), [t[-1]]])
    normal = np.column_stack([-np.sin(h), np.cos(h)])
    half = 0.5 * np.asarray(widths)[:, None]
    left, right = mid + half * normal, mid - half * normal
    return Polygon(np.vstack([left, right[::-1]])), mid


strips = st.integers(3, 6).flatmap(
    lambda n: st.tuples(
        st.lists(st.floats(-12.0, 12.0), min_size=n, max_size=n),
        st.lists(st.floats(6.0, 14.0), min_size=n + 1, max_size=n + 1),
        st.floats(15.0, 30.0),
    )
)


@settings(max_examples=40, deadline=None)
@given(strips)
def test_strip_tracks_stay_inside_and_leave_no_gap(args) -> None:
    headings, widths, edge = args
    strip, axis = _strip_and_axis(headings, widths, edge)
    tracks = strip_tracks(strip, strip, 3.0)
    assert tracks
    sweep = shapely.union_all(shapely.buffer(list(tracks), 1.5, cap_style="flat"))
    # nothing swept off the strip (the tracks keep half a width inside it)
    assert sweep.difference(strip).area < 1e-3
    # the strip is covered but for its ends, cut square to its first and last edges
    ends = shapely.MultiPoint([axis[0], axis[-1]]).buffer(max(widths))
    body = strip.difference(ends)
    assert sweep.intersection(body).area >= 0.99 * body.area
    # no more tracks than the widest place needs, plus one
    assert len(tracks) <= math.ceil(max(widths) / 3.0) + 1


def test_the_long_sides_of_a_strip_are_its_walls() -> None:
    strip = _bent_strip([0.0, 8.0, -5.0], [10.0, 12.0, 11.0, 10.0], 30.0)
    sides = long_sides(strip)
    assert len(sides) == 2
    # each wall runs the whole strip: about three edges of 30 m
    assert all(80.0 < s.length < 100.0 for s in sides)
    assert [s.length for s in long_sides(box(0, 0, 40, 10))] == [40.0, 40.0]


def _dumbbell() -> tuple[Field, Polygon]:
    """Two 100 m squares joined by a bent corridor 12 m wide and 80 m long: no forward turn of
    R = 5 m with a 3 m implement (2R + w = 13 m) fits across the corridor."""
    corridor = _bent_strip([75.0, 85.0, 95.0], [12.0] * 4, 30.0).buffer(0)
    corridor = shapely.affinity.translate(corridor, 50.0, 95.0)  # y from 95 to about 183
    field = box(0, 0, 100, 100).union(box(0, 175, 100, 275)).union(corridor)
    return Field(field.buffer(0)), corridor


def test_a_corridor_is_worked_along_its_length_turning_in_the_fields_it_joins() -> None:
    field, corridor = _dumbbell()
    # time enough for every fall-back (the corridor is cut out of the field by one of them)
    plan = plan_multicell(field, FORWARD, CoverageOptions(effort_s=None))
    strips = [cp for cp in plan.cell_plans if cp.strategy is Strategy.STRIP]
    assert strips, "the corridor is planned as a strip"
    assert_path_continuous(plan.segments)
    assert all(
        max_curvature(s) <= (1 + 1e-6) / 5.0 for s in plan.segments if s.kind is SegmentKind.TURN
    )
    assert plan.metrics.outside_area_m2 < 0.05
    inner = corridor.intersection(box(0, 110, 100, 165))  # the corridor away from its mouths
    work = [s for s in plan.segments if s.kind is SegmentKind.WORK]
    covered = robust_union(swept_area(work, 3.0)).intersection(inner).area
    assert covered >= 0.99 * inner.area
    # the turns of the strip fit at its mouths: no corner the machine must stop at in it
    corners = [shapely.Point(p[:2]) for p in sharp_corners(plan.segments, 5.0)]
    assert not any(inner.contains(p) for p in corners)


def test_a_strip_plan_turns_where_it_may_and_its_second_way_drives_it_back() -> None:
    field, corridor = _dumbbell()
    cell = corridor.intersection(box(0, 100, 100, 175))
    plan = plan_strip_cell(cell, FORWARD, CoverageOptions(), field.boundary)
    assert plan is not None and plan.strategy is Strategy.STRIP
    work = [s for s in plan.segments if s.kind is SegmentKind.WORK]
    covered = robust_union(swept_area(work, 3.0)).intersection(cell).area
    assert covered >= 0.99 * cell.area
    turns = [s for s in plan.segments if s.kind is SegmentKind.TURN]
    assert turns and all(max_curvature(s) <= (1 + 1e-6) / 5.0 for s in turns)
    # inside the field but for the chords between the sampled points of the arcs
    assert all(s.geometry.buffer(1.5).difference(field.boundary).area < 0.01 for s in turns)
    back = second_way(plan, FORWARD, CoverageOptions(), field.boundary, None)
    assert back is not None
    # from where the first way ends to where it starts, facing the other way
    assert (back.start.x, back.start.y) == pytest.approx((plan.end.x, plan.end.y))
    assert (back.end.x, back.end.y) == pytest.approx((plan.start.x, plan.start.y))
    assert math.cos(back.start.heading - plan.end.heading) == pytest.approx(-1.0)
    assert_path_continuous(back.segments)
    worked = sorted(
        round(s.geometry.length, 6) for s in back.segments if s.kind is SegmentKind.WORK
    )
    assert worked == sorted(round(s.geometry.length, 6) for s in work)


def test_cells_without_two_facing_sides_give_no_strip() -> None:
    # a triangle, a square (no long axis to speak of: every side belongs to a run) and a sliver
    for cell in (Polygon([(0, 0), (40, 0), (20, 5)]), box(0, 0, 2, 2), box(0, 0, 50, 2.9)):
        assert strip_tracks(cell, cell, 3.0) == ()
        assert plan_strip_cell(cell, FORWARD, CoverageOptions(), cell) is None


def test_strip_is_not_a_track_order_a_user_can_force() -> None:
    with pytest.raises(InvalidInputError, match="strip"):
        CoverageOptions(ordering="strip")


def test_tracks_are_cut_where_the_walls_round_the_strips_ends() -> None:
    # a bent strip 8 m wide with round ends (a sliver left inside a field's headland passes):
    # near each end the walls follow the round cap, and the tracks bent with them, turning
    # faster than R allows where they met their straight run-out
    axis = shapely.LineString([(0, 0), (40, 0), (79, 7), (117, 20)])
    strip = axis.buffer(4.0, quad_segs=16)
    bent = strip_tracks(strip, strip, 3.0)
    assert any(sharp_corners([_work(t)], 5.0) for t in bent)
    tracks = strip_tracks(strip, strip, 3.0, 5.0)
    assert len(tracks) == len(bent)
    for track, whole in zip(tracks, bent, strict=True):
        assert sharp_corners([_work(track)], 5.0) == []
        assert whole.buffer(1e-6).covers(track)  # a piece of the same track ...
        assert track.length >= 0.8 * whole.length  # ... losing only its bent end


def _work(line: shapely.LineString) -> Segment:
    return Segment(SegmentKind.WORK, line, 0.0, 0.0, True)


@st.composite
def bent_strips_with_ends(draw) -> Polygon:
    """A strip 6 to 14 m wide along 2 to 5 edges of 25 to 50 m, each turning up to 15 degrees
    from the last, with round or square ends."""
    n = draw(st.integers(2, 5))
    turns = draw(st.lists(st.floats(-15.0, 15.0), min_size=n, max_size=n))
    lengths = draw(st.lists(st.floats(25.0, 50.0), min_size=n, max_size=n))
    heading, pts = 0.0, [(0.0, 0.0)]
    for turn, length in zip(turns, lengths, strict=True):
        heading += math.radians(turn)
        pts.append(
            (pts[-1][0] + length * math.cos(heading), pts[-1][1] + length * math.sin(heading))
        )
    cap = draw(st.sampled_from(["round", "flat"]))
    return shapely.LineString(pts).buffer(draw(st.floats(3.0, 7.0)), quad_segs=16, cap_style=cap)


@settings(max_examples=40, deadline=None)
@given(bent_strips_with_ends())
def test_strip_tracks_for_a_turning_radius_are_drivable_and_nearly_whole(strip: Polygon) -> None:
    whole = strip_tracks(strip, strip, 3.0)
    tracks = strip_tracks(strip, strip, 3.0, 5.0)
    assert len(tracks) == len(whole)
    for track in tracks:
        assert sharp_corners([_work(track)], 5.0) == []
    assert sum(t.length for t in tracks) >= 0.95 * sum(t.length for t in whole)
