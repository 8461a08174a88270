"""Coverage of any field: cells, one route over them, transits, and a geometric safety check.

:func:`plan_multicell` is what :func:`agriplan.coverage.planner.plan_coverage` calls for fields
with obstacles or shapes the tracks do not cross in one piece:

1. small obstacles (a pylon, a tree: at most ``small_obstacle_m`` across) are left in the cells
   and bypassed by local side-steps (:mod:`agriplan.coverage.obstacles`);
2. the rest of the workable area is cut into cells (:func:`agriplan.coverage.cells.decompose`);
3. each cell is planned once by :func:`agriplan.coverage.cell_plan.plan_cell` in the direction
   the decomposition chose (short ordering time limits); then, while the time budget (most of
   ``effort_s``) lasts, the cells covered below 97 % (most unworked area first) are tried in
   plan_cell's own direction and cut further at their concave vertices; cells too small for
   headlands are planned without them; a narrow strip whose plan has places the machine cannot
   drive is also worked along its length (:mod:`agriplan.coverage.strip`) and, for a machine
   that may reverse, in shuttles (:mod:`agriplan.coverage.shuttle`); manoeuvres of a cell plan
   that would leave the workable area are replaced by safe transits;
4. each cell is worked one of up to two ways (its own best, and entered where that one ends);
   the order of the cells and the way of each are chosen together
   (:func:`agriplan.coverage.cell_order.order_cells`), with transits along the shortest drivable
   connections (:mod:`agriplan.coverage.transit`), the I-area and O-area honoured;
5. a field with one smooth border is also planned along offset curves of it
   (:mod:`agriplan.coverage.curved`); the route the objective prefers is kept, unworked ground
   counting as the work it still needs;
6. the route is checked (:func:`check_plan`): consecutive segments join, no path inside an
   obstacle, nothing swept outside the boundary. A plan that fails raises
   :class:`UnsafePlanError` instead of being returned.

Lengths metres, areas square metres, angles radians, times seconds.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
import shapely
from shapely import ops
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from agriplan.coverage.cell_order import order_cells
from agriplan.coverage.cells import Decomposition, decompose, polygons_of, split_concave
from agriplan.coverage.curved import find_smooth_border, plan_cost, plan_curved_cell
from agriplan.coverage.drivable import sharp_corner_segments, sharp_corners
from agriplan.coverage.metrics import compute_metrics
from agriplan.coverage.route import curve_inside, sample_curve
from agriplan.coverage.shuttle import long_axis
from agriplan.coverage.strip import plan_strip_cell
from agriplan.coverage.transit import TransitGraph, shortest_transit, transit_graph
from agriplan.coverage.turns.curve import Curve
from agriplan.coverage.types import (
    CellPlan,
    CoverageMetrics,
    CoverageOptions,
    CoveragePlan,
    Objective,
    Pose,
    Segment,
    SegmentKind,
    Strategy,
)
from agriplan.errors import (
    AgriplanError,
    InfeasiblePlanError,
    InvalidFieldError,
    InvalidInputError,
    NotSupportedError,
    UnreachableError,
)
from agriplan.geo.field import Field
from agriplan.machine import Machine

__all__ = [
    "DEFAULT_SMALL_OBSTACLE_WIDTHS",
    "MulticellMetrics",
    "PlanCheck",
    "UnsafePlanError",
    "check_plan",
    "make_drivable",
    "plan_multicell",
    "reverse_segments",
]

DEFAULT_SMALL_OBSTACLE_WIDTHS = 2.0
"""An obstacle at most this many working widths across is bypassed, not cut out of the cells."""
JOIN_TOLERANCE_M = 1e-6
"""Largest gap between the end of a segment and the start of the next, metres."""
OBSTACLE_TOLERANCE_M = 1e-3
"""Largest length of path inside the obstacles a plan may have, metres (rounding only)."""
DEFAULT_EFFORT_S = 2.0
"""Planning time plan_multicell aims at, seconds (see :data:`FALLBACK_SHARE`)."""
FALLBACK_SHARE = 0.7
"""Fall-backs (cells re-planned, second ways, fewer sharp corners) start only within this share
of the planning time aimed at; the mending of sharp corners stops at :data:`MENDING_SHARE` (and
takes at most :data:`DRIVABLE_BUDGET_S`), and the rest (ordering, transits, the check, the
figures) completes the plan."""
MENDING_SHARE = 0.9
COVERAGE_MARGIN = 0.005
"""Share of the workable area by which one candidate route must cover more than another to win
on coverage alone (below it the objective decides)."""
CELL_ORDERING_TIME_LIMIT_S = 0.02
"""Upper bound of the OR-Tools track-ordering time per cell plan, seconds."""
CELL_ANGLE_SAMPLES = 24
"""Upper bound of the direction scan of a cell re-planned in its own direction (a fall-back)."""
STRIP_WIDTHS = 1.5
"""A cell whose mean width is under this many forward turns (2R + w) is also planned as a strip
worked along its length (:mod:`agriplan.coverage.strip`)."""
FIT_MARGIN = 0.01
"""A cell plan of another kind (in shuttles, along a strip) replaces the cell's plan when it
comes out this share of the cell ahead (:func:`_fitting`), or at most this far behind with
fewer places the machine cannot drive."""
MISFIT_TURNS = 1.0
"""Work a place the machine cannot drive as planned is taken to cost, in forward turns
(2R + w) of the working width: about what giving up work to drive it out takes."""
MAX_UNREACHABLE_SHARE = 0.25
"""Cells cut off by a neck narrower than the implement are left out (reported as skipped) when
they hold at most this share of the planned area; above it the field is two fields, and
infeasible as one."""
GOOD_CELL_COVERAGE = 0.97
"""A cell plan covering less than this share of its cell is tried again another way."""
SHARP_TRADE_SHARE = 0.8
"""A cell plan with fewer sharp corners replaces one with more only when it works at least
this share of the other's area."""
DRIVABLE_BUDGET_S = 0.5
"""Most planning time given to driving sharp corners out of a route (:func:`make_drivable`),
seconds."""
DRIVABLE_MIN_S = 0.1
"""Least planning time given to it, even past :data:`MENDING_SHARE` of the time aimed at."""
OUTSIDE_TOLERANCE_M2_PER_HA = 0.5
"""Largest area swept outside the boundary per hectare of field, m² (sampling of arcs only)."""


class UnsafePlanError(InfeasiblePlanError):
    """A plan failed the geometric check (drives through an obstacle, off the field, or jumps)."""


@dataclass(frozen=True)
class MulticellMetrics(CoverageMetrics):
    """:class:`CoverageMetrics` plus the figures of a multi-cell plan.

    Attributes
    ----------
    n_cells : int
        Number of cells planned.
    obstacle_path_m : float
        Length of path inside any obstacle, metres (0 on a plan that passed the check).
    obstacle_swept_m2 : float
        Area the implement sweeps over obstacles, m².
    small_obstacles : int
        Obstacles bypassed by local detours instead of cells.
    skipped_area_m2 : float
        Area of cells too small or narrow for any track, or cut off from the others by a neck
        narrower than the implement, left unplanned, m².
    repaired_manoeuvres : int
        Manoeuvres of the cell plans that left the workable area, replaced by safe transits.
    """

    n_cells: int = 0
    obstacle_path_m: float = 0.0
    obstacle_swept_m2: float = 0.0
    small_obstacles: int = 0
    skipped_area_m2: float = 0.0
    repaired_manoeuvres: int = 0


