"""Headlands (T-areas) and the working area (W-area) of one cell.

The cell is given in its *track frame*: tracks run along +x. An edge whose direction deviates
from x by more than :data:`SIDE_TOLERANCE` (in metres of lateral drift over its length) is an
*end edge*: tracks end on it, so a T-area of ``passes`` track widths runs along it. The other
edges are *side edges*, covered by the outermost tracks. With ``all_around`` every edge gets
a headland.

Headland passes follow the boundary at offsets ``(k + 0.5) * width``; their corners are rounded
with the turning radius, so the machine can drive them with the tool on: convex corners by an
opening of the offset polygon by a disc of radius R, concave ones (at reflex vertices of the
cell) by a disc of radius R joined to the pass by arcs of R (a closing of the outside): the
pass cuts the corner as close to the reflex vertex as its offset, rather than turning on the
spot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
import shapely.errors
from shapely.geometry import LinearRing, LineString, MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

from agriplan.coverage.drivable import DRIVE_TOLERANCE_M
from agriplan.machine import Machine

__all__ = [
    "SIDE_TOLERANCE",
    "HeadlandPass",
    "Headlands",
    "auto_headland_passes",
    "end_edge_mask",
    "largest_polygon",
    "make_headlands",
    "offset_pass",
    "rounded_pass",
    "within_offset",
]

SIDE_TOLERANCE = 0.05
"""A side edge may drift sideways by at most this fraction of a working width over its length."""

_RING_RESOLUTION = 8
_ROOM_RESOLUTION = 16
_GRID_M = 1e-6  # snap grid of overlays, metres
_ZIGZAG_M = 0.05  # pieces of a rounded pass shorter than this are merged, metres
_STRAY_M = 0.005  # how much closer to the boundary than its offset a pass may run, metres
_INSIDE_M = 0.005  # how far inside the disc rounding a concave corner the corner lies, beyond
# the depth by which the disc's polygon cuts inside its circle, metres


@dataclass(frozen=True)
class HeadlandPass:
    """One headland pass: ``area`` is the T-area it belongs to, ``index`` 0 = outermost."""

    line: LineString
    area: int
    index: int
    closed: bool


@dataclass(frozen=True)
class Headlands:
    """T-areas, their passes, and the W-area left for the straight tracks (track frame)."""

    t_areas: tuple[Polygon, ...]
    passes: tuple[HeadlandPass, ...]
    w_area: Polygon
    depth_m: float
    n_passes: int
    end_edges: tuple[bool, ...]


def auto_headland_passes(machine: Machine) -> int:
    """Fewest headland passes (T-area width in track widths) in which a U-turn fits.

    A U-turn between tracks at least 2R apart reaches R beyond the track ends and the
    implement sweeps half a width further: the T-area is ``ceil((R + w/2) / w)`` widths.
    """
    w, r = machine.width_m, machine.turn_radius_m
    return max(1, math.ceil((r + 0.5 * w) / w - 1e-9))


def largest_polygon(geom: shapely.Geometry) -> Polygon:
    """The largest polygon of a (multi)polygon or collection; an empty Polygon when none."""
    if isinstance(geom, Polygon):
        return geom
    polys = [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon | MultiPolygon)]
    flat: list[Polygon] = []
    for g in polys:
        flat.extend(g.geoms if isinstance(g, MultiPolygon) else [g])
    if not flat:
        return Polygon()
    return max(flat, key=lambda p: p.area)


def end_edge_mask(cell: Polygon, width_m: float, all_around: bool) -> np.ndarray:
    """Which exterior edges (of the CCW-oriented cell, track frame) are end edges."""
    xy = np.asarray(cell.exterior.coords)[:, :2]
    d = np.diff(xy, axis=0)
    n = len(d)
    if all_around:
        return np.ones(n, dtype=bool)
    tol = SIDE_TOLERANCE * width_m
    mask = np.abs(d[:, 1]) > tol
    # a run of near-parallel edges whose total lateral drift is large is an end chain too
    if not mask.all():
        start = int(np.argmax(mask)) if mask.any() else 0
        order = [(start + k) % n for k in range(n)]
        run: list[int] = []
        for idx in [*order, order[0]]:
            if not mask[idx] and idx not in run:
                run.append(idx)
                continue
            if run:
                ys = np.concatenate([xy[run, 1], xy[[r + 1 for r in run], 1]])
                if ys.max() - ys.min() > tol:
                    mask[run] = True
                run = []
    return mask


def _chains(cell: Polygon, mask: np.ndarray) -> list[LineString | LinearRing]:
    xy = np.asarray(cell.exterior.coords)[:, :2]
    n = len(mask)
    if mask.all():
        return [LinearRing(xy)]
    start = int(np.argmin(mask))  # a side edge
    chains: list[LineString | LinearRing] = []
    current: list[int] = []
    for k in range(1, n + 1):
        idx = (start + k) % n
        if mask[idx]:
            current.append(idx)
        elif current:
            pts = [xy[i] for i in current] + [xy[current[-1] + 1]]
            chains.append(LineString(pts))
            current = []
    if current:
        pts = [xy[i] for i in current] + [xy[current[-1] + 1]]
        chains.append(LineString(pts))
    return chains


def _pass_rings(cell: Polygon, width: float, radius: float, passes: int) -> list[LinearRing]:
    """Pass centre lines, outermost first, at offsets ``(k + 0.5) * width``.

    Each is the boundary at its offset with its corners rounded to ``radius``
    (:func:`rounded_pass`). Fewer passes are returned when the cell has no room for them all.
    """
    rings: list[LinearRing] = []
    for k in range(passes):
        offset = (k + 0.5) * width
        core = largest_polygon(
            cell.buffer(-(offset + radius), join_style="mitre", mitre_limit=10.0)
        )
        if core.is_empty or core.area <= 1e-9:
            break
        poly = offset_pass(core, cell, radius, offset)
        if poly.is_empty or poly.area <= 1e-9:
            break
        rings.append(orient(poly, 1.0).exterior)
    return rings


def offset_pass(core: Polygon, region: Polygon, radius: float, offset: float) -> Polygon:
    """The polygon of the headland pass ``offset`` inside ``region`` whose corners are rounded
    to ``radius``, from ``core`` (``region`` shrunk by ``offset + radius``):
    :func:`rounded_pass`, kept to its offset by :func:`within_offset`."""
    if radius <= 0:
        return core
    return within_offset(rounded_pass(core, radius, offset, region), region, offset)


def _cut_angle(radius: float) -> float:
    """Heading change a machine of turning radius ``radius`` drives by cutting the corner by
    :data:`~agriplan.coverage.drivable.DRIVE_TOLERANCE_M`."""
    return 2.0 * math.acos(radius / (radius + DRIVE_TOLERANCE_M))


_VERTEX_M = 0.01  # how near the border the reflex vertex behind a concave corner must be
_MIN_HALF_COS = 0.15  # corners turning more (163 degrees) keep the disc through them
_ARC_STEP_SHARE = 0.2  # of R: the spacing of the points on which tight concave arcs are found
_DIP_M = 0.1  # least depth by which a disc rounding a concave corner crosses the pass, metres


def rounded_pass(
    core: Polygon, radius: float, offset: float | None = None, region: Polygon | None = None
) -> Polygon:
    """``core`` grown by ``radius`` (convex corners rounded) with its concave corners rounded
    to ``radius`` from inside: the outside, with a disc of that radius at each concave corner
    (centred along the corner's bisector), closed by the same disc.

    Without ``offset`` each disc runs through its corner, so the pass swings wide of it. With
    the pass's ``offset`` inside ``region``, a disc sits as far out as keeps the pass that far
    from the region's reflex vertex behind the corner (:func:`_hugging`): the pass then cuts
    the corner instead, as close to the vertex as it runs to the sides.

    A core with holes (a region round obstacles) keeps them: the concave corners of a hole's
    ring (the obstacle's convex corners) are rounded the same way, so the pass round the
    obstacle swings out past each corner of it."""
    grown = orient(largest_polygon(core.buffer(radius, quad_segs=_RING_RESOLUTION)), 1.0)
    frame = shapely.box(*grown.buffer(3 * radius).bounds)
    # each ring's side of the outside (beyond the border, inside a hole) is rounded on its
    # own: closed together, two sides less than two radii apart would pinch the pass between
    sides = [frame.difference(Polygon(grown.exterior)), *map(Polygon, grown.interiors)]
    closed_sides = []
    rounding = False
    for ring, side in zip((grown.exterior, *grown.interiors), sides, strict=True):
        discs: list[Polygon] = []
        tips: list[Polygon] = []
        for xy, concave in _concave_corners(ring, radius):
            ring_discs, ring_tips = _corner_discs(xy, concave, radius, offset, region)
            discs.extend(ring_discs)
            tips.extend(ring_tips)
        rounding = rounding or bool(discs)
        closed_sides.append(_rounded_side(side, discs, tips, radius) if discs else side)
    if not rounding:
        return grown
    closed = shapely.union_all(closed_sides, grid_size=_GRID_M)
    rounded = largest_polygon(_overlay(shapely.difference, frame, closed))
    if rounded.is_empty:
        return rounded
    # where the closing's arcs meet the discs and the offset, centimetre zigzags are left
    rounded = orient(rounded, 1.0)
    shell = _unzigzagged(rounded.exterior)
    if len(shell) < 3:
        return rounded
    holes = [h for h in map(_unzigzagged, rounded.interiors) if len(h) >= 3]
    clean = Polygon(shell, holes)
    return largest_polygon(clean if clean.is_valid else shapely.make_valid(clean))


def _rounded_side(
    side: BaseGeometry, discs: list[Polygon], tips: list[Polygon], radius: float
) -> BaseGeometry:
    """One side of a pass's outside with the tips it cuts taken off, its discs added, and
    closed by ``radius`` (the corners where a disc meets the pass's edge rounded)."""
    if tips:
        # on the snap grid: a tip's leg along a hole's edge leaves a sliver that makes the
        # plain difference invalid, and the union below would drop part of a disc
        side = shapely.make_valid(_overlay(shapely.difference, side, shapely.union_all(tips)))
    side = shapely.union_all([side, *discs], grid_size=_GRID_M)
    return side.buffer(radius, quad_segs=2 * _RING_RESOLUTION).buffer(
        -radius, quad_segs=2 * _RING_RESOLUTION
    )


def _unzigzagged(ring: LinearRing) -> np.ndarray:
    """The ring's vertices without those closer than :data:`_ZIGZAG_M` to the last kept (the
    ring closes on its first vertex, so the last kept are also that far from it)."""
    xy = np.asarray(ring.coords)[:-1]
    keep = [0]
    for i in range(1, len(xy)):
        if math.hypot(*(xy[i] - xy[keep[-1]])) >= _ZIGZAG_M:
            keep.append(i)
    while len(keep) > 1 and math.hypot(*(xy[keep[-1]] - xy[0])) < _ZIGZAG_M:
        keep.pop()
    return xy[keep]


def _turns(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Turn at each vertex of a closed ring ``xy`` (negative: a right turn, a concave corner
    of the polygon on its left), and the edges coming in and going out."""
    d_in = xy - np.roll(xy, 1, axis=0)
    d_out = np.roll(xy, -1, axis=0) - xy
    cross = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
    return np.arctan2(cross, (d_in * d_out).sum(axis=1)), d_in, d_out


def _concave_corners(ring: LinearRing, radius: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """The concave corners of a pass's ring that need rounding: ``(xy, indices)`` pairs.

    A kink that the machine drives by cutting it within the guidance tolerance needs none. A
    concave arc tighter than the turning radius, drawn so finely that no vertex turns by that
    much (a round pond's border), is found on points taken every :data:`_ARC_STEP_SHARE` of
    R along the ring instead: each that turns more than that step allows at radius R (those
    beside a kink already found excepted)."""
    xy = np.asarray(ring.coords)[:-1]
    if len(xy) < 3:
        return []
    least = 0.5 * _cut_angle(radius)
    kinks = _turns(xy)[0] < -least
    out = [(xy, np.nonzero(kinks)[0])]
    step = _ARC_STEP_SHARE * radius
    n = int(ring.length // step)
    if n >= 3:
        along = np.linspace(0.0, ring.length, n, endpoint=False)
        points = shapely.get_coordinates(shapely.line_interpolate_point(ring, along))
        p_turn, p_in, p_out = _turns(points)
        mean = 0.5 * (np.hypot(*p_in.T) + np.hypot(*p_out.T))
        tight = (p_turn < -least) & (-p_turn * radius > mean)
        if kinks.any():
            near = shapely.distance(shapely.points(points), shapely.multipoints(xy[kinks]))
            tight &= near > step
        out.append((points, np.nonzero(tight)[0]))
    return [(pts, idx) for pts, idx in out if len(idx)]


def _corner_discs(
    xy: np.ndarray,
    concave: np.ndarray,
    radius: float,
    offset: float | None,
    region: Polygon | None,
) -> tuple[list[Polygon], list[Polygon]]:
    """The discs rounding the concave corners ``xy[concave]`` of one ring ``xy`` of a pass (the
    polygon on its left), and the tips the pass cuts where a disc hugs a reflex vertex
    (:func:`_hugging`)."""
    turn, d_in, d_out = _turns(xy)
    u_in = d_in[concave] / np.hypot(*d_in[concave].T)[:, None]
    u_out = d_out[concave] / np.hypot(*d_out[concave].T)[:, None]
    # the bisector pointing out of the polygon: between the right normals of both edges
    normal = np.column_stack([u_in[:, 1] + u_out[:, 1], -(u_in[:, 0] + u_out[:, 0])])
    normal /= np.hypot(*normal.T)[:, None]
    sagitta = radius * (1.0 - math.cos(math.pi / (4 * _RING_RESOLUTION)))
    reach = np.full(len(concave), radius)
    tips: list[Polygon] = []
    if offset is not None and region is not None:
        reach, tips = _hugging(
            xy, concave, -turn[concave], u_in, u_out, normal, radius, offset, region
        )
    centres = xy[concave] + (reach - sagitta - _INSIDE_M)[:, None] * normal
    discs = shapely.buffer(shapely.points(centres), radius, quad_segs=_RING_RESOLUTION)
    return list(discs), tips


def _hugging(
    xy: np.ndarray,
    concave: np.ndarray,
    turn: np.ndarray,
    u_in: np.ndarray,
    u_out: np.ndarray,
    normal: np.ndarray,
    radius: float,
    offset: float,
    region: Polygon,
) -> tuple[np.ndarray, list[Polygon]]:
    """For the concave corners ``xy[concave]`` of a pass (turning right by ``turn`` radians,
    sides along ``u_in`` and ``u_out``), how far out along the bisector the disc rounding
    each is centred, and the tips of the outside between the corner and its disc that the
    pass then cuts.

    The border's reflex vertex lies ``offset / cos(turn / 2)`` beyond the corner; a disc
    centred ``t`` out keeps the pass ``offset`` from it for ``t <= offset / cos + R - offset``,
    and a disc centred farther than ``(R - dip) / cos`` would no longer cross both sides (a
    pass ``R`` or more from the border rounds the corner by that nearly tangent disc). A
    corner turning more than 163 degrees, whose sides are too short for the tip, or with no
    reflex vertex of ``region`` where one should be (the corner comes from several nearby
    features), keeps the disc through it."""
    half = np.cos(0.5 * turn)
    behind = xy[concave] + (offset / np.maximum(half, 1e-9))[:, None] * normal
    on_border = shapely.distance(shapely.points(behind), region.boundary) < _VERTEX_M
    reach = np.full(len(concave), radius)
    tips: list[Polygon] = []
    n = len(xy)
    for j, i in enumerate(concave):
        c = float(half[j])
        if c < _MIN_HALF_COS or not on_border[j]:
            continue
        t = min((radius - _DIP_M) / c, offset / c + radius - offset)
        if t <= radius + 1e-6:
            continue
        # where the disc crosses the sides: the tip runs a little short of the far crossing
        foot, depth = t * math.sqrt(1.0 - c * c), t * c
        length = foot + 0.9 * math.sqrt(max(radius * radius - depth * depth, 0.0))
        back = math.hypot(*(xy[i] - xy[(i - 1) % n]))
        ahead = math.hypot(*(xy[(i + 1) % n] - xy[i]))
        if length > 0.9 * min(back, ahead):
            continue
        reach[j] = t
        tips.append(Polygon([xy[i], xy[i] - length * u_in[j], xy[i] + length * u_out[j]]))
    return reach, tips


def within_offset(poly: Polygon, region: Polygon, offset: float) -> Polygon:
    """A rounded pass's polygon cut back to ``offset`` inside ``region`` where it (its border or
    a hole round an obstacle) strays more than :data:`_STRAY_M` closer to the boundary. The
    closing that rounds its concave corners draws arcs as chords: the vertex where an arc
    meets a straight piece can sit a sagitta (up to 2.5 cm) off, and tilt the whole straight
    piece towards the boundary."""
    if poly.is_empty or not shapely.dwithin(poly.boundary, region.boundary, offset - _STRAY_M):
        return poly
    # round about reflex vertices, as the true erosion is (chords within 2 mm of a 1.5 m arc)
    room = region.buffer(-offset, quad_segs=_ROOM_RESOLUTION)
    return largest_polygon(_overlay(shapely.intersection, poly, room))


def _swept(line: LineString, width: float) -> Polygon:
    return line.buffer(
        0.5 * width, cap_style="flat", join_style="round", quad_segs=_RING_RESOLUTION
    )


def make_headlands(cell: Polygon, machine: Machine, passes: int, *, all_around: bool) -> Headlands:
    """Build the T-areas, their passes and the W-area of ``cell`` (track frame, CCW).

    Parameters
    ----------
    cell : Polygon
        The cell in the track frame (tracks along +x), metres.
    machine : Machine
        Gives the working width and turning radius.
    passes : int
        Number of headland passes (>= 0).
    all_around : bool
        Headland along every edge.

    The W-area is what the passes' implement strips leave of the cell (its largest part).
    """
    cell = orient(cell, 1.0)
    w, r = machine.width_m, machine.turn_radius_m
    mask = end_edge_mask(cell, w, all_around)
    if passes == 0 or not mask.any():
        return Headlands((), (), cell, 0.0, 0, tuple(bool(m) for m in mask))
    chains = _chains(cell, mask)
    rings = _pass_rings(cell, w, r, passes)
    passes = len(rings)
    depth = passes * w
    reach = depth + r + w  # open passes run this far along the side edges
    pass_list: list[HeadlandPass] = []
    if len(chains) == 1 and isinstance(chains[0], LinearRing):
        for k, ring in enumerate(rings):
            pass_list.append(HeadlandPass(LineString(ring.coords), 0, k, True))
    else:
        for area, chain in enumerate(chains):
            zone = chain.buffer(reach)
            for k, ring in enumerate(rings):
                piece = _open_piece(ring, zone)
                if piece is not None:
                    pass_list.append(HeadlandPass(piece, area, k, False))
    t_areas: list[Polygon] = []
    for area in sorted({p.area for p in pass_list}):
        sweep = shapely.union_all(
            [_swept(p.line, w) for p in pass_list if p.area == area], grid_size=_GRID_M
        )
        t_areas.append(largest_polygon(_overlay(shapely.intersection, sweep, cell)))
    if t_areas:
        union = shapely.union_all(t_areas, grid_size=_GRID_M)
        w_area = largest_polygon(_overlay(shapely.difference, cell, union))
    else:
        w_area = cell
    return Headlands(
        tuple(t_areas), tuple(pass_list), w_area, depth, passes, tuple(bool(m) for m in mask)
    )


def _overlay(op, a, b):  # type: ignore[no-untyped-def]
    """A set operation on the snap grid (both inputs snapped), repaired inputs as a fallback."""
    try:
        return op(a, b, grid_size=_GRID_M)
    except shapely.errors.GEOSException:
        return op(shapely.make_valid(a).buffer(0), shapely.make_valid(b).buffer(0))


def _open_piece(ring: LinearRing, zone: Polygon) -> LineString | None:
    part = ring.intersection(zone)
    if part.is_empty:
        return None
    merged = shapely.line_merge(part) if not isinstance(part, LineString) else part
    lines = [merged] if isinstance(merged, LineString) else list(getattr(merged, "geoms", []))
    lines = [g for g in lines if isinstance(g, LineString) and g.length > 1e-6]
    if not lines:
        return None
    if len(lines) > 1:
        # the ring's seam splits the piece: join pieces that touch end to start
        lines.sort(key=lambda g: g.length, reverse=True)
        first = lines[0]
        for other in lines[1:]:
            if _touch(first, other):
                if np.allclose(other.coords[-1], first.coords[0]):
                    first = LineString(list(other.coords) + list(first.coords)[1:])
                elif np.allclose(first.coords[-1], other.coords[0]):
                    first = LineString(list(first.coords) + list(other.coords)[1:])
        return first
    return lines[0]


def _touch(a: LineString, b: LineString) -> bool:
    ends_a = [a.coords[0], a.coords[-1]]
    ends_b = [b.coords[0], b.coords[-1]]
    return any(np.allclose(p, q) for p in ends_a for q in ends_b)
