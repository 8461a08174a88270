"""Plan one cell: headlands, direction, tracks, track order and the turns between them.

The unit of the planner: :func:`plan_cell` covers one polygon every track crosses in one
piece. The field-level planner (:mod:`agriplan.coverage.planner`) and the multi-cell planner
call it once per cell.

Work happens in the *track frame* (:mod:`agriplan.coverage.layout`); the route of each
candidate layout is built by :mod:`agriplan.coverage.route`, and results are turned back into
the planning CRS at the end.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np
import shapely
from shapely.geometry import Point, Polygon
from shapely.geometry.polygon import orient

from agriplan.coverage.direction import Direction, candidate_angles, fixed_direction
from agriplan.coverage.graph import build_track_graph
from agriplan.coverage.headlands import auto_headland_passes
from agriplan.coverage.layout import CellLayout, make_layout
from agriplan.coverage.ordering import OrderProblem
from agriplan.coverage.route import EntryLike, RouteMemo, build_route
from agriplan.coverage.types import (
    CellPlan,
    CoverageOptions,
    Objective,
    Pose,
    Segment,
    SegmentKind,
    Strategy,
)
from agriplan.errors import (
    InfeasiblePlanError,
    InvalidFieldError,
    InvalidInputError,
    NotSupportedError,
)
from agriplan.machine import Machine

__all__ = ["EntryLike", "check_cell", "plan_cell"]

_MAX_REPAIRS = 3
_MAX_EXTRA_PASSES = 1
_CHECK_LONGEST_MAX_TRACKS = 16
"""Cells with at most this many tracks also plan along their longest edge and keep the cheaper."""
ALTERNATIVES_SHARE = 0.75
"""Share of ``options.effort_s`` after which a cell tries no further alternative (an extra
headland pass, the longest edge): the configuration planned first is kept or bettered only
within it."""


def check_cell(cell: object, machine: Machine) -> Polygon:
    """Validate a cell polygon for ``machine``; returns it oriented counter-clockwise."""
    if not isinstance(machine, Machine):
        raise InvalidInputError(
            f"machine must be an agriplan Machine, got {type(machine).__name__}"
        )
    if not isinstance(cell, Polygon) or cell.is_empty:
        raise InvalidFieldError(
            f"a cell must be a non-empty shapely Polygon, got {type(cell).__name__}"
        )
    if not cell.is_valid:
        raise InvalidFieldError(
            f"the field polygon is not valid ({shapely.is_valid_reason(cell)}): repair it, "
            "e.g. with shapely.make_valid, before planning"
        )
    if cell.buffer(-0.5 * machine.width_m).is_empty:
        raise InvalidFieldError(
            f"the field is narrower than one working width ({machine.width_m:g} m): "
            "use a narrower implement or a larger field"
        )
    return orient(Polygon(cell.exterior.coords), 1.0)


def _validate_point(value: EntryLike, region: Polygon, what: str) -> None:
    if value is None:
        return
    if isinstance(value, Polygon):
        if not value.intersects(region):
            raise InvalidInputError(
                f"the {what} area does not touch the field: give an area that overlaps it"
            )
        return
    xy = (value.x, value.y) if isinstance(value, Pose) else value
    if not region.buffer(1e-6).contains(Point(xy)):
        raise InvalidInputError(
            f"the {what} point ({xy[0]:.2f}, {xy[1]:.2f}) is outside the field: give a point "
            "inside "
            "the boundary (in the field's coordinates)"
        )


def _estimate(lay: CellLayout, machine: Machine, options: CoverageOptions) -> float:
    """Cheap cost of a layout in the objective's units (for the direction search); in metres,
    the overlap counts as :attr:`CoverageOptions.overlap_weight` metres per metre worked twice."""
    lines = list(lay.tracks.lines)
    r, w = machine.turn_radius_m, machine.width_m
    n_pass = len(lay.headlands.passes)
    n_areas = len({p.area for p in lay.headlands.passes})
    work = sum(ln.length for ln in lines) + sum(p.line.length for p in lay.headlands.passes)
    turn_guess = 2 * math.pi * r + w
    if lines:
        graph = build_track_graph(lines, lay.cell, machine, options.objective, options.edge_costs)
        m = graph.cost.shape[0]
        from agriplan.coverage.ordering import solve_geometric

        w_cost = solve_geometric(OrderProblem(graph.cost, np.zeros(m), np.zeros(m))).cost
    else:
        w_cost = 0.0
    if options.objective is Objective.MANOEUVRES:
        return w_cost + len(lines) + n_pass + n_areas
    nonworking = w_cost + (n_pass + n_areas) * turn_guess
    # working over ground already worked (overlap), as metres driven
    redundant = options.overlap_weight * max(0.0, work - lay.cell.area / w)
    if options.objective is Objective.LENGTH:
        return nonworking + work + redundant
    return nonworking + redundant


_FREE_ANGLE_GAIN = 0.95
"""A direction parallel to no edge must beat the best edge direction by 5 % to be chosen."""


def _search_direction(
    cell: Polygon,
    region: Polygon,
    machine: Machine,
    options: CoverageOptions,
    angles: list[float],
    passes: int,
) -> tuple[float, bool]:
    xy = np.asarray(cell.exterior.coords)[:, :2]
    d = np.diff(xy, axis=0)
    edge_dirs = np.arctan2(d[:, 1], d[:, 0]) % math.pi
    # rank the directions with a headland all around (defined for every direction), then
    # choose the headland mode at the best one
    mode0 = True if options.headland_all_around is None else bool(options.headland_all_around)
    best_edge: tuple[float, bool, float] | None = None
    best_free: tuple[float, bool, float] | None = None
    for a in angles:
        gap = np.abs((edge_dirs - a + math.pi / 2) % math.pi - math.pi / 2).min()
        on_edge = gap < 1e-6
        mode = mode0
        lay = make_layout(cell, region, machine, options, Direction(a), passes, mode)
        if not lay.tracks.single_piece and options.headland_all_around is None and on_edge:
            mode = False  # rings can pinch a narrow neck shut; T-areas at the ends may not
            lay = make_layout(cell, region, machine, options, Direction(a), passes, mode)
        if not lay.tracks.single_piece:
            continue
        c = _estimate(lay, machine, options)
        if on_edge:
            if best_edge is None or c < best_edge[2]:
                best_edge = (a, mode, c)
        elif best_free is None or c < best_free[2]:
            best_free = (a, mode, c)
    if options.headland_all_around is None and best_edge is not None:
        lay = make_layout(cell, region, machine, options, Direction(best_edge[0]), passes, False)
        if lay.tracks.single_piece:
            c = _estimate(lay, machine, options)
            if c < best_edge[2]:
                best_edge = (best_edge[0], False, c)
    if best_edge is None and best_free is None:
        return angles[0], mode0
    if best_edge is None:
        assert best_free is not None
        return best_free[0], best_free[1]
    if best_free is not None and best_free[2] < _FREE_ANGLE_GAIN * best_edge[2]:
        return best_free[0], best_free[1]
    return best_edge[0], best_edge[1]


def _route_cost(segments: list[Segment], options: CoverageOptions) -> float:
    """Cost of a built route in the objective's units."""
    nonwork = sum(s.length_m for s in segments if s.kind is not SegmentKind.WORK)
    if options.objective is Objective.NONWORKING:
        return nonwork
    if options.objective is Objective.LENGTH:
        return sum(s.length_m for s in segments)
    from agriplan.coverage.metrics import count_turns

    transits = sum(1 for s in segments if s.kind is SegmentKind.TRANSIT)
    return count_turns(segments) + transits + 1e-3 * nonwork