@dataclass(frozen=True)
class PlanCheck:
    """Result of :func:`check_plan` (lengths metres, areas m²)."""

    max_gap_m: float
    obstacle_path_m: float
    obstacle_swept_m2: float
    outside_area_m2: float

    def problems(self, field: Field) -> list[str]:
        """What is wrong, in words; empty when the plan is safe."""
        out = []
        if self.max_gap_m > JOIN_TOLERANCE_M:
            out.append(f"consecutive segments are {self.max_gap_m:.3f} m apart")
        if self.obstacle_path_m > OBSTACLE_TOLERANCE_M:
            out.append(f"{self.obstacle_path_m:.2f} m of path run inside an obstacle")
        tol = OUTSIDE_TOLERANCE_M2_PER_HA * max(field.area_ha, 1.0)
        if self.outside_area_m2 > tol:
            out.append(f"{self.outside_area_m2:.2f} m2 are swept outside the boundary")
        if self.obstacle_swept_m2 > tol:
            out.append(f"{self.obstacle_swept_m2:.2f} m2 are swept over obstacles")
        return out


def check_plan(field: Field, machine: Machine, segments: Sequence[Segment]) -> PlanCheck:
    """Measure what makes a route unsafe: gaps, path in obstacles, area swept off the field.

    Parameters
    ----------
    field : Field
        The field (planning CRS).
    machine : Machine
        Its working width sets the swept strip (half the width each side).
    segments : sequence of Segment
        The route in order.

    Returns
    -------
    PlanCheck
        Use :meth:`PlanCheck.problems` to get the violations in words.
    """
    gap = 0.0
    for a, b in itertools.pairwise(segments):
        pa, pb = a.geometry.coords[-1], b.geometry.coords[0]
        gap = max(gap, math.hypot(pa[0] - pb[0], pa[1] - pb[1]))
    lines = np.array([s.geometry for s in segments], dtype=object)
    if not len(lines):
        return PlanCheck(gap, 0.0, 0.0, 0.0)
    half = 0.5 * machine.width_m
    sweeps = shapely.buffer(lines, half, cap_style="flat", join_style="round", quad_segs=4)
    obstacle_path = 0.0
    obstacle_swept = 0.0
    if field.obstacles:
        obstacles = shapely.union_all(np.array(field.obstacles, dtype=object))
        core = obstacles.buffer(-1e-6)
        if not core.is_empty:
            obstacle_path = float(shapely.length(shapely.intersection(lines, core)).sum())
        obstacle_swept = _united_area(shapely.intersection(sweeps, obstacles))
    # each sweep's part off the field first (mostly empty), then their union: the same area
    outside = _united_area(shapely.difference(sweeps, field.boundary))
    return PlanCheck(gap, obstacle_path, obstacle_swept, outside)


def _united_area(pieces: np.ndarray) -> float:
    """Area of the union of ``pieces`` (the empty ones skipped)."""
    pieces = pieces[~shapely.is_empty(pieces)]
    return float(shapely.union_all(pieces).area) if len(pieces) else 0.0


def reverse_segments(segments: Sequence[Segment]) -> tuple[Segment, ...]:
    """The same path driven the other way: order and lines reversed, headings turned by pi."""
    out = []
    for s in reversed(segments):
        out.append(
            replace(
                s,
                geometry=LineString(list(s.geometry.coords)[::-1]),
                start_heading=s.end_heading + math.pi,
                end_heading=s.start_heading + math.pi,
            )
        )
    return tuple(out)


def _curve_segments(curve: Curve, kind: SegmentKind, step: float) -> list[Segment]:
    """A manoeuvre sampled into segments that end at its own end pose."""
    return sample_curve(curve, curve.end, kind, curve.label, step)


def _headings(line: LineString) -> tuple[float, float]:
    xy = np.asarray(line.coords)
    d = np.diff(xy, axis=0)
    d = d[np.hypot(d[:, 0], d[:, 1]) > 1e-9]
    if len(d) == 0:
        return 0.0, 0.0
    return math.atan2(d[0, 1], d[0, 0]), math.atan2(d[-1, 1], d[-1, 0])


_FREE_CACHE: dict[int, tuple[TransitGraph, BaseGeometry]] = {}


def _prepared_free(tg: TransitGraph) -> BaseGeometry:
    """Where manoeuvres of ``tg``'s transits may drive (its ``clear`` region, or the free
    region grown by 1e-6 m), prepared, built once per graph."""
    hit = _FREE_CACHE.get(id(tg))
    if hit is not None and hit[0] is tg:
        return hit[1]
    free = tg.clear if tg.clear is not None else tg.free.buffer(1e-6)
    shapely.prepare(free)
    if len(_FREE_CACHE) >= 4:
        _FREE_CACHE.clear()
    _FREE_CACHE[id(tg)] = (tg, free)
    return free


def _transit(tg: TransitGraph, a: Pose, b: Pose, machine: Machine, step: float) -> list[Segment]:
    """Segments from pose ``a`` to pose ``b`` inside the free region (corners the turning
    radius cannot drive are left where no manoeuvre fits: :mod:`agriplan.coverage.drivable`
    finds them)."""
    from agriplan.coverage.turns import connect

    r = machine.turn_radius_m
    if math.hypot(a.x - b.x, a.y - b.y) < JOIN_TOLERANCE_M:
        return []
    free = _prepared_free(tg)

    def fits(curve: Curve) -> bool:
        return curve_inside(curve, free, step)

    if r > 0:
        curve, ok = connect(a, b, r, machine.can_reverse, fits)
        if ok:
            segs = _curve_segments(curve, SegmentKind.TRANSIT, step)
            if segs:
                segs[-1] = _end_at(segs[-1], b)
                segs[0] = _start_at(segs[0], a)
                return segs
    line = shortest_transit(tg, (a.x, a.y), (b.x, b.y), turn_radius_m=r)
    if r > 0 and line.length > 1e-6:
        segs = _drive_along(line, a, b, r, machine.can_reverse, fits, step)
    else:
        g0, g1 = _headings(line)
        segs = [Segment(SegmentKind.TRANSIT, line, g0, g1, False, False, None, "transit")]
    segs = [s for s in segs if s.geometry.length > 1e-9]
    if not segs:
        return []
    return _chain(segs, a, b)


