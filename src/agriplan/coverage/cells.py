"""Cell decomposition of a workable area: plane sweep, concave splits and merging.

Seed (B) §3.2-3.3 plans a field cell by cell. A *cell* here is a polygon that every straight track
along its direction crosses in one piece (it is *monotone* for that direction), so the single-cell
planner can cover it.

* :func:`boustrophedon_cells` sweeps a line across the area (vertical plane sweep in the frame
  where the tracks are horizontal) and closes a cell at each critical point, where the number of
  pieces the sweep line meets changes (obstacle tops and bottoms, concave boundary vertices).
* :func:`split_concave` cuts a polygon without holes at its concave vertices, each cut the
  shortest segment from the vertex that makes both sides convex there (the paper's rule; every
  cut adds a T-area to cover).
* :func:`merge_cells` joins neighbouring cells back when one direction serves their union.
* :func:`decompose` chains them and keeps the decomposition with the smallest estimated cost.

All lengths are metres, angles radians counter-clockwise from the x axis (east).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity, ops
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from agriplan.coverage.direction import width_across
from agriplan.errors import InfeasiblePlanError, InvalidFieldError

__all__ = [
    "Decomposition",
    "boustrophedon_cells",
    "candidate_angles",
    "crosses_in_one_piece",
    "decompose",
    "merge_cells",
    "narrowest_first",
    "polygons_of",
    "split_concave",
]

_EPS = 1e-7
_GRID_M = 1e-6
DEFAULT_SIMPLIFY_M = 0.25
"""Tolerance of the simplification applied before sweeping, metres (kills vertex jitter)."""
BENT_SOLIDITY = 0.9
"""A cell whose area is below this share of its convex hull's is cut at its concave vertices."""
DEFAULT_MIN_REFLEX_RAD = math.radians(12.0)
"""A concave vertex turning less than this is treated as straight by :func:`split_concave`."""


@dataclass(frozen=True)
class Decomposition:
    """Cells of a workable area and how they were made.

    Attributes
    ----------
    cells : tuple of shapely.Polygon
        The cells, disjoint, their union the decomposed area (metres, the area's CRS).
    angles : tuple of float or None
        Per cell, a track direction (radians) for which every track crosses the cell in one piece
        (up to notches of about one working width, where tiny cells were absorbed); None when the
        cell is convex (any direction does) or no such direction was found.
    cuts : tuple of shapely.LineString
        Boundaries between neighbouring cells (each adds a T-area to be covered).
    method : str
        ``"single"``, ``"sweep"`` or ``"concave"``.
    cost : float
        The estimated cost the decomposition was chosen by (metres of path).
    """

    cells: tuple[Polygon, ...]
    angles: tuple[float | None, ...]
    cuts: tuple[LineString, ...]
    method: str
    cost: float

    @property
    def n_cells(self) -> int:
        """Number of cells."""
        return len(self.cells)


def polygons_of(geometry: BaseGeometry, *, min_area_m2: float = 1e-6) -> list[Polygon]:
    """The polygon parts of any geometry (collections flattened), dropping slivers."""
    if geometry is None or geometry.is_empty:
        return []
    if isinstance(geometry, Polygon):
        return [geometry] if geometry.area > min_area_m2 else []
    parts = getattr(geometry, "geoms", ())
    out: list[Polygon] = []
    for part in parts:
        out.extend(polygons_of(part, min_area_m2=min_area_m2))
    return out


def _clean(cell: Polygon) -> Polygon:
    """Snap to the micrometre grid: removes the zero-width spikes unions leave on shared edges."""
    snapped = shapely.set_precision(cell, _GRID_M)
    parts = polygons_of(snapped, min_area_m2=1e-9)
    return max(parts, key=lambda p: p.area) if parts else cell


def _rotate(geom: BaseGeometry, angle_rad: float) -> BaseGeometry:
    return affinity.rotate(geom, angle_rad, origin=(0.0, 0.0), use_radians=True)


def _ring_coords(polygon: Polygon) -> np.ndarray:
    rings = [np.asarray(polygon.exterior.coords)[:-1]]
    rings += [np.asarray(r.coords)[:-1] for r in polygon.interiors]
    return np.concatenate(rings)


