"""Checking field geometry and building a :class:`~agriplan.geo.field.Field` from a polygon.

Every check raises :class:`~agriplan.errors.InvalidFieldError` with a message that names the
polygon, says what is wrong (and where, in the coordinates the user gave) and what to do.
``repair=True`` fixes invalid rings with shapely's ``make_valid`` and reports what changed as a
:class:`GeometryRepairWarning` and in ``Field.properties["repair"]``.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
import shapely
from pyproj import CRS
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from agriplan.errors import CRSError, InvalidFieldError
from agriplan.geo.crs import check_coordinates, parse_crs, planning_crs_for, transform_geometry
from agriplan.geo.field import Field

__all__ = [
    "GeometryRepairWarning",
    "check_polygon",
    "field_from_polygon",
    "polygon_parts",
    "prepare_polygon",
    "repair_polygon",
]

_REL_TOL = 1e-9


class GeometryRepairWarning(UserWarning):
    """A polygon was invalid and was repaired (``repair=True``); the message says what changed."""


def _fmt_point(x: float, y: float) -> str:
    return f"({x:.8g}, {y:.8g})"


def polygon_parts(geometry: BaseGeometry | None) -> list[Polygon]:
    """The polygons in a geometry (Polygon, MultiPolygon, GeometryCollection); others dropped."""
    if geometry is None or geometry.is_empty:
        return []
    geometry = shapely.force_2d(geometry)
    if isinstance(geometry, Polygon):
        return [geometry]
    if hasattr(geometry, "geoms"):
        parts: list[Polygon] = []
        for part in geometry.geoms:
            parts.extend(polygon_parts(part))
        return parts
    return []


def check_polygon(polygon: Polygon, what: str = "field boundary") -> None:
    """Raise :class:`InvalidFieldError` unless ``polygon`` is a usable, valid polygon.

    Checks, each with its own message: at least 3 distinct points, a non-zero area, no
    self-intersection (the message gives the crossing point), valid holes.
    """
    if not isinstance(polygon, Polygon):
        raise InvalidFieldError(
            f"{what} must be a polygon, got {type(polygon).__name__}: give a Polygon"
        )
    if polygon.is_empty:
        raise InvalidFieldError(f"{what} is empty: give a polygon with at least 3 points")
    coords = np.asarray(polygon.exterior.coords)
    if not np.all(np.isfinite(coords)):
        raise InvalidFieldError(f"{what} has coordinates that are not finite numbers: fix them")
    distinct = len(np.unique(coords.round(12), axis=0))
    if distinct < 3:
        raise InvalidFieldError(
            f"{what} has only {distinct} distinct point{'s' if distinct != 1 else ''}: "
            "a field needs at least 3 corners"
        )
    if _collinear(coords):
        raise InvalidFieldError(
            f"{what} has zero area (all its {distinct} points lie on one line): "
            "give a boundary that encloses an area"
        )
    if polygon.is_valid:
        return
    reason = shapely.is_valid_reason(polygon)
    match = re.match(r"(.*?)\s*\[\s*([-+0-9.eE]+)\s+([-+0-9.eE]+)\s*\]", reason)
    kind = match.group(1) if match else reason
    at = f" at {_fmt_point(float(match.group(2)), float(match.group(3)))}" if match else ""
    if "self-intersection" in kind.lower():
        raise InvalidFieldError(
            f"{what} crosses itself{at}: fix the ring there, or pass --repair (repair=True) "
            "to fix it with make_valid"
        )
    raise InvalidFieldError(
        f"{what} is not a valid polygon ({kind}{at}): fix it, or pass --repair (repair=True) "
        "to fix it with make_valid"
    )


def area_unit(crs: CRS | None) -> str:
    """The unit of an area in ``crs``'s coordinates: m² for metres (and local metres)."""
    if crs is None:
        return "m²"
    if crs.is_geographic:
        return "square degrees"
    unit = crs.axis_info[0].unit_name if crs.axis_info else "metre"
    return "m²" if unit in ("metre", "meter") else f"square {unit}"


