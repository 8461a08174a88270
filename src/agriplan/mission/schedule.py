"""Cost changes scheduled during a mission: "at t = 300 s block this polygon" (a fallen branch).

A change takes effect in the world at its time; the robot learns of it when it comes within
sensing range of the changed cells, and then repairs its plans (D* Lite ``update_costs``).

Files (``--events FILE``): a JSON list of objects, or a GeoJSON FeatureCollection whose
features carry the same keys as properties::

    [{"at_s": 300, "rect": [x0, y0, x1, y1], "set": "inf", "name": "fallen branch"},
     {"at_s": 600, "polygon": [[x, y], ...], "add": 2}]

``set`` accepts a number or ``"inf"`` (blocked). Coordinates (``rect``, ``polygon``, the
GeoJSON geometries) are in the map's metres, or, given ``source_crs`` and ``to_crs``, in
``source_crs`` (the layout or field file's CRS: lon/lat degrees for a lon/lat file) and
transformed to ``to_crs`` like the layout; a GeoJSON's declared ``crs`` member overrides
``source_crs``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pyproj import CRS
from shapely.geometry import Polygon, box, shape

from agriplan.errors import CRSError
from agriplan.mission.regions import CostRegion, InvalidRegionError

__all__ = ["ScheduledChange", "read_changes", "read_regions"]


@dataclass(frozen=True)
class ScheduledChange:
    """A cost region that appears at a given mission time.

    Attributes
    ----------
    at_s : float
        Mission time when the change happens, seconds (>= 0).
    region : CostRegion
        Where, and the new or added cost.
    """

    at_s: float
    region: CostRegion

    def __post_init__(self) -> None:
        if not (isinstance(self.at_s, int | float) and math.isfinite(self.at_s) and self.at_s >= 0):
            raise InvalidRegionError(
                f"a scheduled change needs a time at_s >= 0 seconds, got {self.at_s!r}"
            )


def _cost(value: Any, key: str, where: str) -> float:
    if isinstance(value, str) and value.strip().lower() in ("inf", "infinity", "blocked"):
        return math.inf
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InvalidRegionError(
            f"{where}: {key} must be a number or 'inf', got {value!r}"
        ) from None


def _change(item: dict[str, Any], geometry: Any, where: str) -> ScheduledChange:
    if "at_s" not in item:
        raise InvalidRegionError(f"{where} has no at_s (the time of the change, seconds)")
    if geometry is None:
        if "rect" in item:
            try:
                x0, y0, x1, y1 = (float(v) for v in item["rect"])
            except (TypeError, ValueError):
                raise InvalidRegionError(
                    f"{where}: rect must be [x0, y0, x1, y1] in metres, got {item['rect']!r}"
                ) from None
            geometry = box(min(x0, x1), min(y0, y1), max(x0, x1), max(y0, y1))
        elif "polygon" in item:
            try:
                geometry = Polygon(item["polygon"])
            except (TypeError, ValueError) as err:
                raise InvalidRegionError(
                    f"{where}: polygon must be a list of [x, y] metres ({err})"
                ) from err
        else:
            raise InvalidRegionError(f"{where} needs a rect, a polygon or a geometry")
    has_set, has_add = "set" in item, "add" in item
    if has_set == has_add:
        raise InvalidRegionError(f"{where}: give exactly one of set (new cost) or add (added cost)")
    region = CostRegion(
        geometry,
        add_cost=_cost(item["add"], "add", where) if has_add else None,
        set_cost=_cost(item["set"], "set", where) if has_set else None,
        name=str(item.get("name", f"change at {item['at_s']} s")),
    )
    try:
        at = float(item["at_s"])
    except (TypeError, ValueError):
        raise InvalidRegionError(f"{where}: at_s must be a number of seconds") from None
    return ScheduledChange(at, region)


def read_regions(
    path: str | Path, *, source_crs: CRS | None = None, to_crs: CRS | None = None
) -> tuple[CostRegion, ...]:
    """Read terrain cost regions known from the start: the same file format, ``at_s`` optional.

    ``source_crs`` and ``to_crs`` as in :func:`read_changes`.

    Raises
    ------
    InvalidRegionError, CRSError
        As :func:`read_changes`.
    """
    changes = read_changes(path, timed=False, source_crs=source_crs, to_crs=to_crs)
    return tuple(c.region for c in changes)


def read_changes(
    path: str | Path,
    *,
    timed: bool = True,
    source_crs: CRS | None = None,
    to_crs: CRS | None = None,
) -> tuple[ScheduledChange, ...]:
    """Read scheduled cost changes from a JSON list or a GeoJSON FeatureCollection.

    Parameters
    ----------
    path : str or Path
        The file.
    timed : bool
        Whether each entry needs its ``at_s``.
    source_crs : pyproj.CRS or None
        CRS of the coordinates (a GeoJSON's ``crs`` member overrides it); None: the map's
        metres, nothing is transformed.
    to_crs : pyproj.CRS or None
        The planning CRS of the map the changes apply to; None for local metres.

    Raises
    ------
    InvalidRegionError
        The file is missing, not JSON, or an entry lacks its time, place or cost.
    CRSError
        The coordinates are no positions in their CRS (metres for lon/lat), or the file
        declares a CRS while the map has none.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InvalidRegionError(f"events file {path} does not exist: check the path") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise InvalidRegionError(f"events file {path} is not valid JSON ({err})") from err
    changes = []
    if isinstance(data, dict) and data.get("type") == "FeatureCollection":
        source = _declared_crs(data, path) or source_crs
        for i, feat in enumerate(data.get("features", [])):
            where = f"events file {path}, feature {i}"
            try:
                geom = shape(feat["geometry"])
            except (KeyError, TypeError, ValueError, AttributeError) as err:
                raise InvalidRegionError(f"{where} has no usable geometry ({err})") from err
            props = dict(feat.get("properties") or {})
            if not timed:
                props.setdefault("at_s", 0.0)
            changes.append(_change(props, geom, where))
    elif isinstance(data, list):
        source = source_crs
        for i, item in enumerate(data):
            if not isinstance(item, dict):
                raise InvalidRegionError(f"events file {path}, entry {i} is not an object")
            if not timed:
                item = {"at_s": 0.0, **item}
            changes.append(_change(item, None, f"events file {path}, entry {i}"))
    else:
        raise InvalidRegionError(
            f"events file {path} must hold a JSON list of changes or a GeoJSON FeatureCollection"
        )
    if source is not None and source != to_crs:
        changes = [_to_planning(c, source, to_crs, path) for c in changes]
    return tuple(sorted(changes, key=lambda c: c.at_s))


def _declared_crs(data: dict[str, Any], path: Path) -> CRS | None:
    """The CRS a GeoJSON names in its ``crs`` member (GDAL writes one for non-WGS84 files)."""
    member = data.get("crs")
    if member is None:
        return None
    name = member.get("properties", {}).get("name") if isinstance(member, dict) else None
    try:
        return CRS.from_user_input(name)
    except Exception as err:  # pyproj raises its own CRSError and TypeError
        raise CRSError(
            f"events file {path} declares a crs {member!r} pyproj does not know: name it like "
            '{"type": "name", "properties": {"name": "EPSG:32630"}} or leave it out'
        ) from err


def _to_planning(
    change: ScheduledChange, source: CRS, target: CRS | None, path: Path
) -> ScheduledChange:
    """The change with its geometry transformed from ``source`` to the planning CRS."""
    from agriplan.geo.crs import crs_label, transform_geometry

    region = change.region
    if target is None:
        raise CRSError(
            f"events file {path} gives {region.name!r} in {crs_label(source)}, but the map is in "
            "local metres (no CRS): give the coordinates in the map's metres"
        )
    x0, y0, x1, y1 = region.geometry.bounds
    if source.is_geographic and not (-180 <= x0 and x1 <= 180 and -90 <= y0 and y1 <= 90):
        raise CRSError(
            f"events file {path}: {region.name!r} has x {x0:.2f}..{x1:.2f}, y {y0:.2f}..{y1:.2f}, "
            f"which are no lon/lat degrees, but event coordinates are read in "
            f"{crs_label(source)} (the layout or field file's CRS): give them as lon,lat, or "
            f'write a GeoJSON that declares its CRS ("crs": {{"type": "name", "properties": '
            f'{{"name": "{target.to_string()}"}}}})'
        )
    geom = transform_geometry(region.geometry, source, target)
    moved = CostRegion(geom, add_cost=region.add_cost, set_cost=region.set_cost, name=region.name)
    return ScheduledChange(change.at_s, moved)
