"""Upper bounds on coverage: the ground no plan can work without leaving the field.

Two bounds, both independent of the planner:

- :func:`reachable_area`: the ground an implement of width w can sweep at all while it stays
  inside the field and off the obstacles, whatever the machine's turning: the morphological
  opening of the workable area by a disc of radius w/2 (every point within w/2 of a place the
  implement's centre fits). A machine that may reverse can in principle reach all of it.
- :func:`corner_tips`: what a forward-only machine of turning radius R cannot reach at the
  convex corners of the boundary. Driving round a corner whose sides meet at an interior angle
  theta, the outer edge of the implement stays on or outside the circle of radius R + w/2
  tangent to both sides; the tip between that circle and the corner, (R + w/2)^2 (cot(theta/2)
  - (pi - theta)/2), stays unworked. Corners with a side shorter than the circle's tangent
  point is far, and obstacles' corners, are left out, and so are the two largest tips, where
  a route may start and end (the bound stays a bound; on digitised borders, whose corners are
  chains of short sides, it is a loose one).

A third figure, :func:`layout_share`, belongs to a plan rather than to the field: the share
its own headland passes and working areas can work. With rounded headland passes (a forward-only
machine) each pass turns on its own arc of radius R at a convex corner, and the arcs of nested
passes leave a crescent, 2Rw (cot(theta/2) - (pi - theta)/2), between them that neither works.

Areas in square metres, planning CRS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

from agriplan.coverage.types import CoveragePlan, checked_inputs
from agriplan.geo.field import Field
from agriplan.machine import Machine

__all__ = ["CoverageBound", "corner_tips", "coverage_bound", "layout_share", "reachable_area"]

ROUTE_ENDS = 2
"""Tips a route may work all the same: where it starts and where it ends."""
_QUAD_SEGS = 32
_STRAIGHT_RAD = 1e-3


def _opened(field: Field, machine: Machine) -> BaseGeometry:
    half = 0.5 * machine.width_m
    workable = field.workable
    opened = workable.buffer(-half, quad_segs=_QUAD_SEGS).buffer(half, quad_segs=_QUAD_SEGS)
    return opened.intersection(workable)


def reachable_area(field: Field, machine: Machine) -> float:
    """Area of the workable ground an implement of the machine's width can sweep inside the
    boundary and off the obstacles (the opening by a disc of half the width), m²."""
    field, machine, _ = checked_inputs(field, machine)
    return float(_opened(field, machine).area)


def _tip(
    b: np.ndarray, u: np.ndarray, v: np.ndarray, sides: tuple[float, float], r: float
) -> Polygon | None:
    """The tip at vertex ``b`` between unit sides ``u``, ``v`` (of lengths ``sides``) beyond
    the circle of radius ``r`` tangent to both; None at a straight vertex or where a side is
    shorter than the circle's tangent point is far (the field may open out there)."""
    theta = math.acos(float(np.clip(u @ v, -1.0, 1.0)))
    if theta > math.pi - _STRAIGHT_RAD or theta < _STRAIGHT_RAD:
        return None
    reach = r / math.tan(0.5 * theta)
    if min(sides) < reach:
        return None
    bisector = (u + v) / float(np.hypot(*(u + v)))
    centre = b + bisector * (r / math.sin(0.5 * theta))
    wedge = Polygon([b, b + u * reach, centre, b + v * reach])
    return wedge.difference(Point(centre).buffer(r, quad_segs=_QUAD_SEGS))


def _tips(field: Field, machine: Machine) -> list[BaseGeometry]:
    """The tip of each convex corner within the workable area, largest first."""
    if machine.can_reverse or machine.turn_radius_m <= 0:
        return []
    r = machine.turn_radius_m + 0.5 * machine.width_m
    ring = shapely.orient_polygons(field.boundary).exterior
    xy = np.asarray(ring.coords)[:-1]
    tips = []
    for i in range(len(xy)):
        a, b, c = xy[i - 1], xy[i], xy[(i + 1) % len(xy)]
        ab, bc = b - a, c - b
        if ab[0] * bc[1] - ab[1] * bc[0] <= 0:  # exterior counter-clockwise: reflex or straight
            continue
        la, lc = float(np.hypot(*ab)), float(np.hypot(*bc))
        if la == 0 or lc == 0:
            continue
        tip = _tip(b, -ab / la, bc / lc, (la, lc), r)
        if tip is not None and not tip.is_empty:
            tips.append(tip)
    inside = [t.intersection(field.workable) for t in tips]
    return sorted((t for t in inside if not t.is_empty), key=lambda t: -t.area)


def corner_tips(field: Field, machine: Machine) -> float:
    """Area at the boundary's convex corners a forward-only machine cannot work (the tips
    beyond the circles of radius R + w/2 tangent to both sides, at corners whose sides reach
    the tangent points), within the field, m².

    0 for a machine that may reverse or turns on the spot (R = 0)."""
    field, machine, _ = checked_inputs(field, machine)
    return float(shapely.union_all(_tips(field, machine)).area)


@dataclass(frozen=True)
class CoverageBound:
    """The most of a field's workable area any plan can work with a machine (m²).

    Attributes
    ----------
    workable_m2 : float
        The field less its obstacles.
    reachable_m2 : float
        What the implement's width can sweep at all (:func:`reachable_area`).
    tips_m2 : float
        Corner tips a forward-only machine cannot work (:func:`corner_tips`).
    bound_m2 : float
        The reachable ground less the tips but the two largest (a route may start heading out
        of one corner and end heading into another): no plan works more.
    """

    workable_m2: float
    reachable_m2: float
    tips_m2: float
    bound_m2: float

    @property
    def ratio(self) -> float:
        """Upper bound of the coverage ratio (share of the workable area)."""
        return self.bound_m2 / self.workable_m2 if self.workable_m2 > 0 else 0.0


def coverage_bound(field: Field, machine: Machine) -> CoverageBound:
    """Upper bound of the coverage any plan reaches on ``field`` with ``machine``."""
    field, machine, _ = checked_inputs(field, machine)
    opened, tips = _opened(field, machine), _tips(field, machine)
    # a route may start in one tip (heading out of it) and end in another
    unreachable = shapely.union_all(tips[ROUTE_ENDS:])
    return CoverageBound(
        workable_m2=float(field.workable.area),
        reachable_m2=float(opened.area),
        tips_m2=float(shapely.union_all(tips).area),
        bound_m2=float(opened.difference(unreachable).area),
    )


def layout_share(plan: CoveragePlan) -> float:
    """Share of the workable area that ``plan``'s own headlands (T-areas, passes' bands) and its
    cells' working areas cover: what a route over that layout can work at most when its passes
    are rounded (a plan that works corners square, reversing, can work more)."""
    parts = [h for cp in plan.cell_plans for h in (*cp.headlands, cp.working_area) if h is not None]
    parts += list(plan.headlands)
    workable = plan.field.workable
    if not parts or workable.area <= 0:
        return 0.0
    return float(shapely.union_all(parts).intersection(workable).area / workable.area)
