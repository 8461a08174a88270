"""Coordinate reference systems: parsing, the UTM zone of a place, checks on coordinates.

Planning happens in a projected metric CRS. A field given in geographic lon/lat is projected to
the UTM zone of its centroid; a field already in a metric projected CRS keeps it.
"""

from __future__ import annotations

import math
import threading
from typing import Any

import numpy as np
import shapely
from pyproj import CRS, Transformer
from pyproj.exceptions import CRSError as _PyprojCRSError
from shapely.geometry.base import BaseGeometry

from agriplan.errors import CRSError

__all__ = [
    "WGS84",
    "check_coordinates",
    "crs_label",
    "looks_like_lonlat",
    "looks_swapped",
    "parse_crs",
    "planning_crs_for",
    "transform_geometry",
    "transformer_for",
    "utm_crs_for",
]

WGS84 = CRS.from_epsg(4326)
"""WGS84 geographic lon/lat (EPSG:4326)."""


def parse_crs(value: CRS | str | int | None, what: str = "crs") -> CRS | None:
    """Turn a user's CRS (``"EPSG:25832"``, ``25832``, a WKT or PROJ string) into a pyproj CRS.

    Parameters
    ----------
    value : pyproj.CRS, str, int or None
        The CRS as the user gave it; None passes through.
    what : str
        What the value is, for the error message (``"--crs"``).

    Raises
    ------
    CRSError
        When pyproj does not know the CRS.

    Examples
    --------
    >>> parse_crs("EPSG:25832").to_epsg()
    25832
    """
    if value is None or isinstance(value, CRS):
        return value
    if isinstance(value, str) and value.strip().isdigit():
        value = int(value.strip())
    try:
        return CRS.from_user_input(value)
    except (_PyprojCRSError, TypeError, ValueError) as err:
        raise CRSError(
            f"{what} {value!r} is not a coordinate reference system pyproj knows: "
            "give an EPSG code such as EPSG:25832 or EPSG:4326"
        ) from err


def crs_label(crs: CRS | None) -> str:
    """A short name for reports: ``"EPSG:25832 (ETRS89 / UTM zone 32N)"`` or ``"local metres"``."""
    if crs is None:
        return "local metres (no CRS)"
    code = crs.to_authority(min_confidence=90)
    if code is not None:
        return f"{code[0]}:{code[1]} ({crs.name})"
    return crs.name


