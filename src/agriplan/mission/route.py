"""Routes a mission drives: an ordered list of points, each leg working or not.

A route comes from the orchard rows (:func:`agriplan.orchard.route.row_route`), from a CSV of
waypoints (:func:`route_from_csv`) or from a coverage plan's GeoJSON
(:func:`route_from_geojson`). Between consecutive points the simulator drives the shortest grid
path, so the points need not be neighbours.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
from pyproj import CRS

from agriplan.errors import InvalidInputError

__all__ = ["InvalidRouteError", "Route", "route_from_csv", "route_from_geojson"]


class InvalidRouteError(InvalidInputError):
    """A route (points, leg flags, route file) is not usable."""


@dataclass(frozen=True, eq=False)
class Route:
    """An ordered list of waypoints.

    Attributes
    ----------
    points_m : numpy.ndarray
        Shape (n, 2) float64, waypoints (x, y) in metres, in driving order (n >= 1).
    working : numpy.ndarray
        Shape (n - 1,) bool: whether the leg from point i to point i + 1 does work (a row pass,
        a coverage track) or only moves (a turn, a transfer).
    crs : pyproj.CRS or None
        The CRS of the points; None for local metres.
    name : str
        A label.
    """

    points_m: npt.NDArray[np.float64]
    working: npt.NDArray[np.bool_]
    crs: CRS | None = None
    name: str = "route"

    def __post_init__(self) -> None:
        pts = np.asarray(self.points_m, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 1:
            raise InvalidRouteError(
                f"route points must be an (n, 2) array of x, y metres with n >= 1, "
                f"got shape {pts.shape}"
            )
        if not np.isfinite(pts).all():
            raise InvalidRouteError("route points must be finite numbers: remove empty or NaN rows")
        work = np.asarray(self.working, dtype=bool)
        if work.shape != (pts.shape[0] - 1,):
            raise InvalidRouteError(
                f"working must have one flag per leg ({pts.shape[0] - 1}), got shape {work.shape}"
            )
        pts.setflags(write=False)
        work.setflags(write=False)
        object.__setattr__(self, "points_m", pts)
        object.__setattr__(self, "working", work)

    def __len__(self) -> int:
        return int(self.points_m.shape[0])

    @property
    def length_m(self) -> float:
        """Straight-line length through the points, metres."""
        if len(self) < 2:
            return 0.0
        return float(np.hypot(*np.diff(self.points_m, axis=0).T).sum())

    @classmethod
    def from_points(
        cls,
        points_m: npt.ArrayLike,
        *,
        working: bool = True,
        name: str = "route",
        crs: CRS | None = None,
    ) -> Route:
        """A route through ``points_m`` with every leg ``working``."""
        pts = np.asarray(points_m, dtype=np.float64)
        n = pts.shape[0] if pts.ndim == 2 else 0
        return cls(pts, np.full(max(n - 1, 0), working, dtype=bool), crs=crs, name=name)


_X_NAMES = ("x", "x_m", "easting", "e")
_Y_NAMES = ("y", "y_m", "northing", "n")


def route_from_csv(
    path: str | Path, *, source_crs: CRS | None = None, crs: CRS | None = None
) -> Route:
    """Read waypoints from a CSV with columns ``x`` and ``y``, optional ``working``/``tool_on``.

    Column names are matched case-insensitively (``x``/``easting``, ``y``/``northing``); a
    ``working`` or ``tool_on`` column (1/0, true/false) flags the leg that starts at that row,
    so the waypoints :func:`agriplan.coverage.export.plan_to_csv` writes drive as planned.
    ``x, y`` are metres of the route's frame; lon/lat degrees (the waypoints of a plan on a
    lon/lat field file) are projected from ``source_crs`` (that file's CRS) to ``crs``.

    Raises
    ------
    InvalidRouteError
        The file is missing, has no x/y columns, holds non-numbers, or lon/lat degrees given
        without the CRS to project them to.
    """
    import pandas as pd

    path = Path(path)
    try:
        df = pd.read_csv(path)
    except FileNotFoundError:
        raise InvalidRouteError(f"route file {path} does not exist: check the path") from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as err:
        raise InvalidRouteError(f"route file {path} is not a readable CSV ({err})") from err
    cols = {str(c).strip().lower(): c for c in df.columns}
    xc = next((cols[n] for n in _X_NAMES if n in cols), None)
    yc = next((cols[n] for n in _Y_NAMES if n in cols), None)
    if xc is None or yc is None:
        raise InvalidRouteError(
            f"route file {path} needs columns x and y (metres); it has {list(df.columns)}"
        )
    try:
        pts = df[[xc, yc]].to_numpy(dtype=np.float64)
    except ValueError as err:
        raise InvalidRouteError(f"route file {path}: x and y must be numbers ({err})") from err
    if not np.isfinite(pts).all() or len(pts) == 0:
        raise InvalidRouteError(f"route file {path} has empty or non-numeric x/y values")
    flag_col = next((cols[n] for n in ("working", "tool_on") if n in cols), None)
    if flag_col is not None:
        flags = np.array([_is_on(v) for v in df[flag_col]], dtype=bool)[:-1]
    else:
        flags = np.ones(len(pts) - 1, dtype=bool)
    if _looks_like_degrees(pts):
        if source_crs is None or not source_crs.is_geographic or crs is None:
            raise InvalidRouteError(
                f"route file {path} holds lon/lat degrees, not metres: give the lon/lat field "
                "it was planned on (--field) so they are projected, or write them in metres"
            )
        from pyproj import Transformer

        t = Transformer.from_crs(source_crs, crs, always_xy=True)
        pts = np.column_stack(t.transform(pts[:, 0], pts[:, 1]))
    return Route(pts, flags, name=path.stem)


def _looks_like_degrees(pts: np.ndarray) -> bool:
    """Whether x, y look like lon/lat degrees of a field (a span under a degree)."""
    x, y = pts[:, 0], pts[:, 1]
    inside = bool((np.abs(x) <= 180).all() and (np.abs(y) <= 90).all())
    return (
        inside
        and float(np.ptp(x)) < 1.0
        and float(np.ptp(y)) < 1.0
        and float(np.abs(x).max()) > 1.0
    )


def _is_on(value: object) -> bool:
    """A ``tool_on`` value as read from a file: true, 1 (1.0) or "true"/"1"/"yes" is on."""
    if isinstance(value, str):
        return value.strip().lower() in ("true", "1", "1.0", "yes")
    try:
        return float(value) == 1.0  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return False


def _segment_flags(seg: object) -> list[bool]:
    """Working flag per segment: ``tool_on`` if present, else ``type == "work"``, else True."""
    import pandas as pd

    df = pd.DataFrame(seg)
    n = len(df)
    if "tool_on" in df.columns:
        # JSON booleans (read as bool, or as 1.0 / 0.0 where other features lack them) or text
        return [_is_on(v) for v in df["tool_on"]]
    if "type" in df.columns:
        return (df["type"].astype(str).str.lower() == "work").tolist()
    return [True] * n


def route_from_geojson(path: str | Path, *, crs: CRS | None = None) -> Route:
    """Read a coverage plan's GeoJSON as a route.

    The features with ``kind == "segment"`` are taken in the order of their ``order`` property
    (as :func:`agriplan.coverage.export.plan_to_geojson` writes them); the vertices of each
    segment become waypoints. A leg is working when its segment has ``tool_on`` true (or
    ``type == "work"``); a gap between one segment's end and the next one's start is a
    non-working leg (the simulator finds the move on the grid). Geographic lon/lat is projected
    to ``crs`` (default: the UTM zone of the plan).

    Raises
    ------
    InvalidRouteError
        The file is unreadable or holds no ``segment`` features with an ``order``.
    """
    import geopandas as gpd

    from agriplan.geo.crs import planning_crs_for, transform_geometry

    path = Path(path)
    if not path.exists():
        raise InvalidRouteError(f"route file {path} does not exist: check the path")
    try:
        gdf = gpd.read_file(path)
    except Exception as err:  # pyogrio raises its own error types
        raise InvalidRouteError(f"route file {path} is not a readable GeoJSON ({err})") from err
    if "kind" not in gdf.columns or "order" not in gdf.columns:
        raise InvalidRouteError(
            f"route file {path} is not a coverage plan: it needs features with properties "
            "'kind' = 'segment' and 'order'"
        )
    seg = gdf[gdf["kind"].astype(str) == "segment"].copy()
    if seg.empty:
        raise InvalidRouteError(f"route file {path} has no features with kind = 'segment'")
    try:
        seg["order"] = seg["order"].astype(float)
    except (TypeError, ValueError) as err:
        raise InvalidRouteError(f"route file {path}: 'order' must be a number ({err})") from err
    seg = seg.sort_values("order", kind="stable")
    geoms = list(seg.geometry)
    source = CRS.from_user_input(gdf.crs) if gdf.crs is not None else None
    target = crs
    if source is not None and target is None:
        import shapely

        target = planning_crs_for(source, shapely.union_all(geoms))
    if source is not None and target is not None:
        geoms = [transform_geometry(g, source, target) for g in geoms]
    flags = _segment_flags(seg)
    points: list[tuple[float, float]] = []
    working: list[bool] = []
    for g, work in zip(geoms, flags, strict=True):
        if g is None or g.is_empty or g.geom_type not in ("LineString", "MultiLineString"):
            continue
        parts = [g] if g.geom_type == "LineString" else list(g.geoms)
        for part in parts:
            xy = [(float(c[0]), float(c[1])) for c in part.coords]
            if not points:
                points.append(xy[0])
            elif math.dist(xy[0], points[-1]) > 1e-9:
                working.append(False)  # a gap between segments: the grid planner bridges it
                points.append(xy[0])
            for p in xy[1:]:
                if math.dist(p, points[-1]) > 0:
                    working.append(work)
                    points.append(p)
    if not points:
        raise InvalidRouteError(f"route file {path} has no line geometry in its segments")
    return Route(np.asarray(points), np.asarray(working, dtype=bool), crs=target, name=path.stem)
