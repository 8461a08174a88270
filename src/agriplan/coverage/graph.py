"""The graph of characteristic points: track end points joined by edges of types p1..p7.

Nodes of the ordering problem are *driven tracks*: node ``2 * i + o`` is W-area track ``i``
driven left to right (``o = 0``, heading 0 in the track frame) or right to left (``o = 1``).
``cost[k, l]`` is the cost of the edge from the exit end of ``k`` to the entry end of ``l``:

* p2 to the next track, p3 to the track after next, p4 to any other track (a turn at the same
  end, or a transit to the other end);
* p5 between a track and a T-area pass, p6 between passes of one T-area, p7 between T-areas
  (those edges join the ordered blocks, see :mod:`agriplan.coverage.cell_plan`);
* p1 works a track (its cost does not depend on the order).

Default costs come from turn lengths in the objective's units: U and bulb turns in closed
form; for a machine that may reverse, the turn the route will drive between tracks closer
than 2R (the cheapest candidate of :mod:`agriplan.coverage.turns`, tabulated by spacing).
``CoverageOptions.edge_costs`` replaces the cost of every edge of a type. A turn that cannot
fit inside the cell carries :data:`INFEASIBLE_COST` on top.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry import LineString, Polygon

from agriplan.coverage.types import Objective
from agriplan.machine import Machine

__all__ = [
    "INFEASIBLE_COST",
    "TrackGraph",
    "build_track_graph",
    "edge_type",
    "turn_estimate",
]

INFEASIBLE_COST = 1.0e6
"""Added to the cost of an edge whose turn would not fit inside the cell."""


@dataclass(frozen=True)
class TrackGraph:
    """Costs between driven W-area tracks (see the module docstring).

    Attributes
    ----------
    cost : ndarray (2n, 2n)
        Edge costs, objective units; the diagonal blocks (a track to itself) are inf.
    length : ndarray (2n, 2n)
        Estimated length of each connection, metres.
    kind : ndarray (2n, 2n) of str
        Edge type p2, p3 or p4.
    feasible : ndarray (2n, 2n) of bool
        Whether the estimated turn fits inside the cell.
    entry, exit : ndarray (2n, 2)
        Entry and exit point of each driven track, metres (track frame).
    """

    cost: npt.NDArray[np.float64]
    length: npt.NDArray[np.float64]
    kind: npt.NDArray[np.str_]
    feasible: npt.NDArray[np.bool_]
    entry: npt.NDArray[np.float64]
    exit: npt.NDArray[np.float64]

    @property
    def n_tracks(self) -> int:
        return self.cost.shape[0] // 2


def edge_type(i: int, j: int, same_end: bool) -> str:
    """p2 / p3 / p4 for the move from track ``i`` to track ``j``."""
    gap = abs(i - j)
    if same_end and gap == 1:
        return "p2"
    if same_end and gap == 2:
        return "p3"
    return "p4"


def turn_estimate(
    spacing: npt.NDArray[np.float64], along: npt.NDArray[np.float64], machine: Machine
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Closed-form length, manoeuvre count and reach of a 180-degree turn.

    Parameters
    ----------
    spacing : ndarray
        Distance between the two tracks, metres.
    along : ndarray
        Offset of the entry point ahead of the exit point along the tracks, metres.

    Returns
    -------
    length, manoeuvres, reach : ndarray
        Turn length (m), manoeuvres (1 for a U-turn, 2 for a bulb, 3 for a fishtail) and how
        far the turn reaches beyond the outer of the two track ends (m).
    """
    r = machine.turn_radius_m
    d = np.abs(spacing)
    lead = np.abs(along)
    if r <= 0:
        return d + lead, np.ones_like(d), np.zeros_like(d)
    u_len = math.pi * r + (d - 2 * r) + lead
    if machine.can_reverse:
        # the manoeuvre the route will drive (the cheapest Reeds-Shepp or fishtail turn)
        keys, inverse = np.unique(np.round(d * 1000.0).astype(np.int64), return_inverse=True)
        table = np.array([_reversing_turn(int(k), float(r))[:2] for k in keys]).reshape(-1, 2)
        small_len = table[inverse.reshape(d.shape), 0] + lead
        small_man = np.full_like(d, 3.0)
        small_reach = table[inverse.reshape(d.shape), 1]
    else:
        big = d + 2 * r
        h = np.sqrt(np.maximum(4 * r * r - 0.25 * big * big, 0.0))
        beta = np.arctan2(h, 0.5 * big)
        small_len = r * (math.pi + 4 * beta) + lead
        small_man = np.full_like(d, 2.0)
        small_reach = h + r
    wide = d >= 2 * r - 1e-9
    length = np.where(wide, u_len, small_len)
    man = np.where(wide, 1.0, small_man)
    reach = np.where(wide, r, small_reach)
    return length, man, reach


@functools.lru_cache(maxsize=4096)
def _reversing_turn(spacing_mm: int, radius_m: float) -> tuple[float, float]:
    """Length and reach (m) of the turn a reversing machine drives between opposite tracks
    ``spacing_mm`` millimetres apart: the cheapest candidate of
    :func:`agriplan.coverage.turns.candidates` (length plus gear changes)."""
    from agriplan.coverage.turns import candidates
    from agriplan.coverage.types import Pose

    d = spacing_mm / 1000.0
    best = candidates(Pose(0.0, 0.0, 0.0), Pose(0.0, d, math.pi), radius_m, True)[0]
    pts = best.sample(0.05 * radius_m)
    return best.length_m, max(float(pts[:, 0].max()), 0.0)


