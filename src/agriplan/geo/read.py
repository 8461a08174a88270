"""Reading fields from files: every parcel of a file, or one chosen by index, id or attribute.

GIS formats are read by GDAL through pyogrio; Fields2Cover GML, WKT, CSV and AgOpenGPS folders
by the small readers in :mod:`agriplan.geo.gml`, :mod:`agriplan.geo.text` and
:mod:`agriplan.geo.agopengps`. Every reader returns :class:`~agriplan.geo.formats.Layer` values;
this module turns them into validated, projected :class:`~agriplan.geo.field.Field` values.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

from pyproj import CRS
from shapely.geometry import Polygon

from agriplan.errors import FieldFileError, InvalidFieldError, InvalidInputError
from agriplan.geo.crs import (
    WGS84,
    check_coordinates,
    looks_like_lonlat,
    looks_swapped,
    parse_crs,
)
from agriplan.geo.field import Field
from agriplan.geo.formats import FieldFormat, Layer, Record, detect_format
from agriplan.geo.validate import (
    GeometryRepairWarning,
    area_unit,
    field_from_polygon,
    polygon_parts,
    prepare_polygon,
)

__all__ = [
    "CROP_KEYS",
    "ID_KEYS",
    "LOCAL_CRS_NAMES",
    "REGISTER_ID_KEYS",
    "FieldSelectionError",
    "id_property",
    "property_key",
    "read_field",
    "read_fields",
    "read_layers",
    "select_fields",
]

LOCAL_CRS_NAMES = frozenset({"local", "none"})
"""``crs=`` values that mean: the coordinates are local metres, no CRS, no projection."""

ID_KEYS = ("id", "src_index", "fid", "name", "Name")
"""Properties ``id=`` matches: the first of these the file has (then the field name)."""
REGISTER_ID_KEYS = ("Marknr", "FS_KENNUNG", "GEO_ID", "parcel_id", "field_id")
"""Register identifiers ``id=`` matches in a file with none of :data:`ID_KEYS` (the Danish
``Marknr``, the Austrian ``FS_KENNUNG`` and ``GEO_ID``), whatever their case. They do not
name the fields: a farm's field number repeats across farms."""
CROP_KEYS = ("crop", "crop_name", "Afgroede", "gewas", "SNAR_BEZEICHNUNG")
"""Properties that hold a parcel's crop in the registers read here, whatever their case."""


_INTERNAL = ("source_file", "source_format", "feature_index", "crs_origin")


class FieldSelectionError(InvalidInputError):
    """A file holds several fields (or none match) and the selection does not pick one."""


def _gdal_layers(path: Path, fmt: FieldFormat) -> list[Layer]:
    import pyogrio
    from pyogrio.errors import DataLayerError, DataSourceError, FieldError, GeometryError

    errors = (DataSourceError, DataLayerError, FieldError, GeometryError, RuntimeError, OSError)
    try:
        listed = pyogrio.list_layers(path)
    except errors as err:
        raise FieldFileError(
            f"cannot read {path} as {fmt.value} ({_gdal_message(err)}): the file is damaged, "
            "truncated or not of that format; check it opens in a GIS or export it again"
        ) from err
    layers: list[Layer] = []
    for name, _geom_type in listed:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                frame = pyogrio.read_dataframe(
                    path, layer=name, fid_as_index=fmt is FieldFormat.GEOJSON
                )
        except errors as err:
            raise FieldFileError(
                f"cannot read layer {name!r} of {path} ({_gdal_message(err)}): the file is "
                "damaged or truncated; export it again"
            ) from err
        crs = frame.crs
        names_crs, has_ids = _geojson_meta(path) if fmt is FieldFormat.GEOJSON else (True, False)
        if not names_crs:
            crs = None
        if fmt is FieldFormat.KML:
            crs = WGS84
        if has_ids and "id" not in frame.columns:
            frame["id"] = frame.index.to_numpy()  # GDAL turns a numeric feature "id" into the FID
        columns = [c for c in frame.columns if c != frame.geometry.name]
        records = []
        for geometry, row in zip(
            frame.geometry.values, frame[columns].itertuples(index=False), strict=True
        ):
            props = {c: _plain(v) for c, v in zip(columns, row, strict=True)}
            if fmt is FieldFormat.KML:
                props = {k: v for k, v in props.items() if k not in _KML_DEFAULT_KEYS}
                if "Name" in props and "name" not in props:
                    props["name"] = props.pop("Name")
            records.append(Record(geometry, props))
        layers.append(Layer(tuple(records), CRS.from_user_input(crs) if crs else None, str(name)))
    return layers