def repair_polygon(
    polygon: BaseGeometry, what: str = "field boundary", unit: str = "square source units"
) -> tuple[Polygon, str]:
    """Make an invalid polygon valid with ``shapely.make_valid``; keep its largest part.

    Areas in the note are in ``unit`` (the polygon's coordinates; :func:`area_unit`).

    Returns
    -------
    polygon : shapely.Polygon
        The repaired polygon (the input unchanged when it was valid).
    note : str
        What changed (empty when nothing did).
    """
    if polygon.is_valid and isinstance(polygon, Polygon):
        return polygon, ""
    reason = shapely.is_valid_reason(polygon)
    fixed = shapely.make_valid(polygon)
    parts = sorted(polygon_parts(fixed), key=lambda p: p.area, reverse=True)
    if not parts:
        raise InvalidFieldError(
            f"{what} could not be repaired ({reason}): make_valid left no area; fix the file"
        )
    kept = parts[0]
    total = sum(p.area for p in parts)
    note = f"{what} was invalid ({reason}) and was repaired with make_valid"
    if len(parts) > 1:
        note += (
            f"; it fell into {len(parts)} parts and the largest was kept "
            f"({kept.area / total:.1%} of the area; {len(parts) - 1} smaller part(s) of "
            f"{total - kept.area:.6g} {unit} dropped)"
        )
    note += f"; the kept boundary encloses {kept.area:.6g} {unit}"
    return kept, note


def _check_obstacle_inside(obstacle: Polygon, boundary: Polygon, what: str) -> Polygon:
    outline = Polygon(boundary.exterior)
    if obstacle.within(outline):
        return obstacle
    overlap = obstacle.intersection(outline).area
    if overlap <= _REL_TOL * obstacle.area:
        c = obstacle.representative_point()
        raise InvalidFieldError(
            f"{what} lies outside the field boundary (near {_fmt_point(c.x, c.y)}): "
            "remove it or give the field it belongs to"
        )
    outside = obstacle.area - overlap
    if outside <= 1e-7 * obstacle.area:
        return shapely.intersection(obstacle, outline).buffer(0)  # rounding only
    crossing = shapely.intersection(obstacle.exterior, boundary.exterior)
    point = crossing.representative_point() if not crossing.is_empty else obstacle.centroid
    raise InvalidFieldError(
        f"{what} crosses the field boundary at {_fmt_point(point.x, point.y)} "
        f"({outside / obstacle.area:.1%} of it lies outside): move it inside the boundary "
        "or cut it off at the boundary"
    )


def field_from_polygon(
    polygon: BaseGeometry,
    *,
    crs: CRS | str | int | None = None,
    obstacles: Iterable[BaseGeometry] = (),
    name: str = "field",
    properties: Mapping[str, Any] | None = None,
    repair: bool = False,
) -> Field:
    """Validate a boundary polygon and its obstacles and build a planning :class:`Field`.

    Holes of the polygon become obstacles. Geometry in a geographic CRS (lon/lat) is projected
    to its UTM zone; geometry in a projected metric CRS keeps it; ``crs=None`` means local metres
    (no projection).

    Parameters
    ----------
    polygon : shapely.Polygon (or a MultiPolygon of one part)
        The field boundary, in ``crs`` (x = east / longitude).
    crs : pyproj.CRS, str, int or None
        CRS of ``polygon`` and ``obstacles``; becomes ``Field.source_crs``.
    obstacles : iterable of shapely.Polygon
        Areas inside the boundary that must not be entered, in ``crs``.
    name : str
        Field name.
    properties : mapping, optional
        Attributes kept in ``Field.properties``.
    repair : bool
        Repair invalid polygons with ``shapely.make_valid`` instead of raising.

    Returns
    -------
    Field
        Geometry in the planning CRS (metres).

    Raises
    ------
    InvalidFieldError
        Self-intersection (with the point), fewer than 3 distinct points, zero area, an obstacle
        outside or crossing the boundary.
    CRSError
        Coordinates that do not fit ``crs`` (lat/lon swapped, metres labelled as degrees).

    Examples
    --------
    >>> from shapely.geometry import box
    >>> f = field_from_polygon(box(0, 0, 200, 100), obstacles=[box(50, 40, 60, 50)])
    >>> f.area_ha, len(f.obstacles)
    (2.0, 1)
    """
    source_crs = parse_crs(crs)
    props = dict(properties or {})
    notes: list[str] = []
    if not isinstance(polygon, BaseGeometry):
        raise InvalidFieldError(
            f"field {name!r}: boundary must be a shapely Polygon, got {type(polygon).__name__}"
        )
    parts = polygon_parts(polygon)
    if not parts:
        raise InvalidFieldError(
            f"field {name!r}: boundary is {polygon.geom_type}"
            f"{' (empty)' if polygon.is_empty else ''}, not a polygon: give a Polygon"
        )
    if len(parts) > 1:
        raise InvalidFieldError(
            f"field {name!r}: boundary is a MultiPolygon of {len(parts)} parts: "
            "give one polygon per field (read_fields splits multi-part parcels)"
        )
    boundary = parts[0]
    what = f"boundary of field {name!r}"
    unit = area_unit(source_crs)
    boundary, note = prepare_polygon(boundary, what, repair=repair, unit=unit)
    if note:
        notes.append(note)
    if source_crs is not None:
        check_coordinates(boundary.bounds, source_crs, f"field {name!r}")
        if source_crs.is_geographic:
            _check_extent_deg(boundary, name)

    shell = Polygon(boundary.exterior)
    obstacle_list: list[Polygon] = [Polygon(ring) for ring in boundary.interiors]
    for k, hole in enumerate(obstacle_list):
        check_polygon(hole, f"hole {k} of field {name!r}")
    for k, obstacle in enumerate(obstacles):
        o_what = f"obstacle {k} of field {name!r}"
        o_parts = polygon_parts(obstacle)
        if not o_parts:
            raise InvalidFieldError(
                f"{o_what} is a {getattr(obstacle, 'geom_type', type(obstacle).__name__)}, "
                "not a polygon: give obstacles as polygons (buffer points and lines first)"
            )
        for part in o_parts:
            part, note = prepare_polygon(part, o_what, repair=repair, unit=unit)
            if note:
                notes.append(note)
            part = _check_obstacle_inside(part, shell, o_what)
            obstacle_list.append(Polygon(part.exterior))

    for note in notes:
        warnings.warn(note, GeometryRepairWarning, stacklevel=2)
    if notes:
        props["repair"] = "; ".join(notes)

    planning = planning_crs_for(source_crs, shell) if source_crs is not None else None
    shell_p = transform_geometry(shell, source_crs, planning)
    obstacles_p = tuple(transform_geometry(o, source_crs, planning) for o in obstacle_list)
    return Field(
        boundary=shell_p,
        obstacles=obstacles_p,
        crs=planning,
        source_crs=source_crs,
        name=name,
        properties=props,
    )


