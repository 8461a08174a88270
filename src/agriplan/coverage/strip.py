"""A narrow strip worked along its length: tracks between its two long sides.

A strip narrower than a turn (an arm of a field, a neck between two of its parts) worked across
has short tracks whose every connection is sharp: no manoeuvre of the turning radius fits
between them. Worked along, it has a few long tracks that turn at its ends, in the cells it
opens on. The tracks run between its two long sides, spread evenly across it, so a bent strip
is followed as it bends and one that widens is still covered; it has no headlands.

Lengths metres, angles radians.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import shapely.ops
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.polygon import orient

from agriplan.coverage.curved import drive_tracks, plan_cost
from agriplan.coverage.drivable import sharp_corners
from agriplan.coverage.shuttle import long_axis
from agriplan.coverage.transit import TransitGraph
from agriplan.coverage.types import (
    CellPlan,
    CoverageOptions,
    Segment,
    SegmentKind,
    Strategy,
    TrackRole,
)
from agriplan.machine import Machine

__all__ = ["ALONG_RAD", "long_sides", "plan_strip_cell", "strip_tracks"]

ALONG_RAD = math.radians(35.0)
"""Most an edge may turn away from the strip's long axis and still belong to a long side."""

INSET_MARGIN_M = 1e-3
"""Beyond half a width, how far the outer tracks keep from the sides (the chords of the offset
arcs pass inside them), metres."""
QUAD_SEGS = 64
"""Chords per quarter circle of the offset curves and insets (their sag stays under 0.1 mm for
a half width of 1.5 m)."""
MAX_CUTS = 4
"""Most times a track is cut at a sharp corner before it is kept as it is."""


def long_sides(cell: Polygon) -> tuple[LineString, ...]:
    """The runs of the cell's outer ring along its long axis, longest first.

    A run is a chain of consecutive edges each within :data:`ALONG_RAD` of the long axis of
    the cell's minimum rotated rectangle (:func:`agriplan.coverage.shuttle.long_axis`).
    """
    axis = long_axis(cell)
    xy = np.asarray(orient(cell, 1.0).exterior.coords)[:-1, :2]
    n = len(xy)
    d = np.roll(xy, -1, axis=0) - xy
    off = (np.arctan2(d[:, 1], d[:, 0]) - axis) % math.pi
    along = np.minimum(off, math.pi - off) <= ALONG_RAD
    if along.all() or not along.any():
        return ()
    first = int(np.argmin(along))  # an edge across: runs never wrap past it
    runs: list[list[int]] = []
    run: list[int] = []
    for k in [*np.roll(np.arange(n), -first).tolist(), first]:
        if along[k]:
            run.append(k)
        elif run:
            runs.append(run)
            run = []
    sides = [LineString(xy[[*r, (r[-1] + 1) % n]]) for r in runs]
    return tuple(sorted(sides, key=lambda s: -s.length))


def strip_tracks(
    cell: Polygon, region: Polygon, width_m: float, turn_radius_m: float = 0.0
) -> tuple[LineString, ...]:
    """Tracks between the strip's longest side and the longest one facing it across the strip
    (:func:`long_sides`), the first side's first.

    The outer tracks run half a width inside the sides (their offset curves); the others are
    spread evenly between them, as few as leave no gap wider than ``width_m`` where the strip
    is widest, so every track bends as the sides do. Tracks are carried on straight to the
    strip's ends and clipped to the cell kept half a width inside ``region`` (the longest piece
    of each is kept). With ``turn_radius_m``, a track that bends faster than that radius allows
    (where the sides round the strip's ends) is cut there (:func:`_drivable`).
    """
    axis = long_axis(cell)
    u_dir = np.array([math.cos(axis), math.sin(axis)])
    pair = _facing_sides(cell, long_sides(cell), u_dir)
    if pair is None:
        return ()
    inset = 0.5 * width_m + INSET_MARGIN_M
    insets = [_inward(side, cell, inset) for side in pair]
    if any(line is None for line in insets):
        return ()
    walls = [_wall(line, u_dir) for line in insets if line is not None]
    if any(len(u) < 2 for _, u in walls):
        return ()
    (xa, ua), (xb, ub) = walls
    lo, hi = max(ua[0], ub[0]), min(ua[-1], ub[-1])
    if hi - lo < width_m:
        return ()
    u = np.unique(np.clip(np.concatenate([ua, ub]), lo, hi))
    pa = np.column_stack([np.interp(u, ua, xa[:, 0]), np.interp(u, ua, xa[:, 1])])
    pb = np.column_stack([np.interp(u, ub, xb[:, 0]), np.interp(u, ub, xb[:, 1])])
    gap = float(np.hypot(*(pb - pa).T).max())
    n = 1 + max(1, math.ceil(gap / width_m - 1e-9))
    # the outer tracks lie half the margin inside the edge of where tracks are kept
    keep = cell.intersection(region.buffer(-inset + 0.5 * INSET_MARGIN_M, quad_segs=QUAD_SEGS))
    reach = float(cell.length)
    out = []
    for i in range(n):
        mid = pa + (i / (n - 1)) * (pb - pa)
        ends = [mid[0] - reach * u_dir, *mid, mid[-1] + reach * u_dir]
        piece = LineString(ends).intersection(keep)
        lines = [g for g in getattr(piece, "geoms", [piece]) if isinstance(g, LineString)]
        lines = [g for g in lines if g.length > width_m]
        if lines:
            track = _drivable(max(lines, key=lambda g: g.length), turn_radius_m)
            if track.length > width_m:
                out.append(track)
    return tuple(out)