def _drive_along(
    line: LineString,
    a: Pose,
    b: Pose,
    r: float,
    can_reverse: bool,
    fits: Callable[[Curve], bool],
    step: float,
) -> list[Segment]:
    """Follow the transit polyline from pose ``a`` to pose ``b`` with manoeuvres that fit.

    Poses are taken along the line every R/2 or so (tangent headings; a machine that may
    reverse may also face backwards); from each pose the farthest one a manoeuvre (Dubins, or
    Reeds-Shepp with reversing) reaches inside the free region is driven to. Where none fits
    the line itself is followed to the next pose (that corner stays sharp).
    """
    from agriplan.coverage.turns import connect

    spacing = max(0.5, 0.5 * r)
    n = max(1, math.ceil(line.length / spacing))
    poses = [a]
    for k in range(1, n):
        d = line.length * k / n
        p = line.interpolate(d)
        q = line.interpolate(min(d + 0.05, line.length))
        o = line.interpolate(max(d - 0.05, 0.0))
        poses.append(Pose(p.x, p.y, math.atan2(q.y - o.y, q.x - o.x)))
    poses.append(b)
    dist = [0.0] + [line.length * k / n for k in range(1, n)] + [line.length]
    segs: list[Segment] = []
    i = 0
    last = len(poses) - 1
    while i < last:
        tries = sorted({last, *(i + 2**k for k in range(12) if i + 2**k < last)}, reverse=True)
        for j in tries:
            # a machine that may reverse may also back along the line (facing the other way)
            goals = [poses[j]]
            if can_reverse and j < last:
                goals.append(Pose(poses[j].x, poses[j].y, poses[j].heading + math.pi))
            found = None
            for goal in goals:
                curve, ok = connect(poses[i], goal, r, can_reverse, fits)
                if ok:
                    found = (curve, goal)
                    break
            if found is not None:
                segs.extend(_curve_segments(found[0], SegmentKind.TRANSIT, step))
                i = j
                poses[i] = found[1]
                break
        else:
            piece = ops.substring(line, dist[i], dist[i + 1])
            g0, g1 = _headings(piece)
            segs.append(Segment(SegmentKind.TRANSIT, piece, g0, g1, False, False, None, "transit"))
            i += 1
            if i < last:
                poses[i] = Pose(poses[i].x, poses[i].y, g1)
    return segs


def _start_at(seg: Segment, pose: Pose) -> Segment:
    coords = list(seg.geometry.coords)
    coords[0] = (pose.x, pose.y)
    return replace(seg, geometry=LineString(coords))


def _end_at(seg: Segment, pose: Pose) -> Segment:
    coords = list(seg.geometry.coords)
    coords[-1] = (pose.x, pose.y)
    return replace(seg, geometry=LineString(coords))


def _chain(segs: list[Segment], a: Pose, b: Pose) -> list[Segment]:
    """Snap the ends of consecutive segments together (rounding of sampled curves)."""
    out = [_start_at(segs[0], a)]
    for s in segs[1:]:
        end = out[-1].geometry.coords[-1]
        out.append(_start_at(s, Pose(end[0], end[1], s.start_heading)))
    out[-1] = _end_at(out[-1], b)
    return out


def make_drivable(
    segments: Sequence[Segment],
    tg: TransitGraph,
    machine: Machine,
    step: float,
    budget_s: float = math.inf,
) -> list[Segment]:
    """The route with the sharp corners of its manoeuvres and transits driven out where that
    can be done by working a little less.

    Each run of non-work segments holding a sharp corner (:mod:`agriplan.coverage.drivable`:
    where no manoeuvre of the turning radius fits) is driven again with the tool lifted
    earlier on the work before it and/or lowered later on the work after it, as little as
    gives a drivable connection (:func:`_drivable_run`); where none does, the run stays as it
    was (and is counted in the metrics), and so do the runs not reached within ``budget_s``
    seconds. Kinks inside work segments are left as they are.
    """
    deadline = time.perf_counter() + budget_s
    r = machine.turn_radius_m
    out = list(segments)
    runs = set()
    for a, b in sharp_corner_segments(out, r):
        i = a if out[a].kind is not SegmentKind.WORK else b
        if out[i].kind is SegmentKind.WORK:
            continue
        lo, hi = i, i
        while lo > 0 and out[lo - 1].kind is not SegmentKind.WORK:
            lo -= 1
        while hi + 1 < len(out) and out[hi + 1].kind is not SegmentKind.WORK:
            hi += 1
        runs.add((lo, hi))
    for lo, hi in sorted(runs, reverse=True):  # from the end: earlier indices stay valid
        before = out[lo - 1] if lo > 0 else None
        after = out[hi + 1] if hi + 1 < len(out) else None
        fix = _drivable_run(before, after, out[lo : hi + 1], tg, machine, step, deadline)
        if fix is not None:
            out[lo - (before is not None) : hi + 1 + (after is not None)] = fix
    return out


def _mending_budget(until: float) -> float:
    """Seconds :func:`make_drivable` may take to finish by ``until`` (a
    :func:`time.perf_counter` time), within :data:`DRIVABLE_MIN_S` and :data:`DRIVABLE_BUDGET_S`."""
    return max(DRIVABLE_MIN_S, min(DRIVABLE_BUDGET_S, until - time.perf_counter()))


MAX_TRIM_M = 40.0
"""Most work given up at each end of a connection to make it drivable, metres."""
TRIM_STEPS = 5
"""Bisection steps of the trim length (to MAX_TRIM_M / 2**5 = 1.25 m)."""
MIN_WORK_M = 1.0
"""Shortest work segment a trim may leave, metres."""
_TRIM_SHARES = ((1.0, 1.0), (0.0, 1.0), (1.0, 0.0))


def _drivable_run(
    before: Segment | None,
    after: Segment | None,
    run: Sequence[Segment],
    tg: TransitGraph,
    machine: Machine,
    step: float,
    deadline: float,
) -> list[Segment] | None:
    """``before``, a drivable connection, ``after``: trimmed as little as it takes.

    Both ends, then only the work after, then only the work before, are trimmed by a length
    found by bisection up to :data:`MAX_TRIM_M`; the way that gives up the least work wins.
    None when no trim makes the connection drivable or the deadline (a
    :func:`time.perf_counter` time) passed.
    """
    r = machine.turn_radius_m

    def attempt(cut_before: float, cut_after: float) -> list[Segment] | None:
        head = _trimmed(before, 0.0, cut_before) if before is not None else None
        tail = _trimmed(after, cut_after, 0.0) if after is not None else None
        if (before is not None and head is None) or (after is not None and tail is None):
            return None
        a = head.end if head is not None else run[0].start
        b = tail.start if tail is not None else run[-1].end
        ends = [s for s in (head, *_transit(tg, a, b, machine, step), tail) if s is not None]
        # the connection and the last and first R of the work either side
        near = [_trimmed(ends[0], max(0.0, ends[0].length_m - r), 0.0) or ends[0], *ends[1:]]
        near[-1] = _trimmed(near[-1], 0.0, max(0.0, near[-1].length_m - r)) or near[-1]
        return None if sharp_corners(near, r) else ends

    best: tuple[float, list[Segment]] | None = None
    for share_before, share_after in _TRIM_SHARES:
        if (share_before and before is None) or (share_after and after is None):
            continue
        room = [
            seg.length_m - MIN_WORK_M
            for seg, share in ((before, share_before), (after, share_after))
            if seg is not None and share
        ]
        lo, hi = 0.0, min(MAX_TRIM_M, *room)
        if hi <= 0:
            continue
        found = None
        for k in range(TRIM_STEPS + 1):
            if time.perf_counter() > deadline:
                return best[1] if best else None
            d = hi if k == 0 else 0.5 * (lo + hi)
            got = attempt(share_before * d, share_after * d)
            if got is not None:
                found, hi = got, d
            elif k == 0:
                break
            else:
                lo = d
        lost = (share_before + share_after) * hi
        if found is not None and (best is None or lost < best[0]):
            best = (lost, found)
    return best[1] if best else None


