"""The field-level coverage planner: :func:`plan_coverage`.

A field without obstacles that every track crosses in one piece is one cell and goes to
:func:`agriplan.coverage.cell_plan.plan_cell`; any other field goes to
:func:`agriplan.coverage.multicell.plan_multicell`, which cuts it into cells. A one-cell plan
whose manoeuvres leave the field, or that leaves a part of it out, is planned in cells too
(for a part left out, with headland passes round the whole field first).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace
from typing import NoReturn

from shapely.geometry import Polygon

from agriplan.coverage.cell_plan import check_cell, plan_cell
from agriplan.coverage.direction import candidate_angles, fixed_direction
from agriplan.coverage.metrics import compute_metrics
from agriplan.coverage.types import (
    CoverageOptions,
    CoveragePlan,
    Segment,
    checked_inputs,
)
from agriplan.errors import (
    AgriplanError,
    InfeasiblePlanError,
    InvalidFieldError,
    NotSupportedError,
)
from agriplan.geo.field import Field
from agriplan.machine import Machine

__all__ = ["OUTSIDE_TOLERANCE_M2", "OUTSIDE_TOLERANCE_M2_PER_HA", "is_single_cell", "plan_coverage"]

OUTSIDE_TOLERANCE_M2 = 0.05
"""Area swept outside the boundary that counts as none (chords of sampled arcs), m²."""
OUTSIDE_TOLERANCE_M2_PER_HA = 0.1
"""... plus this much per hectare of field, m²."""
RETRY_COVERAGE = 0.97
"""A one-cell plan covering less of the field than this is also planned in cells."""
COVERAGE_GAIN = 0.005
"""... and replaced by the plan in cells when that covers this share of the field more."""


def is_single_cell(field: Field, machine: Machine, options: CoverageOptions) -> bool:
    """Whether ``field`` is one cell: no obstacles and the tracks cross it in one piece.

    For an optimised direction, one of the candidate directions must give one-piece tracks
    (a slightly bent edge does not make a field need cells).
    """
    if field.obstacles:
        return False
    from shapely import affinity

    from agriplan.coverage.tracks import crosses_in_one_piece

    cell = check_cell(field.boundary, machine)
    fixed = fixed_direction(field.boundary, options)  # edge numbers: the boundary as given
    if fixed is not None:
        angles = [fixed.angle_rad]
    else:
        angles = candidate_angles(cell, options.angle_samples)
    c = cell.centroid
    for a in angles:
        local = affinity.rotate(cell, -a, origin=c, use_radians=True)
        if crosses_in_one_piece(local, machine.width_m):
            return True
    return False


def plan_coverage(
    field: Field, machine: Machine, options: CoverageOptions | None = None
) -> CoveragePlan:
    """Plan the complete coverage of a field.

    Parameters
    ----------
    field : Field
        The field, planning CRS (metres).
    machine : Machine
        The machine and implement.
    options : CoverageOptions, optional
        Planner options.

    Returns
    -------
    CoveragePlan
        Headlands, tracks, the continuous route as segments, and its metrics.

    Raises
    ------
    InvalidFieldError, InvalidInputError
        The field, the machine or an option is wrong.
    InfeasiblePlanError
        No turn fits inside the field, or somewhere the implement would sweep outside the
        boundary and no safe transit replaces that manoeuvre (unless ``options.allow_outside``).
    NotSupportedError
        The field needs cells and the multi-cell planner is not available.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> plan = plan_coverage(Field(box(0, 0, 120, 80)), Machine(width_m=3.0, turn_radius_m=5.0))
    >>> plan.metrics.coverage_ratio > 0.99
    True
    """
    field, machine, options = checked_inputs(field, machine, options)
    if not isinstance(field.boundary, Polygon) or field.boundary.is_empty:
        raise InvalidFieldError(
            "the field has no boundary polygon: give a Field with a Polygon boundary"
        )
    t0 = time.perf_counter()
    if not is_single_cell(field, machine, options):
        from agriplan.coverage.multicell import plan_multicell

        return plan_multicell(field, machine, options)
    try:
        cp = plan_cell(field.boundary, machine, options)
    except NotSupportedError:
        from agriplan.coverage.multicell import plan_multicell

        return plan_multicell(field, machine, options)
    segments = cp.segments
    if options.mop_up:
        segments = tuple(_mopped(field, machine, segments, back_to_end=options.exit is not None))
    elapsed = time.perf_counter() - t0
    metrics = compute_metrics(
        field,
        machine,
        segments,
        planning_time_s=elapsed,
        strategy=cp.strategy.value,
        tracks=len(cp.tracks),
    )
    if not options.allow_outside and _too_far_outside(field, metrics.outside_area_m2):
        # the cell planner's manoeuvres do not all fit: the multi-cell planner replaces those
        # by safe transits (and may cut the field); refused only when it cannot either
        from agriplan.coverage.multicell import plan_multicell

        try:
            plan = plan_multicell(field, machine, _effort_left(options, elapsed))
        except InfeasiblePlanError as err:
            _refuse_outside(field, machine, metrics.outside_area_m2, cp.headland_passes, err)
        return _timed_from(plan, t0)
    if metrics.coverage_ratio < RETRY_COVERAGE:
        # a part the cell's tracks leave out (an arm beyond the largest piece of the W-area):
        # the multi-cell planner may plan it as a cell of its own
        better = _planned_in_cells(field, machine, options, metrics.coverage_ratio, elapsed)
        if better is not None:
            return _timed_from(better, t0)
    return CoveragePlan(
        field=field,
        machine=machine,
        options=options,
        cells=(cp.cell,),
        headlands=cp.headlands,
        tracks=cp.tracks,
        segments=segments,
        metrics=metrics,
        strategy=cp.strategy.value,
        angle_rad=cp.angle_rad,
        cell_plans=(cp,),
    )


def _mopped(
    field: Field, machine: Machine, segments: Sequence[Segment], *, back_to_end: bool
) -> list[Segment]:
    """The one-cell route followed by mop-up passes (:func:`~agriplan.coverage.mopup.mop_up`)."""
    from agriplan.coverage.mopup import mop_up
    from agriplan.coverage.transit import transit_graph

    tg = transit_graph(field.workable, 0.5 * machine.width_m)
    return mop_up(segments, field.workable, tg, machine, back_to_end=back_to_end)


def _planned_in_cells(
    field: Field, machine: Machine, options: CoverageOptions, coverage: float, elapsed: float
) -> CoveragePlan | None:
    """The field planned by the multi-cell planner in the time left, when that covers
    :data:`COVERAGE_GAIN` more than ``coverage``; None otherwise. Passes round the whole field
    come first: they are the cell's own headland, and the parts of its W-area that its tracks
    left out become cells inside them."""
    from agriplan.coverage.multicell import plan_multicell

    try:
        plan = plan_multicell(field, machine, _effort_left(options, elapsed), rings_first=True)
    except AgriplanError:
        return None
    return plan if plan.metrics.coverage_ratio > coverage + COVERAGE_GAIN else None


def _effort_left(options: CoverageOptions, elapsed: float) -> CoverageOptions:
    """``options`` with the planning time aimed at for the multi-cell planner after ``elapsed``
    seconds of the one-cell planner (at least half of it; no deadline stays none)."""
    if options.effort_s is None:
        return options
    left = max(0.5 * options.effort_s, options.effort_s - elapsed)
    return replace(options, effort_s=left)


def _timed_from(plan: CoveragePlan, t0: float) -> CoveragePlan:
    """``plan`` with its planning time counted from ``t0`` (both planners' time)."""
    return replace(plan, metrics=replace(plan.metrics, planning_time_s=time.perf_counter() - t0))


def _too_far_outside(field: Field, outside_m2: float) -> bool:
    return outside_m2 > OUTSIDE_TOLERANCE_M2 + OUTSIDE_TOLERANCE_M2_PER_HA * field.area_ha


def _refuse_outside(
    field: Field, machine: Machine, outside_m2: float, passes: int, why: InfeasiblePlanError
) -> NoReturn:
    """Raise: a single-cell plan sweeps more than the tolerance outside the boundary, and
    planning it with safe transits failed (``why``)."""
    w, r = machine.width_m, machine.turn_radius_m
    ways = [f"a machine with a turning radius below {r:g} m"]
    if not machine.can_reverse:
        ways.append("one that can reverse (fishtail turns)")
    ways.append(f"more headland passes (headland_passes={passes + 1} or more)")
    raise InfeasiblePlanError(
        f"no manoeuvre of a {w:g} m implement turning on {r:g} m fits everywhere inside this "
        f"field: the plan would sweep {outside_m2:.1f} m² outside the boundary, and with "
        f"transits instead: {why}. Use "
        + ", ".join(ways[:-1])
        + f" or {ways[-1]}; or accept it with allow_outside=True (--allow-outside)"
    ) from why