def _check_region(region: BaseGeometry) -> Polygon:
    if not isinstance(region, Polygon) or region.is_empty:
        raise InvalidFieldError(
            "a cell decomposition needs one polygon, got "
            f"{getattr(region, 'geom_type', region)!r}: "
            "decompose each part of a multi-part area on its own"
        )
    if not region.is_valid:
        raise InvalidFieldError(
            "the area to decompose is not a valid polygon (self-intersecting?): "
            "repair it first, e.g. with shapely.make_valid"
        )
    return region


def _ring_extrema_y(xy: np.ndarray) -> np.ndarray:
    """y of the vertices of a closed ring (last point not repeated) that are local extrema in y."""
    y = xy[:, 1]
    prev, nxt = np.roll(y, 1), np.roll(y, -1)
    crit = ((y >= prev) & (y >= nxt)) | ((y <= prev) & (y <= nxt))
    return y[crit]


def _sweep_levels(rotated: Polygon) -> np.ndarray:
    """Sweep-line levels: the critical points (local y extrema) of every ring."""
    rings = [np.asarray(rotated.exterior.coords)[:-1]]
    rings += [np.asarray(r.coords)[:-1] for r in rotated.interiors]
    ys = np.unique(np.concatenate([_ring_extrema_y(r) for r in rings]))
    if len(ys) < 2:
        return ys
    keep = np.concatenate([[True], np.diff(ys) > 0.5 * _GRID_M])
    return ys[keep]


def _sweep_trapezoids(rotated: Polygon) -> list[list[Polygon]]:
    ys = _sweep_levels(rotated)
    minx, _, maxx, _ = rotated.bounds
    boxes = shapely.box(minx - 1.0, ys[:-1], maxx + 1.0, ys[1:])
    pieces = shapely.intersection(rotated, boxes)
    return [polygons_of(p, min_area_m2=1e-9) for p in pieces]


class _UnionFind:
    def __init__(self, n: int) -> None:
        self.parent = list(range(n))

    def find(self, i: int) -> int:
        while self.parent[i] != i:
            self.parent[i] = self.parent[self.parent[i]]
            i = self.parent[i]
        return i

    def union(self, i: int, j: int) -> None:
        ri, rj = self.find(i), self.find(j)
        if ri != rj:
            self.parent[max(ri, rj)] = min(ri, rj)


def boustrophedon_cells(region: Polygon, angle_rad: float) -> tuple[Polygon, ...]:
    """Boustrophedon (plane-sweep) decomposition for tracks along ``angle_rad``.

    The sweep line runs along the tracks and moves across them; a cell ends wherever the number of
    pieces the sweep line cuts from the area changes (a critical point of the boundary or of an
    obstacle). Every line along ``angle_rad`` crosses each cell in one piece.

    Parameters
    ----------
    region : shapely.Polygon
        The workable area, holes being obstacles (metres).
    angle_rad : float
        Track direction, radians counter-clockwise from east.

    Returns
    -------
    tuple of shapely.Polygon
        Disjoint cells whose union is ``region``, largest first.

    Examples
    --------
    >>> from shapely.geometry import Polygon
    >>> ring = Polygon([(0, 0), (10, 0), (10, 10), (0, 10)], [[(4, 4), (6, 4), (6, 6), (4, 6)]])
    >>> len(boustrophedon_cells(ring, 0.0))
    4
    """
    region = _check_region(region)
    rotated = _rotate(region, -angle_rad)
    # snap to a micrometre grid: edges along the sweep line become exactly level, so the slab
    # boundaries run exactly along them instead of a rounding error away
    rotated = shapely.set_precision(rotated, _GRID_M)
    if not isinstance(rotated, Polygon):
        parts = polygons_of(rotated)
        rotated = max(parts, key=lambda p: p.area) if parts else Polygon()
    if rotated.is_empty:
        return ()
    slabs = _sweep_trapezoids(rotated)
    flat: list[Polygon] = []
    index: list[list[int]] = []
    for slab in slabs:
        index.append(list(range(len(flat), len(flat) + len(slab))))
        flat.extend(slab)
    if not flat:
        return ()
    uf = _UnionFind(len(flat))
    for k in range(len(slabs) - 1):
        lower, upper = index[k], index[k + 1]
        if not lower or not upper:
            continue
        ups: dict[int, list[int]] = {i: [] for i in lower}
        downs: dict[int, list[int]] = {j: [] for j in upper}
        for i in lower:
            bi = flat[i].bounds
            for j in upper:
                bj = flat[j].bounds
                if bi[2] < bj[0] - _EPS or bj[2] < bi[0] - _EPS:
                    continue
                if flat[i].intersection(flat[j]).length > 1e-6:
                    ups[i].append(j)
                    downs[j].append(i)
        for i in lower:
            if len(ups[i]) == 1 and len(downs[ups[i][0]]) == 1:
                uf.union(i, ups[i][0])
    groups: dict[int, list[Polygon]] = {}
    for i, piece in enumerate(flat):
        groups.setdefault(uf.find(i), []).append(piece)
    cells = []
    for pieces in groups.values():
        merged = shapely.union_all(pieces) if len(pieces) > 1 else pieces[0]
        for part in polygons_of(merged, min_area_m2=1e-9):
            cells.append(_clean(_rotate(part, angle_rad)))
    cells.sort(key=lambda c: -c.area)
    return tuple(cells)


