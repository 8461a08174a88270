"""Headland passes round the whole field, and the cells inside them (agriplan.coverage.rings)."""

from __future__ import annotations

import math

import pytest
import shapely
import shapely.affinity
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st
from shapely.geometry import LinearRing, LineString, Polygon, box

from agriplan.coverage.cell_plan import plan_cell
from agriplan.coverage.drivable import sharp_corners
from agriplan.coverage.multicell import plan_multicell
from agriplan.coverage.rings import field_rings, inner_area, ring_plan
from agriplan.coverage.transit import transit_graph
from agriplan.coverage.types import CoverageOptions, Objective, Segment, SegmentKind
from agriplan.geo import Field
from agriplan.machine import Machine

from .checks import assert_path_continuous, covered_ratio, max_curvature, outside_area

FORWARD = Machine(width_m=3.0, turn_radius_m=5.0)


def _as_segment(ring: LineString) -> Segment:
    return Segment(SegmentKind.WORK, ring, 0.0, 0.0, True)


@st.composite
def star_fields(draw) -> Polygon:
    """Star-shaped fields of 5 to 9 rays, 45 to 75 m long: often non-convex."""
    n = draw(st.integers(5, 9))
    radii = draw(st.lists(st.floats(45.0, 75.0), min_size=n, max_size=n))
    return Polygon(
        [
            (r * math.cos(2 * math.pi * k / n), r * math.sin(2 * math.pi * k / n))
            for k, r in enumerate(radii)
        ]
    )


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(star_fields())
def test_rings_keep_the_implement_inside_and_nest_at_one_width(field: Polygon) -> None:
    rings = field_rings(field, FORWARD, 3)
    assert rings
    for ring in rings:
        assert ring.is_closed
        assert LinearRing(ring.coords).is_ccw
        # the implement's strip stays inside the field ...
        strip = ring.buffer(1.5, cap_style="flat")
        assert strip.difference(field).area < 1e-6 * field.area
        # ... and the pass is one a machine of radius R can follow, up to the guidance
        # tolerance at a concave kink (sharp_corners' own allowance)
        assert sharp_corners([_as_segment(ring)], FORWARD.turn_radius_m) == []
    # the outermost pass runs half a width in from the border where it is nearest
    depth = float(shapely.distance(field.exterior, shapely.points(rings[0].coords)).min())
    assert abs(depth - 1.5) < 1e-3


def test_a_rectangle_gets_one_pass_per_width_and_its_inside_is_what_they_leave() -> None:
    field = box(0, 0, 120, 80)
    rings = field_rings(field, FORWARD, 3)
    assert len(rings) == 3
    for k, ring in enumerate(rings):
        # straight sides at (k + 0.5) widths, corners rounded with the turning radius
        d = shapely.distance(field.exterior, shapely.points(ring.coords))
        assert abs(float(d.min()) - (k + 0.5) * 3) < 1e-6
        assert max_curvature(_as_segment(ring)) <= 1.0 / 5.0 * (1 + 1e-6)
    parts = inner_area(field, rings, FORWARD)
    assert len(parts) == 1
    inside = parts[0]
    strips = shapely.union_all([ring.buffer(1.5, cap_style="flat") for ring in rings])
    assert inside.intersection(strips).area < 1e-3
    # the inside reaches 9 m (three widths) from the border, less the rounded corners
    core = box(9, 9, 111, 71)
    assert inside.difference(core).area < 1e-3
    assert inside.area > core.area - 4 * 40.0


