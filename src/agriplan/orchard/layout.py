"""Orchard layouts: tree rows as lines, the trees or posts on them, a dock, the mapped area.

A layout is a value: row centre lines (shapely LineStrings, metres, in a planning CRS or local
metres), optional tree/post points, the dock position and the rectangle the map covers. Layouts
come from :func:`generated_layout` (a regular block of rows), from a surveyed file
(:mod:`agriplan.orchard.files`) or the seed's map (:func:`agriplan.orchard.paper.paper_layout`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import numpy.typing as npt
import shapely
from pyproj import CRS
from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry

from agriplan.errors import InvalidInputError

__all__ = [
    "MAX_DOCK_DISTANCE_M",
    "InvalidLayoutError",
    "OrchardLayout",
    "bounds_around",
    "check_dock_near",
    "generated_layout",
]

Bounds = tuple[float, float, float, float]

DEFAULT_MARGIN_M = 4.0
"""Free ground kept around the rows when a layout's bounds are not given, metres."""
MAX_DOCK_DISTANCE_M = 100.0
"""How far beyond the rows' bounding box a dock may stand (the map grows to hold it), metres."""


class InvalidLayoutError(InvalidInputError):
    """An orchard layout (rows, spacing, dock, bounds) is not usable."""


@dataclass(frozen=True)
class OrchardLayout:
    """Tree rows, the dock and the mapped rectangle.

    Attributes
    ----------
    rows : tuple of shapely.LineString
        Row centre lines, metres; trees (or the trellis) stand along them.
    dock_xy_m : tuple of float
        Docking-station position (x, y), metres.
    bounds_m : tuple of float
        The mapped rectangle (xmin, ymin, xmax, ymax), metres; it holds rows and dock.
    trees : tuple of shapely.Point
        Individual trees, vines or posts, metres (may be empty: the rows are then solid lines).
    row_half_width_m : float
        Half the width of the canopy or trellis around each row line, metres (>= 0).
    crs : pyproj.CRS or None
        The planning CRS of the coordinates; None for local metres.
    source_crs : pyproj.CRS or None
        The CRS of the file the layout was read from (None for generated layouts).
    name : str
        A label for reports.
    properties : dict
        Anything read with the layout (file name, row ids).
    """

    rows: tuple[LineString, ...]
    dock_xy_m: tuple[float, float]
    bounds_m: tuple[float, float, float, float]
    trees: tuple[Point, ...] = ()
    row_half_width_m: float = 0.0
    crs: CRS | None = None
    source_crs: CRS | None = None
    name: str = "orchard"
    properties: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)

    def __post_init__(self) -> None:
        if not self.rows:
            raise InvalidLayoutError("an orchard layout needs at least one row: give rows >= 1")
        for i, row in enumerate(self.rows):
            if not isinstance(row, LineString) or row.is_empty or row.length <= 0:
                raise InvalidLayoutError(
                    f"row {i} is not a line of positive length ({row!r}): give each row as a "
                    "LineString of two or more distinct points"
                )
        xmin, ymin, xmax, ymax = (float(v) for v in self.bounds_m)
        if (
            not all(math.isfinite(v) for v in (xmin, ymin, xmax, ymax))
            or xmin >= xmax
            or ymin >= ymax
        ):
            raise InvalidLayoutError(
                f"layout bounds {self.bounds_m} are not a rectangle: "
                "give xmin < xmax and ymin < ymax"
            )
        dx, dy = (float(v) for v in self.dock_xy_m)
        if not (xmin <= dx <= xmax and ymin <= dy <= ymax):
            box = ", ".join(f"{v:.2f}" for v in (xmin, ymin, xmax, ymax))
            raise InvalidLayoutError(
                f"the dock ({dx:.2f}, {dy:.2f}) m lies outside the mapped area ({box}) m: "
                "move the dock inside or widen the bounds"
            )
        if not (math.isfinite(self.row_half_width_m) and self.row_half_width_m >= 0):
            raise InvalidLayoutError(
                f"row_half_width_m must be >= 0 metres, got {self.row_half_width_m!r}"
            )

    @property
    def row_direction(self) -> npt.NDArray[np.float64]:
        """Mean unit direction (x, y) of the rows, towards increasing y (x for rows along x)."""
        total = np.zeros(2)
        for row in self.rows:
            xy = np.asarray(row.coords, dtype=np.float64)
            d = xy[-1] - xy[0]
            if d[1] < 0 or (d[1] == 0 and d[0] < 0):
                d = -d
            total += d
        return total / float(np.hypot(*total))

    @property
    def row_spacing_m(self) -> float:
        """Median distance between neighbouring rows, metres (0 for a single row)."""
        if len(self.rows) < 2:
            return 0.0
        d = self.row_direction
        normal = np.array([d[1], -d[0]])
        across = np.sort([float(np.asarray(r.centroid.coords)[0] @ normal) for r in self.rows])
        return float(np.median(np.diff(across)))

    @property
    def total_row_length_m(self) -> float:
        """Summed length of all rows, metres."""
        return float(sum(r.length for r in self.rows))

    def with_dock(self, dock_xy_m: tuple[float, float]) -> OrchardLayout:
        """A copy with another dock position (validated again)."""
        return replace(self, dock_xy_m=(float(dock_xy_m[0]), float(dock_xy_m[1])))


