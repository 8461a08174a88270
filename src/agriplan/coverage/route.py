"""The route builder: chains the worked passes of one cell and the manoeuvres between them.

:func:`build_route` orders the T-area passes and the W-area tracks (the characteristic-point
graph and its Hamiltonian path) and drives from each to the next with a manoeuvre that fits
inside the region (:class:`RouteBuilder`): a turn, a drive on along a closed headland pass to a
place to turn in, or two manoeuvres through an intermediate pose. Everything is in the track
frame of a :class:`~agriplan.coverage.layout.CellLayout`.
"""

from __future__ import annotations

import math
from typing import TypeAlias

import numpy as np
import shapely
import shapely.ops
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from agriplan.coverage.corners import CornerFill, square_corners
from agriplan.coverage.graph import INFEASIBLE_COST, build_track_graph
from agriplan.coverage.headlands import HeadlandPass, Headlands
from agriplan.coverage.layout import CellLayout, TrackFrame
from agriplan.coverage.ordering import Order, OrderProblem, solve_best, solve_boustrophedon
from agriplan.coverage.turns import Curve, connect
from agriplan.coverage.turns.curve import advance, sample_primitives
from agriplan.coverage.types import (
    CoverageOptions,
    Objective,
    Pose,
    Segment,
    SegmentKind,
    Strategy,
    Track,
    TrackRole,
)
from agriplan.errors import InvalidInputError
from agriplan.machine import Machine

__all__ = [
    "EntryLike",
    "RouteBuilder",
    "RouteMemo",
    "build_route",
    "forced_order",
    "sampling_step",
]

EntryLike: TypeAlias = Pose | tuple[float, float] | Polygon | None
"""An entry or exit: a pose, a point (x, y) or an area (I-area / O-area), planning CRS."""

_JOIN_TOL = 1e-6
_VIA_TRIES = 3
_CLEAR_TOL_M = 0.01
"""Slack on the implement's clearance from the boundary (chords of rounded passes), metres."""


def _line_headings(line: LineString) -> tuple[float, float]:
    xy = np.asarray(line.coords)[:, :2]
    d = np.diff(xy, axis=0)
    ok = np.hypot(d[:, 0], d[:, 1]) > 1e-9
    d = d[ok]
    if len(d) == 0:
        return 0.0, 0.0
    return math.atan2(d[0, 1], d[0, 0]), math.atan2(d[-1, 1], d[-1, 0])


def _work_segment(line: LineString, track: int) -> Segment:
    h0, h1 = _line_headings(line)
    return Segment(SegmentKind.WORK, line, h0, h1, True, False, track, "")


def sampling_step(machine: Machine) -> float:
    """Spacing of the points manoeuvres are sampled at, metres: a quarter of the width and of
    the turning radius, within 5 cm and 50 cm."""
    w, r = machine.width_m, machine.turn_radius_m
    return max(0.05, min(0.5, 0.25 * w, 0.25 * r if r > 0 else 0.5))


def sample_curve(
    curve: Curve, goal: Pose, kind: SegmentKind, label: str, step: float
) -> list[Segment]:
    """A manoeuvre sampled every ``step`` metres into segments, one per driving direction,
    the last ending exactly at ``goal``."""
    out: list[Segment] = []
    pose = curve.start

    pieces = curve.pieces()
    for k, (rev, prims) in enumerate(pieces):
        pts = sample_primitives(pose, prims, curve.radius_m, step)
        for steer, length in prims:
            pose = advance(pose, steer, length, curve.radius_m)
        if k == len(pieces) - 1:
            pts[-1] = (goal.x, goal.y, goal.heading)
            pose = goal
        if len(pts) < 2 or (np.hypot(*(pts[-1, :2] - pts[0, :2])) < 1e-9 and len(pts) < 3):
            if np.allclose(pts[0, :2], pts[-1, :2]):
                continue
        out.append(
            Segment(
                kind,
                LineString(pts[:, :2]),
                float(pts[0, 2]),
                float(pts[-1, 2]),
                False,
                rev,
                None,
                label,
            )
        )
    return out