def _gdal_message(err: BaseException) -> str:
    return " ".join(str(err).split())[:200]


def _geojson_meta(path: Path) -> tuple[bool, bool]:
    """Whether a GeoJSON document names a CRS (top-level ``crs``) and gives feature ids."""
    import json

    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False, False
    if not isinstance(doc, dict):
        return False, False
    features = doc.get("features", [doc])
    has_ids = isinstance(features, list) and any(
        isinstance(f, dict) and "id" in f for f in features
    )
    return "crs" in doc, has_ids


_KML_DEFAULT_KEYS = (
    "id", "description", "timestamp", "begin", "end", "altitudeMode", "tessellate", "extrude",
    "visibility", "drawOrder", "icon",
)  # fmt: skip


def _plain(value: Any) -> Any:
    """A JSON-friendly Python value from what pandas gives (numpy scalars, NaN, timestamps)."""
    import pandas as pd

    if value is None or (not isinstance(value, list | dict | tuple) and pd.isna(value)):
        return None
    if hasattr(value, "item") and not isinstance(value, str | bytes):
        try:
            value = value.item()
        except (ValueError, AttributeError):
            pass
    if isinstance(value, float) and math.isnan(value):
        return None
    if hasattr(value, "isoformat"):
        return value.isoformat()
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    return value


def _readers() -> dict[FieldFormat, Callable[[Path], list[Layer]]]:
    from agriplan.geo import agopengps, gml, text

    return {
        FieldFormat.GEOJSON: lambda p: _gdal_layers(p, FieldFormat.GEOJSON),
        FieldFormat.KML: lambda p: _gdal_layers(p, FieldFormat.KML),
        FieldFormat.SHAPEFILE: lambda p: _gdal_layers(p, FieldFormat.SHAPEFILE),
        FieldFormat.GEOPACKAGE: lambda p: _gdal_layers(p, FieldFormat.GEOPACKAGE),
        FieldFormat.WKT: text.read_wkt_layer,
        FieldFormat.CSV: text.read_csv_layer,
        FieldFormat.GML: gml.read_gml_layers,
        FieldFormat.AGOPENGPS: agopengps.read_agopengps_layer,
    }


def read_layers(path: str | Path) -> tuple[FieldFormat, list[Layer]]:
    """Read the raw features of a field file (source CRS, no validation) and its format."""
    path = Path(path)
    fmt = detect_format(path)
    if fmt is FieldFormat.AGOPENGPS and path.is_file():
        path = path.parent
    layers = _readers()[fmt](path)
    return fmt, layers


def _is_obstacle(props: Mapping[str, Any]) -> bool:
    return str(props.get("role") or "").strip().lower() == "obstacle"


def _id_key(records: list[Record]) -> str | None:
    for key in ID_KEYS:
        if any(r.properties.get(key) not in (None, "") for r in records):
            return key
    return None


def property_key(properties: Iterable[Mapping[str, Any]], keys: tuple[str, ...]) -> str | None:
    """The property name (as the file spells it) of the first of ``keys``, compared without
    regard to case, that one of the fields' ``properties`` has a value for; None otherwise."""
    properties = list(properties)
    for wanted in keys:
        for props in properties:
            for name, value in props.items():
                if name.casefold() == wanted.casefold() and value not in (None, ""):
                    return name
    return None


def id_property(properties: Iterable[Mapping[str, Any]]) -> str | None:
    """The property ``id=`` matches in fields with these ``properties``: the first of
    :data:`ID_KEYS` they have, else a register identifier (:data:`REGISTER_ID_KEYS`)."""
    properties = list(properties)
    key = _id_key([Record(None, dict(p)) for p in properties])
    return key if key is not None else property_key(properties, REGISTER_ID_KEYS)


def _selection_key(fields: list[Field]) -> str | None:
    return id_property(f.properties for f in fields)


def _text(value: Any) -> str:
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    return str(value).strip()


