"""Headland corners worked square by a machine that can reverse.

A headland pass rounds every convex corner with the turning radius R, so a forward-only
machine leaves the corner itself unworked (and a crescent between neighbouring passes). A
machine that may reverse works the corner square instead, as drivers do: it works straight on
into the corner until the implement reaches the next side's strip, reverses back to where the
rounded corner began, drives the rounded corner with the tool lifted, reverses down the next
side to the corner and works on from there.

The rounded corner is the one the pass already had (it fits inside the field by
construction), and the reverse pieces run along the pass's own strips, so the manoeuvre stays
inside wherever the rounded pass did; the straight extensions into the corner are checked
against the region.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from shapely.geometry import LineString, Polygon

from agriplan.coverage.turns.curve import Curve
from agriplan.coverage.types import Pose

__all__ = ["MIN_CORNER_TURN_RAD", "CornerFill", "square_corners"]

MIN_CORNER_TURN_RAD = math.radians(30.0)
"""Rounded corners turning less than this are driven as they are (they lose little)."""

_RADIUS_RTOL = 1e-3  # three vertices on an arc: circumradius within this fraction of R
_FIT_TOL_M = 1e-3


@dataclass(frozen=True)
class CornerFill:
    """A pass with its corners squared: ``works[i]`` is worked, then ``turns[i]`` driven."""

    works: tuple[LineString, ...]
    turns: tuple[Curve, ...]


def _circumradius(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    ab = np.hypot(*(b - a).T)
    bc = np.hypot(*(c - b).T)
    ca = np.hypot(*(a - c).T)
    cross = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(cross > 1e-12, ab * bc * ca / (2.0 * cross), np.inf)


def _arc_runs(xy: np.ndarray, radius: float) -> list[tuple[int, int]]:
    """Index ranges ``(i0, i1)`` of the line's vertices that lie on arcs of radius R (the
    arc runs from ``xy[i0]`` to ``xy[i1]``), with at least one straight segment either side."""
    if len(xy) < 4:
        return []
    r = _circumradius(xy[:-2], xy[1:-1], xy[2:])
    on_arc = np.abs(r - radius) <= _RADIUS_RTOL * radius  # vertex i + 1 is inside an arc
    runs: list[tuple[int, int]] = []
    k = 0
    n = len(on_arc)
    while k < n:
        if not on_arc[k]:
            k += 1
            continue
        j = k
        while j + 1 < n and on_arc[j + 1]:
            j += 1
        i0, i1 = k, j + 2  # arc from vertex k to vertex j + 2
        if i0 >= 1 and i1 <= len(xy) - 2:
            runs.append((i0, i1))
        k = j + 1
    return runs


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.hypot(*v)


def square_corners(
    line: LineString, width_m: float, radius_m: float, region: Polygon
) -> CornerFill | None:
    """Split a headland pass at its rounded convex corners and square them.

    Parameters
    ----------
    line : LineString
        The pass as driven (track frame, metres), its convex corners arcs of radius R.
    width_m, radius_m : float
        Working width and turning radius, metres.
    region : Polygon
        Where the implement may sweep.

    Returns
    -------
    CornerFill or None
        The work pieces and the corner manoeuvres between them; None when no corner of the
        pass turns by at least :data:`MIN_CORNER_TURN_RAD` or none can be squared.
    """
    if radius_m <= 0:
        return None
    xy = np.asarray(line.coords)[:, :2]
    half = 0.5 * width_m
    allowed = region.buffer(_FIT_TOL_M)
    works: list[LineString] = []
    turns: list[Curve] = []
    head = [xy[0]]  # the piece being built: its first points
    rest_from = 1  # first vertex of the line not yet in a piece
    for i0, i1 in _arc_runs(xy, radius_m):
        u = _unit(xy[i0] - xy[i0 - 1])
        v = _unit(xy[i1 + 1] - xy[i1])
        delta = math.atan2(u[0] * v[1] - u[1] * v[0], float(u @ v))
        if not MIN_CORNER_TURN_RAD <= abs(delta) <= math.radians(170.0):
            continue
        q = radius_m * math.tan(0.5 * abs(delta))
        t1, t2 = xy[i0], xy[i1]
        corner = t1 + q * u
        if np.hypot(*(corner + q * v - t2)) > 1e-3 * max(1.0, radius_m):
            continue  # not one arc between two straights
        # how far into the corner the incoming strip reaches without leaving its own band
        e = half * (1.0 - abs(math.cos(delta))) / math.sin(abs(delta))
        a = corner + e * u
        if not allowed.covers(LineString([t1, a]).buffer(half, cap_style="flat")):
            continue
        before = LineString([xy[i0 - 1], t1, a]).buffer(half, cap_style="flat")
        rounded = LineString(xy[i0 - 1 : i1 + 2]).buffer(half, cap_style="flat")
        start = _next_start(before, corner, v, t2, xy[i1 + 1], q, e, half, delta, allowed)
        # square only where that works more ground than the rounded corner
        if start is None or start[1] <= rounded.area:
            continue
        t = start[0]
        b = corner + t * v
        works.append(_clean([*head, *xy[rest_from : i0 + 1], a]))
        steer = 1 if delta > 0 else -1
        prims = ((0, -(e + q)), (steer, radius_m * abs(delta)), (0, t - q))
        pose = Pose(float(a[0]), float(a[1]), math.atan2(u[1], u[0]))
        turns.append(Curve(pose, radius_m, prims, "square-corner"))
        head = [b, t2] if q > t else [b]
        rest_from = i1 + 1
    if not turns:
        return None
    works.append(_clean([*head, *xy[rest_from:]]))
    if any(w.length < 1e-6 for w in works):
        return None
    return CornerFill(tuple(works), tuple(turns))


def _next_start(
    before: Polygon,
    corner: np.ndarray,
    v: np.ndarray,
    t2: np.ndarray,
    onward: np.ndarray,
    q: float,
    e: float,
    half: float,
    delta: float,
    allowed: Polygon,
) -> tuple[float, float] | None:
    """Where the next side's work starts (``corner + t * v``) and the area the two strips then
    work. A corner of other than 90 degrees leaves a gap beside the incoming strip's end unless
    the next strip begins before the corner point; it begins as early as pays: the ground it
    adds, less the ground it works twice."""
    earliest = min(e, -half * math.tan(0.5 * abs(delta)) - 0.25 * half)
    found: list[tuple[float, float, float]] = []
    for t in np.linspace(e, earliest, 6):
        b = corner + t * v
        if t >= q + np.hypot(*(onward - t2)) - 1e-6:
            continue  # the next side ends before the start
        after = LineString([b, t2, onward] if q > t else [b, onward]).buffer(half, cap_style="flat")
        if not allowed.covers(after):
            continue
        union = float(before.union(after).area)
        overlap = float(before.area + after.area) - union
        found.append((union - overlap, float(t), union))
    if not found:
        return None
    _, t, union = max(found)
    return t, union


def _clean(points: list[np.ndarray]) -> LineString:
    """A line through ``points`` without repeated vertices."""
    arr = np.asarray(points, dtype=float)
    keep = np.ones(len(arr), dtype=bool)
    keep[1:] = np.hypot(*np.diff(arr, axis=0).T) > 1e-9
    arr = arr[keep]
    if len(arr) < 2:
        arr = np.vstack([arr, arr])
    return LineString(arr)
