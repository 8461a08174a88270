"""Figures of a coverage plan: covered area, overlap, area swept outside, lengths, turns, time."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
import shapely.errors
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from agriplan.coverage.drivable import sharp_corners
from agriplan.coverage.types import MOP_UP_LABEL, CoverageMetrics, Segment, SegmentKind
from agriplan.geo.field import Field
from agriplan.machine import Machine

__all__ = [
    "MIN_UNWORKED_M2",
    "compute_metrics",
    "count_turns",
    "robust_intersection",
    "robust_union",
    "swept_area",
    "unworked_area",
]

UNION_GRID_M = 1e-6
"""Snap grid of unions, metres: GEOS's floating overlay can drop parts of unions of many
nearly parallel strips; snap rounding on a micrometre grid does not."""


def swept_area(segments: Sequence[Segment], width_m: float) -> list[BaseGeometry]:
    """Area swept by the implement along each segment: the path buffered by half the width
    with flat ends (square metres, planning CRS)."""
    geoms = np.array([s.geometry for s in segments], dtype=object)
    if len(geoms) == 0:
        return []
    swept = shapely.buffer(geoms, 0.5 * width_m, cap_style="flat", join_style="round", quad_segs=4)
    # a flat-ended strip along an arc tighter than half the width folds over itself
    bad = ~shapely.is_valid(swept)
    if bad.any():
        swept[bad] = shapely.buffer(shapely.make_valid(swept[bad]), 0.0)
    return list(swept)


def robust_union(geoms: Sequence[BaseGeometry] | np.ndarray) -> BaseGeometry:
    """Union of many polygons, snapped to :data:`UNION_GRID_M`."""
    return shapely.union_all(np.array(list(geoms), dtype=object), grid_size=UNION_GRID_M)


def robust_intersection(a: BaseGeometry, b: BaseGeometry) -> BaseGeometry:
    """``a`` ∩ ``b``; on the snap grid of the unions where floating overlay fails (a union
    snapped to the grid against an unsnapped polygon)."""
    try:
        return a.intersection(b)
    except shapely.errors.GEOSException:
        return shapely.intersection(a, b, grid_size=UNION_GRID_M)


MIN_UNWORKED_M2 = 0.5
"""Unworked parts smaller than this are left out of :func:`unworked_area`, m² (slivers
between strips that meet, and specks too small to send anyone to)."""


def unworked_area(field: Field, machine: Machine, segments: Sequence[Segment]) -> list[Polygon]:
    """The parts of the workable field that no work segment of the route sweeps, largest
    first, each at least :data:`MIN_UNWORKED_M2` (planning CRS): what is left for another
    pass or for working by hand."""
    workable = field.workable
    work = [s for s in segments if s.kind is SegmentKind.WORK]
    left = (
        shapely.difference(
            workable, robust_union(swept_area(work, machine.width_m)), grid_size=UNION_GRID_M
        )
        if work
        else workable
    )
    parts = [g for g in getattr(left, "geoms", [left]) if g.geom_type == "Polygon"]
    return sorted((g for g in parts if g.area >= MIN_UNWORKED_M2), key=lambda g: -g.area)


def _within(geoms: np.ndarray, region: BaseGeometry) -> np.ndarray:
    """Which of ``geoms`` lie in ``region`` (boundary contact allowed; ``region`` is prepared
    for the test)."""
    if not len(geoms):
        return np.zeros(0, dtype=bool)
    shapely.prepare(region)
    return np.asarray(shapely.covers(region, geoms), dtype=bool)


def count_turns(segments: Sequence[Segment]) -> int:
    """Number of manoeuvres: runs of consecutive turn segments (a fishtail counts once)."""
    turns = 0
    previous = None
    for s in segments:
        if s.kind is SegmentKind.TURN and previous is not SegmentKind.TURN:
            turns += 1
        previous = s.kind
    return turns


def compute_metrics(
    field: Field,
    machine: Machine,
    segments: Sequence[Segment],
    *,
    planning_time_s: float = 0.0,
    strategy: str = "",
    tracks: int = 0,
) -> CoverageMetrics:
    """Measure a route over ``field``.

    Parameters
    ----------
    field : Field
        The field (planning CRS, metres).
    machine : Machine
        Working width and speeds.
    segments : sequence of Segment
        The route in order.
    planning_time_s : float
        Time the planner took, seconds (reported as is).
    strategy : str
        Ordering strategy that won (reported as is).
    tracks : int
        Number of tracks (W-area and headland) of the plan.

    Returns
    -------
    CoverageMetrics
        Field area (m², inside the boundary, obstacles excluded); covered area (work segments
        buffered by half the width with flat ends, united, intersected with the workable
        field); coverage ratio; overlap (sum of each work segment's covered area minus the
        united covered area, m²); area swept outside the workable field by the implement along
        every segment, turns included (m²); working, non-working and total length (m);
        number of turns; estimated time (s) from the machine's work, turn and transit speeds;
        sharp corners (places the path turns faster than the turning radius allows).
    """
    workable = field.workable
    field_area = float(workable.area)
    w = machine.width_m
    work = [s for s in segments if s.kind is SegmentKind.WORK]
    swept_work = np.array(swept_area(work, w), dtype=object)
    # most sweeps lie inside the field: only the others are cut by it
    within = _within(swept_work, workable)
    inside_area = float(shapely.area(swept_work[within]).sum())
    if (~within).any():
        inside_area += float(
            shapely.area(shapely.intersection(swept_work[~within], workable)).sum()
        )
    covered_geom = robust_union(swept_work) if len(swept_work) else None
    covered = (
        float(robust_intersection(covered_geom, workable).area) if covered_geom is not None else 0.0
    )
    overlap = max(0.0, inside_area - covered)
    swept_all = np.array(swept_area(segments, w), dtype=object)
    if len(swept_all):
        # each sweep's part outside the field first (only those not inside it), then their union
        out_of = swept_all[~_within(swept_all, workable)]
        outs = shapely.difference(out_of, workable, grid_size=UNION_GRID_M)
        outs = [g for g in outs if not g.is_empty and g.area > 0]
        outside = float(robust_union(outs).area) if outs else 0.0
    else:
        outside = 0.0
    lengths = {k: 0.0 for k in SegmentKind}
    for s in segments:
        lengths[s.kind] += s.length_m
    working = lengths[SegmentKind.WORK]
    nonworking = lengths[SegmentKind.TURN] + lengths[SegmentKind.TRANSIT]
    time_s = (
        working / machine.work_speed_mps
        + lengths[SegmentKind.TURN] / machine.turn_speed_mps
        + lengths[SegmentKind.TRANSIT] / machine.transit_speed_mps
    )
    return CoverageMetrics(
        field_area_m2=field_area,
        covered_area_m2=covered,
        coverage_ratio=covered / field_area if field_area > 0 else 0.0,
        overlap_area_m2=overlap,
        outside_area_m2=outside,
        working_length_m=working,
        nonworking_length_m=nonworking,
        total_length_m=working + nonworking,
        turns=count_turns(segments),
        tracks=tracks,
        estimated_time_s=time_s,
        planning_time_s=planning_time_s,
        strategy=strategy,
        sharp_corners=len(sharp_corners(segments, machine.turn_radius_m)),
        mop_up_passes=sum(s.label == MOP_UP_LABEL for s in segments),
    )