def test_a_field_pinched_by_a_neck_gets_passes_round_each_part_one_part_after_the_other() -> None:
    # two squares joined by a 16 m neck: three passes need 2 * (2.5 * 3 + 5) = 25 m, so the
    # passes split at the neck from the first on
    field = box(0, 0, 80, 80).union(box(80, 32, 110, 48)).union(box(110, 0, 170, 80))
    rings = field_rings(field, FORWARD, 3)
    left, right = box(-1, -1, 80, 81), box(110, -1, 171, 81)
    sides = [
        "left"
        if left.contains(Polygon(r.coords))
        else "right"
        if right.contains(Polygon(r.coords))
        else "both"
        for r in rings
    ]
    assert "both" not in sides[1:]
    # the parts come one after the other, the larger (left: 80 m) first
    first_right = sides.index("right")
    assert all(s == "right" for s in sides[first_right:])
    assert sides[:first_right] and set(sides[:first_right]) <= {"left", "both"}


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.floats(60.0, 90.0),
    st.floats(45.0, 55.0),
    st.floats(15.0, 35.0),
    st.floats(12.0, 20.0),
    st.floats(0.0, math.pi),
)
# an obstacle's corner about two offsets and two radii from the border: mitred, the third
# pass's core ran a spike down to the border's, and the pass came to a point there or merged
@example(60.0, 45.0, 32.0, 17.0, 1.0)
@example(60.0, 45.0, 33.0, 16.0, 1.0)
def test_passes_round_an_obstacle_keep_off_it_and_are_drivable(
    x: float, y: float, length: float, width: float, turn: float
) -> None:
    obstacle = shapely.affinity.rotate(
        box(x - 0.5 * length, y - 0.5 * width, x + 0.5 * length, y + 0.5 * width),
        turn,
        "centroid",
        use_radians=True,
    )
    region = Polygon(box(0, 0, 150, 100).exterior, [obstacle.exterior])
    rings = field_rings(region, FORWARD, 3)
    # the passes along the border enclose the obstacle too, and most of the field
    around = [
        r
        for r in rings
        if Polygon(r.coords).contains(obstacle) and Polygon(r.coords).area < 0.5 * region.area
    ]
    assert len(around) == 3  # one per width, like the passes along the border
    for k, ring in enumerate(around):
        assert ring.is_closed
        # the nearest first, a width further out each: the implement clears the obstacle,
        # and runs along its sides (a little wider where the rounded corners take them up)
        gap = float(shapely.distance(obstacle, shapely.points(ring.coords)).min())
        assert (k + 0.5) * 3.0 - 1e-3 <= gap <= (k + 0.5) * 3.0 + 0.25
        assert sharp_corners([_as_segment(ring)], FORWARD.turn_radius_m) == []
    # the cells inside leave room for the obstacle's passes
    for part in inner_area(region, rings, FORWARD):
        strips = shapely.union_all([r.buffer(1.5, cap_style="flat") for r in around])
        assert part.intersection(strips).area < 1e-3
        assert part.intersection(obstacle).area < 1e-6


@st.composite
def star_fields_with_a_pond(draw) -> Polygon:
    """A star field (:func:`star_fields`) with a 4- to 7-sided obstacle 3 to 10 m across
    somewhere near its middle (kept at least 1 m inside)."""
    field = draw(star_fields())
    m = draw(st.integers(4, 7))
    size = draw(st.floats(3.0, 10.0))
    cx, cy = draw(st.floats(-25.0, 25.0)), draw(st.floats(-25.0, 25.0))
    shrink = draw(st.lists(st.floats(0.6, 1.0), min_size=m, max_size=m))
    pond = Polygon(
        [
            (
                cx + size * f * math.cos(2 * math.pi * k / m),
                cy + size * f * math.sin(2 * math.pi * k / m),
            )
            for k, f in enumerate(shrink)
        ]
    )
    assume(field.contains(pond.buffer(1.0)))
    return Polygon(field.exterior, [pond.exterior])


@st.composite
def star_fields_with_a_round_pond(draw) -> Polygon:
    """A star field with a round obstacle 2 to 8 m in radius drawn with 128 chords."""
    field = draw(star_fields())
    centre = shapely.Point(draw(st.floats(-25.0, 25.0)), draw(st.floats(-25.0, 25.0)))
    pond = centre.buffer(draw(st.floats(2.0, 8.0)), quad_segs=32)
    assume(field.contains(pond.buffer(1.0)))
    return Polygon(field.exterior, [pond.exterior])


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(star_fields_with_a_pond(), star_fields_with_a_round_pond()))
def test_passes_of_fields_with_a_pond_are_drivable_and_keep_the_implement_inside(
    region: Polygon,
) -> None:
    # the passes along the border and round the pond are rounded apart: rounded together,
    # where they ran under two turning radii apart one pinched the other (a sharp corner);
    # a pass round a small round pond, a circle tighter than R drawn with many short chords,
    # swings wide of it (no vertex turned enough to be rounded, and the pass kept circling)
    for ring in field_rings(region, FORWARD, 3):
        assert sharp_corners([_as_segment(ring)], FORWARD.turn_radius_m) == []
        # a pass may stray a few millimetres nearer than its offset (as in the test above)
        swept = shapely.buffer(ring, 1.5, cap_style="flat")
        assert swept.difference(region).area < 1e-6 * region.area