class RouteMemo:
    """What the manoeuvre searches found in one region, shared by the routes built in it.

    The candidate layouts of a cell are built several times (repairs, orderings); the same
    pairs of poses come back, and their searches (which manoeuvre fits, which via pose) give
    the same answers, so they are looked up here instead of being run again.
    """

    def __init__(self) -> None:
        self.clear: dict[tuple[float, float], Polygon] = {}
        self.connect: dict[tuple[float, ...], tuple[Curve, bool]] = {}
        self.via: dict[tuple[float, ...], tuple[Curve, Curve] | None] = {}
        self.least: dict[tuple[float, ...], Curve] = {}
        self.along: dict[tuple[float, ...], tuple[float, Curve] | None] = {}
        self.corners: dict[bytes, CornerFill | None] = {}


def curve_inside(curve: Curve, region: BaseGeometry, step_m: float) -> bool:
    """Whether every point of ``curve`` sampled every ``step_m`` metres lies in ``region``
    (prepared, for speed); the primitives' middles and ends are checked first, where most
    manoeuvres that do not fit already fail."""
    marks = curve.marks()
    if len(marks) and not shapely.contains_xy(region, marks[:, 0], marks[:, 1]).all():
        return False
    pts = curve.sample(step_m)
    return bool(shapely.contains_xy(region, pts[:, 0], pts[:, 1]).all())


def _key(a: Pose, b: Pose) -> tuple[float, ...]:
    return tuple(round(v, 7) for v in (a.x, a.y, a.heading, b.x, b.y, b.heading))


