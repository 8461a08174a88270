"""The seed's orchard route: each row on its left, on its right, then the next gap's centre.

Reading (C) as DESIGN.md gives it: from the dock the robot passes the first row on its left
side (``x - side``), turns beyond the row end (``y = ymax + turn``), passes the row on its right
side (``x + side``), turns beyond the other end (``y = ymin - turn``) and drives up the centre of
the gap to the next row, and so on; the passes alternate up and down so that each step changes
only x or only y. For the seed's map (tree lines at x = 6n, y 6..30, dock (1, 1)) this gives
X = [1 5 5 7 7 9 9 11 11 ...], Y = [1 5 31 31 5 5 31 31 5 ...].

Any layout works: the rows are taken in a frame where they run along the local y axis, ordered
from the row nearest the dock, and starting at the row end nearest the dock. Each row's own end
points are used, so rows of different lengths and slightly skewed rows are followed.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from agriplan.mission.route import Route
from agriplan.orchard.layout import InvalidLayoutError, OrchardLayout

__all__ = ["DEFAULT_SIDE_OFFSET_M", "DEFAULT_TURN_OFFSET_M", "MAX_ROW_SKEW_DEG", "row_route"]

DEFAULT_SIDE_OFFSET_M = 1.0
"""Distance of a side pass from the row line, metres (the seed's one cell)."""
DEFAULT_TURN_OFFSET_M = 1.0
"""How far beyond a row end the robot turns, metres (the seed's one cell)."""
MAX_ROW_SKEW_DEG = 30.0
"""How far a row's direction may differ from the rows' mean direction, degrees."""


def row_route(
    layout: OrchardLayout,
    *,
    side_offset_m: float | None = None,
    turn_offset_m: float = DEFAULT_TURN_OFFSET_M,
    last_gap: bool = True,
) -> Route:
    """The seed's route over a layout, starting at the dock.

    Parameters
    ----------
    layout : OrchardLayout
        Rows and dock.
    side_offset_m : float or None
        Distance of the left and right passes from each row line, metres (> 0); default the
        seed's 1 m, or a quarter of the row spacing when that is less.
    turn_offset_m : float
        How far beyond each row end the passes reach, metres (>= 0).
    last_gap : bool
        Also drive the centre of the strip beyond the last row (half a row spacing out) when it
        lies inside the mapped area, as the seed's map does.

    Returns
    -------
    Route
        Points in metres: the dock first, then two points per pass (start, end). Legs along a
        row are working; the first leg (from the dock) and the turns between passes are not.

    Raises
    ------
    InvalidLayoutError
        Bad offsets, a row more than :data:`MAX_ROW_SKEW_DEG` off the rows' mean direction (the
        route needs near-parallel rows), or a route point outside the mapped area.

    Examples
    --------
    >>> from agriplan.orchard.paper import paper_layout
    >>> r = row_route(paper_layout())
    >>> r.points_m[:5].astype(int).tolist()
    [[1, 1], [5, 5], [5, 31], [7, 31], [7, 5]]
    """
    if side_offset_m is None:
        spacing = layout.row_spacing_m
        side_offset_m = min(DEFAULT_SIDE_OFFSET_M, spacing / 4) if spacing > 0 else 1.0
    if not (math.isfinite(side_offset_m) and side_offset_m > 0):
        raise InvalidLayoutError(f"side_offset_m must be > 0 metres, got {side_offset_m!r}")
    spacing = layout.row_spacing_m
    if spacing > 0 and side_offset_m >= spacing / 2:
        raise InvalidLayoutError(
            f"side_offset_m {side_offset_m:g} m puts the side passes at or past the gap centre "
            f"(rows {spacing:g} m apart): use less than {spacing / 2:g} m"
        )
    if not (math.isfinite(turn_offset_m) and turn_offset_m >= 0):
        raise InvalidLayoutError(f"turn_offset_m must be >= 0 metres, got {turn_offset_m!r}")
    along = layout.row_direction
    _check_parallel(layout, along)
    across = np.array([along[1], -along[0]])
    dock = np.asarray(layout.dock_xy_m, dtype=np.float64)

    # Each row as (bottom, top) end points in the local frame (u across, v along).
    ends = []
    for row in layout.rows:
        xy = np.asarray(row.coords, dtype=np.float64)[:, :2]
        u = xy @ across
        v = xy @ along
        lo, hi = int(np.argmin(v)), int(np.argmax(v))
        ends.append(((u[lo], v[lo]), (u[hi], v[hi])))
    order = sorted(range(len(ends)), key=lambda i: (ends[i][0][0] + ends[i][1][0]) / 2)
    ends = [ends[i] for i in order]
    du, dv = float(dock @ across), float(dock @ along)
    mean_u = [(b[0] + t[0]) / 2 for b, t in ends]
    nearer_last = abs(du - mean_u[-1]) < abs(du - mean_u[0])
    if (len(ends) > 1 and nearer_last) or (len(ends) == 1 and du > mean_u[0]):
        ends = [((-b[0], b[1]), (-t[0], t[1])) for b, t in reversed(ends)]
        across = -across
        du = -du
    v_mid = np.mean([(b[1] + t[1]) / 2 for b, t in ends])
    if dv > v_mid:
        ends = [((t[0], -t[1]), (b[0], -b[1])) for b, t in ends]
        along = -along
        dv = -dv

    s, t = side_offset_m, turn_offset_m
    passes: list[tuple[tuple[float, float], tuple[float, float]]] = []
    for i, (bot, top) in enumerate(ends):
        passes.append(((bot[0] - s, bot[1] - t), (top[0] - s, top[1] + t)))
        passes.append(((bot[0] + s, bot[1] - t), (top[0] + s, top[1] + t)))
        if i + 1 < len(ends):
            nb, nt = ends[i + 1]
            passes.append(
                (
                    ((bot[0] + nb[0]) / 2, min(bot[1], nb[1]) - t),
                    ((top[0] + nt[0]) / 2, max(top[1], nt[1]) + t),
                )
            )
        elif last_gap and len(ends) > 1:
            half = (mean_u[-1] - mean_u[0]) / (len(ends) - 1) / 2
            half = abs(half)
            passes.append(((bot[0] + half, bot[1] - t), (top[0] + half, top[1] + t)))

    to_world = np.stack([across, along])  # local (u, v) -> world: u * across + v * along
    points_local: list[tuple[float, float]] = [(du, dv)]
    working: list[bool] = []
    for k, (p_lo, p_hi) in enumerate(passes):
        a, b = (p_lo, p_hi) if k % 2 == 0 else (p_hi, p_lo)
        working.append(False)
        points_local.append(a)
        working.append(True)
        points_local.append(b)
    pts = np.asarray(points_local, dtype=np.float64) @ to_world
    pts = _clean(pts)
    inside = _inside(pts, layout.bounds_m)
    if last_gap and not inside[-2:].all() and len(ends) > 1:
        pts, working = pts[:-2], working[:-2]
        inside = inside[:-2]
    if not inside.all():
        bad = pts[~inside][0]
        box = ", ".join(f"{v:.2f}" for v in layout.bounds_m)
        raise InvalidLayoutError(
            f"the route point ({bad[0]:.2f}, {bad[1]:.2f}) m lies outside the mapped area "
            f"({box}) m: widen the bounds or reduce side/turn offsets"
        )
    return Route(pts, np.asarray(working, dtype=bool), crs=layout.crs, name=f"{layout.name} rows")


def _check_parallel(layout: OrchardLayout, along: npt.NDArray[np.float64]) -> None:
    """Refuse a row that runs across the others: the route passes each row along its length."""
    mean = math.degrees(math.atan2(along[1], along[0])) % 180.0
    for i, row in enumerate(layout.rows):
        xy = np.asarray(row.coords, dtype=np.float64)[:, :2]
        d = xy[-1] - xy[0]
        if not np.hypot(*d) > 0:
            continue
        angle = math.degrees(math.atan2(d[1], d[0])) % 180.0
        skew = abs((angle - mean + 90.0) % 180.0 - 90.0)
        if skew > MAX_ROW_SKEW_DEG:
            raise InvalidLayoutError(
                f"row {i} (from {xy[0, 0]:.2f}, {xy[0, 1]:.2f} m, {row.length:.1f} m long) runs at "
                f"{angle:.0f} degrees while the rows run at {mean:.0f} degrees (counter-clockwise "
                "from east): the row route needs near-parallel rows; remove that line from the "
                "layout if it is no row (a drainage line, a path, a fence)"
            )


def _clean(pts: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Round away float noise from the frame change (below a micrometre)."""
    r = np.round(pts, 6)
    return np.where(np.abs(r - pts) < 1e-9, r, pts)


def _inside(
    pts: npt.NDArray[np.float64], bounds: tuple[float, float, float, float]
) -> npt.NDArray[np.bool_]:
    xmin, ymin, xmax, ymax = bounds
    return (pts[:, 0] >= xmin) & (pts[:, 0] <= xmax) & (pts[:, 1] >= ymin) & (pts[:, 1] <= ymax)