def crosses_in_one_piece(polygon: Polygon, angle_rad: float, *, tolerance_m: float = 0.0) -> bool:
    """Whether every line along ``angle_rad`` crosses ``polygon`` in at most one piece.

    True exactly when the outer ring, measured across the tracks, rises once from its minimum to
    its maximum and falls once back; a polygon with holes never is. Reversals of at most
    ``tolerance_m`` (metres across the tracks) are ignored, so notches that shallow pass (and
    always the 10 micrometres of grid snapping).
    """
    if polygon.interiors or polygon.is_empty:
        return False
    xy = np.asarray(polygon.exterior.coords)[:-1]
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    across = -xy[:, 0] * s + xy[:, 1] * c
    tol = max(tolerance_m, 10.0 * _GRID_M)
    seq = np.roll(across, -int(np.argmin(across)))
    imax = int(np.argmax(seq))
    rising = seq[: imax + 1]
    falling = np.concatenate([seq[imax:], seq[:1]])
    drop = float((np.maximum.accumulate(rising) - rising).max())
    rise = float((falling - np.minimum.accumulate(falling)).max())
    return drop <= tol and rise <= tol


def candidate_angles(
    polygon: Polygon, *, max_angles: int = 6, simplify_m: float = 1.0
) -> list[float]:
    """Track directions worth trying: the directions of the longest edges, in [0, pi).

    The longest edges of the simplified outer ring (and of the holes) come first; directions
    closer than 2 degrees to one already listed are skipped.
    """
    shape = polygon.simplify(simplify_m)
    if not isinstance(shape, Polygon) or shape.is_empty:
        shape = polygon
    edges: list[tuple[float, float]] = []
    for ring in [shape.exterior, *shape.interiors]:
        xy = np.asarray(ring.coords)
        d = np.diff(xy, axis=0)
        lengths = np.hypot(d[:, 0], d[:, 1])
        angles = np.mod(np.arctan2(d[:, 1], d[:, 0]), math.pi)
        edges.extend(zip(lengths.tolist(), angles.tolist(), strict=True))
    edges.sort(key=lambda e: -e[0])
    out: list[float] = []
    for _, a in edges:
        if all(_angle_gap(a, b) > math.radians(2.0) for b in out):
            out.append(a)
        if len(out) >= max_angles:
            break
    return out or [0.0]


def _angle_gap(a: float, b: float) -> float:
    d = abs(a - b) % math.pi
    return min(d, math.pi - d)


def _reflex_vertices(polygon: Polygon, min_reflex_rad: float) -> list[tuple[int, float]]:
    xy = np.asarray(shapely.geometry.polygon.orient(polygon, 1.0).exterior.coords)[:-1]
    prev = np.roll(xy, 1, axis=0)
    nxt = np.roll(xy, -1, axis=0)
    a, b = xy - prev, nxt - xy
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    dot = (a * b).sum(axis=1)
    turn = np.arctan2(cross, dot)  # > 0 left (convex in a CCW ring), < 0 right (concave)
    idx = np.nonzero(turn < -min_reflex_rad)[0]
    return sorted(((int(i), float(-turn[i])) for i in idx), key=lambda t: -t[1])


