"""Tests of agriplan.coverage.planner / cell_plan: properties on random fields, bad inputs."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from shapely.geometry import MultiPoint, Point, Polygon, box

from agriplan.coverage import CoverageOptions, plan_cell, plan_coverage
from agriplan.coverage.drivable import sharp_corners
from agriplan.coverage.types import ABLine, SegmentKind, TrackRole
from agriplan.errors import InfeasiblePlanError, InvalidFieldError, InvalidInputError
from agriplan.geo.field import Field
from agriplan.machine import Machine

from .checks import (
    assert_covers,
    assert_curvature,
    assert_path_continuous,
    assert_tracks_once,
    outside_area,
)

MACHINE = Machine(width_m=3.0, turn_radius_m=5.0)


def _convex(seed: int, bend: float) -> Polygon:
    """A random convex polygon about 250-450 m across; ``bend`` pushes edge midpoints inwards
    by that share of their distance to the centroid (a nearly convex field)."""
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(200, 320), rng.uniform(150, 220)
    t = np.sort(rng.uniform(0, 2 * np.pi, rng.integers(4, 8)))
    hull = MultiPoint(np.column_stack([a * np.cos(t), b * np.sin(t)])).convex_hull
    c = np.asarray(hull.exterior.coords)[:-1]
    if bend <= 0:
        return hull
    mids = 0.5 * (c + np.roll(c, -1, axis=0))
    centre = np.asarray(hull.centroid.coords[0])
    mids = mids + (centre - mids) * bend
    pts = np.empty((2 * len(c), 2))
    pts[0::2], pts[1::2] = c, mids
    return Polygon(pts)


def _obtuse_enough(poly: Polygon) -> bool:
    """No corner sharper than 60 degrees (a forward machine cannot work into a sharp tip)."""
    xy = np.asarray(poly.exterior.coords)[:-1]
    v1 = np.roll(xy, 1, axis=0) - xy
    v2 = np.roll(xy, -1, axis=0) - xy
    cos = (v1 * v2).sum(1) / (np.hypot(*v1.T) * np.hypot(*v2.T))
    return bool((np.degrees(np.arccos(np.clip(cos, -1, 1))) >= 60).all())


def _sliver(poly: Polygon) -> bool:
    """Narrower than two headlands and a turn: see the known-limitation test below."""
    return poly.buffer(-(3 * MACHINE.width_m + 2 * MACHINE.turn_radius_m)).is_empty


@pytest.mark.xfail(
    strict=True,
    reason="known limitation: a strip 450 m long tapering from 29 to 14 m gets headland passes "
    "round it and its inside in cells; at its ends the passes turn on arcs of radius R, and "
    "the tips beyond the outer arcs and the crescents between nested arcs leave about 80 m2 "
    "unworked (coverage 0.992)",
)
def test_tapering_sliver_is_covered() -> None:
    poly = _convex(902, 0.0)  # 450 m long, 14-29 m wide
    assert _sliver(poly) and _obtuse_enough(poly)
    assert_covers(plan_coverage(Field(poly), MACHINE), ratio=0.995)


def test_a_tapering_sliver_gets_passes_round_it_when_its_cell_falls_short() -> None:
    # its one-cell plan leaves the narrow end out of the W-area; cut into cells with headlands
    # round each, the cells' meeting ends left about 240 m2 unworked (coverage 0.974) and the
    # route kept four sharp corners
    poly = _convex(902, 0.0)
    plan = plan_coverage(Field(poly), MACHINE)
    assert "cells:rings" in plan.strategy
    assert_covers(plan, ratio=0.99)
    for a, b in zip(plan.segments, plan.segments[1:], strict=False):
        assert math.dist(a.geometry.coords[-1], b.geometry.coords[0]) < 1e-6
    # one place at the narrow end where the machine stops to turn (no arc of radius R fits)
    assert len(sharp_corners(list(plan.segments), MACHINE.turn_radius_m)) <= 1


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.integers(0, 100_000), st.sampled_from([0.0, 0.002]), st.booleans())
@example(seed=378, bend=0.0, reverse=False)  # an extra headland pass once split the W-area
def test_random_fields_are_covered_safely(seed: int, bend: float, reverse: bool) -> None:
    poly = _convex(seed, bend)
    if not _obtuse_enough(poly) or _sliver(poly):
        return
    machine = MACHINE.with_(can_reverse=reverse)
    plan = plan_coverage(Field(poly), machine)
    assert len(plan.cells) == 1
    assert_covers(plan, ratio=0.995)
    assert_tracks_once(plan)
    assert_path_continuous(plan.segments)
    assert_curvature(plan)
    assert sharp_corners(plan.segments, machine.turn_radius_m) == []  # work passes too
    m = plan.metrics
    assert m.coverage_ratio == pytest.approx(m.covered_area_m2 / m.field_area_m2)
    assert m.total_length_m == pytest.approx(m.working_length_m + m.nonworking_length_m)


def test_rectangle_plan_is_complete_and_reports_strategy() -> None:
    plan = plan_coverage(Field(box(0, 0, 240, 160)), MACHINE)
    assert_covers(plan, ratio=0.995)
    assert_path_continuous(plan.segments)
    assert plan.strategy in {"exact", "ortools", "geometric"}
    cp = plan.cell_plans[0]
    assert cp.strategy.value == plan.strategy
    assert cp.cost == pytest.approx(min(cp.strategy_costs.values()))
    # the direction is parallel to an edge of the rectangle
    assert min(abs(math.sin(plan.angle_rad)), abs(math.cos(plan.angle_rad))) < 1e-9


def test_skipping_tracks_beats_plain_boustrophedon() -> None:
    """2R > width: the ordering skips tracks instead of looping into every neighbour."""
    from agriplan.coverage.direction import Direction
    from agriplan.coverage.graph import build_track_graph
    from agriplan.coverage.layout import make_layout as _layout
    from agriplan.coverage.ordering import OrderProblem, solve_best, solve_boustrophedon

    cell = box(0, 0, 200, 90)
    lay = _layout(cell, cell, MACHINE, CoverageOptions(), Direction(0.0), 3, True)
    g = build_track_graph(lay.tracks.lines, lay.cell, MACHINE, CoverageOptions().objective)
    zero = np.zeros(g.cost.shape[0])
    p = OrderProblem(g.cost, zero, zero)
    best, _ = solve_best(p, exact_max_tracks=12, time_limit_s=0.1)
    base = solve_boustrophedon(p)
    assert best.cost < 0.85 * base.cost
    jumps = [abs(a // 2 - b // 2) for a, b in zip(best.nodes, best.nodes[1:], strict=False)]
    assert max(jumps) >= 2


@pytest.mark.parametrize("work", ["harvest", "spray", "plough"])
def test_work_kind_decides_when_headlands_are_worked(work: str) -> None:
    plan = plan_coverage(Field(box(0, 0, 200, 120)), MACHINE, CoverageOptions(work=work))
    roles = [plan.tracks[s.track].role for s in plan.segments if s.kind is SegmentKind.WORK]
    first = roles.index(TrackRole.WORKING)
    last = len(roles) - 1 - roles[::-1].index(TrackRole.WORKING)
    if work == "plough":
        assert all(r is TrackRole.WORKING for r in roles[: last + 1])
        assert roles[-1] is TrackRole.HEADLAND
    else:
        assert all(r is TrackRole.HEADLAND for r in roles[:first])
        assert roles[0] is TrackRole.HEADLAND and roles[-1] is TrackRole.WORKING


def test_entry_and_exit_points_are_honoured() -> None:
    opts = CoverageOptions(entry=(10.0, 10.0), exit=(190.0, 110.0))
    plan = plan_coverage(Field(box(0, 0, 200, 120)), MACHINE, opts)
    assert plan.start.distance(Point(10, 10)) < 1e-6
    assert plan.end.distance(Point(190, 110)) < 1e-6
    assert_path_continuous(plan.segments)


def test_fixed_angle_edge_and_ab_line() -> None:
    field = Field(Polygon([(0, 0), (200, 0), (230, 120), (-20, 120)]))
    plan = plan_coverage(field, MACHINE, CoverageOptions(angle_rad=math.radians(30)))
    assert plan.angle_rad == pytest.approx(math.radians(30))
    plan = plan_coverage(field, MACHINE, CoverageOptions(edge=1))
    assert plan.angle_rad == pytest.approx(math.atan2(120, 30))
    ab = ABLine.from_points((0.0, 7.0), (10.0, 7.0))
    plan = plan_coverage(field, MACHINE, CoverageOptions(ab_line=ab, headland_all_around=False))
    ys = sorted({round(t.line.coords[0][1], 6) for t in plan.tracks if t.role is TrackRole.WORKING})
    inner = np.array(ys[1:-1])
    assert np.allclose((inner - 7.0) / 3.0, np.round((inner - 7.0) / 3.0), atol=1e-6)


def test_objectives_trade_off() -> None:
    field = Field(Polygon([(0, 0), (260, 0), (300, 140), (-30, 160)]))
    plans = {
        o: plan_coverage(field, MACHINE, CoverageOptions(objective=o))
        for o in ("manoeuvres", "nonworking")
    }
    assert plans["manoeuvres"].metrics.turns <= plans["nonworking"].metrics.turns + 2
    assert (
        plans["nonworking"].metrics.nonworking_length_m
        <= plans["manoeuvres"].metrics.nonworking_length_m * 1.05
    )


def test_a_cell_past_its_deadline_tries_no_alternative(monkeypatch) -> None:
    # a small cell whose best direction is not its longest edge also plans along that edge;
    # with effort_s long spent it keeps the configuration it planned first
    from agriplan.coverage import cell_plan as cell_plan_module

    routes: list[int] = []
    real = cell_plan_module.build_route

    def counted(*args, **kwargs):  # type: ignore[no-untyped-def]
        routes.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(cell_plan_module, "build_route", counted)
    cell = Polygon([(24.2, 1.1), (-3.5, 23.0), (-18.0, -23.5), (-6.0, -31.5), (17.6, -29.6)])
    counts = {}
    for effort in (None, 1e-6):
        routes.clear()
        cp = plan_cell(cell, MACHINE, CoverageOptions(effort_s=effort))
        counts[effort] = len(routes)
        plan = plan_coverage(Field(cell), MACHINE, CoverageOptions(effort_s=effort))
        assert_covers(plan, 0.9)  # a 0.2 ha field: its corners weigh
        assert_path_continuous(cp.segments)
    assert counts[1e-6] < counts[None]


def test_field_narrower_than_width() -> None:
    with pytest.raises(InvalidFieldError, match="narrower than one working width"):
        plan_coverage(Field(box(0, 0, 100, 2.5)), MACHINE)


def test_no_turn_fits() -> None:
    with pytest.raises(InfeasiblePlanError, match="no turn of radius 30 m fits"):
        plan_coverage(Field(box(0, 0, 200, 40)), Machine(width_m=3.0, turn_radius_m=30.0))


def test_manoeuvres_that_leave_the_field_are_replaced_unless_outside_is_allowed() -> None:
    # 30 m wide: a 12 m implement turning on 6 m has no manoeuvre that fits at the ends
    field, machine = Field(box(0, 0, 200, 30)), Machine(width_m=12.0, turn_radius_m=6.0)

    def outside(plan) -> float:  # oracle: the implement's sweep of every segment, from shapely
        swept = shapely.union_all(
            [s.geometry.buffer(6.0, cap_style="flat") for s in plan.segments if s.length_m > 0]
        )
        return swept.difference(field.boundary).area

    loose = plan_coverage(field, machine, CoverageOptions(allow_outside=True))
    assert outside(loose) > 1.0
    assert loose.metrics.outside_area_m2 == pytest.approx(outside(loose), rel=0.05)
    t0 = time.perf_counter()
    safe = plan_coverage(field, machine)  # the misfit manoeuvres driven as safe transits
    wall = time.perf_counter() - t0
    assert 0.8 * wall <= safe.metrics.planning_time_s <= wall  # both planners' time counted
    assert outside(safe) < 0.05
    assert safe.metrics.sharp_corners == 0
    assert safe.metrics.coverage_ratio > 0.9
    with pytest.raises(InvalidInputError, match="allow_outside must be true or false"):
        CoverageOptions(allow_outside="yes")  # type: ignore[arg-type]


def test_a_field_neither_planner_can_plan_safely_is_refused_with_both_reasons(monkeypatch):
    import agriplan.coverage.multicell as multicell

    def no_safe_plan(*args, **kwargs):
        raise InfeasiblePlanError("a neck narrower than the implement")

    monkeypatch.setattr(multicell, "plan_multicell", no_safe_plan)
    field, machine = Field(box(0, 0, 200, 30)), Machine(width_m=12.0, turn_radius_m=6.0)
    with pytest.raises(
        InfeasiblePlanError,
        match=r"sweep [0-9.]+ m² outside.*transits instead: a neck narrower.*radius below 6 m"
        r".*reverse.*headland_passes=\d+",
    ) as caught:
        plan_coverage(field, machine)
    assert isinstance(caught.value.__cause__, InfeasiblePlanError)


@pytest.mark.parametrize("ccw", [True, False])
def test_edge_numbers_refer_to_the_boundary_as_given(ccw: bool) -> None:
    pts = [(0, 0), (0, 60), (150, 60), (150, 0)]  # clockwise: edge 0 is the west side
    if ccw:
        pts = pts[::-1]  # (150, 0) -> (150, 60) -> (0, 60) -> (0, 0): edge 0 is the east side
    plan = plan_coverage(Field(Polygon(pts)), MACHINE, CoverageOptions(edge=0))
    assert abs(math.sin(plan.angle_rad)) == pytest.approx(1.0)  # tracks run north-south
    plan = plan_coverage(Field(Polygon(pts)), MACHINE, CoverageOptions(edge=1))
    assert abs(math.sin(plan.angle_rad)) == pytest.approx(0.0, abs=1e-9)  # east-west


def test_entry_outside_the_field() -> None:
    with pytest.raises(InvalidInputError, match=r"entry point .* is outside the field"):
        plan_coverage(Field(box(0, 0, 100, 100)), MACHINE, CoverageOptions(entry=(-50.0, 3.0)))


def test_bad_options_list_valid_choices() -> None:
    with pytest.raises(InvalidInputError, match="choose one of harvest, plough, spray"):
        CoverageOptions(work="mow")
    with pytest.raises(InvalidInputError, match="at most one of angle, edge and AB line"):
        CoverageOptions(angle_rad=0.1, edge=2)
    with pytest.raises(InvalidInputError, match="unknown edge types"):
        CoverageOptions(edge_costs={"p9": 1.0})
    with pytest.raises(InvalidInputError, match="edge 9 does not exist"):
        plan_coverage(Field(box(0, 0, 100, 100)), MACHINE, CoverageOptions(edge=9))


def test_plan_cell_with_region_and_pose_entry() -> None:
    from agriplan.coverage.types import Pose

    cell = box(0, 0, 150, 100)
    cp = plan_cell(cell, MACHINE, region=box(-20, -20, 170, 120), entry=Pose(5.0, 50.0, 0.0))
    assert cp.segments[0].geometry.coords[0] == pytest.approx((5.0, 50.0))
    assert cp.segments[0].start_heading == pytest.approx(0.0)
    assert_path_continuous(cp.segments)


def test_non_convex_field_goes_to_cells() -> None:
    u_shape = Polygon(
        [(0, 0), (300, 0), (300, 200), (200, 200), (200, 60), (100, 60), (100, 200), (0, 200)]
    )
    plan = plan_coverage(Field(u_shape), MACHINE, CoverageOptions(angle_rad=0.0))
    assert len(plan.cells) >= 2


def test_entry_and_exit_areas() -> None:
    i_area = box(0, 0, 30, 30)
    o_area = box(170, 90, 200, 120)
    plan = plan_coverage(
        Field(box(0, 0, 200, 120)), MACHINE, CoverageOptions(entry=i_area, exit=o_area)
    )
    assert i_area.buffer(1e-6).contains(plan.start)
    assert o_area.buffer(1e-6).contains(plan.end)


def test_p5_override_is_the_cost_of_entering_the_w_area() -> None:
    field = Field(box(0, 0, 200, 120))
    plain = plan_coverage(field, MACHINE, CoverageOptions(angle_rad=0.0)).cell_plans[0]
    zero = plan_coverage(field, MACHINE, CoverageOptions(angle_rad=0.0, edge_costs={"p5": 0.0}))
    huge = plan_coverage(field, MACHINE, CoverageOptions(angle_rad=0.0, edge_costs={"p5": 1e5}))
    assert zero.cell_plans[0].cost <= plain.cost + 1e-6
    # the entry edge now costs 1e5 whatever track is entered first
    assert huge.cell_plans[0].cost == pytest.approx(zero.cell_plans[0].cost + 1e5)


def test_an_arm_the_one_cell_plan_leaves_out_is_planned_as_a_cell_of_its_own() -> None:
    # a 6 m wide dead-end arm along the tracks: one cell for the direction search, but the
    # W-area keeps only its largest piece, so the one-cell plan leaves the arm unworked; a
    # machine that may reverse can work the arm (in along a track, back out)
    machine = Machine(width_m=3.0, turn_radius_m=5.0, can_reverse=True)
    arm = box(-60, 20, 0.5, 26)
    field = Field(box(0, 0, 120, 80).union(arm))
    one_cell = plan_cell(field.boundary, machine)
    work = [s.geometry for s in one_cell.segments if s.kind is SegmentKind.WORK]
    sweep = shapely.union_all(shapely.buffer(work, 1.5, cap_style="flat"))
    assert sweep.intersection(arm).area < 0.5 * arm.area
    # 2 s, not the default 1.7 s aim: on a loaded machine the mending of the arm's sharp
    # corner is sometimes cut short within the default
    plan = plan_coverage(field, machine, CoverageOptions(effort_s=2.0))
    work = [s.geometry for s in plan.segments if s.kind is SegmentKind.WORK]
    sweep = shapely.union_all(shapely.buffer(work, 1.5, cap_style="flat"))
    assert sweep.intersection(arm).area > 0.9 * arm.area
    assert plan.metrics.coverage_ratio > 0.985
    # nothing outside but the chords of sampled arcs (the multi-cell safety check's tolerance)
    assert plan.metrics.outside_area_m2 < 0.5
    assert all(
        math.dist(a.geometry.coords[-1], b.geometry.coords[0]) < 1e-6
        for a, b in zip(plan.segments, plan.segments[1:], strict=False)
    )
    assert plan.metrics.sharp_corners == len(sharp_corners(plan.segments, 5.0)) == 0


def test_a_dead_end_arm_a_forward_machine_cannot_turn_in_is_given_up_not_driven() -> None:
    # the same arm: going forward, no turn of R = 5 m fits in it, so any work in it ends in a
    # turn on the spot; the plan leaves it and stays drivable
    machine = Machine(width_m=3.0, turn_radius_m=5.0)
    arm = box(-60, 20, 0.5, 26)
    field = Field(box(0, 0, 120, 80).union(arm))
    plan = plan_coverage(field, machine)
    assert sharp_corners(plan.segments, 5.0) == []
    assert plan.metrics.sharp_corners == 0
    work = [s.geometry for s in plan.segments if s.kind is SegmentKind.WORK]
    sweep = shapely.union_all(shapely.buffer(work, 1.5, cap_style="flat"))
    rest = field.boundary.difference(arm)
    assert sweep.intersection(rest).area > 0.98 * rest.area
    assert plan.metrics.outside_area_m2 < 0.5


def test_without_deadlines_a_field_gets_the_same_plan_on_every_run(monkeypatch):
    # a concave field planned in cells; a slow machine is imitated by a clock that runs ten
    # times as fast, which would cut the fall-backs short if the plan had deadlines
    import shapely

    from agriplan.coverage import multicell

    field = Field(shapely.union_all([box(0, 0, 60, 60), box(59, 19, 69, 41), box(68, 0, 128, 60)]))
    machine = Machine(width_m=3.0, turn_radius_m=5.0)
    options = CoverageOptions(effort_s=None)
    first = plan_coverage(field, machine, options)
    real = time.perf_counter
    monkeypatch.setattr(multicell.time, "perf_counter", lambda: 10.0 * real())
    again = plan_coverage(field, machine, options)
    assert [s.geometry.wkb for s in again.segments] == [s.geometry.wkb for s in first.segments]
    assert again.strategy == first.strategy


@pytest.mark.parametrize("effort", [0.0, -1.0, float("nan"), float("inf"), "2"])
def test_an_effort_that_is_not_a_positive_number_of_seconds_is_refused(effort):
    with pytest.raises(InvalidInputError, match="effort_s must be a number of seconds > 0"):
        CoverageOptions(effort_s=effort)  # type: ignore[arg-type]


@pytest.mark.parametrize("share", [-0.1, 1.5, float("nan"), "1", True])
def test_an_end_overlap_outside_zero_to_one_is_refused(share):
    with pytest.raises(InvalidInputError, match="end_overlap must be a share between 0 and 1"):
        CoverageOptions(end_overlap=share)  # type: ignore[arg-type]


def test_less_end_overlap_ends_tracks_nearer_and_stays_safe():
    # ends leaning tan = 35/60 from the tracks' normal: every track crosses them obliquely
    field = Field(Polygon([(0, 0), (150, 0), (185, 60), (35, 60)]))
    machine = Machine(width_m=3.0, turn_radius_m=5.0)
    t = 35.0 / 60.0
    shift = 9.0 * math.hypot(1.0, t)  # three passes: the W-area's ends lie 9 m inside
    plans = {
        share: plan_coverage(
            field, machine, CoverageOptions(end_overlap=share, angle_rad=0.0, headland_passes=3)
        )
        for share in (1.0, 0.5)
    }

    def ends(plan):
        out = {}
        for track in plan.tracks:
            if track.role is TrackRole.WORKING:
                (x0, y0), (x1, _) = track.line.coords[0], track.line.coords[-1]
                out[round(y0, 6)] = (min(x0, x1), max(x0, x1))
        return out

    full, half = ends(plans[1.0]), ends(plans[0.5])
    assert full.keys() == half.keys()
    straight = 0
    for y, (a, b) in full.items():
        assert a - 1e-9 <= half[y][0] < half[y][1] <= b + 1e-9
        if not 20.0 <= y <= 40.0:
            continue  # the ends of the outer tracks meet the W-area's rounded corners
        # (to a centimetre across the strip: its extent leaves out slivers along its edges)
        if b == pytest.approx(150.0 + t * (y + 1.5) - shift, abs=0.01):
            assert half[y][1] == pytest.approx(150.0 + t * y - shift, abs=1e-3)
            straight += 1
        if a == pytest.approx(t * (y - 1.5) + shift, abs=0.01):
            assert half[y][0] == pytest.approx(t * y + shift, abs=1e-3)
            straight += 1
    assert straight == 2 * sum(20.0 <= y <= 40.0 for y in full) >= 12
    assert plans[0.5].metrics.overlap_area_m2 < plans[1.0].metrics.overlap_area_m2
    assert outside_area(plans[0.5]) <= 1e-4 * field.boundary.area  # chords of sampled arcs


def test_options_survive_pickling_for_worker_processes():
    import pickle

    options = CoverageOptions(
        edge_costs={"p3": 2.0}, end_overlap=0.5, effort_s=None, entry=(1.0, 2.0), work="plough"
    )
    again = pickle.loads(pickle.dumps(options))
    assert again == options
    assert dict(again.edge_costs) == {"p3": 2.0}
    with pytest.raises(TypeError):
        again.edge_costs["p3"] = 1.0  # type: ignore[index]  # still read-only
