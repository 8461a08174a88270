"""Small obstacles (a pylon, a tree): bypassed by a drivable detour instead of cut out of the cells.

An obstacle whose larger side is at most a threshold (default two working widths) stays inside
its cell. Every work pass whose implement would touch it bends round it where it runs straight
past it (a track, the straight side of a headland pass), just far enough for the implement to
clear the obstacle, on the side away from the obstacle's centre (the other side where that
leaves the field): an arc holding the obstacle's bounding circle between two arcs of the turning
radius that leave the line as late and rejoin it as early as they can. Curvature never exceeds
1/R and the tool stays on. Passes on both sides of the obstacle bend away from it, so they work
the strips that hug it; what is left is the obstacle's margin and the wedges where the passes
bend aside.

Everything is metres and radians, planning CRS.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import shapely
import shapely.ops
from shapely.geometry import LineString, Polygon

from agriplan.coverage.types import CellPlan, Pose, Segment, SegmentKind
from agriplan.errors import InvalidInputError, UnreachableError
from agriplan.machine import Machine

__all__ = [
    "DETOUR_MARGIN_M",
    "Detour",
    "bypass_small_obstacles",
    "detour_around",
    "obstacle_size",
    "split_by_size",
]

DETOUR_MARGIN_M = 0.25
"""Clearance between the implement and a bypassed obstacle, metres."""
_STEP_RAD = math.radians(5.0)


def obstacle_size(obstacle: Polygon) -> float:
    """Larger side of the obstacle's minimum rotated rectangle, metres."""
    rect = obstacle.minimum_rotated_rectangle
    xy = np.asarray(getattr(rect, "exterior", rect).coords)
    if len(xy) < 3:
        return 0.0
    sides = np.hypot(*np.diff(xy[:3], axis=0).T)
    return float(max(sides))


def split_by_size(
    obstacles: Sequence[Polygon], limit_m: float
) -> tuple[tuple[Polygon, ...], tuple[Polygon, ...]]:
    """Split obstacles into (small, large): small ones are at most ``limit_m`` across."""
    if not (math.isfinite(limit_m) and limit_m >= 0):
        raise InvalidInputError(f"the small-obstacle size must be >= 0 metres, got {limit_m!r}")
    small = tuple(o for o in obstacles if obstacle_size(o) <= limit_m)
    large = tuple(o for o in obstacles if obstacle_size(o) > limit_m)
    return small, large


@dataclass(frozen=True)
class Detour:
    """A pass bent round one obstacle.

    Attributes
    ----------
    line : shapely.LineString
        The new pass: straight, an arc of the turning radius away from its line, an arc round
        the obstacle, an arc back onto its line, straight (metres).
    shift_m : float
        Signed sideways shift past the obstacle (positive: to the left of the pass), metres.
    """

    line: LineString
    shift_m: float


def _arc(centre: np.ndarray, radius: float, a0: float, a1: float) -> np.ndarray:
    n = max(2, math.ceil(abs(a1 - a0) / _STEP_RAD))
    t = np.linspace(a0, a1, n + 1)
    return centre + radius * np.column_stack([np.cos(t), np.sin(t)])


def _bump(cx: float, shift: float, rho: float, r: float) -> np.ndarray:
    """Points of the tightest drivable bump off the line y = 0 (heading +x) round the circle of
    radius ``rho`` whose far side lies ``shift`` across at x = ``cx``.

    An arc of radius ``max(r, rho)`` holds the circle (concentric, or touching it at the apex
    when the turning radius is the larger), and two arcs of radius ``r`` lead onto it from the
    line and back: the path leaves the line as late as its curvature allows.
    """
    s = 1.0 if shift > 0 else -1.0
    h = abs(shift)
    rb = max(r, rho)
    dy = h - rb - r  # from the lead-in arc's centre (x_t, r) to the bump's (cx, h - rb)
    dx = math.sqrt(max((r + rb) ** 2 - dy * dy, 0.0))
    alpha = math.atan2(dy, dx)
    lead = _arc(np.array([cx - dx, r]), r, -math.pi / 2, alpha)
    hold = _arc(np.array([cx, h - rb]), rb, alpha + math.pi, math.pi / 2)
    half = np.vstack([lead, hold[1:]])
    mirrored = np.column_stack([2.0 * cx - half[::-1, 0], half[::-1, 1]])
    out = np.vstack([half, mirrored[1:]])
    return np.column_stack([out[:, 0], s * out[:, 1]])