def _trimmed(seg: Segment, from_start_m: float, from_end_m: float) -> Segment | None:
    """``seg`` without its first and last metres (None when under :data:`MIN_WORK_M` is left)."""
    length = seg.length_m
    if not (from_start_m or from_end_m):
        return seg
    if length - from_start_m - from_end_m < MIN_WORK_M:
        return None
    line = ops.substring(seg.geometry, from_start_m, length - from_end_m)
    h0, h1 = _headings(line)
    turn = math.pi if seg.reverse else 0.0
    return replace(
        seg,
        geometry=line,
        start_heading=h0 + turn if from_start_m else seg.start_heading,
        end_heading=h1 + turn if from_end_m else seg.end_heading,
    )


def _violates(segs: Sequence[Segment], workable: BaseGeometry, half: float) -> bool:
    lines = np.array([sg.geometry for sg in segs], dtype=object)
    swept = shapely.buffer(lines, half, cap_style="flat", join_style="round", quad_segs=4)
    return bool((shapely.area(shapely.difference(swept, workable)) > 0.01).any())


def _repair(
    cp: CellPlan, tg: TransitGraph, workable: BaseGeometry, machine: Machine, step: float
) -> tuple[CellPlan, int]:
    """Replace the manoeuvres of a cell plan that leave the workable area by safe transits.

    Runs of non-work segments between two work segments are redone when any part of the
    implement's strip along them leaves the workable area (off the field or over an obstacle).
    Returns the plan and the number of runs replaced.
    """
    half = 0.5 * machine.width_m
    prepared = workable.buffer(1e-6)
    shapely.prepare(prepared)
    out: list[Segment] = []
    run: list[Segment] = []
    fixed = 0

    def flush() -> None:
        nonlocal fixed
        if not run:
            return
        if _violates(run, prepared, half):
            a, b = run[0].start, run[-1].end
            out.extend(_transit(tg, a, b, machine, step))
            fixed += 1
        else:
            out.extend(run)
        run.clear()

    for seg in cp.segments:
        if seg.kind is SegmentKind.WORK:
            flush()
            out.append(seg)
        else:
            run.append(seg)
    flush()
    if not fixed:
        return cp, 0
    return replace(cp, segments=tuple(out)), fixed


def _validate(field: object, machine: object, options: object) -> CoverageOptions:
    if not isinstance(field, Field):
        raise InvalidInputError(f"field must be an agriplan Field, got {type(field).__name__}")
    if not isinstance(machine, Machine):
        raise InvalidInputError(
            f"machine must be an agriplan Machine, got {type(machine).__name__}"
        )
    if options is None:
        return CoverageOptions()
    if not isinstance(options, CoverageOptions):
        raise InvalidInputError(f"options must be CoverageOptions, got {type(options).__name__}")
    return options


def _fixed_angle(field: Field, options: CoverageOptions) -> float | None:
    """A user-fixed direction as an angle (an edge of the field boundary turned into its angle)."""
    if options.angle_rad is not None:
        return float(options.angle_rad)
    if options.ab_line is not None:
        return float(options.ab_line.heading)
    if options.edge is not None:
        xy = np.asarray(field.boundary.exterior.coords)
        n = len(xy) - 1
        if not 0 <= options.edge < n:
            raise InvalidInputError(
                f"edge {options.edge} does not exist: the boundary has edges 0 to {n - 1}"
            )
        d = xy[options.edge + 1] - xy[options.edge]
        return math.atan2(d[1], d[0])
    return None


def _cell_options(options: CoverageOptions, angle: float | None) -> CoverageOptions:
    """Options for one cell: no field-level entry/exit; a field edge becomes its angle."""
    to_angle = angle is not None and options.ab_line is None
    return replace(
        options,
        entry=None,
        exit=None,
        ordering_time_limit_s=min(options.ordering_time_limit_s, CELL_ORDERING_TIME_LIMIT_S),
        angle_samples=min(options.angle_samples, CELL_ANGLE_SAMPLES),
        angle_rad=angle if to_angle else options.angle_rad,
        edge=None if to_angle else options.edge,
    )


def _covered(plans: Sequence[CellPlan], cell: Polygon, width_m: float) -> float:
    """Area of ``cell`` the work segments of ``plans`` cover, m²."""
    work = [sg.geometry for cp in plans for sg in cp.segments if sg.kind is SegmentKind.WORK]
    if not work:
        return 0.0
    swept = shapely.buffer(np.array(work, dtype=object), 0.5 * width_m, cap_style="flat")
    return float(shapely.union_all(swept).intersection(cell).area)


def _plan_once(
    cell: Polygon,
    a: float | None,
    machine: Machine,
    options: CoverageOptions,
    region: Polygon,
) -> CellPlan | None:
    """plan_cell in direction ``a`` (None: its own choice); None when it cannot."""
    from agriplan.coverage.cell_plan import plan_cell

    try:
        return plan_cell(cell, machine, _cell_options(options, a), region=region)
    except NotSupportedError:
        return None
    except (InfeasiblePlanError, InvalidFieldError):
        if options.headland_passes == 0:
            return None
        # a cell too small for headlands: tracks only, turning in the neighbouring cells
        try:
            bare = replace(_cell_options(options, a), headland_passes=0)
            return plan_cell(cell, machine, bare, region=region)
        except AgriplanError:
            return None


