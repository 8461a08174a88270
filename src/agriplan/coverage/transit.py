"""Transit between cells: shortest drivable connections inside the workable area.

The machine's reference point may go wherever the whole working width stays inside the boundary
and off the obstacles: the workable area eroded by half the width (plus a small margin), the
*free region*. The shortest path between two points of a polygonal free region runs straight
between its concave corners (where it hugs the headland along a border or round an obstacle), so
a visibility graph over those corners (networkx) gives exact shortest polylines; corners are then
rounded with arcs of the turning radius wherever such an arc stays in the free region.

Lengths in metres, headings in radians counter-clockwise from east.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import networkx as nx
import numpy as np
import shapely
from scipy.sparse import csgraph
from shapely import ops
from shapely.geometry import LineString, MultiPolygon, Point, Polygon
from shapely.geometry.base import BaseGeometry

from agriplan.errors import InvalidInputError, UnreachableError

__all__ = [
    "TransitGraph",
    "fillet_corners",
    "shortest_transit",
    "transit_graph",
    "transit_lengths",
]

DEFAULT_MARGIN_M = 0.15
"""Extra clearance beyond half the working width, metres: absorbs arc approximation and
simplification, so a transit stays clear of the boundary by at least half the width."""
CLEAR_TOLERANCE_M = 0.01
"""Slack on the clearance of manoeuvres (chords of sampled arcs), metres, as in route building."""
_QUAD_SEGS = 4

_Node = int | tuple[str, int]
"""A graph node: a corner index, or ("s", k) / ("t", k) for source or target k."""


@dataclass(frozen=True)
class TransitGraph:
    """A visibility graph over the free region of a workable area.

    Attributes
    ----------
    free : shapely.Polygon or MultiPolygon
        Where the reference point may drive (metres).
    nodes : numpy.ndarray, shape (n, 2)
        The concave corners of ``free`` used as graph nodes, metres.
    graph : networkx.Graph
        Nodes 0..n-1, edges between mutually visible corners weighted by length (``weight``, m).
    clearance_m : float
        Distance kept from the boundary and the obstacles, metres.
    clear : shapely.Polygon or MultiPolygon or None
        Where the reference point of a manoeuvre may be: the workable area eroded by the
        clearance less :data:`CLEAR_TOLERANCE_M`, not simplified (``free`` keeps a margin more,
        so a manoeuvre ending where a headland pass starts would not fit in it).
    """

    free: BaseGeometry
    nodes: np.ndarray
    graph: nx.Graph
    clearance_m: float
    clear: BaseGeometry | None = None

    @cached_property
    def corner_paths(self) -> tuple[np.ndarray, np.ndarray]:
        """Shortest path lengths between all corners (``inf`` where none) and the scipy
        predecessor matrix to rebuild the paths, computed once per graph."""
        n = len(self.nodes)
        if n == 0:
            return np.zeros((0, 0)), np.zeros((0, 0), dtype=np.int32)
        weights = nx.to_scipy_sparse_array(self.graph, nodelist=range(n), weight="weight")
        dist, pred = csgraph.shortest_path(
            weights.tocsr(), method="D", directed=False, return_predecessors=True
        )
        return dist, pred


def _concave_corners(free: BaseGeometry) -> np.ndarray:
    pts = []
    for poly in getattr(free, "geoms", [free]):
        if not isinstance(poly, Polygon) or poly.is_empty:
            continue
        poly = shapely.geometry.polygon.orient(poly, 1.0)
        for ring in [poly.exterior, *poly.interiors]:
            xy = np.asarray(ring.coords)[:-1]
            if len(xy) < 3:
                continue
            a = xy - np.roll(xy, 1, axis=0)
            b = np.roll(xy, -1, axis=0) - xy
            cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
            # exterior counter-clockwise, holes clockwise: a right turn is a concave corner
            pts.append(xy[cross < -1e-12])
    return np.concatenate(pts) if pts else np.zeros((0, 2))


def _visible(free: BaseGeometry, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether each segment a[i] -> b[i] lies in ``free`` (vectorised)."""
    if len(a) == 0:
        return np.zeros(0, dtype=bool)
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    return shapely.covers(free, lines)


