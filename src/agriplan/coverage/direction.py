"""Driving direction (S-edge): fixed by the user, or chosen by optimisation.

The search runs over every boundary edge's direction and over a continuous range of angles:
a scan of ``angle_samples`` angles in [0, pi), refined by a bounded scalar minimisation of the
field's width across the tracks around the best scanned angle. A closed-form estimate ranks
all candidates; the best few are laid out for real (headlands, tracks, track order) and the
cheapest in the chosen objective wins.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar
from shapely.geometry import Polygon

from agriplan.coverage.types import CoverageOptions
from agriplan.errors import InvalidInputError

__all__ = ["Direction", "candidate_angles", "edge_angle", "fixed_direction", "width_across"]

_FULL_EVALUATIONS = 3
_SNAP_RAD = math.radians(5.0)


@dataclass(frozen=True)
class Direction:
    """A driving direction (radians, in [0, pi)) and the AB-line point tracks align on."""

    angle_rad: float
    anchor: tuple[float, float] | None = None
    source: str = "optimised"


def edge_angle(polygon: Polygon, edge: int) -> float:
    """Direction of exterior edge ``edge`` (from vertex ``edge`` to ``edge + 1``), radians."""
    xy = np.asarray(polygon.exterior.coords)[:, :2]
    n = len(xy) - 1
    if not 0 <= edge < n:
        raise InvalidInputError(
            f"edge {edge} does not exist: the field boundary has {n} edges, numbered 0 to {n - 1}"
        )
    dx, dy = xy[edge + 1] - xy[edge]
    return math.atan2(dy, dx) % math.pi


def fixed_direction(polygon: Polygon, options: CoverageOptions) -> Direction | None:
    """The direction the options fix (angle, edge or AB line), or None to optimise."""
    if options.angle_rad is not None:
        return Direction(options.angle_rad % math.pi, None, "angle")
    if options.edge is not None:
        return Direction(edge_angle(polygon, options.edge), None, "edge")
    if options.ab_line is not None:
        ab = options.ab_line
        return Direction(ab.heading % math.pi, (ab.x, ab.y), "ab-line")
    return None


def width_across(hull_xy: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Extent of the points across each direction (perpendicular to it), metres."""
    nx, ny = -np.sin(angles), np.cos(angles)
    proj = hull_xy[:, 0][:, None] * nx[None, :] + hull_xy[:, 1][:, None] * ny[None, :]
    return proj.max(axis=0) - proj.min(axis=0)


def candidate_angles(polygon: Polygon, samples: int, keep: int = _FULL_EVALUATIONS) -> list[float]:
    """The most promising directions: edge directions and scanned/refined angles.

    Ranked by the width across the direction (fewer tracks and turns); the returned list holds
    the ``keep`` best distinct ones, with the longest edge's direction always among them.
    """
    hull = np.asarray(polygon.convex_hull.exterior.coords)[:, :2]
    xy = np.asarray(polygon.exterior.coords)[:, :2]
    d = np.diff(xy, axis=0)
    lengths = np.hypot(d[:, 0], d[:, 1])
    edge_dirs = np.arctan2(d[:, 1], d[:, 0]) % math.pi
    scan = np.linspace(0.0, math.pi, samples, endpoint=False)
    widths = width_across(hull, scan)
    best = float(scan[int(np.argmin(widths))])
    step = math.pi / samples
    refined = minimize_scalar(
        lambda a: float(width_across(hull, np.array([a]))[0]),
        bounds=(best - step, best + step),
        method="bounded",
        options={"xatol": 1e-4},
    )
    # continuous candidates close to an edge direction are artefacts of the scan: a direction
    # a few degrees off an edge only turns that edge into a ragged end
    free = np.concatenate([scan, [float(refined.x) % math.pi]])
    gaps = np.abs((free[:, None] - edge_dirs[None, :] + math.pi / 2) % math.pi - math.pi / 2)
    free = free[gaps.min(axis=1) > _SNAP_RAD]
    cands = np.concatenate([edge_dirs, free])
    score = width_across(hull, cands)
    order = np.argsort(score, kind="stable")
    out: list[float] = [float(edge_dirs[int(np.argmax(lengths))])]
    for k in order:
        a = float(cands[k])
        if all(_angle_gap(a, b) > 1e-3 for b in out):
            out.append(a)
        if len(out) >= keep:
            break
    return out


def _angle_gap(a: float, b: float) -> float:
    g = abs(a - b) % math.pi
    return min(g, math.pi - g)