def _plan_cell_robust(
    cell: Polygon,
    angle: float | None,
    fixed: float | None,
    machine: Machine,
    options: CoverageOptions,
    region: Polygon,
    depth: int = 0,
    deadline: float = math.inf,
    first: list[CellPlan] | None = None,
    tg: TransitGraph | None = None,
) -> list[CellPlan]:
    """plan_cell with fall-backs, keeping whatever covers the cell best.

    Tried in turn until the cell is covered to :data:`GOOD_CELL_COVERAGE`: the cell's sweep
    direction (chosen by the decomposition), plan_cell's own direction, and (up to two levels)
    the cell cut at its concave vertices (or in halves) with each piece planned the same way.
    Cells too small for headlands are planned without them. A narrow strip (:func:`_is_strip`)
    whose plan has places the machine cannot drive is also worked along its length, when the
    cell is first planned (``tg``: the transit graph of ``region``); for a machine that may
    reverse, in shuttles. Plans of a narrow strip, and a cell against its pieces, are judged by
    their score (:class:`_Judged`: the area worked, less the work each place the machine cannot
    drive costs); others by the area worked. No fall-back is started after ``deadline``
    (:func:`time.perf_counter` seconds) once the cell has a plan. ``first`` is the result of
    the first try when it was already made (it is not made again).

    Returns the plans of the cell (several when it had to be cut further); empty when the cell
    holds no track at all.
    """
    w = machine.width_m
    narrow = fixed is None and _is_strip(cell, machine)
    tries: list[float | None] = [fixed] if fixed is not None else [angle, None]
    best = _judge(first or [], cell, region, machine)
    if first is not None:
        tries = tries[1:]
    late = False
    for a in dict.fromkeys(tries):
        if best.plans and time.perf_counter() > deadline:
            late = True
            break
        cp = _plan_once(cell, a, machine, options, region)
        if cp is None:
            continue
        got = _judge([cp], cell, region, machine)
        # a narrow strip is judged by what the machine can drive too (it may be worked along)
        if (got.score if narrow else got.covered) > (best.score if narrow else best.covered):
            best = got
        if got.covered >= GOOD_CELL_COVERAGE * cell.area and not (
            (machine.can_reverse or narrow) and got.misfits
        ):
            return list(best.plans)
    if narrow and first is None:
        # a strip worked along its length, turning at its ends
        best = _fitting(best, [_strip_plan(cell, machine, options, region, tg)], region, machine)
    if late:
        return list(best.plans)
    if machine.can_reverse:
        # a strip too narrow to turn in: in and back out along every track
        best = _fitting(best, _shuttles(cell, machine, region, fixed), region, machine)
    if best.covered >= GOOD_CELL_COVERAGE * cell.area:
        return list(best.plans)
    if depth >= 2 or cell.area < 4 * (machine.turn_radius_m + w) ** 2:
        return list(best.plans)
    if best.plans and time.perf_counter() > deadline:
        return list(best.plans)
    pieces, _ = split_concave(
        cell.simplify(max(0.5, 0.5 * w)) if depth == 0 else cell, min_solidity=0.95
    )
    if len(pieces) < 2:
        pieces = tuple(
            polygons_of(
                shapely.intersection(
                    cell, shapely.box(*_halves(cell, angle if angle is not None else 0.0))
                )
            )
        )
        pieces = (*pieces, *polygons_of(cell.difference(shapely.union_all(pieces))))
    out: list[CellPlan] = []
    for piece in pieces:
        piece = piece.intersection(cell)
        for part in polygons_of(piece, min_area_m2=1e-6):
            out.extend(
                _plan_cell_robust(
                    part, None, fixed, machine, options, region, depth + 1, deadline, tg=tg
                )
            )
    if out and _judge(out, cell, region, machine).score > best.score:
        return out
    return list(best.plans)


def _fewest_sharp(
    cell: Polygon,
    first: CellPlan,
    fixed: float | None,
    machine: Machine,
    options: CoverageOptions,
    region: Polygon,
    tg: TransitGraph,
    workable: BaseGeometry,
    step: float,
    deadline: float = math.inf,
) -> CellPlan:
    """A cell plan whose manoeuvres do not all fit, made drivable, and the same cell planned in
    plan_cell's own direction and along the cell's long axis (a narrow strip worked lengthwise
    turns at its ends): the plan with the fewest sharp corners once its misfit manoeuvres are
    replaced and driven out (:func:`make_drivable`) wins, then the one working most of the
    cell; one working under :data:`SHARP_TRADE_SHARE` of the first's area does not compete.
    Nothing more is started after ``deadline`` (:func:`time.perf_counter` seconds)."""
    w, r = machine.width_m, machine.turn_radius_m
    if not _leaving(first, region, w):
        return first

    def drivable(cp: CellPlan) -> tuple[int, float, CellPlan]:
        cp = _repair(cp, tg, workable, machine, step)[0]
        drivable_segments = make_drivable(
            cp.segments, tg, machine, step, budget_s=_mending_budget(deadline)
        )
        cp = replace(cp, segments=tuple(drivable_segments))
        return len(sharp_corners(cp.segments, r)), _covered([cp], cell, w), cp

    best = drivable(first)
    if best[0] == 0 or fixed is not None:
        return best[2]
    floor = SHARP_TRADE_SHARE * best[1]
    for angle in (None, long_axis(cell)):
        if time.perf_counter() > deadline:
            break
        cp = _plan_once(cell, angle, machine, options, region)
        if cp is None:
            continue
        got = drivable(cp)
        if got[1] >= floor and (got[0], -got[1]) < (best[0], -best[1]):
            best = got
        if best[0] == 0:
            break
    return best[2]


def _leaving(cp: CellPlan, region: Polygon, width_m: float) -> int:
    """How many manoeuvres of ``cp`` sweep outside ``region`` (they did not fit)."""
    moves = [s.geometry for s in cp.segments if s.kind is not SegmentKind.WORK]
    if not moves:
        return 0
    swept = shapely.buffer(
        np.array(moves, dtype=object), 0.5 * width_m, cap_style="flat", quad_segs=4
    )
    return int((shapely.area(shapely.difference(swept, region)) > 0.01).sum())


@dataclass(frozen=True)
class _Judged:
    """Plans of a cell judged: the area of the cell they work and, worked out when first asked
    for, the places the machine cannot drive as planned (:func:`_misfits`) and the score that
    weighs the two (the area less :data:`MISFIT_TURNS` forward turns' width of work, 2R + w
    wide, for each such place), m²."""

    plans: tuple[CellPlan, ...]
    cell: Polygon
    region: Polygon
    machine: Machine
    covered: float

    @cached_property
    def misfits(self) -> int:
        return sum(_misfits(p, self.region, self.machine) for p in self.plans)

    @cached_property
    def score(self) -> float:
        w, r = self.machine.width_m, self.machine.turn_radius_m
        return self.covered - MISFIT_TURNS * (2.0 * r + w) * w * self.misfits


def _judge(plans: Sequence[CellPlan], cell: Polygon, region: Polygon, machine: Machine) -> _Judged:
    """``plans`` judged (:class:`_Judged`)."""
    covered = _covered(plans, cell, machine.width_m) if plans else 0.0
    return _Judged(tuple(plans), cell, region, machine, covered)


def _fitting(
    best: _Judged, others: Iterable[CellPlan | None], region: Polygon, machine: Machine
) -> _Judged:
    """``best``, or the best of ``others`` by score: one with the same or more places the
    machine cannot drive must come out :data:`FIT_MARGIN` of the cell ahead, one with fewer at
    most that far behind."""
    margin = FIT_MARGIN * best.cell.area
    for cp in others:
        if cp is None:
            continue
        got = _judge([cp], best.cell, region, machine)
        if got.score > best.score + (margin if got.misfits >= best.misfits else -margin):
            best = got
    return best


def _misfits(cp: CellPlan, region: Polygon, machine: Machine) -> int:
    """How many places of ``cp`` the machine cannot drive as planned: manoeuvres that sweep
    outside ``region`` (each to be replaced by a transit) and sharp corners."""
    leaving = _leaving(cp, region, machine.width_m)
    return leaving + len(sharp_corners(cp.segments, machine.turn_radius_m))


def _strip_plan(
    cell: Polygon,
    machine: Machine,
    options: CoverageOptions,
    region: Polygon,
    tg: TransitGraph | None,
) -> CellPlan | None:
    """:func:`agriplan.coverage.strip.plan_strip_cell`; None where it cannot be driven (a
    transit finds no way between two of its tracks)."""
    try:
        return plan_strip_cell(cell, machine, options, region, tg)
    except AgriplanError:
        return None