def detour_around(
    line: LineString, obstacle: Polygon, machine: Machine, *, far_side: bool = False
) -> Detour | None:
    """Bend the straight pass ``line`` sideways past ``obstacle`` (None when it does not fit).

    The pass bends (:func:`_bump`) just far enough for the implement to clear the obstacle's
    bounding circle by :data:`DETOUR_MARGIN_M`, on the side away from the obstacle's centre
    (``far_side``: round the other side, further): it leaves its line as late and rejoins it
    as early as the turning radius allows, holding the circle on an arc in between.

    Parameters
    ----------
    line : shapely.LineString
        A straight pass (its first and last points are used), metres.
    obstacle : shapely.Polygon
        The obstacle the implement would touch.
    machine : Machine
        Width (clearance) and turning radius (arcs).

    Returns
    -------
    Detour or None
        None when the side-steps would begin before the pass starts or end after it ends.
    """
    p0, p1 = np.asarray(line.coords[0][:2]), np.asarray(line.coords[-1][:2])
    length = float(np.hypot(*(p1 - p0)))
    if length < 1e-9:
        return None
    u = (p1 - p0) / length
    n = np.array([-u[1], u[0]])
    half = 0.5 * machine.width_m
    r = max(machine.turn_radius_m, 0.5)
    centre = np.asarray(shapely.minimum_bounding_circle(obstacle).centroid.coords[0])
    rho = float(shapely.minimum_bounding_radius(obstacle)) + half + DETOUR_MARGIN_M
    cx, cy = float((centre - p0) @ u), float((centre - p0) @ n)
    if abs(cy) >= rho:
        return None
    s = -1.0 if cy > 0 else 1.0
    s = -s if far_side else s
    shift = cy + s * rho
    bump = _bump(cx, shift, rho, r)
    if bump[0, 0] <= 1e-6 or bump[-1, 0] >= length - 1e-6:
        return None
    local = np.vstack([[0.0, 0.0], bump, [length, 0.0]])
    world = p0 + local[:, :1] * u + local[:, 1:2] * n
    keep = np.concatenate([[True], np.hypot(*np.diff(world, axis=0).T) > 1e-9])
    return Detour(LineString(world[keep]), shift)


Link = Callable[[Pose, Pose], list[Segment]]
"""Segments that drive from one pose to another keeping clear of the obstacles (a transit)."""


def bypass_small_obstacles(
    plan: CellPlan,
    obstacles: Sequence[Polygon],
    machine: Machine,
    region: Polygon,
    link: Link | None = None,
) -> CellPlan:
    """Bend every work pass the implement would drive into an obstacle round it, where the pass
    runs straight past it (a track, or the straight side of a headland pass).

    A pass with no straight run past the obstacle, or whose detour would leave ``region`` (the
    drivable area) on either side, is cut where its implement would touch the obstacle, and
    its pieces are joined by ``link`` (the tool off round the obstacle). Without ``link`` such
    passes are left as they are; the caller's safety check then rejects the plan, and the
    obstacle should be cut out of the cells instead.
    """
    if not obstacles:
        return plan
    half = 0.5 * machine.width_m
    zones = [o.buffer(half) for o in obstacles]
    allowed = region.buffer(1e-6)
    new: list[Segment] = []
    for seg in plan.segments:
        hits = (
            [k for k, z in enumerate(zones) if seg.geometry.intersects(z)]
            if seg.kind is SegmentKind.WORK
            else []
        )
        if not hits:
            new.append(seg)
            continue
        geom = _detoured(seg.geometry, [obstacles[k] for k in hits], machine, allowed)
        if geom is not None:
            new.append(replace(seg, geometry=geom, label="detour"))
        elif link is not None:
            new.extend(_cut_around(seg, [obstacles[k] for k in hits], half, link))
        else:
            new.append(seg)
    if not new:
        return plan
    return replace(plan, segments=tuple(new), start=new[0].start, end=new[-1].end)