def _resolve_crs(layer: Layer, user_crs: CRS | None, path: Path, bounds: tuple) -> tuple[CRS, str]:
    if layer.crs is not None:
        if user_crs is not None and user_crs != layer.crs:
            warnings.warn(
                f"{path.name} names its CRS ({layer.crs.to_string()}); "
                f"--crs {user_crs.to_string()} is only used for files that name none",
                UserWarning,
                stacklevel=3,
            )
        return layer.crs, "named by the file"
    if user_crs is not None:
        return user_crs, "given with --crs"
    if looks_swapped(bounds):
        check_coordinates(bounds, WGS84, path.name)  # raises, naming the swap
    if looks_like_lonlat(bounds):
        return WGS84, "assumed: the file names none and its coordinates fit lon/lat"
    minx, miny, maxx, maxy = bounds
    raise FieldFileError(
        f"{path.name} names no coordinate reference system and its coordinates "
        f"(x {minx:.10g}..{maxx:.10g}, y {miny:.10g}..{maxy:.10g}) are not lon/lat degrees: "
        "pass the CRS they are in with --crs (crs=...), e.g. --crs EPSG:25832"
    )


def _layer_fields(
    layer: Layer,
    *,
    path: Path,
    fmt: FieldFormat,
    user_crs: CRS | None,
    repair: bool,
    multi_layer: bool,
    local: bool = False,
) -> list[Field]:
    records = [r for r in layer.records if r.geometry is not None and not r.geometry.is_empty]
    parcels: list[tuple[Polygon, dict[str, Any], str]] = []
    obstacles: list[tuple[Polygon, str]] = []
    parcel_records = [r for r in records if not _is_obstacle(r.properties)]
    id_key = _id_key(parcel_records)
    stem = path.name.split(".")[0] if path.is_file() else path.name
    if multi_layer and layer.name:
        stem = f"{stem}-{layer.name}"
    skipped: dict[str, int] = {}
    for i, record in enumerate(records):
        parts = polygon_parts(record.geometry)
        if not parts:
            kind = getattr(record.geometry, "geom_type", "feature without geometry")
            if _is_obstacle(record.properties):
                raise InvalidFieldError(
                    f"obstacle feature {i} of {path.name} is a {kind}, "
                    "not a polygon: draw obstacles as polygons (buffer a pylon point by its "
                    "radius, a ditch line by half its width)"
                )
            skipped[kind] = skipped.get(kind, 0) + 1
            continue
        if _is_obstacle(record.properties):
            for k, part in enumerate(parts):
                obstacles.append((part, f"obstacle feature {i}{f' part {k}' if k else ''}"))
            continue
        base = _field_name(stem, record.properties, id_key, i, len(parcel_records))
        for k, part in enumerate(parts):
            props = dict(record.properties)
            props.update(source_file=str(path), source_format=fmt.value, feature_index=i)
            name = base
            if len(parts) > 1:
                props["part"] = k
                name = f"{base}.{k}"
            parcels.append((part, props, name))
    if not parcels:
        return []
    if skipped:
        listed = ", ".join(f"{n} {kind}" for kind, n in sorted(skipped.items()))
        warnings.warn(
            f"{path.name}: ignored {listed} feature(s); only polygons are fields or obstacles",
            UserWarning,
            stacklevel=3,
        )
    bounds = _bounds([p for p, _, _ in parcels] + [o for o, _ in obstacles])
    source_crs: CRS | None
    if local and layer.crs is None:
        source_crs, crs_origin = None, "given with --crs local"
    else:
        if local and layer.crs is not None:
            warnings.warn(
                f"{path.name} names its CRS ({layer.crs.to_string()}); --crs local is only "
                "used for files that name none",
                UserWarning,
                stacklevel=3,
            )
        source_crs, crs_origin = _resolve_crs(layer, user_crs, path, bounds)
        check_coordinates(bounds, source_crs, path.name)

    prepared: list[tuple[Polygon, dict[str, Any], str]] = []
    unit = area_unit(source_crs)
    for polygon, props, name in parcels:
        polygon, note = prepare_polygon(
            polygon,
            f"boundary of field {name!r} (feature {props['feature_index']} of {path.name})",
            repair=repair,
            unit=unit,
        )
        if note:
            props["repair"] = note
            warnings.warn(note, GeometryRepairWarning, stacklevel=3)
        props["crs_origin"] = crs_origin
        prepared.append((polygon, props, name))
    assigned: list[list[Polygon]] = [[] for _ in prepared]
    shells = [Polygon(p.exterior) for p, _, _ in prepared]
    for obstacle, label in obstacles:
        obstacle, note = prepare_polygon(
            obstacle, f"{label} of {path.name}", repair=repair, unit=unit
        )
        if note:
            warnings.warn(note, GeometryRepairWarning, stacklevel=3)
        overlaps = [shell.intersection(obstacle).area for shell in shells]
        best = max(range(len(shells)), key=overlaps.__getitem__)
        if overlaps[best] <= 1e-9 * obstacle.area:
            c = obstacle.representative_point()
            raise InvalidFieldError(
                f"{label} of {path.name} lies outside every field boundary "
                f"(near ({c.x:.8g}, {c.y:.8g})): move it inside its field or remove it"
            )
        assigned[best].append(obstacle)
    return [
        field_from_polygon(
            polygon, crs=source_crs, obstacles=assigned[k], name=name, properties=props
        )
        for k, (polygon, props, name) in enumerate(prepared)
    ]


