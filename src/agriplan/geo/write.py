"""Writing fields and other geometry (tracks, routes, cells) to files, the format from the suffix.

Every command that writes geometry goes through :func:`write_features` (or its GeoJSON face
:func:`write_geojson`): geometry is computed in the planning CRS and written in the CRS the user
works in (by default the field's source CRS). GeoJSON in any CRS but WGS84 carries the CRS name
(a ``crs`` member), so agriplan and GDAL read it back in the right place.

Writable suffixes: ``.geojson``/``.json``, ``.gpkg``, ``.shp``, ``.zip``/``.shp.zip``/``.shz``
(a zipped Shapefile), ``.kml`` (always WGS84), ``.wkt``, ``.csv`` (vertices), ``.gml``/``.xml``
(Fields2Cover), and a path without suffix (an AgOpenGPS field folder).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import warnings
import zipfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import shapely
from pyproj import CRS
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from agriplan.errors import CRSError, FieldFileError, InvalidInputError
from agriplan.geo.crs import WGS84, looks_like_lonlat, parse_crs, transform_geometry
from agriplan.geo.field import Field
from agriplan.geo.formats import FieldFormat, detect_format

__all__ = [
    "field_features",
    "write_features",
    "write_field",
    "write_fields",
    "write_geojson",
]

Item = tuple[BaseGeometry, dict[str, Any]]

_INTERNAL_KEYS = ("source_file", "source_format", "feature_index", "crs_origin")
_GDAL_DRIVERS = {
    FieldFormat.GEOJSON: "GeoJSON",
    FieldFormat.GEOPACKAGE: "GPKG",
    FieldFormat.SHAPEFILE: "ESRI Shapefile",
    FieldFormat.KML: "KML",
}


def _as_items(features: Any) -> tuple[list[Item], CRS | None]:
    """A GeoDataFrame, or an iterable of (geometry, properties) pairs or bare geometries."""
    if hasattr(features, "geometry") and hasattr(features, "crs"):
        geometry_name = features.geometry.name
        columns = [c for c in features.columns if c != geometry_name]
        items = [
            (geometry, {c: row[c] for c in columns})
            for geometry, (_, row) in zip(features.geometry, features.iterrows(), strict=True)
        ]
        return items, CRS.from_user_input(features.crs) if features.crs is not None else None
    items = []
    for entry in features:
        if isinstance(entry, BaseGeometry):
            items.append((entry, {}))
        elif isinstance(entry, tuple) and len(entry) == 2 and isinstance(entry[0], BaseGeometry):
            items.append((entry[0], dict(entry[1] or {})))
        else:
            raise InvalidInputError(
                f"features must be a GeoDataFrame or (geometry, properties) pairs, got an item "
                f"of type {type(entry).__name__}"
            )
    return items, None


def _plain(value: Any) -> Any:
    if hasattr(value, "item") and not isinstance(value, str | bytes):
        try:
            value = value.item()
        except (ValueError, AttributeError):
            pass
    if isinstance(value, dict | list | tuple):
        return json.dumps(value, default=str)
    if isinstance(value, CRS):
        return value.to_string()
    return value


def _remove(path: Path, fmt: FieldFormat) -> None:
    if fmt is FieldFormat.SHAPEFILE and path.suffix.lower() == ".shp":
        for sidecar in ("shp", "shx", "dbf", "prj", "cpg", "qix"):
            path.with_suffix("." + sidecar).unlink(missing_ok=True)
    elif path.is_dir() and fmt is FieldFormat.AGOPENGPS:
        return
    elif path.exists():
        path.unlink()


def _column(values: list[Any]) -> Any:
    """A column's values, typed: booleans and integers stay so where some are missing."""
    import pandas as pd

    present = [v for v in values if v is not None]
    if present and all(isinstance(v, bool) for v in present):
        return pd.array(values, dtype="boolean")
    if present and all(
        isinstance(v, int) and not isinstance(v, bool) and -(2**63) <= v < 2**63 for v in present
    ):
        return pd.array(values, dtype="Int64")
    return values


