"""Curved tracks (seed (B) §3.4): offset curves of one smooth, low-curvature border.

A field with one smooth border (many close vertices turning gently, its radius of curvature
everywhere at least the turning radius) can take that border as its S-edge: the tracks are its
offset curves, one working width apart, so the machine follows the border's shape instead of
cutting it with straight passes. :func:`plan_curved_cell` builds such a plan (headland rings
all round, curved W-area tracks in boustrophedon order, turns a machine of radius R can drive);
:func:`agriplan.coverage.multicell.plan_multicell` keeps it when the objective prefers it.

Lengths metres, angles radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
import shapely.ops
from shapely.geometry import LineString, Polygon
from shapely.geometry.polygon import orient

from agriplan.coverage.driving import chain_segments, curve_segments, transit_segments
from agriplan.coverage.transit import TransitGraph
from agriplan.coverage.types import (
    CellPlan,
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
    "MAX_TURN_RAD",
    "SmoothBorder",
    "curved_tracks",
    "drive_tracks",
    "find_smooth_border",
    "plan_cost",
    "plan_curved_cell",
    "ring_from",
]

MAX_TURN_RAD = math.radians(12.0)
"""Largest turn at one vertex of a smooth border."""
MIN_TOTAL_TURN_RAD = math.radians(15.0)
"""A border turning less than this in total is straight, not curved."""


@dataclass(frozen=True)
class SmoothBorder:
    """A smooth run of the boundary.

    Attributes
    ----------
    line : shapely.LineString
        The run, metres.
    min_radius_m : float
        Smallest radius of curvature along it (vertex turn over mean adjacent edge), metres.
    total_turn_rad : float
        Absolute turn from its first to its last edge, radians.
    """

    line: LineString
    min_radius_m: float
    total_turn_rad: float


def find_smooth_border(
    polygon: Polygon,
    *,
    min_radius_m: float = 0.0,
    min_vertices: int = 6,
    min_length_m: float = 30.0,
) -> SmoothBorder | None:
    """The longest smooth, low-curvature run of the outer ring, or None.

    A run is smooth where every vertex turns by at most :data:`MAX_TURN_RAD` and its radius of
    curvature is at least ``min_radius_m``; it must have ``min_vertices`` vertices, be
    ``min_length_m`` long and turn by :data:`MIN_TOTAL_TURN_RAD` in total (else it is straight).
    """
    if not isinstance(polygon, Polygon) or polygon.is_empty:
        raise InvalidInputError("find_smooth_border needs a polygon")
    xy = np.asarray(orient(polygon, 1.0).exterior.coords)[:-1]
    n = len(xy)
    if n < min_vertices:
        return None
    a = xy - np.roll(xy, 1, axis=0)
    b = np.roll(xy, -1, axis=0) - xy
    la, lb = np.hypot(*a.T), np.hypot(*b.T)
    turn = np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], (a * b).sum(axis=1))
    with np.errstate(divide="ignore"):
        radius = np.where(np.abs(turn) > 1e-9, 0.5 * (la + lb) / np.abs(turn), np.inf)
    good = (np.abs(turn) <= MAX_TURN_RAD) & (radius >= min_radius_m)
    if good.all():
        return None  # the whole ring is smooth: an oval, no border stands out
    start = int(np.argmin(good))  # a bad vertex: runs never wrap past it
    order = np.roll(np.arange(n), -start)
    best: tuple[float, list[int]] | None = None
    run: list[int] = []
    for k in [*order.tolist(), int(order[0])]:
        if good[k]:
            run.append(k)
            continue
        if len(run) >= min_vertices - 2:
            idx = [(run[0] - 1) % n, *run, (run[-1] + 1) % n]
            length = float(LineString(xy[idx]).length)
            total = abs(float(turn[run].sum()))
            if (
                length >= min_length_m
                and total >= MIN_TOTAL_TURN_RAD
                and (best is None or length > best[0])
            ):
                best = (length, idx)
        run = []
    if best is None:
        return None
    idx = best[1]
    inner = idx[1:-1]
    return SmoothBorder(
        LineString(xy[idx]), float(radius[inner].min()), abs(float(turn[inner].sum()))
    )


def curved_tracks(w_area: Polygon, border: LineString, width_m: float) -> tuple[LineString, ...]:
    """Offset curves of ``border`` one width apart, clipped to ``w_area``, nearest first.

    The first track lies half a width inside the border; each track keeps the longest piece of
    its offset inside ``w_area``; offsets stop when nothing is left.
    """
    if width_m <= 0:
        raise InvalidInputError(f"width must be > 0 metres, got {width_m!r}")
    side = _inner_side(w_area, border)
    out: list[LineString] = []
    k = 0
    limit = 2.0 * math.hypot(*np.ptp(np.asarray(w_area.exterior.coords), axis=0))
    while (k + 0.5) * width_m < limit:
        off = border.offset_curve(side * (k + 0.5) * width_m, join_style="round", quad_segs=8)
        piece = off.intersection(w_area)
        lines = [g for g in getattr(piece, "geoms", [piece]) if isinstance(g, LineString)]
        lines = [g for g in lines if g.length > width_m]
        if not lines and k > 0 and (k + 0.5) * width_m > w_area.distance(border) + width_m:
            break
        if lines:
            out.append(max(lines, key=lambda g: g.length))
        k += 1
    return tuple(out)


def _inner_side(area: Polygon, border: LineString) -> float:
    probe = border.offset_curve(1.0)
    return (
        1.0
        if probe.intersection(area).length >= border.offset_curve(-1.0).intersection(area).length
        else -1.0
    )


def ring_from(ring: LineString, point: np.ndarray, ahead_m: float = 0.0) -> LineString:
    """The closed ring re-started at its point nearest ``point``, or ``ahead_m`` metres on
    along it from there."""
    total = ring.length
    s0 = (ring.project(shapely.Point(point)) + ahead_m) % total
    if s0 < 1e-6 or total - s0 < 1e-6:
        return ring
    a = shapely.ops.substring(ring, s0, total)
    b = shapely.ops.substring(ring, 0.0, s0)
    return LineString(list(a.coords) + list(b.coords)[1:])


def plan_cost(segments: tuple[Segment, ...] | list[Segment], objective: Objective) -> float:
    """A plan's cost in the objective's terms: metres, or manoeuvres (work runs and turns)."""
    if objective is Objective.LENGTH:
        return float(sum(s.length_m for s in segments))
    if objective is Objective.MANOEUVRES:
        return float(sum(1 for s in segments if s.kind is not SegmentKind.WORK))
    return float(sum(s.length_m for s in segments if s.kind is not SegmentKind.WORK))


def _headings(coords: np.ndarray) -> tuple[float, float]:
    d0, d1 = coords[1] - coords[0], coords[-1] - coords[-2]
    return math.atan2(d0[1], d0[0]), math.atan2(d1[1], d1[0])


def _work(line: LineString, index: int) -> Segment:
    xy = np.asarray(line.coords)
    h0, h1 = _headings(xy)
    return Segment(SegmentKind.WORK, line, h0, h1, True, False, index, "curved")


def drive_tracks(
    items: list[tuple[LineString, TrackRole]],
    machine: Machine,
    region: Polygon,
    tg: TransitGraph | None = None,
    ring_lead_m: float = 0.0,
    square: bool = False,
) -> tuple[list[Segment], list[Track]]:
    """Work the lines of ``items`` in order, each as it runs (a headland ring re-started where
    the machine is, or ``ring_lead_m`` on along it): a turn inside ``region`` between
    consecutive W-area tracks where one fits, else a transit (``tg``, the transit graph of
    ``region``, built when not given). With ``square``, a machine that may reverse works the
    rounded corners of the headland rings square
    (:func:`agriplan.coverage.corners.square_corners`)."""
    from agriplan.coverage.corners import square_corners
    from agriplan.coverage.route import curve_inside, sample_curve
    from agriplan.coverage.transit import transit_graph
    from agriplan.coverage.turns import Curve, connect

    w, r = machine.width_m, machine.turn_radius_m
    clear = region.buffer(-0.5 * w + 1e-6)
    shapely.prepare(clear)
    step = max(0.05, min(0.5, 0.25 * w))

    def fits(curve: Curve) -> bool:
        return curve_inside(curve, clear, step)

    tg = transit_graph(region, 0.5 * w) if tg is None else tg
    segments: list[Segment] = []
    out_tracks: list[Track] = []
    pose: Pose | None = None
    for idx, (line, role) in enumerate(items):
        if role is TrackRole.HEADLAND and pose is not None:
            line = ring_from(line, np.array([pose.x, pose.y]), ring_lead_m)
        fill = (
            square_corners(line, w, r, region)
            if square and machine.can_reverse and role is TrackRole.HEADLAND
            else None
        )
        works = [_work(piece, idx) for piece in (fill.works if fill else [line])]
        goal = works[0].start
        if pose is not None:
            adjacent = role is TrackRole.WORKING and idx > 0 and items[idx - 1][1] is role
            curve, ok = (
                connect(pose, goal, r, machine.can_reverse, fits) if adjacent else (None, False)
            )
            if ok and curve is not None:
                segs = curve_segments(curve, SegmentKind.TURN, step)
                segs = chain_segments(segs, pose, goal) if segs else segs
            else:
                segs = transit_segments(tg, pose, goal, machine, step)
            segments.extend(segs)
        out_tracks.append(Track(line, idx, role, 0))
        for k, work in enumerate(works):
            if k and fill is not None:
                turn = fill.turns[k - 1]
                segments.extend(sample_curve(turn, work.start, SegmentKind.TURN, turn.label, step))
            segments.append(work)
        pose = works[-1].end
    return segments, out_tracks


def plan_curved_cell(
    cell: Polygon,
    machine: Machine,
    border: SmoothBorder,
    options: CoverageOptions | None = None,
    *,
    region: Polygon | None = None,
    headland_passes: int | None = None,
    tg: TransitGraph | None = None,
) -> CellPlan | None:
    """Cover ``cell`` with offset curves of ``border``; None when the turns do not fit.

    Headland rings run all round the cell (their corners rounded to the turning radius), the
    W-area inside them is worked by curved tracks in boustrophedon order; T-areas first for
    harvest and spray, last for plough. ``tg``, the transit graph of ``region``, is built when
    not given.
    """
    options = options if options is not None else CoverageOptions()
    w, r = machine.width_m, machine.turn_radius_m
    region = cell if region is None else region
    passes = headland_passes
    if passes is None:
        passes = options.headland_passes
    if passes is None:
        passes = max(1, math.ceil((2.0 * r + w) / (2.0 * w)))
    w_area = cell.buffer(-passes * w, join_style="mitre")
    if w_area.is_empty or not isinstance(w_area, Polygon):
        return None
    tracks = curved_tracks(w_area, border.line, w)
    if not tracks:
        return None
    rings = []
    for k in range(passes):
        inner = cell.buffer(-(k + 0.5) * w - r, join_style="mitre").buffer(r)
        if isinstance(inner, Polygon) and not inner.is_empty:
            rings.append(LineString(inner.exterior.coords))
    w_items = []
    for i, t in enumerate(tracks):
        w_items.append((t if i % 2 == 0 else LineString(list(t.coords)[::-1]), TrackRole.WORKING))
    h_items = [(ring, TrackRole.HEADLAND) for ring in rings]
    items = h_items + w_items if options.work.headlands_first else w_items + h_items
    if not options.work.headlands_first:
        pass
    elif w_items and h_items:
        # end the headland block where the W-area starts: rings begin near the first track
        first = np.asarray(w_items[0][0].coords[0])
        items = [(ring_from(ring, first), role) for ring, role in h_items] + w_items
    segments, out_tracks = drive_tracks(items, machine, region, tg)
    if not segments:
        return None
    head = (
        tuple(cell.difference(w_area).geoms)
        if hasattr(cell.difference(w_area), "geoms")
        else (cell.difference(w_area),)
    )
    return CellPlan(
        cell=cell,
        headlands=tuple(g for g in head if isinstance(g, Polygon)),
        tracks=tuple(out_tracks),
        segments=tuple(segments),
        start=segments[0].start,
        end=segments[-1].end,
        strategy=Strategy.BOUSTROPHEDON,
        cost=plan_cost(segments, options.objective),
        angle_rad=0.0,
        headland_passes=passes,
        working_area=w_area,
    )
