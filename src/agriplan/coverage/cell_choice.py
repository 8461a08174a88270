"""One cell's plan, with its fall-backs, for the multi-cell planner.

:func:`plan_cell_robust` plans a cell in the direction the decomposition chose, then in
plan_cell's own direction, then cut at its concave vertices; a narrow strip is also worked
along its length (:mod:`agriplan.coverage.strip`) and, for a machine that may reverse, in
shuttles (:mod:`agriplan.coverage.shuttle`). Plans of different kinds are judged by a score:
the area worked, less the work each place the machine cannot drive costs.
:func:`fewest_sharp` keeps the plan with the fewest sharp corners once driven out, and
:func:`second_way` gives the other way of working a cell (entered where its plan ends).

Lengths metres, areas square metres, angles radians, times seconds.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from agriplan.coverage.cells import (
    boustrophedon_cells,
    candidate_angles,
    narrowest_first,
    polygons_of,
    split_concave,
)
from agriplan.coverage.drivable import sharp_corners
from agriplan.coverage.driving import (
    make_drivable,
    mending_budget,
    repair_manoeuvres,
    reverse_segments,
)
from agriplan.coverage.metrics import swept_area
from agriplan.coverage.shuttle import long_axis
from agriplan.coverage.strip import plan_strip_cell
from agriplan.coverage.transit import TransitGraph
from agriplan.coverage.types import (
    CellPlan,
    CoverageOptions,
    SegmentKind,
    Strategy,
)
from agriplan.errors import (
    AgriplanError,
    InfeasiblePlanError,
    InvalidFieldError,
    NotSupportedError,
)
from agriplan.machine import Machine

__all__ = [
    "CELL_ANGLE_SAMPLES",
    "CELL_ORDERING_TIME_LIMIT_S",
    "FIT_MARGIN",
    "GOOD_CELL_COVERAGE",
    "MISFIT_TURNS",
    "SHARP_TRADE_SHARE",
    "STRIP_WIDTHS",
    "cell_options",
    "covered_area",
    "fewest_sharp",
    "is_strip",
    "manoeuvres_leaving",
    "plan_cell_robust",
    "plan_once",
    "second_way",
]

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
GOOD_CELL_COVERAGE = 0.97
"""A cell plan covering less than this share of its cell is tried again another way."""
SHARP_TRADE_SHARE = 0.8
"""A cell plan with fewer sharp corners replaces one with more only when it works at least
this share of the other's area."""


def cell_options(options: CoverageOptions, angle: float | None) -> CoverageOptions:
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


def covered_area(plans: Sequence[CellPlan], cell: Polygon, width_m: float) -> float:
    """Area of ``cell`` the work segments of ``plans`` cover, m²."""
    work = [sg.geometry for cp in plans for sg in cp.segments if sg.kind is SegmentKind.WORK]
    if not work:
        return 0.0
    swept = shapely.buffer(np.array(work, dtype=object), 0.5 * width_m, cap_style="flat")
    return float(shapely.union_all(swept).intersection(cell).area)


def plan_once(
    cell: Polygon,
    a: float | None,
    machine: Machine,
    options: CoverageOptions,
    region: Polygon,
) -> CellPlan | None:
    """plan_cell in direction ``a`` (None: its own choice); None when it cannot."""
    from agriplan.coverage.cell_plan import plan_cell

    try:
        return plan_cell(cell, machine, cell_options(options, a), region=region)
    except NotSupportedError:
        return None
    except (InfeasiblePlanError, InvalidFieldError):
        if options.headland_passes == 0:
            return None
        # a cell too small for headlands: tracks only, turning in the neighbouring cells
        try:
            bare = replace(cell_options(options, a), headland_passes=0)
            return plan_cell(cell, machine, bare, region=region)
        except AgriplanError:
            return None


def plan_cell_robust(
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
    Cells too small for headlands are planned without them. A narrow strip (:func:`is_strip`)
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
    narrow = fixed is None and is_strip(cell, machine)
    tries: list[float | None] = [fixed] if fixed is not None else [angle, None]
    best = _judge(first or [], cell, region, machine)
    if first is not None:
        tries = tries[1:]
    late = False
    for a in dict.fromkeys(tries):
        if best.plans and time.perf_counter() > deadline:
            late = True
            break
        cp = plan_once(cell, a, machine, options, region)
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
    if cell.area < 4 * (machine.turn_radius_m + w) ** 2:
        return list(best.plans)
    if depth >= 2:
        return list(best.plans) or _swept_pieces(cell, fixed, machine, options, region)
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
                plan_cell_robust(
                    part, None, fixed, machine, options, region, depth + 1, deadline, tg=tg
                )
            )
    if out and _judge(out, cell, region, machine).score > best.score:
        return out
    return list(best.plans)


def _swept_pieces(
    cell: Polygon,
    fixed: float | None,
    machine: Machine,
    options: CoverageOptions,
    region: Polygon,
) -> list[CellPlan]:
    """The plans of the cell's boustrophedon cells along the fixed direction, else its
    narrowest candidate direction (each crossed in one piece by its tracks): the last resort
    for a cell no direction plans whole, so that it is not left unworked."""
    angles = [fixed] if fixed is not None else narrowest_first(cell, candidate_angles(cell))
    if not angles:
        return []
    plans = (
        plan_once(piece, angles[0], machine, options, region)
        for piece in boustrophedon_cells(cell, angles[0])
    )
    return [cp for cp in plans if cp is not None]


def fewest_sharp(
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
    if not manoeuvres_leaving(first, region, w):
        return first

    def drivable(cp: CellPlan) -> tuple[int, float, CellPlan]:
        cp = repair_manoeuvres(cp, tg, workable, machine, step)[0]
        drivable_segments = make_drivable(
            cp.segments, tg, machine, step, budget_s=mending_budget(deadline)
        )
        cp = replace(cp, segments=tuple(drivable_segments))
        return len(sharp_corners(cp.segments, r)), covered_area([cp], cell, w), cp

    best = drivable(first)
    if best[0] == 0 or fixed is not None:
        return best[2]
    floor = SHARP_TRADE_SHARE * best[1]
    for angle in (None, long_axis(cell)):
        if time.perf_counter() > deadline:
            break
        cp = plan_once(cell, angle, machine, options, region)
        if cp is None:
            continue
        got = drivable(cp)
        if got[1] >= floor and (got[0], -got[1]) < (best[0], -best[1]):
            best = got
        if best[0] == 0:
            break
    return best[2]


def manoeuvres_leaving(cp: CellPlan, region: Polygon, width_m: float) -> int:
    """How many manoeuvres of ``cp`` sweep outside ``region`` (they did not fit)."""
    moves = [s for s in cp.segments if s.kind is not SegmentKind.WORK]
    if not moves:
        return 0
    swept = np.array(swept_area(moves, width_m), dtype=object)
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
    covered = covered_area(plans, cell, machine.width_m) if plans else 0.0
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
    leaving = manoeuvres_leaving(cp, region, machine.width_m)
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


def is_strip(cell: Polygon, machine: Machine) -> bool:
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


def second_way(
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

    opts = cell_options(options, cp.angle_rad if fixed is None else fixed)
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
