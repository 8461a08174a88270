"""Invariant checkers shared by the coverage planner tests (independent of the planner)."""

from __future__ import annotations

import itertools
import math
from collections import Counter
from collections.abc import Sequence

import numpy as np
import shapely

from agriplan.coverage.types import CoveragePlan, Segment, SegmentKind, TrackRole

__all__ = [
    "assert_covers",
    "assert_curvature",
    "assert_path_continuous",
    "assert_tracks_once",
    "covered_ratio",
    "max_curvature",
]


def _grid_share(region, polys, step: float) -> float:
    """Share of grid points (``step`` metres apart) of ``region`` that lie in any polygon.

    An oracle independent of GEOS overlays: point-in-polygon tests only.
    """
    x0, y0, x1, y1 = region.bounds
    gx, gy = np.meshgrid(np.arange(x0 + step / 2, x1, step), np.arange(y0 + step / 2, y1, step))
    x, y = gx.ravel(), gy.ravel()
    inside = shapely.contains_xy(region, x, y)
    x, y = x[inside], y[inside]
    hit = np.zeros(len(x), dtype=bool)
    tree = shapely.STRtree(polys)
    pts = shapely.points(x, y)
    idx_pt, _ = tree.query(pts, predicate="intersects")
    hit[np.unique(idx_pt)] = True
    return float(hit.mean()) if len(hit) else 0.0


def covered_ratio(plan: CoveragePlan, step: float = 1.0) -> float:
    """Share of the workable field (less its obstacles) under the implement along the work
    segments (grid of points)."""
    half = 0.5 * plan.machine.width_m
    work = [
        s.geometry.buffer(half, cap_style="flat")
        for s in plan.segments
        if s.kind is SegmentKind.WORK
    ]
    return _grid_share(plan.field.workable, work, step)


def outside_area(plan: CoveragePlan) -> float:
    """Area swept outside the boundary: each segment's strip minus the field, summed."""
    half = 0.5 * plan.machine.width_m
    field = plan.field.boundary
    return float(sum(_strip(s.geometry, half).difference(field).area for s in plan.segments))


def _strip(line, half: float):
    """The implement's strip along ``line``: the line buffered with flat ends or, where that
    folds over itself (an arc tighter than half the width), the union of the hulls of the
    cross-sections at both ends of each piece and of discs at the inner vertices."""
    strip = line.buffer(half, cap_style="flat")
    if strip.is_valid:
        return strip
    xy = np.asarray(line.coords)[:, :2]
    xy = xy[np.concatenate([[True], np.hypot(*np.diff(xy, axis=0).T) > 1e-9])]
    d = np.diff(xy, axis=0)
    n = np.column_stack([-d[:, 1], d[:, 0]]) / np.hypot(d[:, 0], d[:, 1])[:, None] * half
    quads = [
        shapely.MultiPoint([a + m, a - m, b + m, b - m]).convex_hull
        for a, b, m in zip(xy[:-1], xy[1:], n, strict=True)
    ]
    discs = [shapely.Point(p).buffer(half) for p in xy[1:-1]]
    return shapely.union_all(quads + discs)


def assert_covers(plan: CoveragePlan, ratio: float = 0.995, outside_share: float = 1e-4) -> None:
    """Coverage at least ``ratio`` and (almost) nothing swept outside the boundary."""
    got = covered_ratio(plan)
    assert got >= ratio, f"coverage {got:.4f} < {ratio}"
    out = outside_area(plan)
    assert out <= outside_share * plan.field.boundary.area, f"{out:.3f} m2 swept outside"


def assert_path_continuous(segments: Sequence[Segment], tol: float = 1e-6) -> None:
    """Consecutive segments join in position and heading."""
    for a, b in itertools.pairwise(segments):
        pa, pb = a.geometry.coords[-1], b.geometry.coords[0]
        assert math.dist(pa, pb) < tol, f"gap {math.dist(pa, pb)} between {a.kind} and {b.kind}"
        dh = abs(math.remainder(a.end_heading - b.start_heading, 2 * math.pi))
        assert dh < 1e-5, f"heading jump {dh} rad between {a.kind} and {b.kind}"


def max_curvature(segment: Segment) -> float:
    """Largest curvature (1/m) of the circle through any three consecutive path points."""
    xy = np.asarray(segment.geometry.coords)[:, :2]
    if len(xy) < 3:
        return 0.0
    a, b, c = xy[:-2], xy[1:-1], xy[2:]
    ab = np.hypot(*(b - a).T)
    bc = np.hypot(*(c - b).T)
    ca = np.hypot(*(a - c).T)
    cross = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    denom = ab * bc * ca
    ok = denom > 1e-12
    return float(np.max(2 * cross[ok] / denom[ok])) if ok.any() else 0.0


def assert_curvature(plan: CoveragePlan, rel_tol: float = 1e-6) -> None:
    """Every turn and transit has curvature at most 1/R."""
    r = plan.machine.turn_radius_m
    for s in plan.segments:
        if s.kind is SegmentKind.WORK:
            continue
        k = max_curvature(s)
        assert k <= (1 + rel_tol) / r, f"{s.label}: curvature {k:.4f} > 1/R = {1 / r:.4f}"


def assert_tracks_once(plan: CoveragePlan) -> None:
    """Every track (W-area and headland) is worked once: by one work segment, or a headland
    pass by pieces in a row joined only by its square-corner manoeuvres."""
    counts = Counter(s.track for s in plan.segments if s.kind is SegmentKind.WORK)
    assert set(counts) == set(range(len(plan.tracks)))
    for track, n in counts.items():
        if n == 1:
            continue
        assert plan.tracks[track].role is TrackRole.HEADLAND
        at = [i for i, s in enumerate(plan.segments) if s.track == track]
        between = plan.segments[at[0] : at[-1] + 1]
        assert all(
            s.track == track or (s.kind is SegmentKind.TURN and s.label == "square-corner")
            for s in between
        )
    assert any(t.role is TrackRole.WORKING for t in plan.tracks)