def _uncovered_cost(
    lay: CellLayout,
    segments: list[Segment],
    machine: Machine,
    options: CoverageOptions,
    memo: dict[bytes, float],
) -> float:
    """Area a route leaves unworked, as the driving it would take to work it (objective units).

    Routes over one layout mostly work the same pieces in other orders: the covered area of a
    set of work pieces is measured once (``memo``, keyed by the cell and the pieces whatever
    their order and direction)."""
    from agriplan.coverage.metrics import robust_intersection, robust_union, swept_area

    work = [s for s in segments if s.kind is SegmentKind.WORK]
    if not work:
        return 0.0
    lines = shapely.normalize(np.array([s.geometry for s in work], dtype=object))
    key = b"".join([shapely.to_wkb(lay.cell), *sorted(shapely.to_wkb(lines))])
    missing = memo.get(key)
    if missing is None:
        covered = robust_union(swept_area(work, machine.width_m))
        missing = float(lay.cell.area - robust_intersection(covered, lay.cell).area)
        memo[key] = missing
    metres = max(missing, 0.0) / machine.width_m
    if options.objective is Objective.MANOEUVRES:
        return 1e-3 * metres
    return metres


def _choose_mode(
    cell: Polygon,
    region: Polygon,
    machine: Machine,
    options: CoverageOptions,
    direction: Direction,
    passes: int,
) -> bool:
    """T-areas only (False) or a headland all around (True), whichever is cheaper."""
    costs = []
    for mode in (False, True):
        lay = make_layout(cell, region, machine, options, direction, passes, mode)
        ok = lay.tracks.single_piece
        costs.append(_estimate(lay, machine, options) if ok else math.inf)
    return costs[1] < costs[0]