def _is_strip(cell: Polygon, machine: Machine) -> bool:
    """Whether ``cell`` is a strip too narrow to be worked across (a forward turn needs
    2R + w; worked across, its headlands would eat the tracks): its mean width, its area over
    the length of its minimum rotated rectangle, is under :data:`STRIP_WIDTHS` turns."""
    xy = np.asarray(cell.minimum_rotated_rectangle.exterior.coords)[:3, :2]
    length = max(float(np.hypot(*(xy[1] - xy[0]))), float(np.hypot(*(xy[2] - xy[1]))))
    turn = 2.0 * machine.turn_radius_m + machine.width_m
    return length > 0 and cell.area / length < STRIP_WIDTHS * turn


def _shuttles(
    cell: Polygon, machine: Machine, region: Polygon, fixed: float | None
) -> list[CellPlan]:
    """Shuttle plans of ``cell`` from either end (those whose moves fit)."""
    from agriplan.coverage.shuttle import plan_shuttle_cell

    plans = (
        plan_shuttle_cell(cell, machine, region, angle_rad=fixed, from_far_end=far)
        for far in (False, True)
    )
    return [cp for cp in plans if cp is not None]


def _halves(cell: Polygon, angle: float) -> tuple[float, float, float, float]:
    minx, miny, maxx, maxy = cell.bounds
    return (minx - 1, miny - 1, (minx + maxx) / 2, maxy + 1)


def _entry_cost(
    area: tuple[float, float] | Polygon | None, tg: TransitGraph, points: np.ndarray
) -> np.ndarray:
    """Cost from an I-area/O-area (point or polygon) to each point, metres."""
    from agriplan.coverage.transit import transit_lengths

    if area is None:
        return np.zeros(len(points))
    if isinstance(area, Polygon):
        inside = shapely.contains_xy(area, points[:, 0], points[:, 1])
        d = shapely.distance(area, shapely.points(points))
        return np.where(inside, 0.0, d)
    return transit_lengths(tg, [area], [tuple(p) for p in points])[0]


def _area_point(
    area: tuple[float, float] | Polygon | None, toward: Pose, tg: TransitGraph
) -> Pose | None:
    if area is None:
        return None
    if isinstance(area, Polygon):
        if area.covers(Point(toward.x, toward.y)):
            return None
        target = area.intersection(tg.free)
        if target.is_empty:
            target = area
        p = ops.nearest_points(target, Point(toward.x, toward.y))[0]
        return Pose(p.x, p.y, toward.heading)
    x, y = area
    return Pose(float(x), float(y), toward.heading)


def _reachable_ways(ways: list[tuple[int, CellPlan]], between: np.ndarray) -> list[int]:
    """Indices of the ways whose cells lie in the largest group of mutually reachable cells."""
    import networkx as nx

    g = nx.Graph()
    cells = sorted({k for k, _ in ways})
    g.add_nodes_from(cells)
    n = len(ways)
    for a in range(n):
        for b in range(n):
            if a != b and np.isfinite(between[a, b]):
                g.add_edge(ways[a][0], ways[b][0])
    area = {k: cp.cell.area for k, cp in ways}
    best = max(nx.connected_components(g), key=lambda comp: sum(area[k] for k in comp))
    return [i for i, (k, _) in enumerate(ways) if k in best]


def _straight_route(
    deco: Decomposition,
    fixed: float | None,
    machine: Machine,
    options: CoverageOptions,
    drive_region: Polygon,
    workable: BaseGeometry,
    small: tuple[Polygon, ...],
    ways_per_cell: int,
    tg: TransitGraph,
    step: float,
    deadline: float = math.inf,
) -> tuple[list[CellPlan], list[Segment], dict[str, float], str]:
    """Plan every cell, choose their order and ways, and chain them with transits."""
    from agriplan.coverage import obstacles as obst

    w, r = machine.width_m, machine.turn_radius_m
    plans: list[CellPlan] = []
    skipped = 0.0
    # every cell planned once (fall-backs only where no plan comes out); the cells still to
    # plan when the fall-backs' time is up keep the plain track order (the order searches take
    # about half of a cell's planning), so that the plan comes out about on time ...
    plain = replace(options, ordering=Strategy.BOUSTROPHEDON)
    per_cell = []
    for cell, angle in zip(deco.cells, deco.angles, strict=True):
        late = options.ordering is None and time.perf_counter() > deadline
        per_cell.append(
            _plan_cell_robust(
                cell,
                angle,
                fixed,
                machine,
                plain if late else options,
                drive_region,
                deadline=-math.inf,
                tg=tg,
            )
        )
    # ... then the budget goes to the fall-backs of the cells leaving the most area unworked
    short = []
    for k, (cell, got) in enumerate(zip(deco.cells, per_cell, strict=True)):
        if len(got) == 1:
            missing = cell.area - _covered(got, cell, w)
            if missing > (1.0 - GOOD_CELL_COVERAGE) * cell.area:
                short.append((missing, k))
    for _, k in sorted(short, reverse=True):
        if time.perf_counter() > deadline:
            break
        per_cell[k] = _plan_cell_robust(
            deco.cells[k],
            deco.angles[k],
            fixed,
            machine,
            options,
            drive_region,
            deadline=deadline,
            first=per_cell[k],
            tg=tg,
        )
    for k, (cell, got) in enumerate(zip(deco.cells, per_cell, strict=True)):
        if len(got) == 1 and time.perf_counter() < deadline:
            per_cell[k] = [
                _fewest_sharp(
                    cell,
                    got[0],
                    fixed,
                    machine,
                    options,
                    drive_region,
                    tg,
                    workable,
                    step,
                    deadline,
                )
            ]
    for cell, got in zip(deco.cells, per_cell, strict=True):
        if not got:
            skipped += cell.area
        plans.extend(got)
    if small:
        plans = [obst.bypass_small_obstacles(cp, small, machine, drive_region) for cp in plans]
    if not plans:
        raise InfeasiblePlanError(
            f"no cell of this field has room for a track of a {w:g} m implement turning on "
            f"{r:g} m: use a machine with a smaller turning radius, allow reversing, or plan "
            "without headlands (headland_passes=0)"
        )
    repaired = 0

    def safe(cp: CellPlan) -> CellPlan:
        nonlocal repaired
        cp, n = _repair(cp, tg, workable, machine, step)
        repaired += n
        return cp

    # ways of working each cell: the plan as made, and entered where that plan ends
    ways: list[tuple[int, CellPlan]] = []
    for k, cp in enumerate(plans):
        ways.append((k, safe(cp)))
        if ways_per_cell == 2 and len(plans) > 1 and time.perf_counter() < deadline:
            alt = _second_way(cp, machine, options, drive_region, fixed)
            if alt is not None:
                if small:
                    alt = obst.bypass_small_obstacles(alt, small, machine, drive_region)
                ways.append((k, safe(alt)))
    entries = np.array([[cp.start.x, cp.start.y] for _, cp in ways])
    exits = np.array([[cp.end.x, cp.end.y] for _, cp in ways])
    from agriplan.coverage.transit import transit_lengths

    between = transit_lengths(tg, [tuple(p) for p in exits], [tuple(p) for p in entries])
    keep = _reachable_ways(ways, between)
    if len(keep) < len(ways):
        dropped = {k for k, _ in ways} - {ways[i][0] for i in keep}
        # the parts cut off by a neck narrower than the implement: left out, reported as
        # skipped, unless they are too large a share of the field to leave out quietly
        lost = sum(plans[k].cell.area for k in dropped)
        total = sum(cp.cell.area for cp in plans)
        if lost > MAX_UNREACHABLE_SHARE * total:
            raise InfeasiblePlanError(
                f"{len(dropped)} of the cells ({lost:.0f} m2 of {total:.0f}) cannot be reached "
                f"from the others keeping {0.5 * w:g} m from the boundary and the obstacles (a "
                "neck narrower than the working width): plan the parts as separate fields, use a "
                "narrower implement, or allow driving outside the boundary between them"
            )
        skipped += lost
        ways = [ways[i] for i in keep]
        entries, exits = entries[keep], exits[keep]
        between = between[np.ix_(keep, keep)]
    internal = np.array([_length(cp.segments) for _, cp in ways])
    cluster = [k for k, _ in ways]
    from_start = _entry_cost(options.entry, tg, entries)
    to_end = _entry_cost(options.exit, tg, exits)
    try:
        route = order_cells(
            cluster,
            internal,
            between,
            from_start=from_start,
            to_end=to_end,
            time_limit_s=options.ordering_time_limit_s,
        )
    except UnreachableError as err:
        raise InfeasiblePlanError(
            f"{err}; or allow driving outside the boundary between the cells"
        ) from err

    segments: list[Segment] = []
    chosen = [ways[n][1] for n in route.nodes]
    first = chosen[0]
    start_pose = _area_point(options.entry, first.start, tg)
    here: Pose | None = start_pose
    for cp in chosen:
        if here is not None:
            segments.extend(_transit(tg, here, cp.start, machine, step))
        segments.extend(cp.segments)
        here = cp.end
    end_pose = _area_point(options.exit, chosen[-1].end, tg)
    if end_pose is not None and here is not None:
        segments.extend(_transit(tg, here, end_pose, machine, step))

    counts = {"repaired": float(repaired), "skipped": skipped}
    return chosen, segments, counts, route.strategy


