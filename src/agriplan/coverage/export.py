"""Write coverage plans: GeoJSON features and CSV waypoints, in the field's source CRS."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from pyproj import CRS

from agriplan._atomic import replaced_whole
from agriplan.coverage.drivable import sharp_corners
from agriplan.coverage.types import CoveragePlan, SegmentKind
from agriplan.errors import InvalidInputError

__all__ = ["plan_features", "plan_to_csv", "plan_to_geojson", "waypoints"]

_KMH_PER_MPS = 3.6


def plan_features(plan: CoveragePlan) -> list[tuple[Any, dict[str, Any]]]:
    """The plan as (geometry, properties) pairs in the planning CRS.

    ``kind`` is ``headland`` (T-area polygons), ``track`` (tracks to work, with ``index``,
    ``role`` and ``area``) or ``segment`` (the route, with ``type`` work/turn/transit,
    ``order`` from 0, ``tool_on``, ``reverse``, ``label``, ``length_m`` and headings in degrees)
    or ``sharp_corner`` (a point where the route turns faster than the turning radius allows,
    with ``excess_deg``, the heading change beyond it: :mod:`agriplan.coverage.drivable`) or
    ``unworked`` (a part of the field the route leaves unworked, largest first, with
    ``index`` and ``area_m2``: :attr:`CoveragePlan.unworked`).
    """
    feats: list[tuple[Any, dict[str, Any]]] = []
    for i, poly in enumerate(plan.headlands):
        feats.append(
            (poly, {"kind": "headland", "index": i, "area_m2": round(float(poly.area), 3)})
        )
    for i, t in enumerate(plan.tracks):
        feats.append(
            (
                t.line,
                {
                    "kind": "track",
                    "index": i,
                    "track": t.index,
                    "role": t.role.value,
                    "area": t.area,
                },
            )
        )
    for order, s in enumerate(plan.segments):
        feats.append(
            (
                s.geometry,
                {
                    "kind": "segment",
                    "type": s.kind.value,
                    "order": order,
                    "tool_on": s.tool_on,
                    "reverse": s.reverse,
                    "label": s.label,
                    "length_m": round(s.length_m, 3),
                    "start_heading_deg": round(math.degrees(s.start_heading) % 360.0, 3),
                    "end_heading_deg": round(math.degrees(s.end_heading) % 360.0, 3),
                },
            )
        )
    for x, y, excess in sharp_corners(plan.segments, plan.machine.turn_radius_m):
        feats.append(
            (
                shapely.Point(x, y),
                {"kind": "sharp_corner", "excess_deg": round(math.degrees(excess), 1)},
            )
        )
    for i, part in enumerate(plan.unworked):
        feats.append((part, {"kind": "unworked", "index": i, "area_m2": round(part.area, 3)}))
    return feats


def plan_to_geojson(
    plan: CoveragePlan, path: str | Path, *, crs: CRS | str | int | None = None
) -> Path:
    """Write the plan as a GeoJSON FeatureCollection (see :func:`plan_features`).

    Parameters
    ----------
    plan : CoveragePlan
        The plan.
    path : str or Path
        Output ``.geojson`` file.
    crs : CRS, str or int, optional
        CRS to write in (default: the field's source CRS).
    """
    from agriplan.geo.write import write_geojson

    target = crs if crs is not None else (plan.field.source_crs or plan.field.crs)
    return write_geojson(plan_features(plan), path, crs=target, from_crs=plan.field.crs)


def waypoints(plan: CoveragePlan, spacing_m: float) -> np.ndarray:
    """Points along the route every ``spacing_m`` metres (each segment's ends included).

    Returns
    -------
    ndarray (N, 5)
        x, y (planning CRS, metres), heading (radians, the way the machine faces), speed (m/s,
        negative when reversing) and tool state (1 on, 0 off).
    """
    if not (isinstance(spacing_m, int | float) and math.isfinite(spacing_m) and spacing_m > 0):
        raise InvalidInputError(f"waypoint spacing must be a number > 0 metres, got {spacing_m!r}")
    m = plan.machine
    speeds = {
        SegmentKind.WORK: m.work_speed_mps,
        SegmentKind.TURN: m.turn_speed_mps,
        SegmentKind.TRANSIT: m.transit_speed_mps,
    }
    rows: list[np.ndarray] = []
    last: np.ndarray | None = None
    for s in plan.segments:
        g = s.geometry
        n = max(1, math.ceil(g.length / spacing_m))
        dist = np.linspace(0.0, g.length, n + 1)
        pts = shapely.get_coordinates(shapely.line_interpolate_point(g, dist))
        ahead = shapely.get_coordinates(
            shapely.line_interpolate_point(g, np.minimum(dist + 1e-3, g.length))
        )
        behind = shapely.get_coordinates(
            shapely.line_interpolate_point(g, np.maximum(dist - 1e-3, 0.0))
        )
        d = ahead - behind
        heading = np.arctan2(d[:, 1], d[:, 0])
        if s.reverse:
            heading = heading + math.pi
        heading[0], heading[-1] = s.start_heading, s.end_heading
        speed = -speeds[s.kind] if s.reverse else speeds[s.kind]
        block = np.column_stack(
            [
                pts[:, 0],
                pts[:, 1],
                heading,
                np.full(len(pts), speed),
                np.full(len(pts), float(s.tool_on)),
            ]
        )
        if last is not None and np.allclose(block[0, :2], last[:2]) and block[0, 4] == last[4]:
            block = block[1:]
        if len(block):
            rows.append(block)
            last = block[-1]
    return np.vstack(rows) if rows else np.empty((0, 5))


def _heading_deg(heading_rad: float, compass: bool) -> float:
    """A heading in degrees in [0, 360): counter-clockwise from east, or a compass bearing."""
    ccw = math.degrees(heading_rad)
    return (90.0 - ccw) % 360.0 if compass else ccw % 360.0


def plan_to_csv(
    plan: CoveragePlan,
    path: str | Path,
    *,
    spacing_m: float = 1.0,
    crs: CRS | str | int | None = None,
    compass: bool = False,
) -> Path:
    """Write waypoints as CSV with columns ``x, y, heading_deg, speed, tool_on``.

    ``x, y`` are in ``crs`` (default the field's source CRS; lon/lat in degrees for WGS84),
    ``heading_deg`` the machine's heading in degrees counter-clockwise from east (planning
    CRS), or with ``compass`` a bearing clockwise from the planning CRS's grid north, as
    guidance terminals show it; ``speed`` in km/h (negative when reversing), ``tool_on`` 1 or
    0. Points are ``spacing_m`` metres apart along every segment. The file is written whole or
    not at all.
    """
    path = Path(path)
    if path.suffix.lower() != ".csv":
        raise InvalidInputError(f"waypoint file {path} must end in .csv: change the file name")
    if not path.parent.exists():
        raise InvalidInputError(f"cannot write {path}: folder {path.parent} does not exist")
    pts = waypoints(plan, spacing_m)
    field = plan.field
    xy = shapely.points(pts[:, :2]) if len(pts) else np.array([])
    target = crs if crs is not None else field.source_crs
    if len(pts) and target is not None and field.crs is not None:
        tgt = CRS.from_user_input(target)
        xy = np.array([field.to_source(p, tgt) for p in xy], dtype=object)
    coords = shapely.get_coordinates(xy) if len(pts) else np.empty((0, 2))
    geographic = target is not None and CRS.from_user_input(target).is_geographic
    digits = 8 if geographic else 3
    with replaced_whole(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["x", "y", "heading_deg", "speed", "tool_on"])
        for (x, y), row in zip(coords, pts, strict=True):
            w.writerow(
                [
                    f"{x:.{digits}f}",
                    f"{y:.{digits}f}",
                    f"{_heading_deg(row[2], compass):.2f}",
                    f"{row[3] * _KMH_PER_MPS:.2f}",
                    int(row[4]),
                ]
            )
    return path