def plan_cell(
    cell: Polygon,
    machine: Machine,
    options: CoverageOptions | None = None,
    *,
    region: Polygon | None = None,
    entry: EntryLike = None,
    exit: EntryLike = None,
) -> CellPlan:
    """Plan the coverage of one cell.

    Parameters
    ----------
    cell : Polygon
        The cell, planning CRS (metres); every track must cross it in one piece.
    machine : Machine
        Working width, turning radius, reversing.
    options : CoverageOptions, optional
        Planner options (defaults: auto headland, harvest, ``nonworking`` objective).
    region : Polygon, optional
        Where the machine may drive (turns), default the cell.
    entry, exit : Pose, (x, y) or Polygon, optional
        Where the route starts and ends (overrides ``options.entry`` / ``options.exit``).

    Returns
    -------
    CellPlan
        Headlands, tracks and ordered segments in the planning CRS.

    Raises
    ------
    InvalidFieldError
        The cell is invalid or narrower than one working width.
    InvalidInputError
        The entry or exit is outside the field.
    InfeasiblePlanError
        No turn of the machine's radius fits inside the cell.
    NotSupportedError
        The tracks do not cross the cell in one piece.
    """
    options = options if options is not None else CoverageOptions()
    t0 = time.perf_counter()
    given = cell  # edge numbers refer to the boundary as given (check_cell orients it CCW)
    cell = check_cell(cell, machine)
    region = cell if region is None else region
    entry = entry if entry is not None else options.entry
    exit = exit if exit is not None else options.exit
    _validate_point(entry, region, "entry")
    _validate_point(exit, region, "exit")
    n_auto = options.headland_passes is None
    passes = auto_headland_passes(machine) if n_auto else int(options.headland_passes or 0)
    direction = fixed_direction(given, options)
    optimised = direction is None
    if direction is None:
        angles = candidate_angles(cell, options.angle_samples)
        angle, all_around = _search_direction(cell, region, machine, options, angles, passes)
        direction = Direction(angle)
    elif options.headland_all_around is None:
        all_around = _choose_mode(cell, region, machine, options, direction, passes)
    else:
        all_around = options.headland_all_around
    best: list[tuple] = []  # [(score, lay, segs, trs, order, costs, direction)]
    memos: dict[float, RouteMemo] = {}
    covered_memo: dict[bytes, float] = {}

    def evaluate(cand_dir: Direction, mode: bool, n: int, main: bool) -> tuple[int, bool]:
        """Plan one configuration (and, on a small cell, its plain order); keep the best.

        Returns the number of troubles of the configuration and whether the cell is small."""
        lay = make_layout(cell, region, machine, options, cand_dir, n, mode)
        if not lay.tracks.single_piece:
            if not main:
                return 1, False
            raise NotSupportedError(
                "the tracks do not cross this field in one piece for the chosen direction: "
                "the field must be cut into cells (obstacles / non-convex fields)"
            )
        r, w = machine.turn_radius_m, machine.width_m
        items = len(lay.tracks.lines) + len(lay.headlands.passes)
        if items > 1 and r > 0 and lay.region.buffer(-(r + 0.5 * w)).is_empty:
            raise InfeasiblePlanError(
                f"no turn of radius {r:g} m fits inside the field with a {w:g} m implement: use a "
                "machine with a smaller turning radius or a narrower implement"
            )
        small = len(lay.tracks.lines) <= _CHECK_LONGEST_MAX_TRACKS
        # one direction, one track frame: its routes share their manoeuvre searches
        memo = memos.setdefault(round(cand_dir.angle_rad, 9), RouteMemo())
        orderings = [options.ordering]
        if small and options.ordering is None:
            # the turn estimates are conservative: on a small cell also drive the plain order
            orderings.append(Strategy.BOUSTROPHEDON)
        worst = 0
        for forced in orderings:
            opts = options if forced == options.ordering else replace(options, ordering=forced)
            penalties: set[tuple[int, int]] = set()
            for _ in range(_MAX_REPAIRS):
                segs, trs, order, costs, misfits, others, unfit = build_route(
                    lay, machine, opts, entry, exit, penalties, memo
                )
                if not misfits or penalties.issuperset(misfits):
                    break  # fitted, or the order already avoids what it can: no new repair
                penalties.update(misfits)
            bad = len(misfits) + others
            worst = max(worst, bad) if forced == options.ordering else worst
            score = (len(misfits) + unfit, _route_cost(segs, options))
            if bad or small or best:  # candidates compete: count the area each leaves
                uncovered = _uncovered_cost(lay, segs, machine, options, covered_memo)
                score = (score[0], score[1] + uncovered)
            if not best or score < best[0][0]:
                best[:] = [(score, lay, segs, trs, order, costs, cand_dir)]
        return worst, small

    def in_time() -> bool:
        """Whether an alternative may still be tried (always, without deadlines)."""
        effort = options.effort_s
        return effort is None or time.perf_counter() - t0 < ALTERNATIVES_SHARE * effort

    trouble, small = 0, False
    for k in range(_MAX_EXTRA_PASSES + 1 if n_auto else 1):
        # an extra headland pass may split the W-area: then that candidate is dropped
        if k and not in_time():
            break
        trouble, small = evaluate(direction, bool(all_around), passes + k, k == 0)
        if trouble == 0:
            break
    if optimised and (trouble or small):
        # the optimised direction gives trouble, or checking is cheap: try the longest edge
        xy = np.asarray(cell.exterior.coords)[:, :2]
        d = np.diff(xy, axis=0)
        k = int(np.argmax(np.hypot(d[:, 0], d[:, 1])))
        longest = Direction(math.atan2(d[k, 1], d[k, 0]) % math.pi)
        if abs(math.remainder(longest.angle_rad - direction.angle_rad, math.pi)) > 1e-6:
            modes = (False, True) if options.headland_all_around is None else (bool(all_around),)
            for mode_b in modes:
                for k in range(_MAX_EXTRA_PASSES + 1 if n_auto else 1):
                    if not in_time() or evaluate(longest, mode_b, passes + k, False)[0] == 0:
                        break
    chosen = best[0]
    _, lay, segs, trs, order, costs, direction = chosen
    segs_w = lay.frame.segments_to_world(segs)
    trs_w = [replace(t, line=lay.frame.to_world(t.line)) for t in trs]
    frame = lay.frame
    heads = tuple(frame.to_world(t) for t in lay.headlands.t_areas)
    if not segs_w:
        raise InfeasiblePlanError(
            "the cell leaves no room for a single track: check the width and headland passes"
        )
    return CellPlan(
        cell=cell,
        headlands=heads,
        tracks=tuple(trs_w),
        segments=tuple(segs_w),
        start=segs_w[0].start,
        end=segs_w[-1].end,
        strategy=order.strategy,
        cost=float(order.cost),
        angle_rad=direction.angle_rad,
        headland_passes=lay.headlands.n_passes,
        strategy_costs=dict(costs),
        working_area=frame.to_world(lay.headlands.w_area),
    )