def test_passes_keep_off_an_obstacle_whose_corner_tips_run_along_its_sides() -> None:
    # a case where the tip a pass cuts at a corner ran along the obstacle's side: the overlay
    # went invalid, part of the rounding disc was lost and a pass crossed the corner
    obstacle = Polygon(
        [(4.97359, -1.50952), (-3.67228, -2.37597), (-1.93939, -19.66770), (6.70648, -18.80126)]
    )
    region = Polygon(box(-60, -50, 60, 50).exterior, [obstacle.exterior])
    for ring in field_rings(region, FORWARD, 3):  # (12 m2 swept over the obstacle before)
        assert ring.buffer(1.5, cap_style="flat").intersection(obstacle).area < 1e-4
        assert float(shapely.distance(ring, obstacle)) >= 1.5 - 1e-3


def test_passes_round_two_close_obstacles_merge_into_passes_round_both() -> None:
    # 20 m apart: a pass k widths out needs 2 ((k + 0.5) w + R) between them to go round
    # each alone (13 m, 19 m, 25 m): the first two do, the third goes round both
    a, b = box(40, 40, 60, 60), box(80, 40, 100, 60)
    region = Polygon(box(0, 0, 150, 100).exterior, [a.exterior, b.exterior])
    rings = field_rings(region, FORWARD, 3)
    around = [Polygon(r.coords) for r in rings if Polygon(r.coords).area < 0.5 * region.area]
    alone = [p for p in around if p.contains(a) != p.contains(b)]
    both = [p for p in around if p.contains(a) and p.contains(b)]
    assert len(alone) == 4 and len(both) == 1
    assert around.index(both[0]) == len(around) - 1  # driven once the passes round each are
    for ring in rings:  # no pass touches either obstacle with its implement
        assert ring.buffer(1.5, cap_style="flat").intersection(a.union(b)).area < 1e-6


def test_a_field_with_an_obstacle_is_planned_inside_passes_round_both() -> None:
    obstacle = box(60, 35, 90, 60)
    field = Field(box(0, 0, 160, 100), obstacles=(obstacle,))
    plan = plan_multicell(field, FORWARD)
    assert plan.strategy.endswith(("rings+exact", "rings+ortools", "rings+geometric"))
    # one headland band along the border and one round the obstacle, which it encloses
    bands = [h for h in plan.headlands if h.interiors]
    assert any(Polygon(h.interiors[0]).contains(obstacle) for h in bands)
    assert len(bands) >= 2
    # no slivers between neighbouring passes left as holes in them
    assert all(Polygon(h).area >= 9.0 for b in plan.headlands for h in b.interiors)
    for i, c in enumerate(plan.cells):
        for d in plan.cells[i + 1 :]:
            assert c.intersection(d).area < 1e-3


def test_corner_tips_too_small_for_a_track_are_not_inside() -> None:
    # a sharp corner (about 30 degrees): what the passes leave there is kept only where one
    # track and its turn ((2R + w) x w) would fit
    field = Polygon([(0, 0), (160, 0), (160, 90)])
    rings = field_rings(field, FORWARD, 3)
    parts = inner_area(field, rings, FORWARD)
    assert all(p.area >= (2 * 5.0 + 3.0) * 3.0 for p in parts)
    # the area inside the innermost pass, and the small parts it leaves between the passes
    inside = [p for p in parts if p.distance(Polygon(rings[-1].coords).exterior) < 1.5 + 1e-6]
    assert max(p.area for p in parts) == max(p.area for p in inside)


def _neck_field() -> Polygon:
    """Two squares joined by a neck 16 m wide and 8 m long: the third pass splits in two."""
    return shapely.union_all([box(0, 0, 60, 60), box(59, 22, 69, 38), box(68, 0, 128, 60)])


def test_a_small_part_left_between_the_passes_at_a_neck_is_worked() -> None:
    field = _neck_field()
    rings = field_rings(field, FORWARD, 3)
    small = [p for p in inner_area(field, rings, FORWARD) if p.area < (2 * 5.0 + 3.0) ** 2]
    assert len(small) == 1  # at the neck, between the two parts' inner passes
    plan = plan_multicell(Field(boundary=field), FORWARD, CoverageOptions(effort_s=None))
    assert "rings" in plan.strategy
    worked = shapely.union_all(
        [
            s.geometry.buffer(1.5, cap_style="flat")
            for s in plan.segments
            if s.kind is SegmentKind.WORK
        ]
    )
    assert small[0].intersection(worked).area > 0.99 * small[0].area
    assert sharp_corners(plan.segments, 5.0) == []
    assert outside_area(plan) < 0.05


