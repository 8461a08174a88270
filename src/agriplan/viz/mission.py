"""Figures of missions: the map with rows, cost regions, route, returns and resumes; the battery
over time; an animated GIF (matplotlib's PillowWriter); the seed's return cases.

Every function draws with matplotlib's object API and writes a file when given a path; none
changes global state (the backend is the caller's business).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from agriplan.mission.events import EventKind
from agriplan.mission.results import MissionResult, SegmentKind
from agriplan.viz._files import make_folder, save_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from agriplan.grid import CostMap
    from agriplan.mission.regions import CostRegion
    from agriplan.orchard.layout import OrchardLayout
    from agriplan.orchard.paper import PaperCaseResult

__all__ = ["animate_mission", "plot_battery", "plot_map", "plot_mission", "plot_paper_case"]

_COLOURS = {
    SegmentKind.WORK: "#2e7d32",
    SegmentKind.MOVE: "#9e9d24",
    SegmentKind.RETURN: "#c62828",
    SegmentKind.RESUME: "#1565c0",
    SegmentKind.HOME: "#ef6c00",
}


def _figure(figsize: tuple[float, float]) -> tuple[Figure, Axes]:
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.add_subplot()


def _extent(costmap: CostMap) -> tuple[float, float, float, float]:
    ox, oy = costmap.origin_xy_m
    cs = costmap.cell_size_m
    return (ox, ox + costmap.width * cs, oy, oy + costmap.height * cs)


def plot_map(
    ax: Axes,
    costmap: CostMap,
    *,
    layout: OrchardLayout | None = None,
    regions: Sequence[CostRegion] = (),
) -> None:
    """Draw the cost map (grey by cost, black impassable), the rows and the cost regions.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw; axes in metres (the map's planning frame).
    costmap : CostMap
        The grid, ``cost[y, x]``; ``inf`` is drawn dark brown.
    layout : OrchardLayout, optional
        Rows (lines) and trees (dots) drawn over the map.
    regions : sequence of CostRegion
        Terrain or scheduled patches, drawn translucent and labelled by name (for a legend).
    """
    from matplotlib.colors import ListedColormap

    cost = np.array(costmap.cost, dtype=float)
    finite = np.isfinite(cost)
    shown = np.where(finite, cost, np.nan)
    hi = float(np.nanmax(shown)) if finite.any() else 1.0
    cmap = ListedColormap(["#ffffff", "#eeeeee", "#dddddd", "#c8c8c8", "#b0b0b0"])
    ax.imshow(
        shown,
        origin="lower",
        extent=_extent(costmap),
        cmap=cmap,
        vmin=1.0,
        vmax=max(hi, 1.0 + 1e-9),
        interpolation="nearest",
    )
    blocked = np.where(finite, np.nan, 1.0)
    ax.imshow(
        blocked,
        origin="lower",
        extent=_extent(costmap),
        cmap=ListedColormap(["#3e2723"]),
        interpolation="nearest",
    )
    if layout is not None:
        for row in layout.rows:
            xy = np.asarray(row.coords)
            ax.plot(xy[:, 0], xy[:, 1], color="#1b5e20", lw=1.5, alpha=0.8)
        if layout.trees:
            t = np.array([(p.x, p.y) for p in layout.trees])
            ax.plot(t[:, 0], t[:, 1], "o", color="#33691e", ms=2.5)
    named: set[str] = set()
    for region in regions:
        geoms = getattr(region.geometry, "geoms", [region.geometry])
        for g in geoms:
            if g.geom_type == "Polygon":
                xy = np.asarray(g.exterior.coords)
                label = None if region.name in named else region.name
                named.add(region.name)
                ax.fill(xy[:, 0], xy[:, 1], color="#8d6e63", alpha=0.3, lw=0, label=label)
    ax.set_aspect("equal")
    ax.ticklabel_format(useOffset=False, style="plain")
    # Projected coordinates have six or seven digits: few ticks, slanted, so labels never touch.
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(nbins=5))
    ax.yaxis.set_major_locator(MaxNLocator(nbins=6))
    ax.tick_params(axis="x", labelrotation=30)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _cells_xy(costmap: CostMap, cells: np.ndarray) -> np.ndarray:
    ox, oy = costmap.origin_xy_m
    cs = costmap.cell_size_m
    return np.column_stack([ox + (cells[:, 0] + 0.5) * cs, oy + (cells[:, 1] + 0.5) * cs])


def plot_mission(
    result: MissionResult,
    costmap: CostMap,
    *,
    layout: OrchardLayout | None = None,
    regions: Sequence[CostRegion] = (),
    path: str | Path | None = None,
    title: str | None = None,
) -> Figure:
    """The map with the route (dashed), each stretch driven by kind, the dock and stored points.

    Parameters
    ----------
    result : MissionResult
        What :func:`agriplan.mission.simulate_mission` returned.
    costmap : CostMap
        The map the mission ran on (metres).
    layout : OrchardLayout, optional
        Rows and trees to draw.
    regions : sequence of CostRegion
        Cost regions to draw (terrain, scheduled changes).
    path : str or pathlib.Path, optional
        Write the figure here (.png, .svg, .pdf or .jpg; the folder is created).
    title : str, optional
        Default: metres driven, dock trips and whether the robot got home.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = _figure((10, 5.5))
    plot_map(ax, costmap, layout=layout, regions=regions)
    pts = result.route.points_m
    ax.plot(pts[:, 0], pts[:, 1], "--", color="#757575", lw=0.8, label="route")
    seen: set[SegmentKind] = set()
    for seg in result.segments:
        xy = _cells_xy(costmap, seg.cells)
        lw = 1.0 if seg.kind in (SegmentKind.WORK, SegmentKind.MOVE) else 1.8
        ax.plot(
            xy[:, 0],
            xy[:, 1],
            color=_COLOURS[seg.kind],
            lw=lw,
            label=None if seg.kind in seen else str(seg.kind),
        )
        seen.add(seg.kind)
    low = [(e.x_m, e.y_m) for e in result.events if e.kind is EventKind.LOW_BATTERY]
    if low:
        lo = np.asarray(low)
        ax.plot(lo[:, 0], lo[:, 1], "X", color="#c62828", ms=8, label="low battery (stored point)")
    ax.plot(*result.dock_xy_m, "s", color="#000000", ms=8, label="dock")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, framealpha=0.9)
    m = result.metrics
    ax.set_title(
        title
        or (
            f"{m.distance_total_m:.0f} m driven, {m.dock_trips} dock trips, "
            f"{'STRANDED' if m.stranded else 'home'}"
        )
    )
    if path is not None:
        save_figure(fig, path, dpi=120)
    return fig