class RouteBuilder:
    """Chains work items and connections in the track frame.

    ``memo`` (optional) shares the manoeuvre searches between builders over the same region.
    """

    def __init__(self, machine: Machine, region: Polygon, memo: RouteMemo | None = None) -> None:
        self.machine = machine
        self.region = region
        w = machine.width_m
        self.memo = memo if memo is not None else RouteMemo()
        ck = (0.5 * w, float(region.area))
        clear = self.memo.clear.get(ck)
        if clear is None:
            clear = region.buffer(-0.5 * w + _CLEAR_TOL_M, join_style="mitre", mitre_limit=10.0)
            shapely.prepare(clear)
            self.memo.clear[ck] = clear
        self.clear = clear
        self.step = sampling_step(machine)
        self.check_step = max(0.05, min(1.0, 0.5 * w, 0.25 * machine.turn_radius_m or 1.0))
        self.segments: list[Segment] = []
        self.pose: Pose | None = None
        self.misfit = False
        self._vias: np.ndarray | None = None
        self.last_ring: LineString | None = None

    def fits(self, curve: Curve) -> bool:
        """Whether every sampled point of ``curve`` is clear of the boundary."""
        return curve_inside(curve, self.clear, self.check_step)

    def connect_to(self, goal: Pose, kind: SegmentKind, tag: str) -> bool:
        """Drive from the current pose to ``goal``; returns whether the manoeuvre fits."""
        if self.pose is None:
            self.pose = goal
            return True
        p = self.pose
        if (
            math.hypot(goal.x - p.x, goal.y - p.y) < _JOIN_TOL
            and abs(math.remainder(goal.heading - p.heading, 2 * math.pi)) < 1e-6
        ):
            self.pose = goal
            return True
        m = self.machine
        key = _key(p, goal)
        found = self.memo.connect.get(key)
        if found is None:
            found = connect(p, goal, m.turn_radius_m, m.can_reverse, self.fits)
            self.memo.connect[key] = found
        curve, ok = found
        if not ok and self._along_ring(goal, kind, tag):
            return True
        if not ok:
            if key not in self.memo.via:
                self.memo.via[key] = self._via(p, goal)
            pair = self.memo.via[key]
            if pair is not None:
                first, second = pair
                label = "via" + (f"/{tag}" if tag else "")
                self.segments.extend(sample_curve(first, second.start, kind, label, self.step))
                self.segments.extend(sample_curve(second, goal, kind, label, self.step))
                self.pose = goal
                return True
        if not ok:
            if key not in self.memo.least:
                self.memo.least[key] = self._least_outside(p, goal)
            curve = self.memo.least[key]
        label = curve.label + (f"/{tag}" if tag else "")
        self.segments.extend(sample_curve(curve, goal, kind, label, self.step))
        self.pose = goal
        return ok

    def _least_outside(self, start: Pose, goal: Pose) -> Curve:
        """When nothing fits: the candidate that leaves the region least (then the shortest)."""
        from agriplan.coverage.turns import candidates

        m = self.machine
        best: tuple[float, float, Curve] | None = None
        for c in candidates(start, goal, m.turn_radius_m, m.can_reverse):
            pts = c.sample(self.check_step)
            out = float((~shapely.contains_xy(self.clear, pts[:, 0], pts[:, 1])).sum())
            key = (out, c.length_m)
            if best is None or key < best[:2]:
                best = (out, c.length_m, c)
        assert best is not None
        return best[2]

    def _via_points(self) -> np.ndarray:
        if self._vias is None:
            x0, y0, x1, y1 = self.clear.bounds
            n = 9
            gx, gy = np.meshgrid(np.linspace(x0, x1, n + 2)[1:-1], np.linspace(y0, y1, n + 2)[1:-1])
            pts = np.column_stack([gx.ravel(), gy.ravel()])
            inside = shapely.contains_xy(self.clear, pts[:, 0], pts[:, 1])
            self._vias = pts[inside]
        return self._vias

    def _via(self, start: Pose, goal: Pose) -> tuple[Curve, Curve] | None:
        """Two manoeuvres through an intermediate pose, both inside the region."""
        from agriplan.coverage.turns import candidates

        pts = self._via_points()
        if len(pts) == 0 or self._boxed_in(start, 1.0) or self._boxed_in(goal, -1.0):
            return None
        detour = np.hypot(pts[:, 0] - start.x, pts[:, 1] - start.y) + np.hypot(
            pts[:, 0] - goal.x, pts[:, 1] - goal.y
        )
        m = self.machine
        best: tuple[float, Curve, Curve] | None = None
        for k in np.argsort(detour)[:_VIA_TRIES]:
            x, y = pts[k]
            for h in np.linspace(0.0, 2 * math.pi, 8, endpoint=False):
                mid = Pose(float(x), float(y), float(h))
                a = next(
                    (
                        c
                        for c in candidates(start, mid, m.turn_radius_m, m.can_reverse)
                        if self.fits(c)
                    ),
                    None,
                )
                if a is None:
                    continue
                b = next(
                    (
                        c
                        for c in candidates(mid, goal, m.turn_radius_m, m.can_reverse)
                        if self.fits(c)
                    ),
                    None,
                )
                if b is None:
                    continue
                total = a.length_m + b.length_m
                if best is None or total < best[0]:
                    best = (total, a, b)
            if best is not None:
                break
        return None if best is None else (best[1], best[2])

    def _boxed_in(self, pose: Pose, direction: float) -> bool:
        """Whether no path can leave ``pose`` (``direction`` 1) or arrive at it (-1): every
        path starts (ends) with a left arc, a straight or a right arc, forward or, for a
        machine that may reverse, backward, and over its first (last) half metre these fan
        out by only centimetres; none of them stays clear."""
        r = self.machine.turn_radius_m
        if r <= 0:
            return False  # it turns on the spot
        step = min(0.5, 0.1 * r)
        gears = (1.0, -1.0) if self.machine.can_reverse else (1.0,)
        for gear in gears:
            for steer in (-1, 0, 1):
                length = direction * gear * step
                curve = Curve(pose, r, ((steer, length),), "probe")
                if self.fits(curve):
                    return False
        return True

    def work(self, line: LineString, track: int) -> None:
        seg = _work_segment(line, track)
        self.segments.append(seg)
        self.pose = seg.end
        closed = np.allclose(line.coords[0], line.coords[-1]) and line.length > 0
        self.last_ring = line if closed else None

    def work_pass(self, line: LineString, track: int, square: bool) -> None:
        """Work a headland pass; with ``square`` (a machine that may reverse) its rounded
        corners are worked square (:func:`agriplan.coverage.corners.square_corners`)."""
        fill = None
        if square and self.machine.can_reverse:
            key = line.wkb  # the same passes come back in every route built over the layout
            if key not in self.memo.corners:
                m = self.machine
                self.memo.corners[key] = square_corners(
                    line, m.width_m, m.turn_radius_m, self.region
                )
            fill = self.memo.corners[key]
        if fill is None:
            self.work(line, track)
            return
        for k, piece in enumerate(fill.works):
            if k:
                turn = fill.turns[k - 1]
                goal = _start_pose(piece)
                self.segments.extend(
                    sample_curve(turn, goal, SegmentKind.TURN, turn.label, self.step)
                )
            self.work(piece, track)
        closed = np.allclose(line.coords[0], line.coords[-1]) and line.length > 0
        self.last_ring = line if closed else None

    def _along_ring(self, goal: Pose, kind: SegmentKind, tag: str) -> bool:
        """After a closed headland pass: drive on along it (tool off) to where a manoeuvre
        to ``goal`` fits, as a driver follows the headland to a place to turn in."""
        ring = self.last_ring
        if ring is None:
            return False
        x0, y0 = ring.coords[0][:2]
        key = (round(ring.length, 7), round(x0, 7), round(y0, 7), *_key(goal, goal)[:3])
        if key not in self.memo.along:
            self.memo.along[key] = self._search_along(ring, goal)
        found = self.memo.along[key]
        if found is None:
            return False
        dist, curve = found
        piece = shapely.ops.substring(ring, 0.0, dist)
        h0, h1 = _line_headings(piece)
        label = "along-headland" + (f"/{tag}" if tag else "")
        self.segments.append(Segment(SegmentKind.TRANSIT, piece, h0, h1, False, False, None, label))
        self.segments.extend(
            sample_curve(curve, goal, kind, curve.label + (f"/{tag}" if tag else ""), self.step)
        )
        self.pose = goal
        self.last_ring = None
        return True

    def _search_along(self, ring: LineString, goal: Pose) -> tuple[float, Curve] | None:
        """How far along ``ring`` to drive before a manoeuvre to ``goal`` fits, and that one."""
        m = self.machine
        total = ring.length
        for dist in np.linspace(0.05 * total, 0.95 * total, 19):
            piece = shapely.ops.substring(ring, 0.0, float(dist))
            if not isinstance(piece, LineString) or piece.length < 1e-6:
                continue
            _, h1 = _line_headings(piece)
            x, y = piece.coords[-1][:2]
            curve, ok = connect(Pose(x, y, h1), goal, m.turn_radius_m, m.can_reverse, self.fits)
            if ok:
                return float(dist), curve
        return None