def _curved_candidate(
    region: Polygon,
    large: tuple[Polygon, ...],
    machine: Machine,
    options: CoverageOptions,
    drive_region: Polygon,
    small: tuple[Polygon, ...],
    tg: TransitGraph,
    step: float,
) -> tuple[list[CellPlan], list[Segment], dict[str, float]] | None:
    """The whole area worked along offset curves of a smooth border (§3.4), when it has one."""
    from agriplan.coverage import obstacles as obst

    if large or region.interiors or _fixed_angle_given(options):
        return None
    border = find_smooth_border(region, min_radius_m=machine.turn_radius_m)
    if border is None:
        return None
    cp = plan_curved_cell(region, machine, border, options, region=drive_region, tg=tg)
    if cp is None:
        return None
    if small:
        cp = obst.bypass_small_obstacles(cp, small, machine, drive_region)
    cp, repaired = _repair(cp, tg, drive_region, machine, step)
    segments = list(cp.segments)
    start = _area_point(options.entry, cp.start, tg)
    if start is not None:
        segments = _transit(tg, start, cp.start, machine, step) + segments
    end = _area_point(options.exit, cp.end, tg)
    if end is not None:
        segments = segments + _transit(tg, cp.end, end, machine, step)
    return [cp], segments, {"repaired": float(repaired), "skipped": 0.0}


def _worked_area(segments: Sequence[Segment], workable: BaseGeometry, width_m: float) -> float:
    """Area of ``workable`` the work segments sweep, m²."""
    work = [sg.geometry for sg in segments if sg.kind is SegmentKind.WORK]
    if not work:
        return 0.0
    swept = shapely.buffer(np.array(work, dtype=object), 0.5 * width_m, cap_style="flat")
    return float(shapely.union_all(swept).intersection(workable).area)


def _prefer_curved(
    curved: tuple[Segment, ...] | list[Segment],
    straight: tuple[Segment, ...] | list[Segment],
    workable: BaseGeometry,
    machine: Machine,
    options: CoverageOptions,
) -> bool:
    """Whether the curved route beats the straight one.

    Coverage comes first: a route covering :data:`COVERAGE_MARGIN` of the workable area more
    than the other wins; between routes that cover about as much, the objective decides
    (:func:`_judged_cost`).
    """
    w = machine.width_m
    diff = _worked_area(curved, workable, w) - _worked_area(straight, workable, w)
    if abs(diff) > COVERAGE_MARGIN * float(workable.area):
        return diff > 0
    return _judged_cost(curved, workable, machine, options) < _judged_cost(
        straight, workable, machine, options
    )


def _judged_cost(
    segments: tuple[Segment, ...] | list[Segment],
    workable: BaseGeometry,
    machine: Machine,
    options: CoverageOptions,
) -> float:
    """A route's cost in the objective's terms, plus the driving its unworked area would need.

    Unworked area counts as that area divided by the working width (metres of work still to
    do), or that many tracks' worth of manoeuvres for the ``manoeuvres`` objective, so a route
    that leaves ground unworked does not win by driving less.
    """
    w = machine.width_m
    work = [sg.geometry for sg in segments if sg.kind is SegmentKind.WORK]
    covered = 0.0
    if work:
        swept = shapely.buffer(np.array(work, dtype=object), 0.5 * w, cap_style="flat")
        covered = float(shapely.union_all(swept).intersection(workable).area)
    missing = max(float(workable.area) - covered, 0.0) / w
    if options.objective is Objective.MANOEUVRES:
        missing /= max(math.sqrt(float(workable.area)), 1.0)
    return plan_cost(segments, options.objective) + missing


def _fixed_angle_given(options: CoverageOptions) -> bool:
    return any(v is not None for v in (options.angle_rad, options.edge, options.ab_line))


