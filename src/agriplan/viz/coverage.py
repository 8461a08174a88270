"""Figure of a coverage plan: field, headlands, tracks, the path coloured by segment type."""

from __future__ import annotations

from pathlib import Path

from agriplan.coverage.types import MOP_UP_LABEL, CoveragePlan, SegmentKind

__all__ = ["plot_plan"]

_COLOURS = {
    SegmentKind.WORK: "#2a7f2a",
    SegmentKind.TURN: "#d9822b",
    SegmentKind.TRANSIT: "#3b6fc4",
}
_MOP_UP_COLOUR = "#8e44ad"
_UNWORKED_COLOUR = "#e04040"


def plot_plan(
    plan: CoveragePlan, path: str | Path, *, dpi: int = 150, title: str | None = None
) -> Path:
    """Draw ``plan`` into a PNG file and return its path.

    Field boundary and obstacles in black, headlands (T-areas) shaded (the ground left white is
    worked by the tracks), the ground the route
    leaves unworked in red, cells outlined when there are several, the route coloured by
    segment type (work green, turn orange, transit blue, mop-up passes purple, reverse
    dashed), start (circle) and end (square) marked. Axes
    in the planning CRS, metres.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from shapely.plotting import plot_polygon

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(8, 8))
    try:
        b = plan.field.boundary
        shaded = False
        for poly in plan.headlands:
            for part in getattr(poly, "geoms", [poly]):
                if part.is_empty:
                    continue
                x, y = part.exterior.xy
                label = "_" if shaded else "headland (the rest: tracks)"
                ax.fill(x, y, color="#f3e6c4", zorder=1, label=label)
                shaded = True
        if len(plan.cells) > 1:
            for cell in plan.cells:
                x, y = cell.exterior.xy
                ax.plot(x, y, color="#999999", lw=0.8, ls="--", zorder=2)
        for i, part in enumerate(plan.unworked):
            plot_polygon(  # holes and all: the part round an obstacle
                part,
                ax=ax,
                add_points=False,
                facecolor=_UNWORKED_COLOUR,
                edgecolor="none",
                zorder=2,
                label="unworked" if i == 0 else "_",
            )
        x, y = b.exterior.xy
        ax.plot(x, y, color="black", lw=1.5, zorder=3)
        for obs in plan.field.obstacles:
            x, y = obs.exterior.xy
            ax.fill(x, y, color="#555555", zorder=3)
        seen: set[str] = set()
        for seg in plan.segments:
            x, y = seg.geometry.xy
            mop_up = seg.label == MOP_UP_LABEL
            name = "mop-up" if mop_up else seg.kind.value + (" (reverse)" if seg.reverse else "")
            ax.plot(
                x,
                y,
                color=_MOP_UP_COLOUR if mop_up else _COLOURS[seg.kind],
                lw=1.2 if seg.kind is SegmentKind.WORK else 0.9,
                ls="--" if seg.reverse else "-",
                zorder=4,
                label=name if name not in seen else "_",
            )
            seen.add(name)
        if plan.segments:
            s, e = plan.start, plan.end
            ax.plot(s.x, s.y, "o", color="black", ms=8, zorder=5, label="start")
            ax.plot(e.x, e.y, "s", color="red", ms=8, zorder=5, label="end")
        m = plan.metrics
        ax.set_title(
            title
            or (
                f"{plan.field.name}: coverage {100 * m.coverage_ratio:.1f} %, "
                f"non-working {m.nonworking_length_m:.0f} m, {m.turns} turns, "
                f"{len(plan.cells)} cell(s)\nordering: {plan.strategy}"
            ),
            fontsize=10,
        )
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(loc="best", fontsize=8)
        fig.tight_layout()
        fig.savefig(path, dpi=dpi)
    finally:
        plt.close(fig)
    return path