def plot_battery(result: MissionResult, *, path: str | Path | None = None) -> Figure:
    """State of charge (%) over mission time (minutes), with the dock events marked.

    Low-battery signals are dashed red lines, a stranding a black line. ``path`` as in
    :func:`plot_mission`.
    """
    fig, ax = _figure((8, 3.5))
    t_min = result.t_s / 60.0
    ax.plot(t_min, 100.0 * result.energy_wh / result.capacity_wh, color="#1565c0", lw=1.2)
    for e in result.events:
        if e.kind is EventKind.LOW_BATTERY:
            ax.axvline(e.t_s / 60.0, color="#c62828", lw=0.8, ls="--")
        elif e.kind is EventKind.STRANDED:
            ax.axvline(e.t_s / 60.0, color="#000000", lw=1.5)
    ax.set_xlabel("mission time (min)")
    ax.set_ylabel("battery (%)")
    ax.set_ylim(0, 105)
    ax.grid(alpha=0.3)
    if path is not None:
        save_figure(fig, path, dpi=120)
    return fig


def animate_mission(
    result: MissionResult,
    costmap: CostMap,
    path: str | Path,
    *,
    layout: OrchardLayout | None = None,
    frames: int = 60,
    fps: int = 12,
) -> Path:
    """Write an animated GIF of the robot's trajectory (matplotlib's PillowWriter).

    Parameters
    ----------
    result, costmap, layout :
        As in :func:`plot_mission`.
    path : str or pathlib.Path
        The GIF to write (its folder is created).
    frames : int
        Frames sampled evenly over the trajectory (at most one per logged sample).
    fps : int
        Frames per second of the animation.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    from matplotlib.animation import PillowWriter

    fig, ax = _figure((7, 5))
    plot_map(ax, costmap, layout=layout)
    (trail,) = ax.plot([], [], color="#2e7d32", lw=1.0)
    (robot,) = ax.plot([], [], "o", color="#c62828", ms=6)
    ax.plot(*result.dock_xy_m, "s", color="#000000", ms=7)
    label = ax.set_title("")
    n = len(result.t_s)
    idx = np.unique(np.linspace(0, n - 1, max(2, min(frames, n))).astype(int))
    writer = PillowWriter(fps=fps)
    path = Path(path)
    make_folder(path.parent, "folder")
    with writer.saving(fig, str(path), dpi=80):
        for i in idx:
            trail.set_data(result.xy_m[: i + 1, 0], result.xy_m[: i + 1, 1])
            robot.set_data([result.xy_m[i, 0]], [result.xy_m[i, 1]])
            pct = 100.0 * result.energy_wh[i] / result.capacity_wh
            label.set_text(f"t = {result.t_s[i] / 60:.1f} min, battery {pct:.0f} %")
            writer.grab_frame()
    return path


def plot_paper_case(
    case: PaperCaseResult, costmap: CostMap, *, path: str | Path | None = None
) -> Figure:
    """One of the seed's cases: to the dock and back, without (left) and with (right) the block.

    ``case`` comes from :func:`agriplan.orchard.paper.run_paper_cases`, ``costmap`` is
    :func:`agriplan.orchard.paper.paper_costmap`; ``path`` as in :func:`plot_mission`.
    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    fig = Figure(figsize=(11, 3.8), layout="constrained")
    axes = fig.subplots(1, 2)
    x0, y0, x1, y1 = case.case.block
    titles = ("without block", "with +2 block")
    for j, ax in enumerate(axes):
        plot_map(ax, costmap)
        if j == 1:
            ax.add_patch(
                Rectangle(
                    (x0 - 0.5, y0 - 0.5),
                    x1 - x0 + 1,
                    y1 - y0 + 1,
                    color="#8d6e63",
                    alpha=0.35,
                    lw=0,
                )
            )
        to_dock, back = case.paths[j], case.paths[2 + j]
        for cells, colour, name in ((to_dock, "#c62828", "to dock"), (back, "#1565c0", "back")):
            xy = _cells_xy(costmap, np.asarray(cells))
            ax.plot(
                xy[:, 0],
                xy[:, 1],
                color=colour,
                lw=1.6,
                label=f"{name}: {case.cost[j if colour == '#c62828' else 2 + j]:.2f}",
            )
        ax.plot(*case.case.start, "o", color="#000000", ms=6)
        ax.plot(1, 1, "s", color="#000000", ms=6)
        ax.legend(loc="upper right", fontsize=7)
        ax.set_title(f"Fig. {case.case.figure}: {case.case.start} -> (1, 1), {titles[j]}")
    if path is not None:
        save_figure(fig, path, dpi=110)
    return fig