def plan_multicell(
    field: Field,
    machine: Machine,
    options: CoverageOptions | None = None,
    *,
    small_obstacle_m: float | None = None,
    ways_per_cell: int = 2,
    effort_s: float = DEFAULT_EFFORT_S,
) -> CoveragePlan:
    """Plan the coverage of any field: obstacles, non-convex shapes, many cells, one route.

    Parameters
    ----------
    field : Field
        The field, planning CRS (metres); its obstacles must not be entered.
    machine : Machine
        Working width, turning radius, speeds, reversing.
    options : CoverageOptions, optional
        As for :func:`~agriplan.coverage.planner.plan_coverage`; ``entry``/``exit`` are the
        I-area and O-area of the whole field.
    small_obstacle_m : float, optional
        Obstacles whose larger side is at most this (metres) are bypassed by detours instead of
        being cut out; default ``2 * width``. 0 cuts every obstacle out.
    ways_per_cell : int
        1 or 2: how many ways of working each cell the route chooses from.
    effort_s : float
        Planning time aimed at, seconds: fall-backs (re-planning badly covered cells, second
        ways, plans with fewer sharp corners) start only within its first
        :data:`FALLBACK_SHARE`, the mending of sharp corners stops at :data:`MENDING_SHARE`
        (at most :data:`DRIVABLE_BUDGET_S`); the plan is then completed and checked (a large
        field may take longer).

    Returns
    -------
    CoveragePlan
        ``cells`` filled; ``metrics`` a :class:`MulticellMetrics` (with ``n_cells``).

    Raises
    ------
    InvalidInputError
        A wrong field, machine or option.
    InfeasiblePlanError
        The obstacles cut the field into parts with no drivable connection, or no cell has
        room for a track; the message says what would make it plannable.
    UnsafePlanError
        The route failed the geometric check (never returned).

    Examples
    --------
    >>> from shapely.geometry import box
    >>> field = Field(box(0, 0, 160, 100), obstacles=(box(60, 35, 90, 60),))
    >>> plan = plan_multicell(field, Machine(width_m=3.0, turn_radius_m=5.0))
    >>> plan.metrics.n_cells >= 2, plan.metrics.obstacle_path_m == 0.0
    (True, True)
    """
    t0 = time.perf_counter()
    options = _validate(field, machine, options)
    if ways_per_cell not in (1, 2):
        raise InvalidInputError(f"ways_per_cell must be 1 or 2, got {ways_per_cell!r}")
    if not (isinstance(effort_s, int | float) and effort_s > 0):
        raise InvalidInputError(f"effort_s must be a number of seconds > 0, got {effort_s!r}")
    w, r = machine.width_m, machine.turn_radius_m
    small_limit = (
        DEFAULT_SMALL_OBSTACLE_WIDTHS * w if small_obstacle_m is None else small_obstacle_m
    )
    if not (math.isfinite(small_limit) and small_limit >= 0):
        raise InvalidInputError(f"small_obstacle_m must be >= 0 metres, got {small_obstacle_m!r}")
    from agriplan.coverage import obstacles as obst

    small, large = obst.split_by_size(field.obstacles, small_limit)
    workable = field.workable
    parts = polygons_of(workable, min_area_m2=w * w)
    if not parts:
        raise InfeasiblePlanError(
            "the obstacles leave no workable area in the field: check the obstacle polygons"
        )
    if len(parts) > 1:
        raise InfeasiblePlanError(
            f"the obstacles cut the field into {len(parts)} separate parts with no drivable "
            "connection inside the boundary: plan each part as its own field, or allow driving "
            "outside the boundary between them"
        )
    region = polygons_of(
        field.boundary.difference(shapely.union_all(large)) if large else field.boundary
    )
    region_poly = max(region, key=lambda p: p.area)
    drive_region = max(polygons_of(workable), key=lambda p: p.area)
    fixed = _fixed_angle(field, options)
    deco = decompose(region_poly, width_m=w, turn_radius_m=r, angle_rad=fixed)
    step = max(0.05, min(0.5, 0.25 * w, 0.25 * r if r > 0 else 0.5))

    tg = transit_graph(workable, 0.5 * w)
    curved = _curved_candidate(region_poly, large, machine, options, drive_region, small, tg, step)
    try:
        chosen, segments, counts, cells_strategy = _straight_route(
            deco,
            fixed,
            machine,
            options,
            drive_region,
            workable,
            small,
            ways_per_cell,
            tg,
            step,
            deadline=t0 + FALLBACK_SHARE * effort_s,
        )
    except InfeasiblePlanError:
        if curved is None:
            raise
        chosen, segments, counts, cells_strategy = [], [], {}, ""
    if curved is not None:
        c_chosen, c_segments, c_counts = curved
        if not segments or _prefer_curved(c_segments, segments, workable, machine, options):
            chosen, segments, counts, cells_strategy = c_chosen, c_segments, c_counts, "curved"
    repaired = int(counts.get("repaired", 0))
    skipped = float(counts.get("skipped", 0.0))
    mending = _mending_budget(t0 + MENDING_SHARE * effort_s)
    segments = make_drivable(segments, tg, machine, step, budget_s=mending)

    check = check_plan(field, machine, segments)
    problems = check.problems(field)
    if problems:
        raise UnsafePlanError(
            "the plan failed the safety check (" + "; ".join(problems) + "): it is not returned. "
            "Try a smaller turning radius, headland_passes one higher, or allow reversing"
        )
    tracks = tuple(t for cp in chosen for t in cp.tracks)
    strategies = sorted({cp.strategy.value for cp in chosen})
    strategy = "+".join(strategies) + f"/cells:{cells_strategy}"
    elapsed = time.perf_counter() - t0
    base = compute_metrics(
        field, machine, segments, planning_time_s=elapsed, strategy=strategy, tracks=len(tracks)
    )
    metrics = MulticellMetrics(
        **base.as_dict(),
        n_cells=len(chosen),
        obstacle_path_m=check.obstacle_path_m,
        obstacle_swept_m2=check.obstacle_swept_m2,
        small_obstacles=len(small),
        skipped_area_m2=skipped,
        repaired_manoeuvres=repaired,
    )
    return CoveragePlan(
        field=field,
        machine=machine,
        options=options,
        cells=tuple(cp.cell for cp in chosen),
        headlands=tuple(h for cp in chosen for h in cp.headlands),
        tracks=tracks,
        segments=tuple(segments),
        metrics=metrics,
        strategy=strategy,
        angle_rad=chosen[0].angle_rad,
        cell_plans=tuple(chosen),
    )


def _length(segments: Sequence[Segment]) -> float:
    return float(sum(s.length_m for s in segments))


def _second_way(
    cp: CellPlan,
    machine: Machine,
    options: CoverageOptions,
    region: Polygon,
    fixed: float | None,
) -> CellPlan | None:
    """The cell planned again, entered where its first plan ends (a mirror-image way)."""
    from agriplan.coverage.cell_plan import plan_cell

    if cp.strategy is Strategy.STRIP:
        # the same path driven the other way
        back = reverse_segments(cp.segments)
        return replace(cp, segments=back, start=back[0].start, end=back[-1].end)
    if cp.strategy is Strategy.SHUTTLE:
        from agriplan.coverage.shuttle import plan_shuttle_cell

        # the same mouth, the tracks in the other order
        from_high_end = math.cos(cp.start.heading - cp.angle_rad) < 0
        first_low = cp.tracks[0].index == 0
        return plan_shuttle_cell(
            cp.cell,
            machine,
            region,
            angle_rad=cp.angle_rad,
            from_far_end=from_high_end,
            last_first=first_low,
        )

    opts = _cell_options(options, cp.angle_rad if fixed is None else fixed)
    if opts.headland_passes is None:
        # the first plan settled the number of passes: no second search for it
        opts = replace(opts, headland_passes=cp.headland_passes)
    try:
        alt = plan_cell(cp.cell, machine, opts, region=region, entry=(cp.end.x, cp.end.y))
    except AgriplanError:
        return None
    if (
        math.hypot(alt.start.x - cp.start.x, alt.start.y - cp.start.y) < 1.0
        and math.hypot(alt.end.x - cp.end.x, alt.end.y - cp.end.y) < 1.0
    ):
        return None
    return alt