def _shortest_cut(polygon: Polygon, i: int) -> LineString | None:
    ccw = shapely.geometry.polygon.orient(polygon, 1.0)
    xy = np.asarray(ccw.exterior.coords)[:-1]
    n = len(xy)
    v, p, q = xy[i], xy[(i - 1) % n], xy[(i + 1) % n]
    e1 = (v - p) / max(np.hypot(*(v - p)), _EPS)
    e2 = (v - q) / max(np.hypot(*(v - q)), _EPS)
    mid = e1 + e2
    if np.hypot(*mid) < 1e-9:
        return None
    mid = mid / np.hypot(*mid)
    size = 4.0 * max(polygon.length, 1.0)
    wedge = Polygon([v, v + size * e1, v + size * mid, v + size * e2])
    boundary = ccw.exterior.difference(Point(v).buffer(1e-6))
    hits = boundary.intersection(wedge)
    if hits.is_empty:
        return None
    target = ops.nearest_points(Point(v), hits)[1]
    cut = LineString([v, (target.x, target.y)])
    if cut.length < 1e-6:
        return None
    return cut


def _split(polygon: Polygon, i: int, cut: LineString) -> list[Polygon]:
    """Cut a hole-free polygon along ``cut``, from its vertex ``i`` to a point on its boundary.

    The pieces are built by walking the ring (exact), not by noding, so a cut that runs along an
    edge's extension still splits.
    """
    ccw = shapely.geometry.polygon.orient(polygon, 1.0)
    xy = np.asarray(ccw.exterior.coords)[:-1]
    n = len(xy)
    q = np.asarray(cut.coords[-1])
    a, b = xy, np.roll(xy, -1, axis=0)
    ab = b - a
    t = np.clip(((q - a) * ab).sum(axis=1) / np.maximum((ab * ab).sum(axis=1), 1e-300), 0, 1)
    dist = np.hypot(*(a + t[:, None] * ab - q).T)
    j = int(np.argmin(dist))  # q lies on edge j -> j+1
    if j == i or (j + 1) % n == i:
        return [polygon]
    first = [xy[(i + k) % n] for k in range((j - i) % n + 1)] + [q]
    second = [q] + [xy[(j + 1 + k) % n] for k in range((i - j - 1) % n + 1)]
    out = []
    for ring in (first, second):
        piece = Polygon(ring)
        if not piece.is_valid:
            piece = shapely.make_valid(piece)
        out.extend(polygons_of(piece, min_area_m2=1e-9))
    if len(out) < 2 or abs(sum(p.area for p in out) - polygon.area) > 1e-6 * polygon.area:
        return [polygon]
    return out


def split_concave(
    polygon: Polygon,
    *,
    min_reflex_rad: float = DEFAULT_MIN_REFLEX_RAD,
    max_cells: int = 64,
    min_solidity: float = 1.0,
) -> tuple[tuple[Polygon, ...], tuple[LineString, ...]]:
    """Cut a polygon without holes at its concave vertices until every piece is convex enough.

    At the sharpest concave vertex the cut is the shortest segment from it to the boundary
    that leaves both sides convex there; the pieces are cut again until no vertex turns inwards by
    more than ``min_reflex_rad``.

    Returns
    -------
    cells, cuts
        The pieces (union = ``polygon``) and the cut segments.
    """
    polygon = _check_region(polygon)
    if polygon.interiors:
        raise InvalidFieldError(
            "split_concave takes a polygon without holes: sweep the obstacles out first "
            "(boustrophedon_cells)"
        )
    todo: list[Polygon] = [polygon]
    done: list[Polygon] = []
    cuts: list[LineString] = []
    while todo:
        piece = todo.pop()
        if (
            len(done) + len(todo) >= max_cells
            or piece.area >= min_solidity * piece.convex_hull.area
        ):
            done.append(piece)
            continue
        parts = [piece]
        for i, _ in _reflex_vertices(piece, min_reflex_rad):
            cut = _shortest_cut(piece, i)
            if cut is None:
                continue
            parts = _split(piece, i, cut)
            if len(parts) >= 2:
                cuts.append(cut)
                break
        if len(parts) >= 2:
            todo.extend(parts)
        else:
            done.append(piece)
    done.sort(key=lambda c: -c.area)
    return tuple(done), tuple(cuts)