def _drivable(line: LineString, turn_radius_m: float) -> LineString:
    """The longest piece of ``line`` between its sharp corners
    (:func:`agriplan.coverage.drivable.sharp_corners`), which a machine of turning radius
    ``turn_radius_m`` follows as it is; ``line`` itself for a radius of 0."""
    for _ in range(MAX_CUTS):
        work = Segment(SegmentKind.WORK, line, 0.0, 0.0, True)
        corners = sharp_corners([work], turn_radius_m)
        if not corners:
            break
        cuts = sorted(line.project(Point(x, y)) for x, y, _ in corners)
        a, b = max(itertools.pairwise([0.0, *cuts, line.length]), key=lambda ab: ab[1] - ab[0])
        line = shapely.ops.substring(line, a, b)
    return line


def _facing_sides(
    cell: Polygon, sides: tuple[LineString, ...], u_dir: np.ndarray
) -> tuple[LineString, LineString] | None:
    """The longest of ``sides`` and the longest on the other side of the cell's long axis."""
    if len(sides) < 2:
        return None
    c = np.asarray(cell.centroid.coords[0])
    normal = np.array([-u_dir[1], u_dir[0]])
    side_of = [float((np.asarray(s.centroid.coords[0]) - c) @ normal) for s in sides]
    facing = [s for s, v in zip(sides[1:], side_of[1:], strict=True) if v * side_of[0] < 0]
    return (sides[0], facing[0]) if facing else None


def _inward(side: LineString, cell: Polygon, distance: float) -> LineString | None:
    """``side`` offset by ``distance`` into the cell (the longest piece); None when nothing
    of it is left (a side shorter than the offset turns)."""
    probe = [side.offset_curve(d).intersection(cell).length for d in (distance, -distance)]
    off = side.offset_curve(distance if probe[0] >= probe[1] else -distance, quad_segs=QUAD_SEGS)
    lines = [
        g for g in getattr(off, "geoms", [off]) if isinstance(g, LineString) and not g.is_empty
    ]
    lines = [g for g in lines if len(g.coords) >= 2]
    return max(lines, key=lambda g: g.length) if lines else None


def _wall(line: LineString, u_dir: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points of ``line`` ordered along ``u_dir`` and their coordinate along it (strictly
    increasing: points that would turn back are dropped)."""
    xy = np.asarray(line.coords)[:, :2]
    u = xy @ u_dir
    if u[-1] < u[0]:
        xy, u = xy[::-1], u[::-1]
    ahead = np.concatenate([[True], u[1:] > np.maximum.accumulate(u)[:-1]])
    return xy[ahead], u[ahead]


def plan_strip_cell(
    cell: Polygon,
    machine: Machine,
    options: CoverageOptions,
    region: Polygon,
    tg: TransitGraph | None = None,
) -> CellPlan | None:
    """The cell worked along its length (:func:`strip_tracks`) in boustrophedon order, turns
    and transits anywhere in ``region`` (``tg`` its transit graph); None when no track comes
    out."""
    tracks = strip_tracks(cell, region, machine.width_m, machine.turn_radius_m)
    if not tracks:
        return None
    items = [
        (t if i % 2 == 0 else LineString(list(t.coords)[::-1]), TrackRole.WORKING)
        for i, t in enumerate(tracks)
    ]
    segments, out_tracks = drive_tracks(items, machine, region, tg)
    cost = plan_cost(segments, options.objective)
    return CellPlan(
        cell=cell,
        headlands=(),
        tracks=tuple(out_tracks),
        segments=tuple(segments),
        start=segments[0].start,
        end=segments[-1].end,
        strategy=Strategy.STRIP,
        cost=cost,
        angle_rad=long_axis(cell),
        headland_passes=0,
        strategy_costs={Strategy.STRIP.value: cost},
        working_area=cell,
    )
