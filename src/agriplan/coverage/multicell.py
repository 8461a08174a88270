"""Coverage of any field: cells, one route over them, transits, and the safety check.

:func:`plan_multicell` is what :func:`agriplan.coverage.planner.plan_coverage` calls for fields
with obstacles or shapes the tracks do not cross in one piece:

1. small obstacles (a pylon, a tree: at most ``small_obstacle_m`` across) are left in the cells
   and bypassed by local side-steps (:mod:`agriplan.coverage.obstacles`);
2. the rest of the workable area is cut into cells (:func:`agriplan.coverage.cells.decompose`),
   each with its own headlands; on a concave field or one with large obstacles, the area
   inside headland passes round the field and round each obstacle is cut instead
   (:mod:`agriplan.coverage.rings`), and the better of the two routes kept;
3. each cell is planned once (:func:`agriplan.coverage.cell_choice.plan_cell_robust`) in the
   direction the decomposition chose (short ordering time limits); then, while the time budget
   (most of ``effort_s``) lasts, the cells covered below 97 % (most unworked area first) get
   the fall-backs of :mod:`agriplan.coverage.cell_choice` (other directions, pieces, a strip
   worked along its length, shuttles); manoeuvres of a cell plan that would leave the workable
   area are replaced by safe transits (:mod:`agriplan.coverage.driving`);
4. each cell is worked one of up to two ways (its own best, and entered where that one ends);
   the order of the cells and the way of each are chosen together
   (:func:`agriplan.coverage.cell_order.order_cells`), with transits along the shortest drivable
   connections (:mod:`agriplan.coverage.transit`), the I-area and O-area honoured;
5. a field with one smooth border is also planned along offset curves of it
   (:mod:`agriplan.coverage.curved`); the route the objective prefers is kept, unworked ground
   counting as the work it still needs;
6. the route's sharp corners are mended where working a little less makes them drivable, and
   the few tracks that lead into a dead end are given up
   (:func:`agriplan.coverage.driving.make_drivable`), and the route is checked
   (:func:`agriplan.coverage.check.check_plan`): consecutive segments join, no path inside an
   obstacle, nothing swept outside the boundary. A plan that fails raises
   :class:`~agriplan.coverage.check.UnsafePlanError` instead of being returned.

Lengths metres, areas square metres, angles radians, times seconds.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from dataclasses import field as dc_field

import numpy as np
import shapely
from shapely import ops
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

from agriplan.coverage.cell_choice import (
    GOOD_CELL_COVERAGE,
    MISFIT_TURNS,
    covered_area,
    fewest_sharp,
    manoeuvres_leaving,
    plan_cell_robust,
    plan_once,
    second_way,
)
from agriplan.coverage.cell_order import order_cells
from agriplan.coverage.cells import Decomposition, decompose, polygons_of
from agriplan.coverage.check import UnsafePlanError, check_plan
from agriplan.coverage.curved import find_smooth_border, plan_cost, plan_curved_cell
from agriplan.coverage.drivable import sharp_corners
from agriplan.coverage.driving import (
    make_drivable,
    mending_budget,
    repair_manoeuvres,
    transit_segments,
)
from agriplan.coverage.headlands import auto_headland_passes
from agriplan.coverage.metrics import compute_metrics
from agriplan.coverage.mopup import mop_up
from agriplan.coverage.rings import field_rings, inner_area, ring_plan
from agriplan.coverage.route import sampling_step
from agriplan.coverage.shuttle import long_axis
from agriplan.coverage.transit import TransitGraph, transit_graph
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
    checked_inputs,
)
from agriplan.errors import (
    AgriplanError,
    InfeasiblePlanError,
    InvalidInputError,
    UnreachableError,
)
from agriplan.geo.field import Field
from agriplan.machine import Machine

__all__ = [
    "DEFAULT_SMALL_OBSTACLE_WIDTHS",
    "MulticellMetrics",
    "UnsafePlanError",
    "judged_cost",
    "plan_multicell",
]

DEFAULT_SMALL_OBSTACLE_WIDTHS = 2.0
"""An obstacle at most this many working widths across is bypassed, not cut out of the cells."""
FALLBACK_SHARE = 0.6
"""Fall-backs (cells re-planned, second ways, fewer sharp corners) start only within this share
of the planning time aimed at; the mending of sharp corners stops at :data:`MENDING_SHARE` (and
takes at most :data:`~agriplan.coverage.driving.DRIVABLE_BUDGET_S`), and the rest (ordering,
transits, the check, the figures) completes the plan."""
MENDING_SHARE = 0.85
MOP_UP_SHARE = 0.8
"""Mop-up passes (:mod:`agriplan.coverage.mopup`) are tried until this share of the planning time
aimed at (none on a field whose plan is later than that)."""
RINGS_SOLIDITY = 0.97
"""A field with large obstacles, or one whose area is under this share of its convex hull's,
is planned with headland passes all round it and round its obstacles and its inside cut into
cells (:mod:`agriplan.coverage.rings`) first; one closer to convex first with headlands round
every cell (:func:`agriplan.coverage.cells.decompose`)."""
SECOND_WAY_SHARE = 0.5
"""When the first of those two plans covers under
:data:`~agriplan.coverage.cell_choice.GOOD_CELL_COVERAGE` of the field and took under this
share of the planning time aimed at, the field is also planned the other way,
and the better route kept."""
COVERAGE_MARGIN = 0.005
"""Share of the workable area by which one candidate route must cover more than another to win
on coverage alone (below it the objective decides)."""
MAX_UNREACHABLE_SHARE = 0.25
"""Cells cut off by a neck narrower than the implement are left out (reported as skipped) when
they hold at most this share of the planned area; above it the field is two fields, and
infeasible as one."""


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
    given_up_m : float
        Work the cell plans had that the route gives up to stay drivable (tool lifted earlier
        or lowered later, or tracks into a dead end too narrow to turn in left out), metres.
    """

    n_cells: int = 0
    obstacle_path_m: float = 0.0
    obstacle_swept_m2: float = 0.0
    small_obstacles: int = 0
    skipped_area_m2: float = 0.0
    repaired_manoeuvres: int = 0
    given_up_m: float = 0.0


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


