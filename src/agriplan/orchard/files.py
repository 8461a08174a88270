"""Reading surveyed orchards and vineyards: row lines, or tree/post points, from GeoJSON or CSV.

GeoJSON (read with geopandas): LineString features are rows and Point features trees or posts.
Features are told apart by their labels (the ``type``, ``class``, ``class_string``,
``feature_type``, ``category`` and ``name`` properties) and row-id properties:

* mid-row lines (a label such as ``mid_row_line``, or a ``mid_row_line_id``) are left out;
* when some lines are marked as rows (a label ``row`` / ``vine_row``, or a row id such as
  ``vine_row_id``), only those are rows: drainage lines, paths and fences are left out;
  otherwise every other line is a row;
* a point is a tree or post unless its labels name something else (an entrance, a toilet).

When there are no row lines the posts are grouped into rows by a row property (``vine_row_id``,
``row``, ``row_id``, ...) or by row numbers inside an id such as ``ROW03POLE07``, and each group
is joined in order along its main direction. CSV: coordinate columns ``x``/``y`` (or
``easting``/``northing``) in metres, or ``lon``/``lat`` (``longitude``, ``long``, ``latitude``)
in degrees, and a row column (``row``, ``vine row``, ``row_id``) or row numbers inside an id such
as ``ROW03VINE07``. Lon/lat is projected to its UTM zone, as fields are.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from pyproj import CRS
from shapely.geometry import LineString, Point

from agriplan.errors import CRSError
from agriplan.orchard.layout import (
    InvalidLayoutError,
    OrchardLayout,
    bounds_around,
    check_dock_near,
)

__all__ = ["read_layout"]

_ROW_KEYS = ("vine_row_id", "row_id", "row", "vine row", "vine_row", "row number", "row_no")
_LON_KEYS = ("lon", "long", "longitude", "lng")
_LAT_KEYS = ("lat", "latitude")
_X_KEYS = ("x", "x_m", "easting", "east")
_Y_KEYS = ("y", "y_m", "northing", "north")
_ROW_IN_ID = re.compile(r"row[ _-]?0*(\d+)", re.IGNORECASE)
# Label properties, from the most general to the most specific.
_LABEL_KEYS = ("name", "category", "type", "feature_type", "class_string", "class")
_NAME_KEYS = ("name",)  # a name may mark a row or a post, but says nothing against it
_GENERIC = frozenset({"", "point", "points", "line", "feature", "marker", "none", "nan"})
_MID_ROW = re.compile(r"mid[ _-]?row", re.IGNORECASE)
_ROW_WORD = re.compile(r"(?<![a-z])rows?(?![a-z])", re.IGNORECASE)
_POST_WORD = re.compile(
    r"(?<![a-z])(pole|post|vine|tree|trunk|stake|plant)s?(?![a-z])", re.IGNORECASE
)


def read_layout(
    path: str | Path,
    *,
    dock_xy_m: tuple[float, float] | None = None,
    dock_xy: tuple[float, float] | None = None,
    crs: CRS | str | None = None,
    margin_m: float = 3.0,
    row_half_width_m: float = 0.1,
) -> OrchardLayout:
    """Read an orchard or vineyard layout.

    Parameters
    ----------
    path : str or Path
        A ``.geojson``/``.json`` or ``.csv`` file.
    dock_xy_m : tuple of float or None
        Dock position in the planning CRS, metres; default: beyond the start of the first row.
    dock_xy : tuple of float or None
        Dock position in the file's own CRS instead (lon, lat degrees for a lon/lat file), as
        the rows are given. At most one of ``dock_xy_m`` and ``dock_xy``.
    crs : pyproj.CRS, str or None
        CRS of a CSV's x/y columns (ignored for lon/lat and for GeoJSON, which carry their own).
    margin_m : float
        Free ground kept around the rows in the map, metres.
    row_half_width_m : float
        Half the width of a row (trellis, trunks), metres.

    Returns
    -------
    OrchardLayout
        In the planning CRS (the UTM zone for lon/lat input), ``source_crs`` set; its
        ``properties["left_out"]`` lists the labels of the lines and points that were not taken
        as rows or trees.

    Raises
    ------
    InvalidLayoutError
        Missing file, unknown format, no rows found, no coordinate columns, a dock farther than
        :data:`~agriplan.orchard.layout.MAX_DOCK_DISTANCE_M` from the rows.
    CRSError
        ``dock_xy`` is no position in the file's CRS (metres given for a lon/lat file).
    """
    path = Path(path)
    if dock_xy_m is not None and dock_xy is not None:
        raise InvalidLayoutError(
            "give the dock once: in the planning CRS (dock_xy_m) or in the file's CRS (dock_xy)"
        )
    if not path.exists():
        raise InvalidLayoutError(f"layout file {path} does not exist: check the path")
    suffix = path.suffix.lower()
    left_out: list[str] = []
    if suffix in (".geojson", ".json"):
        rows, trees, source = _read_geojson(path, left_out)
    elif suffix == ".csv":
        rows, trees, source = _read_csv(path, crs)
    else:
        raise InvalidLayoutError(
            f"layout file {path} has an unknown format {suffix!r}: give a .geojson or a .csv"
        )
    planning = None
    if source is not None:
        from agriplan.geo.crs import planning_crs_for, transform_geometry

        planning = planning_crs_for(source, shapely.union_all([*rows, *trees]))
        rows = [transform_geometry(r, source, planning) for r in rows]
        trees = [transform_geometry(t, source, planning) for t in trees]
    rows = [r for r in rows if r.length > 0]
    if not rows:
        raise InvalidLayoutError(f"layout file {path} holds no row of positive length")
    if dock_xy is not None:
        dock, frame = _dock_from_source(dock_xy, source, planning, path)
        given = f"{float(dock_xy[0]):.10g},{float(dock_xy[1]):.10g}"
        check_dock_near([*rows, *trees], dock, frame, given)
    elif dock_xy_m is not None:
        dock = (float(dock_xy_m[0]), float(dock_xy_m[1]))
        check_dock_near([*rows, *trees], dock, _frame_text(planning, None))
    else:
        dock = _default_dock(rows)
    return OrchardLayout(
        rows=tuple(rows),
        dock_xy_m=(float(dock[0]), float(dock[1])),
        bounds_m=bounds_around([*rows, *trees, Point(dock)], margin_m),
        trees=tuple(trees),
        row_half_width_m=row_half_width_m,
        crs=planning,
        source_crs=source,
        name=path.stem,
        properties={"file": str(path), "left_out": left_out},
    )


def _frame_text(planning: CRS | None, source: CRS | None) -> str:
    """How the dock's coordinates were read, for messages."""
    from agriplan.geo.crs import crs_label

    if source is not None:
        unit = "lon,lat degrees" if source.is_geographic else "x,y in its units"
        return f"in {crs_label(source)} ({unit}), the layout file's CRS"
    if planning is not None:
        return f"in {crs_label(planning)} metres, the planning CRS"
    return "in the layout file's x,y metres"