def _field_name(stem: str, props: Mapping[str, Any], key: str | None, i: int, n: int) -> str:
    value = props.get(key) if key else None
    if key in ("name", "Name") and value not in (None, ""):
        return _text(value)
    if n == 1:
        return stem
    return f"{stem}-{_text(value)}" if value not in (None, "") else f"{stem}-{i}"


def _bounds(polygons: list[Polygon]) -> tuple[float, float, float, float]:
    boxes = [p.bounds for p in polygons]
    return (
        min(b[0] for b in boxes),
        min(b[1] for b in boxes),
        max(b[2] for b in boxes),
        max(b[3] for b in boxes),
    )


def read_fields(
    path: str | Path, *, crs: CRS | str | int | None = None, repair: bool = False
) -> list[Field]:
    """Read every field (parcel) of a file.

    Each polygon feature is a field (each part of a multi-part feature its own field, with a
    ``part`` property); a feature whose property ``role`` is ``obstacle`` is an obstacle of the
    field it lies in; holes are obstacles too. Geometry is validated, then projected: lon/lat to
    the UTM zone of each field, a metric projected CRS kept.

    Parameters
    ----------
    path : str or Path
        A field file or AgOpenGPS folder (formats: :mod:`agriplan.geo.formats`).
    crs : pyproj.CRS, str, int or None
        The CRS to assume when the file names none (WKT, CSV, a Shapefile without .prj, GeoJSON
        without a ``crs`` member). Without it such a file is taken as lon/lat when its
        coordinates fit, and refused otherwise. ``"local"`` reads the coordinates as local
        metres (no CRS, no projection), as for synthetic test fields.
    repair : bool
        Fix invalid polygons with shapely's ``make_valid``; what changed is reported as a
        :class:`~agriplan.geo.validate.GeometryRepairWarning` and in ``properties["repair"]``.

    Returns
    -------
    list of Field
        In file order. ``Field.properties`` holds the feature's attributes plus ``source_file``,
        ``source_format`` and ``feature_index``.

    Raises
    ------
    FieldFileError
        Missing, unreadable, truncated or unknown file; no polygon in it; no CRS where one is
        needed.
    InvalidFieldError, CRSError
        Invalid geometry or coordinates that do not fit the CRS.

    Examples
    --------
    >>> fields = read_fields("examples/fields/dk_parcels.geojson")  # doctest: +SKIP
    """
    path = Path(path)
    local = isinstance(crs, str) and crs.strip().lower() in LOCAL_CRS_NAMES
    user_crs = None if local else parse_crs(crs, "--crs")
    fmt, layers = read_layers(path)
    fields: list[Field] = []
    for layer in layers:
        fields.extend(
            _layer_fields(
                layer,
                path=path,
                fmt=fmt,
                user_crs=user_crs,
                repair=repair,
                multi_layer=len(layers) > 1,
                local=local,
            )
        )
    if not fields:
        kinds = sorted(
            {r.geometry.geom_type for layer in layers for r in layer.records if r.geometry}
        )
        found = f"only {', '.join(kinds)} geometries" if kinds else "no geometry at all"
        raise FieldFileError(
            f"{path} holds no polygon ({found}): a field file needs at least one polygon "
            "feature (a field boundary)"
        )
    return fields


def _describe_choices(fields: list[Field]) -> str:
    key = _selection_key(fields)
    shown = []
    for k, f in enumerate(fields[:5]):
        label = f"{k}"
        if key:
            label += f" ({key}={_text(f.properties.get(key))})"
        shown.append(label)
    more = f", ... ({len(fields)} in all)" if len(fields) > 5 else ""
    id_hint = f"--id <{key}>" if key else "--id <name>"
    return (
        f"choose one with --index 0..{len(fields) - 1}, {id_hint} or --where key=value "
        f"(index=, id=, where= in Python); indices: {', '.join(shown)}{more}"
    )


