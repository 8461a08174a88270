"""Cost regions: a patch of the map whose cells get another cost (mud, a slope, a fallen branch).

Used for terrain when an orchard is rasterised and for the cost changes scheduled during a
mission. Polygons cover the cells whose centre lies inside; lines and points the cells they
touch.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry.base import BaseGeometry

from agriplan.errors import InvalidInputError
from agriplan.grid import CostMap

__all__ = ["CostRegion", "InvalidRegionError", "cells_in", "check_on_map", "with_regions"]


class InvalidRegionError(InvalidInputError):
    """A cost region (geometry, cost) is not usable."""


@dataclass(frozen=True)
class CostRegion:
    """A patch of terrain with its own cost: mud, a slope, a fallen branch.

    Attributes
    ----------
    geometry : shapely geometry
        Polygon (cells whose centre lies inside) or line/point (cells it touches), metres.
    add_cost : float or None
        Added to the cell cost (>= 0, ``inf`` blocks).
    set_cost : float or None
        Replaces the cell cost (> 0, ``inf`` blocks). Exactly one of the two is given.
    name : str
        A label for figures.
    """

    geometry: BaseGeometry
    add_cost: float | None = None
    set_cost: float | None = None
    name: str = "region"

    def __post_init__(self) -> None:
        if not isinstance(self.geometry, BaseGeometry) or self.geometry.is_empty:
            raise InvalidRegionError(
                f"cost region {self.name!r} needs a non-empty shapely geometry"
            )
        if (self.add_cost is None) == (self.set_cost is None):
            raise InvalidRegionError(
                f"cost region {self.name!r}: give exactly one of add_cost or set_cost"
            )
        if self.add_cost is not None and not (self.add_cost >= 0 and not math.isnan(self.add_cost)):
            raise InvalidRegionError(
                f"cost region {self.name!r}: add_cost must be >= 0 (inf blocks), "
                f"got {self.add_cost!r}"
            )
        if self.set_cost is not None and not (self.set_cost > 0 and not math.isnan(self.set_cost)):
            raise InvalidRegionError(
                f"cost region {self.name!r}: set_cost must be > 0 (inf blocks), "
                f"got {self.set_cost!r}"
            )

    def apply(
        self, cost: npt.NDArray[np.float64], cells: npt.NDArray[np.int64]
    ) -> npt.NDArray[np.float64]:
        """The new costs of ``cells`` (k, 2) given the current ``cost[y, x]`` array."""
        old = cost[cells[:, 1], cells[:, 0]]
        if self.set_cost is not None:
            return np.full(old.shape, float(self.set_cost))
        return old + float(self.add_cost)  # type: ignore[arg-type]


def cells_in(costmap: CostMap, geometry: BaseGeometry) -> npt.NDArray[np.int64]:
    """Cells (k, 2) of (x, y) that a geometry covers.

    Polygons cover the cells whose centre lies inside (or, for a polygon smaller than a cell,
    the cells it touches); lines and points cover the cells they touch.
    """
    h, w = costmap.cost.shape
    cs = float(costmap.cell_size_m)
    ox, oy = (float(v) for v in costmap.origin_xy_m)
    gx0, gy0, gx1, gy1 = geometry.bounds
    x0 = max(math.floor((gx0 - ox) / cs) - 1, 0)
    y0 = max(math.floor((gy0 - oy) / cs) - 1, 0)
    x1 = min(math.floor((gx1 - ox) / cs) + 1, w - 1)
    y1 = min(math.floor((gy1 - oy) / cs) + 1, h - 1)
    if x0 > x1 or y0 > y1:
        return np.empty((0, 2), dtype=np.int64)
    gx, gy = np.meshgrid(np.arange(x0, x1 + 1), np.arange(y0, y1 + 1))
    xs, ys = gx.ravel(), gy.ravel()
    cx = ox + (xs + 0.5) * cs
    cy = oy + (ys + 0.5) * cs
    shapely.prepare(geometry)
    if geometry.geom_type in ("Polygon", "MultiPolygon"):
        mask = shapely.contains_xy(geometry, cx, cy)
        if not mask.any():
            mask = _touches(geometry, xs, ys, ox, oy, cs, 0.0)
    else:
        mask = _touches(geometry, xs, ys, ox, oy, cs, 0.0)
    return np.column_stack([xs[mask], ys[mask]]).astype(np.int64)


def check_on_map(
    costmap: CostMap, regions: Sequence[CostRegion], what: str = "cost region", hint: str = ""
) -> None:
    """Check that every region covers at least one cell of the map.

    Parameters
    ----------
    costmap : CostMap
        The map, metres.
    regions : sequence of CostRegion
        The regions to check.
    what : str
        What the regions are, for the message (``"scheduled change"``).
    hint : str
        How the coordinates were read, appended to the message (``"read in EPSG:4326 ..."``).

    Raises
    ------
    InvalidRegionError
        A region lies wholly outside the map (or between cell centres of no cell); the message
        gives its bounds and the map's, in metres.
    """
    ox, oy = (float(v) for v in costmap.origin_xy_m)
    cs = float(costmap.cell_size_m)
    h, w = costmap.cost.shape
    for region in regions:
        if len(cells_in(costmap, region.geometry)):
            continue
        gx0, gy0, gx1, gy1 = region.geometry.bounds
        raise InvalidRegionError(
            f"{what} {region.name!r} covers no cell of the map: it spans x {gx0:.2f}..{gx1:.2f}, "
            f"y {gy0:.2f}..{gy1:.2f} m, the map x {ox:.2f}..{ox + w * cs:.2f}, "
            f"y {oy:.2f}..{oy + h * cs:.2f} m{' (' + hint + ')' if hint else ''}; "
            "give its coordinates inside the map"
        )


def with_regions(costmap: CostMap, regions: Sequence[CostRegion]) -> CostMap:
    """A copy of ``costmap`` with each region's cost applied to the cells it covers, in order.

    Parameters
    ----------
    costmap : CostMap
        The map; its origin and cell size (metres) stay.
    regions : sequence of CostRegion
        Applied one after the other (a later ``add`` adds to an earlier ``set``).

    Returns
    -------
    CostMap
        The edited map (the input is unchanged).
    """
    cost = np.array(costmap.cost, dtype=np.float64)
    for region in regions:
        cells = cells_in(costmap, region.geometry)
        if len(cells):
            cost[cells[:, 1], cells[:, 0]] = region.apply(cost, cells)
    return CostMap(cost, origin_xy_m=costmap.origin_xy_m, cell_size_m=costmap.cell_size_m)


def _touches(
    geometry: BaseGeometry,
    xs: npt.NDArray[np.int64],
    ys: npt.NDArray[np.int64],
    ox: float,
    oy: float,
    cs: float,
    radius: float,
) -> npt.NDArray[np.bool_]:
    boxes = shapely.box(ox + xs * cs, oy + ys * cs, ox + (xs + 1) * cs, oy + (ys + 1) * cs)
    if radius > 0:
        return shapely.dwithin(boxes, geometry, radius)
    return shapely.intersects(boxes, geometry)