def _ray_depth(
    cell: Polygon, pts: npt.NDArray[np.float64], headings: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """Distance from each point along its heading to the cell boundary, metres."""
    span = 4.0 * (cell.length + 1.0)
    ends = pts + span * np.column_stack([np.cos(headings), np.sin(headings)])
    rays = shapely.linestrings(np.stack([pts, ends], axis=1))
    hits = shapely.intersection(rays, cell.exterior)
    out = np.empty(len(pts))
    for k, hit in enumerate(hits):
        if hit.is_empty:
            out[k] = 0.0
            continue
        coords = shapely.get_coordinates(hit)
        dist = np.hypot(coords[:, 0] - pts[k, 0], coords[:, 1] - pts[k, 1])
        dist = dist[dist > 1e-9]
        out[k] = float(dist.min()) if len(dist) else 0.0
    return out


def build_track_graph(
    lines: Sequence[LineString],
    cell: Polygon,
    machine: Machine,
    objective: Objective,
    overrides: Mapping[str, float] | None = None,
) -> TrackGraph:
    """Cost matrix between driven tracks (track frame: tracks along +x, bottom to top).

    Parameters
    ----------
    lines : sequence of LineString
        The W-area tracks, bottom to top, each from low x to high x.
    cell : Polygon
        The cell the turns must stay in (track frame).
    machine : Machine
        Width, turning radius, reversing.
    objective : Objective
        Units of the costs: metres (length, nonworking) or manoeuvres.
    overrides : mapping, optional
        Cost per edge type (p2, p3, p4) replacing the derived one.
    """
    overrides = dict(overrides or {})
    n = len(lines)
    xy = np.array([[ln.coords[0][0], ln.coords[-1][0], ln.coords[0][1]] for ln in lines]).reshape(
        n, 3
    )
    xa, xb, y = xy[:, 0], xy[:, 1], xy[:, 2]
    entry = np.empty((2 * n, 2))
    exit_ = np.empty((2 * n, 2))
    entry[0::2] = np.column_stack([xa, y])
    exit_[0::2] = np.column_stack([xb, y])
    entry[1::2] = np.column_stack([xb, y])
    exit_[1::2] = np.column_stack([xa, y])
    heading_exit = np.tile([0.0, math.pi], n)
    depth = _ray_depth(cell, exit_, heading_exit)  # room beyond each exit end
    w, r = machine.width_m, machine.turn_radius_m
    ymin, ymax = cell.bounds[1], cell.bounds[3]
    idx = np.arange(2 * n)
    ti, oi = idx // 2, idx % 2
    TI, TJ = np.meshgrid(ti, ti, indexing="ij")
    OI, OJ = np.meshgrid(oi, oi, indexing="ij")
    same_end = OI != OJ  # exit right then enter right (or left, left)
    spacing = y[TJ] - y[TI]
    # along-track offset of the entry point ahead of the exit point, in the exit heading
    sign = np.where(OI == 0, 1.0, -1.0)
    along = sign * (entry[:, 0][None, :] - exit_[:, 0][:, None])
    t_len, t_man, t_reach = turn_estimate(spacing, along, machine)
    # feasibility: the arcs lie at the outer of the two ends and reach beyond it, measured on
    # the outer track's own line; the inner track needs room for the straight lead to it
    ent_room = _entry_room(depth, n)
    room_exit = depth[:, None] + np.zeros_like(along)
    room_entry = ent_room[None, :] + np.zeros_like(along)
    entry_outer = along >= 0
    outer = np.where(entry_outer, room_entry, room_exit)
    inner_room = np.where(entry_outer, room_exit, room_entry)
    lead_fits = inner_room >= np.abs(along) + 0.5 * w - 1e-6
    mid = 0.5 * (y[TI] + y[TJ])
    bulge = np.where(np.abs(spacing) >= 2 * r - 1e-9, 0.0, r)
    fits = (
        (t_reach + 0.5 * w <= outer + 1e-6)
        & lead_fits
        & (mid - bulge - 0.5 * w >= ymin - 1e-6)
        & (mid + bulge + 0.5 * w <= ymax + 1e-6)
    )
    dist = np.hypot(
        entry[:, 0][None, :] - exit_[:, 0][:, None], entry[:, 1][None, :] - exit_[:, 1][:, None]
    )
    transit_len = dist + 2 * math.pi * r
    length = np.where(same_end, t_len, transit_len)
    man = np.where(same_end, t_man, 2.0)
    feasible = np.where(same_end, fits, True)
    gap = np.abs(TI - TJ)
    kind = np.where(same_end & (gap == 1), "p2", np.where(same_end & (gap == 2), "p3", "p4"))
    if objective is Objective.MANOEUVRES:
        cost = man + 1e-3 * length
    else:
        cost = length.copy()
    for key in ("p2", "p3", "p4"):
        if key in overrides:
            cost = np.where(kind == key, float(overrides[key]), cost)
    cost = cost + np.where(feasible, 0.0, INFEASIBLE_COST)
    cost[TI == TJ] = np.inf
    return TrackGraph(cost, length, kind, feasible, entry, exit_)


def _entry_room(depth: npt.NDArray[np.float64], n: int) -> npt.NDArray[np.float64]:
    """Room beyond the entry end of each driven track (the exit end of the opposite drive)."""
    room = np.empty(2 * n)
    room[0::2] = depth[1::2]
    room[1::2] = depth[0::2]
    return room