def generated_layout(
    rows: int,
    row_length_m: float,
    row_spacing_m: float,
    *,
    tree_spacing_m: float = 0.0,
    orientation_rad: float = math.pi / 2,
    origin_xy_m: tuple[float, float] = (0.0, 0.0),
    dock_xy_m: tuple[float, float] | None = None,
    margin_m: float = DEFAULT_MARGIN_M,
    row_half_width_m: float = 0.0,
    name: str = "orchard",
) -> OrchardLayout:
    """A regular block of parallel rows.

    Parameters
    ----------
    rows : int
        Number of rows (>= 1).
    row_length_m : float
        Length of each row, metres (> 0).
    row_spacing_m : float
        Distance between neighbouring row lines, metres (> 0).
    tree_spacing_m : float
        Distance between trees along a row, metres; 0 leaves the rows as solid lines.
    orientation_rad : float
        Direction of the rows, radians counter-clockwise from east (pi/2: rows along y).
    origin_xy_m : tuple of float
        Start of the first row, metres; further rows lie to the right of the row direction.
    dock_xy_m : tuple of float or None
        Dock position, metres; default: ``margin_m / 2`` before and beside the first row's start.
    margin_m : float
        Free ground around the rows inside the map, metres (> 0).
    row_half_width_m : float
        Half the canopy width around each row line, metres.
    name : str
        A label.

    Returns
    -------
    OrchardLayout

    Examples
    --------
    >>> lay = generated_layout(3, 20.0, 4.0)
    >>> len(lay.rows), lay.row_spacing_m
    (3, 4.0)
    """
    if isinstance(rows, bool) or not isinstance(rows, int | np.integer) or rows < 1:
        raise InvalidLayoutError(f"rows must be a whole number >= 1, got {rows!r}")
    for label, value in (
        ("row_length_m", row_length_m),
        ("row_spacing_m", row_spacing_m),
        ("margin_m", margin_m),
    ):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise InvalidLayoutError(f"{label} must be a positive number of metres, got {value!r}")
    if not (math.isfinite(tree_spacing_m) and tree_spacing_m >= 0):
        raise InvalidLayoutError(f"tree_spacing_m must be >= 0 metres, got {tree_spacing_m!r}")
    if not math.isfinite(orientation_rad):
        raise InvalidLayoutError(f"orientation must be a finite angle, got {orientation_rad!r}")
    along = np.array([math.cos(orientation_rad), math.sin(orientation_rad)])
    along[np.abs(along) < 1e-15] = 0.0
    right = np.array([along[1], -along[0]])
    o = np.asarray(origin_xy_m, dtype=np.float64)
    lines = []
    trees: list[Point] = []
    for i in range(int(rows)):
        a = o + right * (i * row_spacing_m)
        b = a + along * row_length_m
        lines.append(LineString([tuple(a), tuple(b)]))
        if tree_spacing_m > 0:
            n = math.floor(row_length_m / tree_spacing_m + 1e-9)
            for k in range(n + 1):
                trees.append(Point(*(a + along * (k * tree_spacing_m))))
    if dock_xy_m is None:
        dock = o - along * (margin_m / 2) - right * (margin_m / 2)
        dock_xy_m = (float(dock[0]), float(dock[1]))
    else:
        check_dock_near([*lines, *trees], dock_xy_m, "in the orchard's local metres")
    return OrchardLayout(
        rows=tuple(lines),
        dock_xy_m=(float(dock_xy_m[0]), float(dock_xy_m[1])),
        bounds_m=bounds_around([*lines, Point(dock_xy_m)], margin_m),
        trees=tuple(trees),
        row_half_width_m=row_half_width_m,
        name=name,
    )


def bounds_around(geometries: Sequence[BaseGeometry], margin_m: float) -> Bounds:
    """The bounding box (xmin, ymin, xmax, ymax) of ``geometries`` grown by ``margin_m`` metres."""
    xmin, ymin, xmax, ymax = shapely.union_all(list(geometries)).bounds
    return (xmin - margin_m, ymin - margin_m, xmax + margin_m, ymax + margin_m)


def check_dock_near(
    geometries: Sequence[BaseGeometry],
    dock_xy_m: Sequence[float],
    frame: str,
    given: str | None = None,
) -> None:
    """Check that a dock lies within :data:`MAX_DOCK_DISTANCE_M` of the rows' bounding box.

    Parameters
    ----------
    geometries : sequence of shapely geometries
        Rows and trees, metres.
    dock_xy_m : sequence of float
        The dock (x, y), metres, in the same frame.
    frame : str
        How the dock was to be given (``"in EPSG:4326 (lon,lat degrees), ..."``), for the
        message.
    given : str or None
        The dock as the user wrote it, for the message (default: ``dock_xy_m``).

    Raises
    ------
    InvalidLayoutError
        The dock is not finite or lies farther away; the message says ``frame``.
    """
    dx, dy = (float(v) for v in dock_xy_m)
    xmin, ymin, xmax, ymax = shapely.union_all(list(geometries)).bounds
    if not (math.isfinite(dx) and math.isfinite(dy)):
        raise InvalidLayoutError(f"the dock ({dx!r}, {dy!r}) must be finite numbers {frame}")
    away = math.hypot(max(xmin - dx, 0.0, dx - xmax), max(ymin - dy, 0.0, dy - ymax))
    if away > MAX_DOCK_DISTANCE_M:
        shown = given if given is not None else f"({dx:.2f}, {dy:.2f}) m"
        raise InvalidLayoutError(
            f"the dock {shown} lies {away:.0f} m from the rows, outside the map "
            f"(rows {xmin:.2f}..{xmax:.2f}, {ymin:.2f}..{ymax:.2f} m, and "
            f"{MAX_DOCK_DISTANCE_M:.0f} m around them): give the dock {frame}"
        )