def _dock_from_source(
    xy: tuple[float, float], source: CRS | None, planning: CRS | None, path: Path
) -> tuple[tuple[float, float], str]:
    """The dock given in the file's CRS, in the planning CRS, and how it was read."""
    x, y = float(xy[0]), float(xy[1])
    frame = _frame_text(planning, source)
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InvalidLayoutError(f"the dock ({x!r}, {y!r}) must be finite numbers {frame}")
    if source is None or planning is None:
        return (x, y), frame
    if source.is_geographic and not (abs(x) <= 180 and abs(y) <= 90):
        raise CRSError(
            f"the dock {x:.10g},{y:.10g} is no position in {path.name}'s CRS: give it {frame}"
        )
    from agriplan.geo.crs import transform_geometry

    p = transform_geometry(Point(x, y), source, planning)
    if not (math.isfinite(p.x) and math.isfinite(p.y)):
        raise CRSError(
            f"the dock {x:.10g},{y:.10g} is no position in {path.name}'s CRS: give it {frame}"
        )
    return (float(p.x), float(p.y)), frame


def _default_dock(rows: list[LineString]) -> tuple[float, float]:
    """Two metres before the first row's start and half a spacing beside it."""
    lay = OrchardLayout(
        rows=tuple(rows),
        dock_xy_m=rows[0].coords[0],
        bounds_m=shapely.union_all(rows).buffer(1.0).bounds,
    )
    along = lay.row_direction
    across = np.array([along[1], -along[0]])
    mids = [float(np.asarray(r.centroid.coords)[0] @ across) for r in rows]
    first = rows[int(np.argmin(mids))]
    xy = np.asarray(first.coords, dtype=np.float64)[:, :2]
    start = xy[int(np.argmin(xy @ along))]
    half = lay.row_spacing_m / 2 if len(rows) > 1 else 1.0
    dock = start - along * 2.0 - across * half
    return float(dock[0]), float(dock[1])