def transit_graph(
    workable: BaseGeometry,
    clearance_m: float,
    *,
    margin_m: float = DEFAULT_MARGIN_M,
) -> TransitGraph:
    """Build the visibility graph of ``workable`` eroded by ``clearance_m`` (+ ``margin_m``).

    Parameters
    ----------
    workable : shapely.Polygon or MultiPolygon
        The area the machine may occupy: boundary minus obstacles (obstacles as holes), metres.
    clearance_m : float
        Distance to keep from the boundary and the obstacles, metres (half the working width).
    margin_m : float
        Extra distance that absorbs the simplification of the free region, metres.

    Returns
    -------
    TransitGraph
    """
    if not isinstance(workable, Polygon | MultiPolygon) or workable.is_empty:
        raise InvalidInputError(
            f"transit needs a polygon to drive in, got {getattr(workable, 'geom_type', workable)!r}"
        )
    if not (math.isfinite(clearance_m) and clearance_m >= 0):
        raise InvalidInputError(f"clearance must be >= 0 metres, got {clearance_m!r}")
    free = workable.buffer(-(clearance_m + margin_m), quad_segs=_QUAD_SEGS)
    if margin_m > 0 and not free.is_empty:
        simpler = free.simplify(margin_m * 0.5)
        if simpler.is_valid and not simpler.is_empty:
            free = simpler
    shapely.prepare(free)  # every visibility test asks it again
    nodes = _concave_corners(free)
    g = nx.Graph()
    g.add_nodes_from(range(len(nodes)))
    if len(nodes) > 1:
        i, j = np.triu_indices(len(nodes), k=1)
        ok = _visible(free, nodes[i], nodes[j])
        d = np.hypot(*(nodes[i] - nodes[j]).T)
        g.add_weighted_edges_from(zip(i[ok].tolist(), j[ok].tolist(), d[ok].tolist(), strict=True))
    clear = workable.buffer(-max(clearance_m - CLEAR_TOLERANCE_M, 0.0), quad_segs=8)
    return TransitGraph(free=free, nodes=nodes, graph=g, clearance_m=clearance_m, clear=clear)


def _sight(tg: TransitGraph, xy: np.ndarray) -> np.ndarray:
    """Straight distance from ``xy`` to every corner it sees (``inf`` for the others)."""
    if not len(tg.nodes):
        return np.zeros(0)
    ok = _visible(tg.free, np.repeat(xy[None, :], len(tg.nodes), axis=0), tg.nodes)
    return np.where(ok, np.hypot(*(tg.nodes - xy).T), np.inf)


def _snap_inside(tg: TransitGraph, xy: np.ndarray) -> np.ndarray:
    """A point of the free region next to ``xy`` (``xy`` itself when it is inside)."""
    p = Point(xy)
    if tg.free.covers(p):
        return xy
    q = ops.nearest_points(tg.free, p)[0]
    # step a hair inside, so the point counts as covered
    inner = tg.free.buffer(-1e-6)
    if not inner.is_empty:
        q = ops.nearest_points(inner, p)[0]
    return np.array([q.x, q.y])


def _paths_from(
    tg: TransitGraph, sources: np.ndarray, targets: np.ndarray
) -> tuple[np.ndarray, list[dict[int, list[_Node]]]]:
    """Shortest lengths and paths from every source to every target: straight when they see
    each other, else from the source to a corner it sees, along the corners' shortest path, to
    a corner the target sees (a shortest path in a polygon bends only at concave corners)."""
    dist, pred = tg.corner_paths
    from_s = np.array([_sight(tg, xy) for xy in sources]).reshape(len(sources), len(tg.nodes))
    to_t = np.array([_sight(tg, xy) for xy in targets]).reshape(len(targets), len(tg.nodes))
    lengths = np.full((len(sources), len(targets)), np.inf)
    paths: list[dict[int, list[_Node]]] = []
    for a in range(len(sources)):
        row: dict[int, list[_Node]] = {}
        direct = np.full(len(targets), np.inf)
        if len(targets):
            ok = _visible(tg.free, np.repeat(sources[a][None, :], len(targets), axis=0), targets)
            direct = np.where(ok, np.hypot(*(targets - sources[a]).T), np.inf)
        if len(tg.nodes):
            via = from_s[a][:, None] + dist  # (first corner i, last corner j)
            first = np.argmin(via, axis=0)  # best first corner for each last corner
            reach = via[first, np.arange(len(tg.nodes))]
            total = reach[None, :] + to_t  # (target, last corner)
            last = np.argmin(total, axis=1)
            around = total[np.arange(len(targets)), last]
        else:
            around = np.full(len(targets), np.inf)
        for b in range(len(targets)):
            if direct[b] <= around[b] and np.isfinite(direct[b]):
                lengths[a, b] = direct[b]
                row[b] = [("s", a), ("t", b)]
            elif np.isfinite(around[b]):
                lengths[a, b] = around[b]
                j = int(last[b])
                i = int(first[j])
                chain = [j]
                while chain[-1] != i:
                    chain.append(int(pred[i, chain[-1]]))
                row[b] = [("s", a), *chain[::-1], ("t", b)]
        paths.append(row)
    return lengths, paths


def _coords_of(tg: TransitGraph, path: list[_Node], s: np.ndarray, t: np.ndarray) -> np.ndarray:
    pts = []
    for node in path:
        if isinstance(node, tuple):
            pts.append(s if node[0] == "s" else t)
        else:
            pts.append(tg.nodes[int(node)])
    return np.asarray(pts)


