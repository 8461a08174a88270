"""The geometric safety check of a route: segments that join, no path inside an obstacle,
nothing swept outside the boundary.

:func:`check_plan` measures; :meth:`PlanCheck.problems` says what is wrong in words. The
multi-cell planner raises :class:`UnsafePlanError` rather than return a plan that fails.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely

from agriplan.coverage.metrics import swept_area
from agriplan.coverage.types import Segment
from agriplan.errors import (
    InfeasiblePlanError,
)
from agriplan.geo.field import Field
from agriplan.machine import Machine

__all__ = [
    "JOIN_TOLERANCE_M",
    "OBSTACLE_TOLERANCE_M",
    "OUTSIDE_TOLERANCE_M2_PER_HA",
    "PlanCheck",
    "UnsafePlanError",
    "check_plan",
]

JOIN_TOLERANCE_M = 1e-6
"""Largest gap between the end of a segment and the start of the next, metres."""
OBSTACLE_TOLERANCE_M = 1e-3
"""Largest length of path inside the obstacles a plan may have, metres (rounding only)."""
OUTSIDE_TOLERANCE_M2_PER_HA = 0.5
"""Largest area swept outside the boundary per hectare of field, m² (sampling of arcs only)."""


class UnsafePlanError(InfeasiblePlanError):
    """A plan failed the geometric check (drives through an obstacle, off the field, or jumps)."""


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
    sweeps = np.array(swept_area(segments, machine.width_m), dtype=object)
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