def _labels(gdf: Any, keys: tuple[str, ...]) -> list[list[str]]:
    """Per feature, the lower-case values of its label properties that say something."""
    by_name = {str(c).lower(): c for c in gdf.columns}
    cols = [by_name[k] for k in keys if k in by_name]
    out: list[list[str]] = [[] for _ in range(len(gdf))]
    for c in cols:
        for i, v in enumerate(gdf[c].tolist()):
            text = "" if v is None or (isinstance(v, float) and math.isnan(v)) else str(v)
            text = text.strip().lower()
            if text not in _GENERIC:
                out[i].append(text)
    return out


def _has_value(gdf: Any, test: Any) -> np.ndarray:
    """Per feature: whether a column whose name passes ``test`` holds a value."""
    mask = np.zeros(len(gdf), dtype=bool)
    for c in gdf.columns:
        if c != "geometry" and test(str(c).lower()):
            mask |= gdf[c].notna().to_numpy()
    return mask


def _read_geojson(
    path: Path, left_out: list[str]
) -> tuple[list[LineString], list[Point], CRS | None]:
    import geopandas as gpd

    try:
        gdf = gpd.read_file(path)
    except Exception as err:  # pyogrio raises its own error types
        raise InvalidLayoutError(f"layout file {path} is not a readable GeoJSON ({err})") from err
    source = CRS.from_user_input(gdf.crs) if gdf.crs is not None else None
    gdf = gdf[gdf.geometry.notna()].reset_index(drop=True)
    labels = _labels(gdf, _LABEL_KEYS)
    described = _labels(gdf, tuple(k for k in _LABEL_KEYS if k not in _NAME_KEYS))
    kinds = gdf.geometry.geom_type.to_numpy()
    is_line = np.isin(kinds, ["LineString", "MultiLineString"])
    mid = np.array([any(_MID_ROW.search(t) for t in ls) for ls in labels], dtype=bool)
    mid |= _has_value(gdf, lambda c: _MID_ROW.search(c) is not None)
    marked = np.array([any(_ROW_WORD.search(t) for t in ls) for ls in labels], dtype=bool)
    marked |= _has_value(gdf, lambda c: c in _ROW_KEYS)
    candidates = is_line & ~mid
    row_mask = candidates & marked if (candidates & marked).any() else candidates
    is_point = kinds == "Point"
    post = np.array([any(_POST_WORD.search(t) for t in ls) for ls in labels], dtype=bool)
    post |= _has_value(gdf, lambda c: _POST_WORD.search(c) is not None and c not in _ROW_KEYS)
    tree_mask = is_point & (post | np.array([not d for d in described], dtype=bool))
    for i in np.flatnonzero((is_line & ~row_mask) | (is_point & ~tree_mask)):
        kind = "line" if is_line[i] else "point"
        left_out.append(f"{kind} {_what(gdf.iloc[i], described[i] or labels[i])}")
    lines = []
    for g in gdf.geometry[row_mask]:
        lines.extend([g] if g.geom_type == "LineString" else list(g.geoms))
    points = list(gdf.geometry[tree_mask])
    if lines:
        return [LineString(np.asarray(g.coords)[:, :2]) for g in lines], points, source
    if not points:
        n_mid = int((is_line & mid).sum())
        if n_mid:
            raise InvalidLayoutError(
                f"layout file {path} holds only mid-row lines ({n_mid} LineStrings marked "
                "mid_row, the centres of the gaps between rows), which are left out: give a file "
                "of the rows themselves (row LineStrings, or tree/post Points with a row property)"
            )
        raise InvalidLayoutError(
            f"layout file {path} has neither row lines nor tree/post points: give LineString rows "
            "or Point features with a row property"
        )
    sub = gdf[tree_mask]
    xy = np.column_stack([sub.geometry.x.to_numpy(), sub.geometry.y.to_numpy()])
    row_key: Any = next((c for c in gdf.columns if str(c).lower() in _ROW_KEYS), None)
    if row_key is not None and sub[row_key].notna().all():
        ids = sub[row_key].astype(str).to_numpy()
    else:
        ids = _ids_with_rows(sub)
        if ids is None:
            raise InvalidLayoutError(
                f"layout file {path} has points but no row property to group them by: add one "
                f"of {list(_ROW_KEYS)} (or ids like ROW03POLE07)"
            )
    return _rows_from_points(xy, ids, path), points, source