def utm_crs_for(lon: float, lat: float) -> CRS:
    """The WGS84 UTM zone CRS (EPSG:326xx north, 327xx south) holding a lon/lat point.

    Parameters
    ----------
    lon, lat : float
        Longitude and latitude, degrees.

    Returns
    -------
    pyproj.CRS
        The projected CRS of that UTM zone (metres). The Norway and Svalbard exceptions of the
        UTM grid are applied.

    Examples
    --------
    >>> utm_crs_for(9.5, 55.7).to_epsg()
    32632
    >>> utm_crs_for(-58.4, -34.6).to_epsg()
    32721
    """
    if not (math.isfinite(lon) and math.isfinite(lat)) or not (-90 <= lat <= 90):
        raise CRSError(
            f"cannot choose a UTM zone for lon={lon!r}, lat={lat!r}: "
            "latitude must lie within ±90 degrees"
        )
    lon = ((lon + 180.0) % 360.0) - 180.0
    zone = int((lon + 180.0) // 6.0) + 1
    zone = min(zone, 60)
    if 56 <= lat < 64 and 3 <= lon < 12:
        zone = 32
    elif 72 <= lat < 84 and 0 <= lon < 42:
        zone = 31 if lon < 9 else 33 if lon < 21 else 35 if lon < 33 else 37
    epsg = (32600 if lat >= 0 else 32700) + zone
    return CRS.from_epsg(epsg)


def _is_metric(crs: CRS) -> bool:
    axes = crs.axis_info
    return bool(axes) and all(
        (a.unit_name or "").lower() in ("metre", "meter", "m") for a in axes[:2]
    )


def planning_crs_for(source_crs: CRS, geometry: BaseGeometry) -> CRS:
    """The metric CRS to plan in for a geometry given in ``source_crs``.

    A projected CRS in metres is kept; a geographic CRS (or a projected one in feet) gives the
    UTM zone of the geometry's centroid.
    """
    if source_crs.is_projected and _is_metric(source_crs):
        return source_crs
    if source_crs.is_geographic:
        lonlat = source_crs if source_crs == WGS84 else None
        centroid = geometry.centroid
        x, y = centroid.x, centroid.y
        if lonlat is None:
            x, y = transformer_for(source_crs, WGS84).transform(x, y)
        return utm_crs_for(x, y)
    if source_crs.is_projected:
        centroid = geometry.centroid
        lon, lat = transformer_for(source_crs, WGS84).transform(centroid.x, centroid.y)
        return utm_crs_for(lon, lat)
    raise CRSError(
        f"{crs_label(source_crs)} is neither geographic nor projected: "
        "reproject the file to lon/lat (EPSG:4326) or a projected CRS in metres"
    )


_LOCAL = threading.local()


def transformer_for(from_crs: CRS, to_crs: CRS) -> Transformer:
    """A cached ``always_xy`` pyproj Transformer (one cache per thread: they are not shared)."""
    cache: dict[tuple[CRS, CRS], Transformer] | None = getattr(_LOCAL, "cache", None)
    if cache is None:
        cache = _LOCAL.cache = {}
    key = (from_crs, to_crs)
    transformer = cache.get(key)
    if transformer is None:
        if len(cache) > 64:
            cache.clear()
        transformer = cache[key] = Transformer.from_crs(from_crs, to_crs, always_xy=True)
    return transformer


def transform_geometry(geometry: Any, from_crs: CRS | None, to_crs: CRS | None) -> Any:
    """Transform a shapely geometry (or array of them) between two CRSs (x = east/lon)."""
    if from_crs is None or to_crs is None or from_crs == to_crs:
        return geometry
    transformer = transformer_for(from_crs, to_crs)

    def _apply(xy: np.ndarray) -> np.ndarray:
        x, y = transformer.transform(xy[:, 0], xy[:, 1])
        return np.column_stack([x, y])

    return shapely.transform(geometry, _apply)


def looks_like_lonlat(bounds: tuple[float, float, float, float]) -> bool:
    """Whether a bounding box (minx, miny, maxx, maxy) fits lon in ±180 and lat in ±90."""
    minx, miny, maxx, maxy = bounds
    return -180.0 <= minx and maxx <= 180.0 and -90.0 <= miny and maxy <= 90.0


def looks_swapped(bounds: tuple[float, float, float, float]) -> bool:
    """Whether a bounding box only makes sense as lon/lat with the two axes exchanged."""
    minx, miny, maxx, maxy = bounds
    return (
        -90.0 <= minx
        and maxx <= 90.0
        and -180.0 <= miny
        and maxy <= 180.0
        and (miny < -90.0 or maxy > 90.0)
    )


def check_coordinates(bounds: tuple[float, float, float, float], crs: CRS, where: str) -> None:
    """Check that coordinates fit their CRS; raise :class:`CRSError` with the fix when not.

    Catches lat/lon written in lon/lat order (latitude outside ±90), projected metres labelled
    as degrees, and degrees labelled as a projected CRS.
    """
    minx, miny, maxx, maxy = bounds
    if not all(math.isfinite(v) for v in bounds):
        raise CRSError(f"{where} holds coordinates that are not finite numbers: fix the file")
    if crs.is_geographic:
        if looks_like_lonlat(bounds):
            return
        if looks_swapped(bounds):
            raise CRSError(
                f"{where} looks like latitude/longitude in swapped order: the second coordinate "
                f"runs {miny:.10g}..{maxy:.10g}, outside the ±90 degrees of a latitude, while the "
                f"first stays within ±90; write coordinates as lon,lat (x = longitude)"
            )
        raise CRSError(
            f"{where} has coordinates x {minx:.10g}..{maxx:.10g}, y {miny:.10g}..{maxy:.10g}, "
            f"which are not lon/lat degrees, but its CRS is {crs_label(crs)}: the file is "
            "projected; pass its real CRS with --crs (crs=...), e.g. --crs EPSG:25832"
        )
    if (
        crs.is_projected
        and looks_like_lonlat(bounds)
        and (maxx - minx) < 1.0
        and (maxy - miny) < 1.0
    ):
        raise CRSError(
            f"{where} has coordinates x {minx:.10g}..{maxx:.10g}, y {miny:.10g}..{maxy:.10g} that "
            f"look like lon/lat degrees, but its CRS is the projected {crs_label(crs)}: "
            "fix the CRS of the file (EPSG:4326 for lon/lat)"
        )