def test_small_parts_the_machine_cannot_drive_into_are_left_out() -> None:
    # the tips between the passes at the sharp corners of a triangle: tracks there could not
    # turn, so they are left unworked rather than planned with places the machine cannot drive
    field = Polygon([(0, 0), (220, 0), (120, 50), (40, 60)])
    rings = field_rings(field, FORWARD, 3)
    small = [p for p in inner_area(field, rings, FORWARD) if p.area < (2 * 5.0 + 3.0) ** 2]
    assert len(small) >= 2
    plan = plan_multicell(Field(boundary=field), FORWARD, CoverageOptions(effort_s=None))
    assert "rings" in plan.strategy
    assert sharp_corners(plan.segments, 5.0) == []
    assert outside_area(plan) < 0.05


_NOTCHED = (
    "POLYGON ((-33.9 214.1, 6.4 245.5, -26.2 259.4, -5 309.1, 30.8 293.8, 11.9 249.7, "
    "116.9 331.2, 144.6 295.7, 53.3 224.7, 66.7 214.8, 102.6 257.6, 114.3 247.9, 79 205.7, "
    "95.5 193.7, 69.3 157.9, 50.6 171.7, 46 166.3, 34.3 176, 38.2 180.8, 22.8 192, "
    "38.3 213.1, -6.3 178.5, -33.9 214.1))"
)


def test_passes_keep_their_offset_next_to_rounded_concave_corners() -> None:
    # a field of arms and notches: the arcs rounding its concave corners are drawn as chords,
    # which tilted the straight piece after one 1.7 cm towards the boundary (1.1 m2 outside;
    # the plan was refused as unsafe)
    field = shapely.from_wkt(_NOTCHED)
    rings = field_rings(field, FORWARD, 3)
    assert len(rings) >= 3
    for ring in rings:
        assert ring.distance(field.exterior) > 1.5 - 0.005
        assert shapely.buffer(ring, 1.5, cap_style="flat").difference(field).area < 1e-3
    pond = shapely.Point(44.74, 190.46).buffer(2.5)
    plan = plan_multicell(
        Field(boundary=field, obstacles=(pond,)), FORWARD, CoverageOptions(effort_s=None)
    )
    assert outside_area(plan) < 0.5


@pytest.mark.parametrize("bend_m", [0.5, 1.0, 2.0])
def test_passes_round_a_finely_drawn_tight_concave_bend_as_a_corner(bend_m: float) -> None:
    # an L whose inner corner is a quarter circle of radius bend_m drawn with 64 chords: the
    # outer pass followed it on radius bend_m + w/2 (under R), yet no vertex turned enough
    # to be seen as a corner (a register parcel's border drawn like this kept a sharp corner)
    ell = box(0, 0, 120, 50).union(box(0, 0, 50, 120))
    notch = box(50, 50, 50 + bend_m, 50 + bend_m).difference(
        shapely.Point(50 + bend_m, 50 + bend_m).buffer(bend_m, quad_segs=64)
    )
    field = ell.union(notch)
    field = Polygon(field.exterior)
    assert len(field.exterior.coords) > 60  # the bend is drawn finely
    rings = field_rings(field, FORWARD, 3)
    assert rings
    for ring in rings:
        assert sharp_corners([_as_segment(ring)], FORWARD.turn_radius_m) == []
        assert ring.distance(field.exterior) > 1.5 - 0.005