def _write_gdal(items: list[Item], path: Path, fmt: FieldFormat, crs: CRS | None) -> None:
    """Write through GDAL to ``path`` (a ``.zip`` Shapefile is zipped from a folder beside)."""
    import geopandas as gpd
    import pyogrio

    keys: list[str] = []
    for _, props in items:
        keys.extend(k for k in props if k not in keys)
    data = {k: _column([_plain(p.get(k)) for _, p in items]) for k in keys}
    frame = gpd.GeoDataFrame(data, geometry=[g for g, _ in items], crs=crs)
    layer = path.name.split(".")[0] or "fields"
    zipped = fmt is FieldFormat.SHAPEFILE and path.suffix.lower() != ".shp"
    target = path.parent / "shp" / f"{layer}.shp" if zipped else path
    target.parent.mkdir(exist_ok=True)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            warnings.filterwarnings("ignore", message="'crs' was not provided")
            pyogrio.write_dataframe(frame, target, driver=_GDAL_DRIVERS[fmt], layer=layer)
    except (pyogrio.errors.DataSourceError, pyogrio.errors.DataLayerError) as err:
        raise FieldFileError(f"cannot write {path.name} ({err})") from err
    if zipped:
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
            for member in sorted(target.parent.iterdir()):
                archive.write(member, member.name)


def _write_items(items: list[Item], path: Path, crs: CRS | None) -> None:
    """Write ``items`` to ``path``: into a folder beside it first, then moved over it, so a
    failed or interrupted write leaves the old file (or Shapefile with its sidecars) whole."""
    from agriplan.geo.agopengps import write_agopengps
    from agriplan.geo.gml import write_gml
    from agriplan.geo.text import write_csv, write_wkt

    fmt = detect_format(path, for_writing=True)
    if not path.parent.exists():
        raise FieldFileError(f"cannot write {path}: folder {path.parent} does not exist")
    items = [(shapely.force_2d(g), p) for g, p in items if g is not None]
    if fmt is FieldFormat.AGOPENGPS:
        _remove(path, fmt)
        write_agopengps(items, path, crs)
        return
    tmp: str | None = None
    try:
        tmp = tempfile.mkdtemp(prefix=".agriplan-", dir=path.parent)
        staged = Path(tmp) / path.name
        if fmt in _GDAL_DRIVERS:
            _write_gdal(items, staged, fmt, crs)
        elif fmt is FieldFormat.WKT:
            write_wkt(items, staged, crs)
        elif fmt is FieldFormat.CSV:
            write_csv(items, staged, crs)
        else:
            write_gml(items, staged, crs)
        if fmt is FieldFormat.SHAPEFILE and path.suffix.lower() == ".shp":
            _remove(path, fmt)  # the old sidecars go only once the new ones are whole
        prj = f"{path.name}.prj"  # beside WKT and CSV: a stale one would name a wrong CRS
        if fmt in (FieldFormat.WKT, FieldFormat.CSV) and not (Path(tmp) / prj).exists():
            (path.parent / prj).unlink(missing_ok=True)
        for member in Path(tmp).iterdir():
            if member.is_file():
                os.replace(member, path.parent / member.name)
    except OSError as err:
        raise FieldFileError(
            f"cannot write {path} ({err}): check the folder is writable and has space"
        ) from err
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def _target_crs(path: Path, crs: CRS | None, explicit: bool) -> CRS | None:
    fmt = detect_format(path, for_writing=True)
    if fmt is FieldFormat.KML:
        if explicit and crs is not None and crs != WGS84:
            raise CRSError(
                f"{path.name}: KML is always WGS84 lon/lat (EPSG:4326); drop --crs "
                f"{crs.to_string()} or write another format"
            )
        return WGS84
    return crs