def _one_piece_angle(polygon: Polygon, angles: list[float], tolerance_m: float) -> float | None:
    for a in angles:
        if crosses_in_one_piece(polygon, a, tolerance_m=tolerance_m):
            return a
    return None


def narrowest_first(polygon: Polygon, angles: list[float]) -> list[float]:
    """``angles`` ordered by the polygon's width across them (fewest tracks first)."""
    if not angles:
        return angles
    hull = np.asarray(polygon.convex_hull.exterior.coords)[:, :2]
    widths = width_across(hull, np.asarray(angles, dtype=float))
    return [angles[k] for k in np.argsort(widths, kind="stable")]


def _shared_border(cell: Polygon, others: list[Polygon]) -> dict[int, float]:
    """Length of border ``cell`` shares with each touching polygon of ``others``, {index: m}."""
    if not others:
        return {}
    grown = shapely.buffer(cell, 1e-6, join_style="bevel")
    arr = np.array(others, dtype=object)
    (hits,) = np.nonzero(shapely.intersects(grown, arr))
    if len(hits) == 0:
        return {}
    shared = shapely.length(shapely.intersection(grown, shapely.boundary(arr[hits])))
    return {int(j): float(v) for j, v in zip(hits, shared, strict=True) if v > 1e-3}


def _adjacency(cells: list[Polygon]) -> dict[tuple[int, int], float]:
    """Length of border shared by each pair of touching cells, {(i, j): metres} with i < j."""
    out: dict[tuple[int, int], float] = {}
    for i in range(len(cells) - 1):
        for j, v in _shared_border(cells[i], cells[i + 1 :]).items():
            out[(i, i + 1 + j)] = v
    return out


def merge_cells(
    cells: tuple[Polygon, ...],
    angles: tuple[float | None, ...] | None = None,
    *,
    tolerance_m: float = 0.0,
) -> tuple[tuple[Polygon, ...], tuple[float | None, ...]]:
    """Join neighbouring cells whose union one track direction still crosses in one piece.

    Pairs sharing the longest borders are tried first; the direction tried for a union is one of
    the two cells', then the union's own edge directions.

    Returns
    -------
    cells, angles
        The merged cells and, per cell, a direction that crosses it in one piece (None: convex).
    """
    # cells by stable identity, so the shared borders are measured once and updated per merge
    cur: dict[int, Polygon] = dict(enumerate(cells))
    ang: dict[int, float | None] = dict(enumerate(angles or [None] * len(cells)))
    adj = _adjacency(list(cells))
    rejected: set[tuple[int, int]] = set()
    while len(cur) > 1:
        pairs = sorted(((s, i, j) for (i, j), s in adj.items()), key=lambda t: (-t[0], t[1], t[2]))
        merged = False
        for _, i, j in pairs:
            if (i, j) in rejected:
                continue
            union = shapely.union_all([cur[i], cur[j]])
            parts = polygons_of(union, min_area_m2=1e-9)
            a = None
            if len(parts) == 1 and not parts[0].interiors:
                union = parts[0]
                tries = [x for x in (ang[i], ang[j]) if x is not None] + candidate_angles(union)
                a = _one_piece_angle(union, tries, tolerance_m)
            if a is None:
                rejected.add((i, j))
                continue
            convex = union.area >= 0.995 * union.convex_hull.area
            new = max(cur) + 1
            del cur[i], cur[j], ang[i], ang[j]
            adj = {k: v for k, v in adj.items() if i not in k and j not in k}
            ids = list(cur)
            for k, v in _shared_border(union, [cur[m] for m in ids]).items():
                adj[(ids[k], new)] = v
            cur[new], ang[new] = union, (None if convex else a)
            merged = True
            break
        if not merged:
            break
    return tuple(cur.values()), tuple(ang.values())