@pytest.mark.parametrize(("gap_m", "turn_deg"), [(12.0, 0.0), (12.0, 10.0), (18.0, 10.0)])
def test_passes_between_the_border_and_a_near_obstacle_are_not_pinched(
    gap_m: float, turn_deg: float
) -> None:
    # a pentagonal obstacle gap_m from the border: the passes along the border and round the
    # obstacle at the same offset are under two turning radii apart; the rounding of one
    # pinched the other (a register parcel's border pass kept two sharp corners there)
    centre = (gap_m + 7.0, 40.0)
    angles = [math.radians(turn_deg + 72.0 * k) for k in range(5)]
    pond = Polygon([(centre[0] + 7 * math.cos(a), centre[1] + 7 * math.sin(a)) for a in angles])
    field = Polygon(box(0, 0, 100, 80).exterior, [pond.exterior])
    rings = field_rings(field, FORWARD, 3)
    assert len(rings) >= 4  # passes along the border and round the obstacle
    for ring in rings:
        assert sharp_corners([_as_segment(ring)], FORWARD.turn_radius_m) == []
        assert shapely.buffer(ring, 1.5, cap_style="flat").difference(field).area < 1e-3


def test_the_rings_are_worked_one_after_another_and_end_where_the_work_inside_starts() -> None:
    field = box(0, 0, 120, 80)
    rings = field_rings(field, FORWARD, 3)
    tg = transit_graph(field, 1.5)
    cp = ring_plan(rings, field, FORWARD, tg, Objective.NONWORKING, (60.0, 12.0))
    assert cp is not None
    assert_path_continuous(cp.segments)
    work = [s for s in cp.segments if s.kind is SegmentKind.WORK]
    assert abs(sum(s.length_m for s in work) - sum(r.length for r in rings)) < 1e-3
    # the lane changes between passes are drivable forward S-bends
    assert sharp_corners(cp.segments, 5.0) == []
    assert math.dist((cp.start.x, cp.start.y), (60.0, 1.5)) < 1e-3


def test_a_reversing_machine_works_the_corners_of_the_rings_square() -> None:
    field = box(0, 0, 120, 80)
    reversing = FORWARD.with_(can_reverse=True)
    rings = field_rings(field, reversing, 3)
    tg = transit_graph(field, 1.5)

    def corner_share(square: bool) -> float:
        cp = ring_plan(rings, field, reversing, tg, Objective.NONWORKING, (60.0, 12.0), square)
        assert cp is not None
        assert_path_continuous(cp.segments)
        swept = shapely.union_all(
            [s.geometry.buffer(1.5, cap_style="flat") for s in cp.segments if s.tool_on]
        )
        # nothing outside, and the reverse pieces are driven with the tool lifted
        assert swept.difference(field).area < 1e-3
        assert all(not s.tool_on for s in cp.segments if s.reverse)
        corners = shapely.union_all(
            [box(x, y, x + 9, y + 9) for x in (0, 111) for y in (0, 71)]
        )  # the four corner squares of the three passes
        return swept.intersection(corners).area / corners.area

    rounded, squared = corner_share(False), corner_share(True)
    assert rounded < 0.8  # tips and crescents left at every corner
    assert squared > 0.99


def test_a_cell_without_headlands_turns_and_sweeps_into_its_neighbours() -> None:
    # a parallelogram cell, its ends oblique to the tracks, in a region with room around it
    cell = Polygon([(20, 20), (100, 20), (110, 50), (30, 50)])
    region = box(0, 0, 130, 70)
    opts = CoverageOptions(headland_passes=0, angle_rad=0.0)
    cp = plan_cell(cell, FORWARD, opts, region=region)
    moves = [s for s in cp.segments if s.kind is not SegmentKind.WORK]
    assert moves and all(s.kind is SegmentKind.TURN for s in moves[1:])
    work = [
        s.geometry.buffer(1.5, cap_style="flat") for s in cp.segments if s.kind is SegmentKind.WORK
    ]
    swept = shapely.union_all(work)
    assert swept.intersection(cell).area > 0.995 * cell.area  # the oblique ends too
    assert swept.difference(region).area < 1e-6


def test_a_concave_field_is_planned_inside_passes_round_it_and_covers_more(monkeypatch) -> None:
    import agriplan.coverage.multicell as multicell

    # an L: cut in two cells, whose own headland rings would round the corners at the cut
    field = Field(box(0, 0, 150, 60).union(box(0, 0, 60, 140)))
    plan = plan_multicell(field, FORWARD, CoverageOptions(effort_s=None))
    assert "rings" in plan.strategy
    assert covered_ratio(plan) >= 0.985
    assert outside_area(plan) < 0.05
    assert_path_continuous(plan.segments)
    assert plan.metrics.sharp_corners == 0
    # the same field with headlands round each cell (and no second way tried) covers less
    monkeypatch.setattr(multicell, "RINGS_SOLIDITY", 0.0)
    monkeypatch.setattr(multicell, "GOOD_CELL_COVERAGE", 0.0)
    per_cell = plan_multicell(field, FORWARD, CoverageOptions(effort_s=None))
    assert "rings" not in per_cell.strategy
    assert covered_ratio(plan) > covered_ratio(per_cell) + 0.002