def transit_lengths(
    tg: TransitGraph, sources: Sequence[tuple[float, float]], targets: Sequence[tuple[float, float]]
) -> np.ndarray:
    """Shortest transit length from every source to every target, metres.

    Returns
    -------
    numpy.ndarray, shape (len(sources), len(targets))
        ``inf`` where no drivable connection exists. Points outside the free region are first
        moved to its nearest point (that short step is counted).
    """
    s = np.asarray(sources, dtype=float).reshape(-1, 2)
    t = np.asarray(targets, dtype=float).reshape(-1, 2)
    s_in = np.array([_snap_inside(tg, p) for p in s]).reshape(-1, 2)
    t_in = np.array([_snap_inside(tg, p) for p in t]).reshape(-1, 2)
    lengths, _ = _paths_from(tg, s_in, t_in)
    lengths += np.hypot(*(s - s_in).T)[:, None] + np.hypot(*(t - t_in).T)[None, :]
    return lengths


def shortest_transit(
    tg: TransitGraph,
    start: tuple[float, float],
    goal: tuple[float, float],
    *,
    turn_radius_m: float = 0.0,
) -> LineString:
    """The shortest drivable polyline from ``start`` to ``goal``, corners rounded where they fit.

    Parameters
    ----------
    tg : TransitGraph
        From :func:`transit_graph`.
    start, goal : (float, float)
        Points, metres; a point just outside the free region is joined to it by a short step.
    turn_radius_m : float
        Corners get arcs of this radius wherever the arc stays in the free region, metres.

    Returns
    -------
    shapely.LineString
        From ``start`` to ``goal``.

    Raises
    ------
    UnreachableError
        When no connection exists inside the free region (the area is cut in two by an obstacle
        or a neck narrower than the working width).
    """
    s0, t0 = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    s, t = _snap_inside(tg, s0), _snap_inside(tg, t0)
    lengths, paths = _paths_from(tg, s[None, :], t[None, :])
    if not np.isfinite(lengths[0, 0]):
        raise UnreachableError(
            f"no drivable connection from ({s0[0]:.1f}, {s0[1]:.1f}) to ({t0[0]:.1f}, "
            f"{t0[1]:.1f}) keeps {tg.clearance_m:.2f} m from the boundary and the obstacles: "
            "a neck of the field is narrower than the working width; plan the parts as separate "
            "fields or use a narrower implement"
        )
    pts = _coords_of(tg, paths[0][0], s, t)
    if np.hypot(*(s - s0)) > 1e-9:
        pts = np.vstack([s0, pts])
    if np.hypot(*(t - t0)) > 1e-9:
        pts = np.vstack([pts, t0])
    line = LineString(_dedupe(pts)) if len(_dedupe(pts)) >= 2 else LineString([s0, s0])
    if turn_radius_m > 0 and len(line.coords) > 2:
        line = fillet_corners(line, tg.free, turn_radius_m)
    return line


def _dedupe(pts: np.ndarray) -> np.ndarray:
    if len(pts) < 2:
        return pts
    keep = np.concatenate([[True], np.hypot(*np.diff(pts, axis=0).T) > 1e-9])
    return pts[keep]


def fillet_corners(
    path: LineString, free: BaseGeometry, radius_m: float, *, step_rad: float = math.radians(10)
) -> LineString:
    """Round the corners of a polyline with arcs of ``radius_m`` where they stay in ``free``.

    A corner keeps its sharp turn when the arc's tangent points do not fit on the two legs or the
    arc would leave ``free``. Arcs are sampled every ``step_rad``.
    """
    pts = np.asarray(path.coords)
    if len(pts) < 3 or radius_m <= 0:
        return path
    out = [pts[0]]
    avail_in = np.hypot(*(pts[1] - pts[0]))
    for k in range(1, len(pts) - 1):
        p, c, n = out[-1], pts[k], pts[k + 1]
        u, v = c - p, n - c
        lu, lv = np.hypot(*u), np.hypot(*v)
        if lu < 1e-9 or lv < 1e-9:
            out.append(c)
            avail_in = lv
            continue
        u, v = u / lu, v / lv
        turn = math.atan2(u[0] * v[1] - u[1] * v[0], float(u @ v))
        tangent = radius_m * math.tan(abs(turn) / 2.0)
        if abs(turn) < 1e-6 or tangent > min(avail_in, lv / 2.0):
            out.append(c)
            avail_in = lv
            continue
        a = c - u * tangent
        b = c + v * tangent
        normal = np.array([-u[1], u[0]]) * (1.0 if turn > 0 else -1.0)
        centre = a + normal * radius_m
        t0 = math.atan2(*(a - centre)[::-1])
        n_steps = max(2, math.ceil(abs(turn) / step_rad))
        ts = t0 + np.linspace(0.0, turn, n_steps + 1)
        arc = centre + radius_m * np.column_stack([np.cos(ts), np.sin(ts)])
        arc[0], arc[-1] = a, b
        if free.buffer(1e-6).covers(LineString(np.vstack([p, arc]))):
            out.extend(arc)
            avail_in = lv - tangent
        else:
            out.append(c)
            avail_in = lv
    out.append(pts[-1])
    return LineString(_dedupe(np.asarray(out)))