def _absorb_small(
    cells: list[Polygon], angles: list[float | None], min_area_m2: float, notch_m: float
) -> tuple[list[Polygon], list[float | None]]:
    """Merge cells smaller than ``min_area_m2`` into a neighbour, sharing most border first.

    A union is kept only if some direction crosses it in one piece but for notches shallower than
    ``notch_m``; a tiny cell with no such neighbour stays a cell of its own.
    """
    stuck: set[int] = set()
    while len(cells) > 1:
        small = [k for k in range(len(cells)) if cells[k].area < min_area_m2 and k not in stuck]
        if not small:
            break
        k = min(small, key=lambda m: cells[m].area)
        others = [m for m in range(len(cells)) if m != k]
        shared = _shared_border(cells[k], [cells[m] for m in others])
        nbrs = sorted(((v, others[j]) for j, v in shared.items()), reverse=True)
        done = False
        for _, best in nbrs:
            parts = polygons_of(shapely.union_all([cells[k], cells[best]]), min_area_m2=1e-9)
            if len(parts) != 1 or parts[0].interiors:
                continue
            tries = [a for a in (angles[best], angles[k]) if a is not None]
            a = _one_piece_angle(parts[0], tries + candidate_angles(parts[0]), notch_m)
            if a is not None:
                cells[best] = parts[0]
                angles[best] = a
                del cells[k], angles[k]
                stuck = {m - (m > k) for m in stuck}
                done = True
                break
        if not done:
            stuck.add(k)
    return cells, angles


def _hand_over_thin(
    cells: list[Polygon], angles: list[float | None], width_m: float, min_area_m2: float
) -> list[Polygon]:
    """Hand each long tail of a cell (a part narrower than two working widths and at least
    :data:`TAIL_ELONGATION` times as long, which the cell's headland passes, rounding their
    corners, cannot enter) to the neighbour that shares the most of its border, where that
    neighbour's direction still crosses the union in one piece. A cell that is mostly such a
    strip stays as it is (it is worked along its length)."""
    for k in range(len(cells)):
        opened = cells[k].buffer(-width_m).buffer(width_m).intersection(cells[k])
        core = max(polygons_of(opened, min_area_m2=1e-9), key=lambda p: p.area, default=None)
        if core is None or core.area < 0.5 * cells[k].area:
            continue
        tails = polygons_of(cells[k].difference(core), min_area_m2=min_area_m2)
        for tail in (t for t in tails if _elongation(t) >= TAIL_ELONGATION):
            others = [m for m in range(len(cells)) if m != k]
            shared = _shared_border(tail, [cells[m] for m in others])
            if not shared:
                continue
            m = others[max(shared, key=lambda j: shared[j])]
            union = polygons_of(shapely.union_all([cells[m], tail]), min_area_m2=1e-9)
            rest = polygons_of(cells[k].difference(tail), min_area_m2=1e-9)
            a = angles[m]
            if (
                len(union) == 1
                and not union[0].interiors
                and len(rest) == 1
                and a is not None
                and crosses_in_one_piece(union[0], a, tolerance_m=0.5 * width_m)
            ):
                cells[m], cells[k] = union[0], rest[0]
    return cells


TAIL_ELONGATION = 10.0
"""A thin part of a cell is handed to a neighbour only when it is at least this many times as
long as it is wide (a short one is mostly worked by the cell's own headland passes)."""


def _rectangle_sides(polygon: Polygon) -> np.ndarray:
    """The two side lengths of ``polygon``'s minimum rotated rectangle (fewer if degenerate)."""
    xy = np.asarray(polygon.minimum_rotated_rectangle.exterior.coords)
    return np.hypot(*np.diff(xy[:3], axis=0).T)


def _elongation(part: Polygon) -> float:
    """Length over width of ``part``'s minimum rotated rectangle."""
    sides = _rectangle_sides(part)
    return float(sides.max() / max(sides.min(), 1e-9)) if len(sides) == 2 else 0.0


def _estimate_cost(
    cells: tuple[Polygon, ...],
    width_m: float,
    turn_radius_m: float,
    angles: tuple[float | None, ...] | None = None,
) -> float:
    """Metres of path a decomposition implies: work length plus turns plus per-cell overhead.

    A cell with a direction of its own (``angles``) is crossed by tracks along it; one without
    by tracks along its minimum rotated rectangle.
    """
    total = 0.0
    turn = math.pi * max(turn_radius_m, width_m / 2.0) + width_m
    for k, c in enumerate(cells):
        angle = angles[k] if angles is not None else None
        if angle is None:
            sides = _rectangle_sides(c)
            across = float(min(sides)) if len(sides) else 0.0
        else:
            xy = np.asarray(c.exterior.coords)[:, :2]
            lateral = xy @ np.array([-math.sin(angle), math.cos(angle)])
            across = float(lateral.max() - lateral.min())
        n_tracks = max(1.0, math.ceil(across / width_m))
        total += c.area / width_m + n_tracks * turn + c.length
    return total