def test_the_area_inside_the_passes_is_cut_in_the_fields_own_directions() -> None:
    from agriplan.coverage.cells import decompose

    # a U: the passes round its corners, whose chords point every way; the cells inside are
    # swept along the field's edges
    field = box(0, 0, 160, 50).union(box(0, 0, 50, 130)).union(box(110, 0, 160, 130))
    rings = field_rings(field, FORWARD, 3)
    (inside,) = inner_area(field, rings, FORWARD)
    deco = decompose(inside, width_m=3.0, turn_radius_m=5.0, like=field)
    assert deco.n_cells >= 2
    for angle in deco.angles:
        if angle is not None:
            gap = math.degrees(angle) % 90.0
            assert min(gap, 90.0 - gap) < 0.5


@pytest.mark.parametrize(
    ("width", "radius", "wkt_text", "grid"),
    [
        # arcs of radius R = w/2: the strips swept along them fold over themselves
        (
            12.0,
            6.0,
            "POLYGON ((-461.7 -445.8, -411.2 -354.4, -405.2 -320.4, -412.2 -312.8, "
            "-402.3 -303.7, -392 -244.1, -345.3 -252.2, -351.5 -287.9, -305.5 -313.3, "
            "-398.1 -481, -461.7 -445.8))",
            0.0,
        ),
        # mending a sharp corner would take a transit through a neck narrower than the implement
        (
            12.0,
            6.0,
            "POLYGON ((-397.4 14.8, -424.8 127.5, -377.3 139, -376.2 186.5, -402.9 189.5, "
            "-394.3 264.3, -302.1 253.7, -310.7 178.9, -364 185.1, -365 142, -363.3 142.4, "
            "-335.9 29.7, -397.4 14.8))",
            0.0,
        ),
        # 12 m / R 6 m: the safety check cut strips folded over themselves (a GEOS error)
        (
            12.0,
            6.0,
            "POLYGON ((-119.3 361.7, -156.6 385.2, -154.4 388.7, -197.7 416.1, -175.2 451.6, "
            "-179.8 474.2, -158.1 478.7, -156.1 481.8, -152.9 479.7, -105.7 489.3, "
            "-137.1 544.5, -115 557.2, -83.2 501.2, -50.2 553.2, -12.9 529.6, -28.5 505, "
            "-24.2 505.9, -15.2 461.6, -55.9 453.2, -41.2 427.3, -56.4 418.5, -56 418.3, "
            "-97.6 352.7, -117.1 365.1, -119.3 361.7))",
            0.0,
        ),
        # 6 m / R 6 m: a piece of a cell cut at its concave vertices, turned into the track
        # frame, crossed itself (a GEOS error)
        (
            6.0,
            6.0,
            "POLYGON ((377.8 -11.4, 347.6 -7.1, 353.7 35.9, 383.9 31.6, 390.3 76, 424.4 71.1, "
            "405.6 -60.6, 371.5 -55.7, 377.8 -11.4))",
            0.0,
        ),
        # a field on a 0.1 m precision grid: its offsets would snap to the grid
        (
            3.0,
            5.0,
            "POLYGON ((-401.3 92.3, -353.2 33.5, -252.6 68.2, -246.6 -59.9, -321.5 -113.1, "
            "-395.6 -105.8, -420.9 -44.7, -420.2 -7.2, -462.2 51.9, -401.3 92.3))",
            0.1,
        ),
    ],
)
def test_fields_that_broke_the_planner_are_planned_safely(
    width: float, radius: float, wkt_text: str, grid: float
) -> None:
    from shapely import wkt

    from agriplan.coverage import plan_coverage

    polygon = wkt.loads(wkt_text)
    if grid:
        polygon = shapely.set_precision(polygon, grid)
    field = Field(polygon)
    plan = plan_coverage(field, Machine(width_m=width, turn_radius_m=radius))
    assert_path_continuous(plan.segments)
    assert outside_area(plan) < 0.5 * max(field.area_ha, 1.0)
    assert covered_ratio(plan) > 0.9