def _detoured(
    line: LineString, obstacles: list[Polygon], machine: Machine, allowed: Polygon
) -> LineString | None:
    """The pass ``line`` bent round each of ``obstacles`` in turn where it runs straight past
    it, on whichever side keeps the implement in ``allowed`` (the nearer side first); None when
    no bend fits for one of them."""
    half = 0.5 * machine.width_m
    xy = np.asarray(line.coords)[:, :2]
    along = [float(line.project(o.centroid)) for o in obstacles]
    for k in np.argsort(along):
        obstacle = obstacles[int(k)]
        lo, hi = _straight_run(xy, obstacle)
        for far in (False, True):
            d = detour_around(LineString([xy[lo], xy[hi]]), obstacle, machine, far_side=far)
            if d is not None and allowed.covers(d.line.buffer(half - 1e-6, cap_style="flat")):
                xy = np.vstack([xy[:lo], np.asarray(d.line.coords), xy[hi + 1 :]])
                break
        else:
            return None
    keep = np.concatenate([[True], np.hypot(*np.diff(xy, axis=0).T) > 1e-9])
    return LineString(xy[keep])


_STRAIGHT_TOL_M = 5e-3
"""Largest offset of a vertex from the chord for a run of a pass to count as straight, metres."""


def _straight_run(xy: np.ndarray, obstacle: Polygon) -> tuple[int, int]:
    """First and last vertex of the straight run of the polyline ``xy`` passing the obstacle
    (the piece nearest its centre, grown while every vertex stays on the chord)."""
    centre = np.asarray(obstacle.centroid.coords[0])
    a, b = xy[:-1], xy[1:]
    ab = b - a
    t = np.clip(((centre - a) * ab).sum(1) / np.maximum((ab * ab).sum(1), 1e-18), 0.0, 1.0)
    k = int(np.argmin(np.hypot(*(a + t[:, None] * ab - centre).T)))
    lo, hi = k, k + 1

    def straight(i: int, j: int) -> bool:
        chord = xy[j] - xy[i]
        norm = float(np.hypot(*chord))
        if norm < 1e-9:
            return False
        rel = xy[i : j + 1] - xy[i]
        off = np.abs(chord[0] * rel[:, 1] - chord[1] * rel[:, 0]) / norm
        return bool(off.max() <= _STRAIGHT_TOL_M)

    while lo > 0 and straight(lo - 1, hi):
        lo -= 1
    while hi < len(xy) - 1 and straight(lo, hi + 1):
        hi += 1
    return lo, hi


_CUT_STEP_M = 0.1
"""Spacing of the points at which a work segment is tested against the obstacles, metres."""


def _cut_around(seg: Segment, obstacles: list[Polygon], half: float, link: Link) -> list[Segment]:
    """``seg`` without the stretches where its implement (flat ends, so clear by half a width
    times sqrt 2, plus a sampling step) would touch ``obstacles``, its pieces joined by
    ``link``, from its start and on to its end (so that the path on either side still
    joins)."""
    keep_out = shapely.union_all([o.buffer(half * math.sqrt(2.0) + _CUT_STEP_M) for o in obstacles])
    line = seg.geometry
    n = max(2, math.ceil(line.length / _CUT_STEP_M) + 1)
    at = np.linspace(0.0, line.length, n)
    pts = shapely.line_interpolate_point(line, at)
    xy_at = shapely.get_coordinates(pts)
    clear = ~shapely.contains_xy(keep_out, xy_at[:, 0], xy_at[:, 1])
    pieces: list[Segment] = []
    try:
        for lo, hi in _runs(clear):
            if at[hi] - at[lo] < _CUT_STEP_M:
                continue
            piece = shapely.ops.substring(line, at[lo], at[hi])
            xy = np.asarray(piece.coords)
            h0 = math.atan2(*(xy[1] - xy[0])[::-1])
            h1 = math.atan2(*(xy[-1] - xy[-2])[::-1])
            last = pieces[-1].end if pieces else seg.start
            if pieces or math.hypot(last.x - xy[0, 0], last.y - xy[0, 1]) > 1e-9:
                pieces.extend(link(last, Pose(xy[0, 0], xy[0, 1], h0)))
            pieces.append(replace(seg, geometry=piece, start_heading=h0, end_heading=h1))
        last = pieces[-1].end if pieces else seg.start
        if not pieces or math.hypot(last.x - seg.end.x, last.y - seg.end.y) > 1e-9:
            pieces.extend(link(last, seg.end))
    except UnreachableError:
        return [seg]  # no way round inside the field: left as it is for the safety check
    return pieces


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """First and last index of each run of True in ``mask``."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts = np.nonzero(edges == 1)[0]
    ends = np.nonzero(edges == -1)[0] - 1
    return list(zip(starts.tolist(), ends.tolist(), strict=True))