def _clip_to(cells: list[Polygon], region: Polygon) -> list[Polygon]:
    """Cells made on a simplified area, cut back to ``region`` with the leftovers absorbed."""
    clipped: list[Polygon] = []
    leftovers: list[Polygon] = []
    for c in cells:
        parts = sorted(polygons_of(c.intersection(region), min_area_m2=1e-9), key=lambda p: -p.area)
        if parts:
            clipped.append(parts[0])
            leftovers.extend(parts[1:])
    rest = region.difference(shapely.union_all(clipped)) if clipped else region
    leftovers.extend(polygons_of(rest, min_area_m2=1e-9))
    for piece in sorted(leftovers, key=lambda p: -p.area):
        grown = piece.buffer(1e-6, join_style="bevel")
        shared = [float(grown.intersection(c.boundary).length) for c in clipped]
        for best in np.argsort(shared)[::-1]:
            if shared[best] <= 0:
                break
            union = polygons_of(shapely.union_all([clipped[best], piece]), min_area_m2=1e-9)
            if len(union) == 1 and len(union[0].interiors) <= len(clipped[best].interiors):
                clipped[best] = union[0]
                break
    return clipped


def _cuts_between(cells: tuple[Polygon, ...]) -> tuple[LineString, ...]:
    cuts = []
    for i, j in _adjacency(list(cells)):
        shared = cells[i].buffer(1e-6, join_style="bevel").intersection(cells[j].boundary)
        lines = [g for g in getattr(shared, "geoms", [shared]) if g.length > 1e-3]
        merged = shapely.line_merge(shapely.union_all(lines)) if lines else None
        for g in getattr(merged, "geoms", [merged]):
            if isinstance(g, LineString):
                cuts.append(g)
    return tuple(cuts)


def decompose(
    region: Polygon,
    *,
    width_m: float,
    turn_radius_m: float = 0.0,
    angle_rad: float | None = None,
    simplify_m: float = DEFAULT_SIMPLIFY_M,
    min_cell_area_m2: float | None = None,
    like: Polygon | None = None,
) -> Decomposition:
    """Split a workable area into cells the single-cell planner can cover, at the lowest cost.

    Candidates: the area as one cell (if some direction crosses it in one piece), concave splits
    (no holes), and plane sweeps along the directions of the longest edges (or ``angle_rad`` when
    given); each is merged back (:func:`merge_cells`), tiny cells are absorbed into a neighbour,
    and the one with the lowest estimated path length wins.

    Parameters
    ----------
    region : shapely.Polygon
        Workable area (boundary minus obstacles, obstacles as holes), metres.
    width_m : float
        Working width, metres (> 0); sets the scale of "tiny".
    turn_radius_m : float
        Minimum turning radius, metres (weighs the turns in the estimate).
    angle_rad : float, optional
        Force the sweep direction (tracks along it), radians.
    simplify_m : float
        Vertex jitter ignored while sweeping, metres.
    min_cell_area_m2 : float, optional
        Cells smaller than this join a neighbour; default ``4 * width_m**2``.
    like : shapely.Polygon, optional
        A polygon whose longest edges give the directions to try instead of ``region``'s (the
        field round an area that headland passes have rounded).

    Returns
    -------
    Decomposition
    """
    region = _check_region(region)
    if not (width_m > 0 and math.isfinite(width_m)):
        raise InvalidFieldError(f"width_m must be a positive number of metres, got {width_m!r}")
    if region.area < width_m * width_m * 1e-3:
        raise InfeasiblePlanError(
            f"the workable area ({region.area:.2f} m2) is far smaller than one working width "
            f"squared ({width_m:g} m wide): nothing to plan; use a narrower implement"
        )
    min_area = 4.0 * width_m * width_m if min_cell_area_m2 is None else min_cell_area_m2
    shape = region.simplify(simplify_m) if simplify_m > 0 else region
    if not isinstance(shape, Polygon) or not shape.is_valid or shape.is_empty:
        shape = region
    angles = [angle_rad] if angle_rad is not None else candidate_angles(like or shape)
    candidates: list[Decomposition] = []

    if not shape.interiors:
        # of the directions that cross it in one piece, the one with the fewest tracks
        one = _one_piece_angle(shape, narrowest_first(shape, angles), 0.0)
        convex = shape.area >= 0.995 * shape.convex_hull.area
        if one is not None or convex:
            cells = (region,)
            angle = None if convex else one
            cost = _estimate_cost(cells, width_m, turn_radius_m, (angle,))
            candidates.append(Decomposition(cells, (angle,), (), "single", cost))
            if convex or angle_rad is not None:
                return candidates[0]
        try:
            pieces, _ = split_concave(shape)
        except InvalidFieldError:
            pieces = ()
        if len(pieces) > 1:
            candidates.append(
                _finish(
                    list(pieces),
                    [None] * len(pieces),
                    region,
                    shape,
                    "concave",
                    width_m,
                    turn_radius_m,
                    min_area,
                )
            )
    for a in angles:
        pieces = boustrophedon_cells(shape, a)
        candidates.append(
            _finish(
                list(pieces),
                [a] * len(pieces),
                region,
                shape,
                "sweep",
                width_m,
                turn_radius_m,
                min_area,
            )
        )
    return min(candidates, key=lambda d: (d.cost, d.n_cells))