def _reversed(line: LineString) -> LineString:
    return LineString(list(line.coords)[::-1])


def _start_pose(line: LineString) -> Pose:
    h0, _ = _line_headings(line)
    x, y = line.coords[0][:2]
    return Pose(x, y, h0)


def _ring_from(line: LineString, point: tuple[float, float] | None, lead: float) -> LineString:
    """A closed pass re-started on a straight stretch near ``point``, ``lead`` metres on.

    Starting on a straight (not on a rounded corner) leaves room for the lane change onto it.
    """
    total = line.length
    xy = np.asarray(line.coords)[:, :2]
    seg = np.hypot(*np.diff(xy, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    if point is None:
        k = int(np.argmax(seg))
        s0 = cum[k] + 0.5 * seg[k]
    else:
        s0 = (line.project(Point(point)) + lead) % total
        k = int(np.searchsorted(cum, s0, side="right") - 1)
        k = min(max(k, 0), len(seg) - 1)
        if seg[k] < 2.0 * lead:
            # not on a long straight: move on to the next straight long enough
            order = [(k + j) % len(seg) for j in range(len(seg))]
            longs = [j for j in order if seg[j] >= 2.0 * lead]
            if longs:
                j = longs[0]
                s0 = cum[j] + min(lead, 0.5 * seg[j])
    if s0 < 1e-9 or total - s0 < 1e-9:
        return line
    a = shapely.ops.substring(line, s0, total)
    b = shapely.ops.substring(line, 0.0, s0)
    return LineString(list(a.coords) + list(b.coords)[1:])


def _t_sequence(
    heads: Headlands,
    pose: Pose | None,
    outer_first: bool,
    lead: float,
    entry_xy: tuple[float, float] | None,
) -> list[tuple[HeadlandPass, LineString]]:
    """Order the T-area passes: area by area (nearest first), passes serpentine."""
    by_area: dict[int, list[HeadlandPass]] = {}
    for p in heads.passes:
        by_area.setdefault(p.area, []).append(p)
    for lst in by_area.values():
        lst.sort(key=lambda p: p.index, reverse=not outer_first)
    out: list[tuple[HeadlandPass, LineString]] = []
    here = (pose.x, pose.y) if pose is not None else entry_xy
    remaining = dict(by_area)
    while remaining:
        if here is None:
            area = min(remaining)
        else:
            point = Point(here)
            area = min(remaining, key=lambda a: float(remaining[a][0].line.distance(point)))
        for p in remaining.pop(area):
            line = p.line
            if p.closed:
                line = _ring_from(line, here, lead if out or pose is not None else 0.0)
            elif here is not None:
                a, b = Point(line.coords[0]), Point(line.coords[-1])
                if b.distance(Point(here)) < a.distance(Point(here)):
                    line = _reversed(line)
            out.append((p, line))
            here = line.coords[-1][:2]
    return out


def _entry_point(
    value: EntryLike, frame: TrackFrame, toward: tuple[float, float] | None
) -> Pose | tuple[float, float] | None:
    """Entry/exit in the track frame: a Pose, a point, or an area's point nearest ``toward``."""
    if value is None:
        return None
    if isinstance(value, Pose):
        return frame.pose_to_local(value)
    if isinstance(value, Polygon):
        local = frame.to_local(value)
        if toward is None:
            c = local.representative_point()
            return (c.x, c.y)
        if local.contains(Point(toward)):
            return toward
        p = shapely.ops.nearest_points(local, Point(toward))[0]
        return (p.x, p.y)
    return frame.point_to_local(*value)


def build_route(
    lay: CellLayout,
    machine: Machine,
    options: CoverageOptions,
    entry: EntryLike,
    exit: EntryLike,
    penalties: set[tuple[int, int]],
    memo: RouteMemo | None = None,
) -> tuple[list[Segment], list[Track], Order, dict[str, float], list[tuple[int, int]], int, int]:
    """Build the route in the track frame. Returns segments, tracks, W order, strategy costs,
    W node pairs whose turns did not fit, a trouble count (manoeuvres that did not fit plus
    W moves estimated not to fit or crossing the field) and the number of manoeuvres other
    than W turns that did not fit."""
    w, r = machine.width_m, machine.turn_radius_m
    heads, lines = lay.headlands, list(lay.tracks.lines)
    frame = lay.frame
    builder = RouteBuilder(machine, lay.region, memo)
    tracks: list[Track] = [Track(ln, i, TrackRole.WORKING, 0) for i, ln in enumerate(lines)]
    head_first = options.work.headlands_first
    lead = 2.0 * r + w
    first_hint = (
        lines[0].coords[0][:2]
        if lines
        else (heads.passes[0].line.coords[0][:2] if heads.passes else None)
    )
    entry_local = _entry_point(entry, frame, first_hint)
    exit_local = _entry_point(exit, frame, None)
    other_misfits = 0

    def start_at(pose_or_point: Pose | tuple[float, float] | None, target: Pose) -> None:
        if pose_or_point is None:
            return
        if isinstance(pose_or_point, Pose):
            builder.pose = pose_or_point
        else:
            x, y = pose_or_point
            bearing = (
                math.atan2(target.y - y, target.x - x)
                if math.hypot(target.x - x, target.y - y) > 1e-9
                else target.heading
            )
            builder.pose = Pose(x, y, bearing)

    def t_block(first: bool) -> None:
        nonlocal other_misfits
        here = builder.pose
        entry_xy = None
        if here is None and entry_local is not None:
            entry_xy = entry_local.xy if isinstance(entry_local, Pose) else entry_local
        seq = _t_sequence(heads, here, outer_first=first, lead=lead, entry_xy=entry_xy)
        prev_area = None
        for p, line in seq:
            goal = _start_pose(line)
            if builder.pose is None and entry_local is not None:
                start_at(entry_local, goal)
            tag = "p6" if prev_area == p.area else ("p7" if prev_area is not None else "p5")
            kind = SegmentKind.TURN if tag == "p6" else SegmentKind.TRANSIT
            if not builder.connect_to(goal, kind, tag):
                other_misfits += 1
            idx = len(tracks)
            tracks.append(Track(line, p.index, TrackRole.HEADLAND, p.area))
            builder.work_pass(line, idx, options.square_corners)
            prev_area = p.area

    # a cell without headlands turns in its neighbours: the room for its turns is the region's
    room = lay.region if lay.headlands.n_passes == 0 else lay.cell
    graph = (
        build_track_graph(lines, room, machine, options.objective, options.edge_costs)
        if lines
        else None
    )

    def w_problem() -> OrderProblem:
        assert graph is not None
        cost = graph.cost.copy()
        for a, b in penalties:
            cost[a, b] += INFEASIBLE_COST
        m = cost.shape[0]
        start = np.zeros(m)
        end = np.zeros(m)
        here: tuple[float, float] | None = None
        if builder.pose is not None:
            here = builder.pose.xy
        elif entry_local is not None:
            here = entry_local.xy if isinstance(entry_local, Pose) else entry_local
        scale = 1e-3 if options.objective is Objective.MANOEUVRES else 1.0
        if here is not None:
            start = scale * np.hypot(graph.entry[:, 0] - here[0], graph.entry[:, 1] - here[1])
        target: tuple[float, float] | None = None
        if not head_first and heads.passes:
            pts = np.array(
                [c for p in heads.passes for c in (p.line.coords[0][:2], p.line.coords[-1][:2])]
            )
            d = np.hypot(
                graph.exit[:, 0][:, None] - pts[:, 0][None, :],
                graph.exit[:, 1][:, None] - pts[:, 1][None, :],
            )
            end = scale * d.min(axis=1)
        elif exit_local is not None:
            target = exit_local.xy if isinstance(exit_local, Pose) else exit_local
            end = scale * np.hypot(graph.exit[:, 0] - target[0], graph.exit[:, 1] - target[1])
        p5 = options.edge_costs.get("p5")
        if p5 is not None and heads.passes:  # the T-area <-> W-area edges have a fixed cost
            if head_first:
                start = np.full(m, float(p5))
            else:
                end = np.full(m, float(p5))
        return OrderProblem(cost, start, end)

    order = Order((), 0.0, Strategy.GEOMETRIC)
    costs: dict[str, float] = {}
    misfits: list[tuple[int, int]] = []
    troubles: list[tuple[int, int]] = []

    def w_block() -> None:
        nonlocal order, costs
        if not lines:
            return
        problem = w_problem()
        if options.ordering is None:
            order, costs = solve_best(
                problem,
                exact_max_tracks=options.exact_max_tracks,
                time_limit_s=options.ordering_time_limit_s,
                solution_limit=options.solution_limit,
            )
        else:
            order = forced_order(problem, options)
            costs = {order.strategy.value: order.cost}
        prev = None
        for node in order.nodes:
            i, o = divmod(node, 2)
            line = lines[i] if o == 0 else _reversed(lines[i])
            goal = _start_pose(line)
            if builder.pose is None and entry_local is not None:
                start_at(entry_local, goal)
            assert graph is not None
            if prev is None:
                kind, tag = SegmentKind.TRANSIT, ("p5" if builder.segments else "")
            else:
                kind, tag = SegmentKind.TURN, str(graph.kind[prev, node])
                if graph.kind[prev, node] == "p4" and (prev % 2) == (node % 2):
                    kind = SegmentKind.TRANSIT
            ok = builder.connect_to(goal, kind, tag)
            if not ok and prev is not None:
                misfits.append((prev, node))
            if prev is not None and (kind is SegmentKind.TRANSIT or not graph.feasible[prev, node]):
                troubles.append((prev, node))
            builder.work(line, i)
            prev = node

    if head_first:
        t_block(True)
        w_block()
    else:
        w_block()
        t_block(False)
    if exit_local is not None and builder.pose is not None:
        if isinstance(exit_local, Pose):
            goal = exit_local
        else:
            x, y = exit_local
            p = builder.pose
            dist = math.hypot(x - p.x, y - p.y)
            bearing = math.atan2(y - p.y, x - p.x) if dist > 1e-9 else p.heading
            goal = Pose(x, y, bearing)
        if not builder.connect_to(goal, SegmentKind.TRANSIT, ""):
            other_misfits += 1
    infeasible = sum(1 for a, b in troubles if graph is not None and not graph.feasible[a, b])
    crossings = len(troubles) - infeasible
    trouble = infeasible + (crossings if crossings > 1 else 0)
    return builder.segments, tracks, order, costs, misfits, other_misfits + trouble, other_misfits


def forced_order(problem: OrderProblem, options: CoverageOptions) -> Order:
    from agriplan.coverage.ordering import solve_exact, solve_geometric, solve_ortools

    kind = options.ordering
    if kind is Strategy.BOUSTROPHEDON:
        return solve_boustrophedon(problem)
    if kind is Strategy.GEOMETRIC:
        return solve_geometric(problem)
    if kind is Strategy.EXACT:
        if problem.n_tracks > 16:
            raise InvalidInputError(
                f"the exact ordering handles at most 16 tracks, this cell has {problem.n_tracks}: "
                "use ordering=None or ortools"
            )
        return solve_exact(problem)
    return solve_ortools(
        problem, options.ordering_time_limit_s, solution_limit=options.solution_limit
    )