def _select(
    fields: list[Field],
    label: str,
    *,
    index: int | None,
    id: str | int | None,
    where: Mapping[str, Any] | None,
) -> list[tuple[int, Field]]:
    chosen = list(enumerate(fields))
    if index is not None:
        if isinstance(index, bool) or not isinstance(index, int):
            raise FieldSelectionError(f"index must be a whole number, got {index!r}")
        if not -len(fields) <= index < len(fields):
            raise FieldSelectionError(
                f"index {index} is out of range: {label} holds {len(fields)} field(s), "
                f"indices 0..{len(fields) - 1}"
            )
        chosen = [(index % len(fields), fields[index])]
    if id is not None:
        wanted = _text(id)
        key = _selection_key(fields)
        chosen = [
            (k, f)
            for k, f in chosen
            if (key is not None and _text(f.properties.get(key)) == wanted) or f.name == wanted
        ]
        if not chosen:
            raise FieldSelectionError(
                f"no field of {label} has id {wanted!r} (matched against "
                f"{'property ' + repr(key) if key else 'the field names'}): "
                + _describe_choices(fields)
            )
    for asked, value in (where or {}).items():
        every = sorted({k for f in fields for k in f.properties})  # internal ones match too
        key = next((k for k in every if k == asked), None) or next(
            (k for k in every if k.casefold() == str(asked).casefold()), None
        )
        if key is None:
            names = [k for k in every if k not in _INTERNAL]
            raise FieldSelectionError(
                f"no field of {label} has a property {asked!r}: properties are {names}"
            )
        wanted = _text(value).casefold()
        before = chosen
        chosen = [(k, f) for k, f in chosen if _text(f.properties.get(key)).casefold() == wanted]
        if not chosen:
            values = sorted({_text(f.properties.get(key)) for _, f in before})
            listed = ", ".join(repr(v) for v in values[:10]) + (" ..." if len(values) > 10 else "")
            raise FieldSelectionError(
                f"no field of {label} has {key}={value!r}: values there are {listed}"
            )
    return chosen


def select_fields(
    fields: list[Field],
    *,
    index: int | None = None,
    id: str | int | None = None,
    where: Mapping[str, Any] | None = None,
    label: str = "the file",
) -> list[tuple[int, Field]]:
    """The (position, field) pairs that match the selectors of :func:`read_field` (any count).

    Raises
    ------
    FieldSelectionError
        When nothing matches; the message lists the choices.
    """
    return _select(fields, label, index=index, id=id, where=where)


def read_field(
    path: str | Path,
    *,
    index: int | None = None,
    id: str | int | None = None,
    where: Mapping[str, Any] | None = None,
    crs: CRS | str | int | None = None,
    repair: bool = False,
) -> Field:
    """Read exactly one field from a file.

    A file with one parcel needs no selector. Otherwise choose by ``index`` (0-based, file
    order), by ``id`` (compared as text with the first of the properties ``id``, ``src_index``,
    ``fid``, ``name``, ``Name`` the file has, or with the field name such as
    ``dk_parcels-3``; in a file with none of them, a register identifier of
    :data:`REGISTER_ID_KEYS`), or by ``where`` (every key equal to its value, keys and values
    compared without regard to case). Selectors combine.

    Parameters
    ----------
    path, crs, repair
        As for :func:`read_fields`.
    index : int, optional
        Position of the field in the file (0-based).
    id : str or int, optional
        Identifier of the field (see above).
    where : mapping, optional
        Attribute filter, e.g. ``{"crop": "winter wheat"}``.

    Raises
    ------
    FieldSelectionError
        No field or several fields match; the message lists how to choose.

    Examples
    --------
    >>> read_field("examples/fields/dk_parcels.geojson", id=3).name  # doctest: +SKIP
    'dk_parcels-3'
    """
    path = Path(path)
    fields = read_fields(path, crs=crs, repair=repair)
    chosen = _select(fields, path.name, index=index, id=id, where=where)
    if len(chosen) == 1:
        return chosen[0][1]
    if len(chosen) == len(fields):
        raise FieldSelectionError(
            f"{path.name} holds {len(fields)} fields: " + _describe_choices(fields)
        )
    matched = ", ".join(f"{k} ({f.name})" for k, f in chosen[:10])
    raise FieldSelectionError(
        f"{len(chosen)} fields of {path.name} match (indices {matched}"
        f"{' ...' if len(chosen) > 10 else ''}): narrow it with --index, --id or more --where"
    )
