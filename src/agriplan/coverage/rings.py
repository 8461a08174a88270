"""Headland passes all round a field, for the field planned in cells inside them.

Seed (B) turns at the ends of the tracks in T-areas along the field's border. Planned cell by
cell with a headland ring round every cell, each cell rounds its own corners, and where two
cells meet (at a cut) both leave the corners of their rings unworked. With the rings round the
whole field instead (:func:`field_rings`), the cuts have no headland: the cells inside
(:func:`inner_area`) are worked by tracks alone, which turn in the rings or in the
neighbouring cells, and the rings are worked as one block (:func:`ring_plan`) before the cells
(harvest, spray) or after them (plough).

Lengths metres, areas square metres.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

from agriplan.coverage.cells import polygons_of
from agriplan.coverage.curved import drive_tracks, plan_cost, ring_from
from agriplan.coverage.headlands import offset_pass
from agriplan.coverage.transit import TransitGraph
from agriplan.coverage.types import CellPlan, Objective, Strategy, TrackRole
from agriplan.machine import Machine

__all__ = ["field_rings", "inner_area", "ring_plan"]

_GRID_M = 1e-6  # snap grid of the overlays, metres
_QUAD_SEGS = 16  # segments a quarter circle round an obstacle's corner


def field_rings(region: Polygon, machine: Machine, passes: int) -> list[LineString]:
    """Closed headland passes round ``region`` at offsets ``(k + 0.5) * w``.

    Each is the border at its offset with its corners rounded to the turning radius
    (:func:`agriplan.coverage.headlands.offset_pass`). Where a narrow neck splits the offset
    area, each part gets its own pass, and a part too narrow for a pass at some offset gets
    none there (its cells are then worked by tracks alone). The passes run counter-clockwise
    and come part by part (the largest first), outermost first within a part.

    Round the holes of ``region`` (obstacles) run passes of their own at the same offsets,
    swinging out past the obstacles' corners (:func:`~agriplan.coverage.headlands.rounded_pass`);
    they come after the passes along the border, obstacle by obstacle, the nearest to it
    first (passes that enclose several obstacles after the last of them), and run clockwise
    (the field on their left, as on the others).
    """
    w, r = machine.width_m, machine.turn_radius_m
    region = _gridless(region)
    found: list[tuple[int, Polygon]] = []
    for k in range(passes):
        offset = (k + 0.5) * w
        core = _core(region, offset, r)
        level = []
        for piece in polygons_of(core, min_area_m2=1e-9):
            poly = offset_pass(piece, region, r, offset)
            if isinstance(poly, Polygon) and not poly.is_empty and poly.area > w * w:
                level.append((k, orient(poly, 1.0)))
        if not level:
            break
        found.extend(level)
    nested = _nested_order(found)
    return [LineString(p.exterior.coords) for p in nested] + _obstacle_rings(found, region)


def _core(region: Polygon, offset: float, radius: float) -> BaseGeometry:
    """``region`` shrunk by ``offset + radius``: grown by ``radius`` again it gives the pass at
    ``offset`` (:func:`~agriplan.coverage.headlands.offset_pass`).

    The border shrinks with mitred corners, which the growth rounds to the turning radius. So
    do the obstacles' corners on passes nearer than a turning radius, which then swing out past
    them; a pass at least a turning radius off grows round them on an arc of its own offset,
    which the machine drives as it is."""
    if offset < radius or not region.interiors:
        return region.buffer(-(offset + radius), join_style="mitre", mitre_limit=10.0)
    border = Polygon(region.exterior).buffer(
        -(offset + radius), join_style="mitre", mitre_limit=10.0
    )
    # the arcs' chords outside the true arcs (the pass must not come nearer than its offset)
    reach = (offset + radius) / math.cos(math.pi / (4 * _QUAD_SEGS))
    grown = [Polygon(h).buffer(reach, quad_segs=_QUAD_SEGS) for h in region.interiors]
    return shapely.difference(border, shapely.union_all(grown))


def _obstacle_rings(found: list[tuple[int, Polygon]], region: Polygon) -> list[LineString]:
    """The holes of the pass polygons (the passes round the obstacles of ``region``), grouped
    by the last obstacle each encloses, the nearest to it first: an obstacle's own passes,
    then those round it and the obstacles before it, once their passes merge."""
    obstacles = [Polygon(hole).representative_point() for hole in region.interiors]
    rings: list[tuple[int, int, LineString]] = []
    for k, poly in found:
        for hole in poly.interiors:
            inside = Polygon(hole)
            enclosed = [i for i, p in enumerate(obstacles) if inside.covers(p)]
            if enclosed:
                rings.append((enclosed[-1], k, LineString(hole.coords)))
    return [ring for _, _, ring in sorted(rings, key=lambda t: (t[0], t[1]))]


def _nested_order(found: list[tuple[int, Polygon]]) -> list[Polygon]:
    """The pass polygons depth first: each pass, then the passes inside it (the larger part
    first), so that the machine finishes one part of the field before the next."""
    children: dict[int, list[int]] = {i: [] for i in range(len(found))}
    roots: list[int] = []
    for i, (k, poly) in enumerate(found):
        inside = poly.representative_point()
        parent = next(
            (j for j, (kj, pj) in enumerate(found) if kj == k - 1 and pj.covers(inside)), None
        )
        (roots if parent is None else children[parent]).append(i)
    out: list[Polygon] = []

    def visit(i: int) -> None:
        out.append(found[i][1])
        for j in sorted(children[i], key=lambda j: -found[j][1].area):
            visit(j)

    for i in sorted(roots, key=lambda i: -found[i][1].area):
        visit(i)
    return out


def inner_area(region: Polygon, rings: list[LineString], machine: Machine) -> list[Polygon]:
    """The parts of ``region`` the rings' implement strips leave, largest first.

    Parts too small for one track and its forward turn ((2R + w) x w) are left out. Smaller
    parts than a turn's square ((2R + w)²), such as the tips of sharp corners and the slivers
    left between rings at a neck, are kept: the planner works them only where the machine
    can drive into and out of them.
    """
    w, r = machine.width_m, machine.turn_radius_m
    region = _gridless(region)
    if not rings:
        return [region]
    inner = shapely.difference(region, _strips(rings, w), grid_size=_GRID_M)
    parts = polygons_of(inner, min_area_m2=(2.0 * r + w) * w)
    return sorted(parts, key=lambda p: -p.area)


def _gridless(region: Polygon) -> Polygon:
    """``region`` without a precision grid: GEOS snaps the offsets of a polygon to its grid, and
    a pass 5 cm off its offset would sweep outside."""
    return Polygon(region.exterior.coords, [ring.coords for ring in region.interiors])


def ring_plan(
    rings: list[LineString],
    region: Polygon,
    machine: Machine,
    tg: TransitGraph,
    objective: Objective,
    start_near: tuple[float, float] | None = None,
    square: bool = False,
) -> CellPlan | None:
    """The rings worked one after another, outermost first; None when there are none.

    Each ring starts a little ahead of where the machine leaves the one before (two turning
    radii along it), so the lane change between them is a forward S-bend; the outermost
    starts next to ``start_near`` when given (the rings end near where they start). With
    ``square``, a machine that may reverse works their rounded corners square.
    """
    if not rings:
        return None
    first = rings[0] if start_near is None else ring_from(rings[0], np.asarray(start_near))
    items = [(first, TrackRole.HEADLAND)] + [(ring, TrackRole.HEADLAND) for ring in rings[1:]]
    segments, tracks = drive_tracks(
        items, machine, region, tg, 2.0 * machine.turn_radius_m, square=square
    )
    if not segments:
        return None
    cost = plan_cost(segments, objective)
    bands = _swept_bands(rings, region, machine.width_m)
    return CellPlan(
        cell=bands[0] if bands else region,
        headlands=tuple(bands),
        tracks=tuple(tracks),
        segments=tuple(segments),
        start=segments[0].start,
        end=segments[-1].end,
        strategy=Strategy.BOUSTROPHEDON,
        cost=cost,
        angle_rad=0.0,
        headland_passes=len(rings),
        strategy_costs={Strategy.BOUSTROPHEDON.value: cost},
        working_area=bands[0] if bands else region,
    )


def _swept_bands(rings: list[LineString], region: Polygon, width_m: float) -> list[Polygon]:
    """The ground the rings' implement strips sweep within ``region``, largest part first
    (the band along the border, then those round the obstacles): the rings' headlands, the
    first their cell, beside the cells inside them. Holes smaller than a width squared (the
    slivers between neighbouring passes) are filled."""
    band = shapely.intersection(_strips(rings, width_m), _gridless(region), grid_size=_GRID_M)
    bands = [
        Polygon(p.exterior, [h for h in p.interiors if Polygon(h).area >= width_m * width_m])
        for p in polygons_of(band, min_area_m2=0.0)
    ]
    return sorted(bands, key=lambda p: -p.area)


def _strips(rings: list[LineString], width_m: float) -> BaseGeometry:
    """The union of the rings' implement strips (flat ends, round joins)."""
    strips = shapely.buffer(
        np.array(rings, dtype=object), 0.5 * width_m, cap_style="flat", join_style="round"
    )
    return shapely.union_all(strips, grid_size=_GRID_M)