def _split_bent(
    cells: tuple[Polygon, ...], angles: tuple[float | None, ...], width_m: float
) -> tuple[tuple[Polygon, ...], tuple[float | None, ...]]:
    """Cut cells far from convex (an arm, a bend) at their concave vertices (paper's rule)."""
    out: list[Polygon] = []
    out_angles: list[float | None] = []
    for cell, angle in zip(cells, angles, strict=True):
        if cell.area >= BENT_SOLIDITY * cell.convex_hull.area or cell.interiors:
            out.append(cell)
            out_angles.append(angle)
            continue
        rough = cell.simplify(max(0.5, 0.5 * width_m))
        if not isinstance(rough, Polygon) or not rough.is_valid or rough.interiors:
            rough = cell
        pieces, _ = split_concave(
            rough, min_reflex_rad=math.radians(20.0), min_solidity=BENT_SOLIDITY
        )
        if len(pieces) < 2:
            out.append(cell)
            out_angles.append(angle)
            continue
        back = _clip_to(list(pieces), cell)
        out.extend(back)
        out_angles.extend([None] * len(back))
    return tuple(out), tuple(out_angles)


def _finish(
    cells: list[Polygon],
    angles: list[float | None],
    region: Polygon,
    shape: Polygon,
    method: str,
    width_m: float,
    turn_radius_m: float,
    min_area: float,
) -> Decomposition:
    cells, angles = _absorb_small(cells, angles, min_area, width_m / 2.0)
    merged, merged_angles = merge_cells(tuple(cells), tuple(angles))
    merged, merged_angles = _split_bent(merged, merged_angles, width_m)
    if len(merged) > 1:
        cells2, angles2 = _absorb_small(list(merged), list(merged_angles), min_area, width_m / 2.0)
        merged, merged_angles = tuple(cells2), tuple(angles2)
    final = tuple(_clip_to(list(merged), region)) if shape is not region else merged
    final = tuple(_clean(c) for c in final)
    if len(final) != len(merged):
        merged_angles = tuple([None] * len(final))
    out_angles: list[float | None] = []
    for cell, a in zip(final, merged_angles, strict=True):
        if a is None and cell.area < 0.995 * cell.convex_hull.area:
            tries = narrowest_first(cell, candidate_angles(cell))
            a = _one_piece_angle(cell, tries, DEFAULT_SIMPLIFY_M)
        out_angles.append(a)
    merged_angles = tuple(out_angles)
    if len(final) > 1:
        final = tuple(_hand_over_thin(list(final), list(merged_angles), width_m, min_area))
    cost = _estimate_cost(final, width_m, turn_radius_m, merged_angles)
    return Decomposition(final, tuple(merged_angles), _cuts_between(final), method, cost)