MAX_FIELD_EXTENT_DEG = 1.0
"""A field wider or taller than this in lon/lat (about 100 km) is taken as a CRS mistake."""


def _check_extent_deg(boundary: Polygon, name: str) -> None:
    minx, miny, maxx, maxy = boundary.bounds
    mid = math.radians((miny + maxy) / 2)
    width, height = (maxx - minx) * math.cos(mid), maxy - miny
    if max(width, height) > MAX_FIELD_EXTENT_DEG:
        km = max(width, height) * 111.3
        raise CRSError(
            f"field {name!r} spans {maxx - minx:.3g} x {maxy - miny:.3g} degrees of lon/lat "
            f"(about {km:,.0f} km), far more than a field: if its coordinates are local metres "
            "pass --crs local (crs=None in Python), if projected pass their CRS with --crs"
        )


def prepare_polygon(
    polygon: Polygon, what: str, *, repair: bool, unit: str = "square source units"
) -> tuple[Polygon, str]:
    """Check a polygon; with ``repair`` fix an invalid one first (areas of the note in
    ``unit``). Returns (polygon, note)."""
    note = ""
    if repair and isinstance(polygon, Polygon) and not polygon.is_valid:
        _check_basic(polygon, what)
        polygon, note = repair_polygon(polygon, what, unit)
    check_polygon(polygon, what)
    return polygon, note


def _collinear(coords: np.ndarray) -> bool:
    """Whether all points lie on one line (singular values of the centred coordinates)."""
    centred = coords - coords.mean(axis=0)
    sv = np.linalg.svd(centred, compute_uv=False)
    return bool(sv[0] == 0 or sv[1] <= 1e-9 * sv[0])


def _check_basic(polygon: Polygon, what: str) -> None:
    """The checks that come before repair: make_valid cannot invent missing corners."""
    if polygon.is_empty:
        raise InvalidFieldError(f"{what} is empty: give a polygon with at least 3 points")
    coords = np.asarray(polygon.exterior.coords)
    distinct = len(np.unique(coords.round(12), axis=0))
    if distinct < 3:
        raise InvalidFieldError(
            f"{what} has only {distinct} distinct point{'s' if distinct != 1 else ''}: "
            "a field needs at least 3 corners"
        )