def _what(feature: Any, labels: list[str]) -> str:
    """A short name for a left-out feature: its most specific label, or its first id column."""
    if labels:
        return labels[-1]
    for key, value in feature.items():
        if (
            key != "geometry"
            and value is not None
            and not (isinstance(value, float) and math.isnan(value))
        ):
            return str(key)
    return "unlabelled"


def _ids_with_rows(df: Any) -> np.ndarray | None:
    """Row numbers read from the first column whose every value is an id like ROW03VINE07."""
    for c in df.columns:
        if c == "geometry":
            continue
        found = df[c].astype(str).str.extract(_ROW_IN_ID, expand=False)
        if found.notna().all():
            return found.to_numpy()
    return None


def _rows_from_points(xy: np.ndarray, row_ids: np.ndarray, path: Path) -> list[LineString]:
    """Join each row's points in order along the row's main direction (an SVD fit)."""
    rows = []
    for rid in sorted(set(row_ids), key=_natural):
        pts = xy[row_ids == rid]
        if len(pts) < 2:
            continue
        centred = pts - pts.mean(axis=0)
        _, _, vt = np.linalg.svd(centred, full_matrices=False)
        order = np.argsort(centred @ vt[0], kind="stable")
        rows.append(LineString(pts[order]))
    if not rows:
        raise InvalidLayoutError(f"layout file {path}: no row has two or more points")
    return rows


def _natural(text: str) -> tuple[Any, ...]:
    return tuple(int(t) if t.isdigit() else t for t in re.split(r"(\d+)", text))


def _read_csv(
    path: Path, crs: CRS | str | None
) -> tuple[list[LineString], list[Point], CRS | None]:
    import pandas as pd

    try:
        df = pd.read_csv(path, encoding="utf-8-sig")
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as err:
        raise InvalidLayoutError(f"layout file {path} is not a readable CSV ({err})") from err
    cols = {str(c).strip().lower(): c for c in df.columns}

    def pick(keys: tuple[str, ...]) -> Any:
        return next((cols[k] for k in keys if k in cols), None)

    source: CRS | None
    lon, lat, x, y = pick(_LON_KEYS), pick(_LAT_KEYS), pick(_X_KEYS), pick(_Y_KEYS)
    if lon is not None and lat is not None:
        from agriplan.geo.crs import WGS84

        xc, yc, source = lon, lat, WGS84
    elif x is not None and y is not None:
        from agriplan.geo.crs import parse_crs

        xc, yc, source = x, y, parse_crs(crs, "crs") if crs is not None else None
    else:
        raise InvalidLayoutError(
            f"layout file {path} needs coordinate columns lon/lat (degrees) or x/y (metres); it "
            f"has {list(df.columns)}"
        )
    try:
        xy = df[[xc, yc]].to_numpy(dtype=np.float64)
    except ValueError as err:
        raise InvalidLayoutError(
            f"layout file {path}: coordinates must be numbers ({err})"
        ) from err
    if not np.isfinite(xy).all():
        raise InvalidLayoutError(f"layout file {path} has empty or non-numeric coordinates")
    if source is not None and source.is_geographic:
        from agriplan.geo.crs import check_coordinates

        check_coordinates(
            (xy[:, 0].min(), xy[:, 1].min(), xy[:, 0].max(), xy[:, 1].max()),
            source,
            f"layout file {path}",
        )
    row_col = pick(_ROW_KEYS)
    if row_col is not None:
        ids = df[row_col].astype(str).to_numpy()
    else:
        ids = _ids_with_rows(df)
        if ids is None:
            raise InvalidLayoutError(
                f"layout file {path} has no row column ({list(_ROW_KEYS)}) and no ids like "
                "ROW03VINE07 to group its points into rows"
            )
    points = [Point(float(a), float(b)) for a, b in xy if math.isfinite(a)]
    return _rows_from_points(xy, ids, path), points, source
