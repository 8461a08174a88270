"""Tests of agriplan.coverage.headlands and agriplan.coverage.graph."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon, box

from agriplan.coverage.graph import INFEASIBLE_COST, build_track_graph, turn_estimate
from agriplan.coverage.headlands import auto_headland_passes, end_edge_mask, make_headlands
from agriplan.coverage.tracks import layout_tracks
from agriplan.coverage.turns import candidates
from agriplan.coverage.types import Objective, Pose, Remainder
from agriplan.machine import Machine

M = Machine(width_m=3.0, turn_radius_m=5.0)


@pytest.mark.parametrize(("w", "r", "n"), [(3, 5, 3), (12, 6, 1), (6, 0, 1), (2, 9, 5)])
def test_auto_passes_fit_a_u_turn(w: float, r: float, n: int) -> None:
    assert auto_headland_passes(Machine(width_m=w, turn_radius_m=r)) == n
    assert n * w >= r + w / 2


def test_t_areas_at_track_ends_only() -> None:
    cell = box(0, 0, 200, 100)  # tracks along x: the left and right edges are ends
    mask = end_edge_mask(cell, 3.0, all_around=False)
    xy = np.asarray(cell.exterior.coords)
    vertical = np.abs(np.diff(xy[:, 0])) < 1e-9
    assert (mask == vertical).all()
    h = make_headlands(cell, M, 3, all_around=False)
    assert len(h.t_areas) == 2 and len(h.passes) == 6
    assert all(not p.closed for p in h.passes)
    # T-areas and W-area tile the cell up to the rounded corners; nothing leaves it
    for p in h.passes:
        assert p.line.buffer(1.5, cap_style="flat").difference(cell).area < 1e-6
    assert h.w_area.within(cell.buffer(1e-9))
    ring = make_headlands(cell, M, 3, all_around=True)
    assert len(ring.passes) == 3 and all(p.closed for p in ring.passes)
    lost = cell.area - ring.w_area.area - sum(t.area for t in ring.t_areas)
    assert 0 <= lost < 0.01 * cell.area


def test_slightly_bent_side_stays_a_side() -> None:
    bent = Polygon([(0, 0), (100, 0.05), (200, 0), (200, 100), (0, 100)])
    mask = end_edge_mask(bent, 3.0, all_around=False)
    assert mask.sum() == 2  # the two ends only


def test_turn_estimates_match_the_built_turns() -> None:
    for d in (3.0, 6.0, 10.0, 15.0):
        length, _, _ = turn_estimate(np.array([d]), np.array([0.0]), M)
        built = candidates(Pose(0, 0, 0), Pose(0, d, math.pi), 5.0, False)[0]
        assert length[0] == pytest.approx(built.length_m, rel=1e-9)
    rev = M.with_(can_reverse=True)
    for d in (1.5, 3.0, 6.0, 9.0):
        length, man, reach = turn_estimate(np.array([d]), np.array([0.0]), rev)
        built = candidates(Pose(0, 0, 0), Pose(0, d, math.pi), 5.0, True)[0]
        assert man[0] == 3 and length[0] == pytest.approx(built.length_m, rel=1e-9)
        # never longer than the bulb a forward-only machine would drive
        assert length[0] <= turn_estimate(np.array([d]), np.array([0.0]), M)[0][0] + 1e-9
        assert reach[0] == pytest.approx(max(0.0, built.sample(0.01)[:, 0].max()), abs=0.05)


def test_graph_edge_types_and_skips() -> None:
    cell = box(0, 0, 200, 60)
    h = make_headlands(cell, M, 3, all_around=True)
    lay = layout_tracks(h.w_area, cell, 3.0, Remainder.SHIFT)
    g = build_track_graph(lay.lines, cell, M, Objective.NONWORKING, {"p3": 1.0})
    # exit track 0 at its right end, enter track 1 / 2 at their right ends
    assert g.kind[0, 3] == "p2" and g.kind[0, 5] == "p3" and g.kind[0, 7] == "p4"
    assert g.kind[0, 2] == "p4"  # other end: a transit
    assert g.cost[0, 5] in (1.0, 1.0 + INFEASIBLE_COST)  # the override
    assert g.feasible[0, 9]  # four tracks apart = 12 m >= 2R: a U-turn fits
    assert not g.feasible[0, 3]  # a bulb into the neighbour does not fit 9 m of headland


def test_rings_turned_into_the_track_frame_match_rings_built_there() -> None:
    from shapely.geometry.polygon import orient

    from agriplan.coverage.direction import Direction
    from agriplan.coverage.layout import make_layout
    from agriplan.coverage.types import CoverageOptions

    cell = Polygon([(0, 0), (130, -10), (150, 70), (20, 90)])
    for angle in (0.0, 0.4, 1.9):
        lay = make_layout(cell, cell, M, CoverageOptions(), Direction(angle), 3, True)
        direct = make_headlands(orient(lay.frame.to_local(cell), 1.0), M, 3, all_around=True)
        assert len(lay.headlands.passes) == len(direct.passes) == 3
        # equal up to where the chords of the rounded corners fall (sagitta of R = 5 m arcs
        # in 32 chords per circle: 2.4 cm)
        for a, b in zip(lay.headlands.passes, direct.passes, strict=True):
            assert a.line.hausdorff_distance(b.line) < 0.025
        assert lay.headlands.w_area.symmetric_difference(direct.w_area).area < 0.01


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000))
def test_headland_passes_are_drivable_and_stay_inside_around_reflex_corners(seed: int) -> None:
    from shapely.geometry import LineString

    from agriplan.coverage.drivable import sharp_corners
    from agriplan.coverage.headlands import _pass_rings
    from agriplan.coverage.types import Segment, SegmentKind

    rng = np.random.default_rng(seed)
    angles = np.sort(rng.uniform(0, 2 * np.pi, 10))
    radii = rng.uniform(40, 100, 10)  # a star: several reflex corners
    cell = Polygon(np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]))
    if not cell.is_valid:
        return
    for ring in _pass_rings(cell, 3.0, 5.0, 3):
        line = LineString(ring.coords)
        assert (
            sharp_corners([Segment(SegmentKind.WORK, line, 0, 0, True, False, None, "")], 5.0) == []
        )
        assert line.buffer(1.5, cap_style="flat").difference(cell).area < 0.05


def _chevron(turn_deg: float) -> tuple[Polygon, tuple[float, float]]:
    """A field whose border turns right by ``turn_deg`` at one reflex vertex, and that vertex."""
    a = math.radians(180.0 - turn_deg)
    vertex = (60.0, 40.0)
    far = (60.0 + 60.0 * math.cos(a), 40.0 + 60.0 * math.sin(a))
    return Polygon([(-80, 0), (120, 0), (120, 40), vertex, far, (-80, far[1])]), vertex


@pytest.mark.parametrize("turn_deg", [30.0, 60.0, 90.0, 115.0, 135.0, 160.0])
def test_passes_cut_a_reflex_corner_as_close_as_their_offset(turn_deg: float) -> None:
    from shapely.geometry import LineString, Point

    from agriplan.coverage.drivable import sharp_corners
    from agriplan.coverage.headlands import _pass_rings
    from agriplan.coverage.types import Segment, SegmentKind

    cell, vertex = _chevron(turn_deg)
    rings = _pass_rings(cell, 3.0, 5.0, 3)
    assert len(rings) == 3
    for k, ring in enumerate(rings):
        offset = (k + 0.5) * 3.0
        line = LineString(ring.coords)
        # never nearer the reflex vertex than the pass's offset (its implement stays inside)
        assert ring.distance(Point(vertex)) >= offset - 0.005
        assert line.buffer(1.5, cap_style="flat").difference(cell).area < 0.01
        work = Segment(SegmentKind.WORK, line, 0, 0, True, False, None, "")
        assert sharp_corners([work], 5.0) == []
    # the outer pass, which cannot turn round the vertex on its 1.5 m offset arc, cuts the
    # corner with an arc of R that comes as close: a disc through the corner of its offset
    # would keep it offset / cos(turn / 2) away (2.1 m at a right angle)
    assert rings[0].distance(Point(vertex)) < 1.5 + 0.05


@pytest.mark.parametrize("start", range(6))
def test_zigzags_are_dropped_from_a_pass_wherever_its_ring_starts(start: int) -> None:
    # two vertices 1 cm apart: wherever the ring starts (on one of them, they meet where it
    # closes), one is dropped, so no piece of the pass is shorter than the zigzag threshold
    from shapely.geometry import LinearRing

    from agriplan.coverage.headlands import _unzigzagged

    pts = [(0.0, 0.0), (60.0, 0.0), (60.0, 40.0), (30.0, 40.0), (29.99, 40.0), (0.0, 40.0)]
    kept = _unzigzagged(LinearRing(pts[start:] + pts[:start]))
    assert len(kept) == 5
    closed = np.vstack([kept, kept[:1]])
    assert np.hypot(*np.diff(closed, axis=0).T).min() >= 0.05