@dataclass(frozen=True)
class _Setting:
    """What every route over one field's cells shares: the fixed direction (if any), the
    machine and options, where the machine may drive, the workable area, the small obstacles,
    how many ways each cell is worked, the transit graph and the sampling step."""

    fixed: float | None
    machine: Machine
    options: CoverageOptions
    drive_region: Polygon
    workable: BaseGeometry
    small: tuple[Polygon, ...]
    ways_per_cell: int
    tg: TransitGraph
    step: float

    def link(self, a: Pose, b: Pose) -> list[Segment]:
        """A transit from pose ``a`` to pose ``b``."""
        return transit_segments(self.tg, a, b, self.machine, self.step)


def _straight_route(
    deco: Decomposition,
    setting: _Setting,
    deadline: float = math.inf,
    optional: tuple[Polygon, ...] = (),
) -> tuple[list[CellPlan], list[Segment], dict[str, float], str]:
    """Plan every cell, choose their order and ways, and chain them with transits. A cell in
    one of the ``optional`` areas whose plan the machine cannot drive (a manoeuvre that leaves
    the field, or a sharp corner on the way in or out) is left unworked."""
    from agriplan.coverage import obstacles as obst

    fixed, machine, options = setting.fixed, setting.machine, setting.options
    drive_region, workable, small = setting.drive_region, setting.workable, setting.small
    ways_per_cell, tg, step = setting.ways_per_cell, setting.tg, setting.step

    w, r = machine.width_m, machine.turn_radius_m
    plans: list[CellPlan] = []
    skipped = 0.0
    # every cell planned once (fall-backs only where no plan comes out); the cells still to
    # plan when the fall-backs' time is up keep the plain track order (the order searches take
    # about half of a cell's planning), so that the plan comes out about on time ...
    plain = replace(options, ordering=Strategy.BOUSTROPHEDON)
    per_cell: list[list[CellPlan]] = []
    spare = [_within_any(cell, optional) for cell in deco.cells]
    for cell, angle, is_spare in zip(deco.cells, deco.angles, spare, strict=True):
        if is_spare:
            per_cell.append([])  # planned last, in the time left
            continue
        late = options.ordering is None and time.perf_counter() > deadline
        per_cell.append(
            plan_cell_robust(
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
        if len(got) == 1 and not spare[k]:
            missing = cell.area - covered_area(got, cell, w)
            if missing > (1.0 - GOOD_CELL_COVERAGE) * cell.area:
                short.append((missing, k))
    for _, k in sorted(short, reverse=True):
        if time.perf_counter() > deadline:
            break
        per_cell[k] = plan_cell_robust(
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
        if len(got) == 1 and not spare[k] and time.perf_counter() < deadline:
            per_cell[k] = [
                fewest_sharp(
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
    for k, (cell, angle) in enumerate(zip(deco.cells, deco.angles, strict=True)):
        if spare[k] and time.perf_counter() < deadline:
            per_cell[k] = _spare_plan(cell, angle, setting)
    for cell, got, is_spare in zip(deco.cells, per_cell, spare, strict=True):
        if not got and not is_spare:
            skipped += cell.area
        plans.extend(got)
    if small:
        plans = [
            obst.bypass_small_obstacles(cp, small, machine, drive_region, setting.link)
            for cp in plans
        ]
    if not plans:
        raise InfeasiblePlanError(
            f"no cell of this field has room for a track of a {w:g} m implement turning on "
            f"{r:g} m: use a machine with a smaller turning radius, allow reversing, or plan "
            "without headlands (headland_passes=0)"
        )
    repaired = 0

    def safe(cp: CellPlan) -> CellPlan:
        nonlocal repaired
        cp, n = repair_manoeuvres(cp, tg, workable, machine, step)
        repaired += n
        return cp

    # ways of working each cell: the plan as made, and entered where that plan ends
    ways: list[tuple[int, CellPlan]] = []
    for k, cp in enumerate(plans):
        ways.append((k, safe(cp)))
        if ways_per_cell == 2 and len(plans) > 1 and time.perf_counter() < deadline:
            alt = second_way(cp, machine, options, drive_region, fixed)
            if alt is not None:
                if small:
                    alt = obst.bypass_small_obstacles(
                        alt, small, machine, drive_region, setting.link
                    )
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
            solution_limit=options.solution_limit,
        )
    except UnreachableError as err:
        raise InfeasiblePlanError(
            f"{err}; or allow driving outside the boundary between the cells"
        ) from err

    chosen = [ways[n][1] for n in route.nodes]
    leads, tail = _chain(chosen, setting)
    awkward = {
        k
        for k, cp in enumerate(chosen)
        if _within_any(cp.cell, optional) and _hard_to_reach(k, chosen, leads, tail, r)
    }
    if awkward and len(awkward) < len(chosen):
        chosen = [cp for k, cp in enumerate(chosen) if k not in awkward]
        leads, tail = _chain(chosen, setting)
    segments = [sg for lead, cp in zip(leads, chosen, strict=True) for sg in (*lead, *cp.segments)]
    segments.extend(tail)

    counts = {"repaired": float(repaired), "skipped": skipped}
    return chosen, segments, counts, route.strategy


def _spare_plan(cell: Polygon, angle: float | None, setting: _Setting) -> list[CellPlan]:
    """A small cell's one plan, worked along ``angle`` (its long axis when None), without
    fall-backs; none when one of its manoeuvres leaves the field."""
    machine, region = setting.machine, setting.drive_region
    along = long_axis(cell) if angle is None else angle
    cp = plan_once(cell, along, machine, setting.options, region)
    if cp is None or manoeuvres_leaving(cp, region, machine.width_m):
        return []
    return [cp]


def _within_any(cell: Polygon, areas: tuple[Polygon, ...]) -> bool:
    """Whether ``cell`` lies in one of ``areas``."""
    inside = cell.representative_point()
    return any(a.covers(inside) for a in areas)


def _chain(chosen: list[CellPlan], setting: _Setting) -> tuple[list[list[Segment]], list[Segment]]:
    """The transits that lead to each cell plan in turn (from the I-area to the first), and
    the one from the last to the O-area."""
    tg, options = setting.tg, setting.options
    here: Pose | None = _area_point(options.entry, chosen[0].start, tg)
    leads: list[list[Segment]] = []
    for cp in chosen:
        leads.append([] if here is None else setting.link(here, cp.start))
        here = cp.end
    end_pose = _area_point(options.exit, chosen[-1].end, tg)
    tail = [] if end_pose is None else setting.link(chosen[-1].end, end_pose)
    return leads, tail


def _hard_to_reach(
    k: int,
    chosen: list[CellPlan],
    leads: list[list[Segment]],
    tail: list[Segment],
    radius: float,
) -> bool:
    """Whether the ``k``-th cell plan, with the transits into and out of it and the ends of the
    plans either side, has a corner the machine cannot drive."""
    before = list(chosen[k - 1].segments[-1:]) if k > 0 else []
    after = [*leads[k + 1], *chosen[k + 1].segments[:1]] if k + 1 < len(chosen) else list(tail)
    return bool(sharp_corners([*before, *leads[k], *chosen[k].segments, *after], radius))


Candidate = tuple[list[CellPlan], list[Segment], dict[str, float], str]
"""A route over the cells: the cell plans in order, the segments, counts and the strategy."""


def _ringed_route(
    region: Polygon, setting: _Setting, deadline: float = math.inf
) -> Candidate | None:
    """The field with headland passes all round it (:mod:`agriplan.coverage.rings`) and its
    inside cut into cells worked by tracks alone, which turn in the passes or in the
    neighbouring cells; the passes first (harvest, spray) or last (plough). None when the
    field has no room for the passes or nothing is left inside them."""
    from agriplan.coverage import obstacles as obst

    fixed, machine, options = setting.fixed, setting.machine, setting.options
    drive_region, workable, small = setting.drive_region, setting.workable, setting.small
    tg, step = setting.tg, setting.step

    w, r = machine.width_m, machine.turn_radius_m
    passes = options.headland_passes
    if passes is None:
        passes = auto_headland_passes(machine)
    if passes * w < r + w:
        # no room for a turn once a track end sweeps half a width into the passes
        return None
    rings = field_rings(region, machine, passes)
    if not rings:
        return None
    cells: list[Polygon] = []
    angles: list[float | None] = []
    parts = inner_area(region, rings, machine)
    # parts with no room for one forward turn are worked only where the machine can drive them
    turn_room = (2.0 * r + w) ** 2
    crumbs = [p for p in parts if p.area < turn_room]
    for part in parts:
        if part.area < turn_room:
            cells.append(part)
            angles.append(fixed)  # planned along its long axis unless the user fixed one
            continue
        try:
            # in the field's directions: the passes round the corners of the area inside
            inner = decompose(
                part,
                width_m=w,
                turn_radius_m=r,
                angle_rad=fixed,
                like=region,
                min_cell_area_m2=(2.0 * r + w) * w,
            )
        except AgriplanError:
            continue
        cells.extend(inner.cells)
        angles.extend(inner.angles)
    if not cells:
        return None
    first = options.work.headlands_first
    inside = replace(
        options,
        headland_passes=0,
        entry=None if first else options.entry,
        exit=options.exit if first else None,
    )
    try:
        chosen, segments, counts, strategy = _straight_route(
            Decomposition(tuple(cells), tuple(angles), (), "rings", 0.0),
            replace(setting, options=inside),
            deadline=deadline,
            optional=tuple(crumbs),
        )
    except InfeasiblePlanError:
        return None
    try:
        near = segments[0].start if first else segments[-1].end
        ring_cp = ring_plan(
            rings,
            drive_region,
            machine,
            tg,
            options.objective,
            (near.x, near.y),
            square=options.square_corners,
        )
        if ring_cp is None:
            return None
        if small:
            ring_cp = obst.bypass_small_obstacles(
                ring_cp, small, machine, drive_region, setting.link
            )
        ring_cp, repaired = repair_manoeuvres(ring_cp, tg, workable, machine, step)
        counts["repaired"] = counts.get("repaired", 0.0) + repaired
        ring_segments = list(ring_cp.segments)
        if first:
            start = _area_point(options.entry, ring_cp.start, tg)
            lead = setting.link(start, ring_cp.start) if start else []
            link = setting.link(ring_cp.end, segments[0].start)
            return (
                [ring_cp, *chosen],
                lead + ring_segments + link + segments,
                counts,
                f"rings+{strategy}",
            )
        link = setting.link(segments[-1].end, ring_cp.start)
        end = _area_point(options.exit, ring_cp.end, tg)
        tail = setting.link(ring_cp.end, end) if end else []
        return (
            [*chosen, ring_cp],
            segments + link + ring_segments + tail,
            counts,
            f"rings+{strategy}",
        )
    except UnreachableError:
        return None  # a ring or the way to it cut off by a neck narrower than the implement


def _curved_candidate(
    region: Polygon, large: tuple[Polygon, ...], setting: _Setting
) -> tuple[list[CellPlan], list[Segment], dict[str, float]] | None:
    """The whole area worked along offset curves of a smooth border (§3.4), when it has one."""
    from agriplan.coverage import obstacles as obst

    machine, options, drive_region = setting.machine, setting.options, setting.drive_region
    small, tg, step = setting.small, setting.tg, setting.step
    if large or region.interiors or _fixed_angle_given(options):
        return None
    border = find_smooth_border(region, min_radius_m=machine.turn_radius_m)
    if border is None:
        return None
    cp = plan_curved_cell(region, machine, border, options, region=drive_region, tg=tg)
    if cp is None:
        return None
    if small:
        cp = obst.bypass_small_obstacles(cp, small, machine, drive_region, setting.link)
    cp, repaired = repair_manoeuvres(cp, tg, drive_region, machine, step)
    segments = list(cp.segments)
    start = _area_point(options.entry, cp.start, tg)
    if start is not None:
        segments = setting.link(start, cp.start) + segments
    end = _area_point(options.exit, cp.end, tg)
    if end is not None:
        segments = segments + setting.link(cp.end, end)
    return [cp], segments, {"repaired": float(repaired), "skipped": 0.0}


def _worked_area(segments: Sequence[Segment], workable: BaseGeometry, width_m: float) -> float:
    """Area of ``workable`` the work segments sweep, m²."""
    work = [sg.geometry for sg in segments if sg.kind is SegmentKind.WORK]
    if not work:
        return 0.0
    swept = shapely.buffer(np.array(work, dtype=object), 0.5 * width_m, cap_style="flat")
    return float(shapely.union_all(swept).intersection(workable).area)


@dataclass
class _Judge:
    """Compares routes over one field; the area each route works is measured once."""

    workable: BaseGeometry
    machine: Machine
    options: CoverageOptions
    _worked: dict[int, tuple[tuple[Segment, ...] | list[Segment], float]] = dc_field(
        default_factory=dict, init=False, repr=False
    )

    def worked(self, segments: tuple[Segment, ...] | list[Segment]) -> float:
        """Area of the field the route's work segments sweep, m²."""
        hit = self._worked.get(id(segments))
        if hit is None or hit[0] is not segments:
            hit = (segments, _worked_area(segments, self.workable, self.machine.width_m))
            self._worked[id(segments)] = hit
        return hit[1]

    def prefer(
        self, first: tuple[Segment, ...] | list[Segment], other: tuple[Segment, ...] | list[Segment]
    ) -> bool:
        """Whether the ``first`` route beats the ``other``.

        The work comes first: a route whose score (the area it works, less
        :data:`~agriplan.coverage.cell_choice.MISFIT_TURNS` forward turns' width of work for
        each sharp corner, as cells are judged) is :data:`COVERAGE_MARGIN` of the workable
        area higher wins; between routes that score about the same, the objective decides
        (:func:`judged_cost`).
        """
        diff = self._score(first) - self._score(other)
        if abs(diff) > COVERAGE_MARGIN * float(self.workable.area):
            return diff > 0
        return self._cost(first) < self._cost(other)

    def _score(self, segments: tuple[Segment, ...] | list[Segment]) -> float:
        w, r = self.machine.width_m, self.machine.turn_radius_m
        sharp = len(sharp_corners(segments, r))
        return self.worked(segments) - MISFIT_TURNS * (2.0 * r + w) * w * sharp

    def _cost(self, segments: tuple[Segment, ...] | list[Segment]) -> float:
        return judged_cost(
            segments, self.workable, self.machine, self.options, self.worked(segments)
        )


def judged_cost(
    segments: tuple[Segment, ...] | list[Segment],
    workable: BaseGeometry,
    machine: Machine,
    options: CoverageOptions,
    covered_m2: float | None = None,
) -> float:
    """A route's cost in the objective's terms, plus the driving its unworked area would need.

    Unworked area counts as that area divided by the working width (metres of work still to
    do), or that many tracks' worth of manoeuvres for the ``manoeuvres`` objective, so a route
    that leaves ground unworked does not win by driving less. ``covered_m2``, the area the
    route works, is measured when not given.
    """
    w = machine.width_m
    covered = _worked_area(segments, workable, w) if covered_m2 is None else covered_m2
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
    rings_first: bool | None = None,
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
    rings_first : bool, optional
        Plan first with headland passes round the whole field and its inside cut into cells
        (True), or with headlands round every cell (False); the other way follows when the
        first covers too little and time allows. Default: rings first for a field with large
        obstacles or one well short of its convex hull (:data:`RINGS_SOLIDITY`).

    The planning time aimed at is ``options.effort_s``: fall-backs (re-planning badly covered
    cells, second ways, plans with fewer sharp corners) start only within its first
    :data:`FALLBACK_SHARE`, the mending of sharp corners stops at :data:`MENDING_SHARE` (at
    most :data:`~agriplan.coverage.driving.DRIVABLE_BUDGET_S`), mop-up passes at
    :data:`MOP_UP_SHARE`; the plan is then completed and checked (a large field may take
    longer). With ``effort_s`` None nothing stops early.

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
    field, machine, options = checked_inputs(field, machine, options)
    if ways_per_cell not in (1, 2):
        raise InvalidInputError(f"ways_per_cell must be 1 or 2, got {ways_per_cell!r}")
    if rings_first is not None and not isinstance(rings_first, bool):
        raise InvalidInputError(f"rings_first must be true, false or None, got {rings_first!r}")
    effort_s = math.inf if options.effort_s is None else options.effort_s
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
    step = sampling_step(machine)

    tg = transit_graph(workable, 0.5 * w)
    setting = _Setting(
        fixed, machine, options, drive_region, workable, small, ways_per_cell, tg, step
    )
    curved = _curved_candidate(region_poly, large, setting)
    deadline = t0 + FALLBACK_SHARE * effort_s

    def ringed() -> Candidate | None:
        return _ringed_route(region_poly, setting, deadline=deadline)

    refusals: list[InfeasiblePlanError] = []

    def straight() -> Candidate | None:
        deco = decompose(region_poly, width_m=w, turn_radius_m=r, angle_rad=fixed)
        try:
            return _straight_route(deco, setting, deadline=deadline)
        except InfeasiblePlanError as err:
            refusals.append(err)  # raised when no other way gives a plan
            return None

    # a field well short of its convex hull (or round obstacles) is cut into cells where
    # headlands round every cell lose most, at the corners they round: it gets passes round
    # the field and its obstacles first
    ways = [straight, ringed]
    if rings_first is None:
        hull = region_poly.convex_hull.area
        rings_first = bool(large) or region_poly.area < RINGS_SOLIDITY * hull
    if rings_first:
        ways.reverse()
    judge = _Judge(workable, machine, options)
    candidates = [ways[0]()]
    first = candidates[0]
    if first is None or (
        time.perf_counter() - t0 < SECOND_WAY_SHARE * effort_s
        and judge.worked(first[1]) < GOOD_CELL_COVERAGE * workable.area
    ):
        candidates.append(ways[1]())
    chosen: list[CellPlan] = []
    segments: list[Segment] = []
    counts: dict[str, float] = {}
    cells_strategy = ""
    for got in candidates:
        if got is not None and (not segments or judge.prefer(got[1], segments)):
            chosen, segments, counts, cells_strategy = got
    if curved is not None:
        c_chosen, c_segments, c_counts = curved
        if not segments or judge.prefer(c_segments, segments):
            chosen, segments, counts, cells_strategy = c_chosen, c_segments, c_counts, "curved"
    if not segments:
        if refusals:
            raise refusals[0]
        raise InfeasiblePlanError(
            f"no part of this field has room for a track of a {w:g} m implement turning on "
            f"{r:g} m: use a machine with a smaller turning radius, allow reversing, or plan "
            "without headlands (headland_passes=0)"
        )
    repaired = int(counts.get("repaired", 0))
    skipped = float(counts.get("skipped", 0.0))
    mending = mending_budget(t0 + MENDING_SHARE * effort_s)
    free_ends = (options.entry is None, options.exit is None)
    planned_work = _work_length(segments)
    segments = make_drivable(segments, tg, machine, step, budget_s=mending, free_ends=free_ends)
    given_up = max(0.0, planned_work - _work_length(segments))
    if options.mop_up or (options.mop_up is None and len(chosen) > 1):
        segments = mop_up(
            segments,
            workable,
            tg,
            machine,
            back_to_end=options.exit is not None,
            deadline=t0 + MOP_UP_SHARE * effort_s,
        )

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
        given_up_m=given_up,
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


def _work_length(segments: Sequence[Segment]) -> float:
    return float(sum(s.length_m for s in segments if s.kind is SegmentKind.WORK))