def write_features(
    features: Any,
    path: str | Path,
    *,
    crs: CRS | str | int | None = None,
    from_crs: CRS | str | int | None = None,
) -> Path:
    """Write geometry with attributes to a file; the format follows the suffix.

    Parameters
    ----------
    features : GeoDataFrame or iterable of (shapely geometry, dict) pairs
        The geometry in the planning CRS (metres) and its attributes. A GeoDataFrame carries
        its CRS; pairs are in ``from_crs``.
    path : str or Path
        Output file (see the module docstring for suffixes).
    crs : pyproj.CRS, str, int or None
        The CRS to write in, usually ``field.source_crs``; None writes in ``from_crs``.
    from_crs : pyproj.CRS, str, int or None
        The CRS of the geometry, usually ``field.crs`` (default: the GeoDataFrame's, else ``crs``).

    Returns
    -------
    Path
        The written path.

    Raises
    ------
    FieldFileError
        Unknown suffix or a folder that does not exist.
    InvalidInputError
        Geometry given in metres without ``from_crs`` while ``crs`` is lon/lat.

    Examples
    --------
    >>> write_features([(track, {"kind": "track"})], "tracks.geojson",
    ...                crs=field.source_crs, from_crs=field.crs)  # doctest: +SKIP
    """
    path = Path(path)
    items, frame_crs = _as_items(features)
    source = parse_crs(from_crs, "from_crs") or frame_crs
    target = parse_crs(crs, "crs")
    explicit = target is not None
    target = _target_crs(path, target if target is not None else source, explicit)
    if source is None and target is not None:
        source = target
        if target.is_geographic and items:
            bounds = shapely.total_bounds([g for g, _ in items])
            if not looks_like_lonlat(tuple(bounds)):
                raise InvalidInputError(
                    f"writing {path.name}: the geometry is not in lon/lat degrees but the output "
                    f"CRS is {target.to_string()}; pass from_crs=field.crs (the planning CRS) "
                    "so it is transformed"
                )
    items = [(transform_geometry(g, source, target), p) for g, p in items]
    _write_items(items, path, target)
    return path


def write_geojson(
    features: Any,
    path: str | Path,
    *,
    crs: CRS | str | int | None = None,
    from_crs: CRS | str | int | None = None,
) -> Path:
    """Write features as GeoJSON (see :func:`write_features`); the suffix must be .geojson/.json."""
    path = Path(path)
    if detect_format(path, for_writing=True) is not FieldFormat.GEOJSON:
        raise FieldFileError(f"{path.name}: write_geojson needs a .geojson or .json path")
    return write_features(features, path, crs=crs, from_crs=from_crs)


def field_features(field: Field) -> list[Item]:
    """A field as (geometry, properties) pairs in its planning CRS.

    The boundary carries the obstacles as holes when they are disjoint and inside (a valid
    polygon); otherwise each obstacle is its own feature with ``role: obstacle``.
    """
    props = {k: v for k, v in field.properties.items() if k not in _INTERNAL_KEYS}
    props = {"name": field.name, **props, "role": "boundary"}
    holed = Polygon(field.boundary.exterior, [o.exterior for o in field.obstacles])
    if not field.obstacles or (holed.is_valid and holed.area > 0):
        return [(holed, props)]
    items: list[Item] = [(field.boundary, props)]
    for k, obstacle in enumerate(field.obstacles):
        items.append((obstacle, {"name": f"{field.name}-obstacle-{k}", "role": "obstacle"}))
    return items


def write_fields(
    fields: Iterable[Field], path: str | Path, *, crs: CRS | str | int | None = None
) -> Path:
    """Write fields to one file, in ``crs`` (default: the first field's source CRS).

    An AgOpenGPS folder holds exactly one field.
    """
    path = Path(path)
    fields = list(fields)
    if not fields:
        raise InvalidInputError(f"no field to write to {path}")
    explicit = crs is not None
    target = parse_crs(crs, "--crs") if explicit else fields[0].source_crs
    target = _target_crs(path, target, explicit)
    items: list[Item] = []
    for f in fields:
        if f.crs is None and target is not None:
            raise CRSError(
                f"field {f.name!r} is in local metres (no CRS), so it cannot be written in "
                f"{target.to_string()}: write GeoJSON, GeoPackage, Shapefile, WKT or CSV "
                "without --crs"
            )
        to = target if target is not None else f.crs
        items.extend((transform_geometry(g, f.crs, to), p) for g, p in field_features(f))
    _write_items(items, path, target if target is not None else fields[0].crs)
    return path


def write_field(field: Field, path: str | Path, *, crs: CRS | str | int | None = None) -> Path:
    """Write one field (boundary and obstacles) in ``crs`` (default: its source CRS).

    The format follows the suffix; see the module docstring.

    Examples
    --------
    >>> write_field(field, "out/north.gpkg")  # doctest: +SKIP
    """
    return write_fields([field], path, crs=crs)
