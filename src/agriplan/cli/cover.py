"""Commands: agriplan cover (complete-coverage plan of one field)."""

from __future__ import annotations

import json
import math
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from agriplan.cli import _common
from agriplan.cli._common import (
    FieldArg,
    IdOpt,
    IndexOpt,
    MachineFileOpt,
    TurnRadiusOpt,
    WhereOpt,
    WidthOpt,
)

__all__ = ["register"]


class _Work(StrEnum):
    harvest = "harvest"
    plough = "plough"
    spray = "spray"


class _Objective(StrEnum):
    manoeuvres = "manoeuvres"
    length = "length"
    nonworking = "nonworking"


def cover(
    field_file: FieldArg,
    width: WidthOpt = None,
    turn_radius: TurnRadiusOpt = None,
    headland_passes: _common.HeadlandPassesOpt = None,
    work: Annotated[
        _Work,
        typer.Option(
            "--work", help="Kind of work: harvest and spray work the headlands first, plough last."
        ),
    ] = _Work.harvest,
    angle: Annotated[
        float | None,
        typer.Option(
            "--angle",
            metavar="DEG",
            help="Fixed driving direction, degrees counter-clockwise from east (on the ground, "
            "also for lon/lat files).",
        ),
    ] = None,
    edge: Annotated[
        int | None,
        typer.Option(
            "--edge",
            metavar="N",
            help="Drive parallel to boundary edge N (0 = first vertex to second).",
        ),
    ] = None,
    ab: Annotated[
        str | None,
        typer.Option(
            "--ab",
            metavar="X1,Y1,X2,Y2",
            help="AB guidance line through two points (field file's CRS); tracks align on it.",
        ),
    ] = None,
    entry: Annotated[
        str | None,
        typer.Option("--entry", metavar="X,Y", help="Start point (field file's CRS units)."),
    ] = None,
    exit_: Annotated[
        str | None,
        typer.Option("--exit", metavar="X,Y", help="End point (field file's CRS units)."),
    ] = None,
    objective: Annotated[
        _Objective,
        typer.Option("--objective", help="What the direction and track order minimise."),
    ] = _Objective.nonworking,
    output: Annotated[
        Path | None,
        typer.Option(
            "-o",
            "--output",
            metavar="PLAN.geojson",
            help="Write the plan as GeoJSON (field's CRS).",
        ),
    ] = None,
    csv_path: Annotated[
        Path | None,
        typer.Option(
            "--csv",
            metavar="PATH.csv",
            help=(
                "Write waypoints x,y (field file's CRS), heading_deg (counter-clockwise from "
                "east), speed (km/h, negative reversing), tool_on (1/0), every 1 m."
            ),
        ),
    ] = None,
    compass: Annotated[
        bool,
        typer.Option(
            "--compass", help="Waypoint headings as compass bearings (0 = north, clockwise)."
        ),
    ] = False,
    plot: Annotated[
        Path | None,
        typer.Option("--plot", metavar="PLAN.png", help="Draw the plan into a PNG figure."),
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the metrics as one JSON object.")
    ] = False,
    allow_outside: Annotated[
        bool,
        typer.Option(
            "--allow-outside",
            help="Keep the turns even where they do not fit and the implement sweeps outside "
            "the boundary (its area in m² is reported); default: drive safe transits there "
            "instead, and refuse a field where none exists.",
        ),
    ] = False,
    reverse: _common.ReverseOpt = None,
    round_corners: Annotated[
        bool,
        typer.Option(
            "--round-corners",
            help="Round the headland corners with the turning radius even when the machine "
            "may reverse (default: a reversing machine works them square).",
        ),
    ] = False,
    reproducible: _common.ReproducibleOpt = False,
    end_overlap: _common.EndOverlapOpt = 1.0,
    mop_up: _common.MopUpOpt = None,
    machine_file: MachineFileOpt = None,
    index: IndexOpt = None,
    id_: IdOpt = None,
    where: WhereOpt = None,
) -> None:
    """Plan the complete coverage of a field: headlands, tracks, track order and turns.

    Lengths in metres, angles in degrees (0 = east, counter-clockwise), coordinates in the
    field file's CRS.

    Examples:

        agriplan cover examples/fields/dk_parcels.geojson --id 11 --width 3 --turn-radius 5
        -o plan.geojson --plot plan.png

        agriplan cover field.geojson --width 12 --turn-radius 6 --work plough --edge 2 --json

        agriplan cover field.geojson --width 3 --turn-radius 5 --reverse --plot plan.png
    """
    from shapely.geometry import Point

    from agriplan.coverage import CoverageOptions, plan_coverage
    from agriplan.coverage.types import ABLine, Objective, WorkKind
    from agriplan.errors import InvalidInputError

    _common.output_file(output, (".geojson", ".json"), "-o")
    _common.output_file(csv_path, (".csv",), "--csv")
    if plot is not None:
        from agriplan.viz._files import figure_path

        figure_path(plot)
    field = _common.load_field(field_file, index=index, id=id_, where=where)
    machine = _common.machine_from_options(width, turn_radius, machine_file, can_reverse=reverse)

    fixed = [
        name for name, v in (("--angle", angle), ("--edge", edge), ("--ab", ab)) if v is not None
    ]
    if len(fixed) > 1:
        raise InvalidInputError(
            f"give only one of --angle, --edge and --ab, got {' and '.join(fixed)}"
        )
    angle_rad = None
    if angle is not None and (field.source_crs is None or field.source_crs.is_geographic):
        # lon/lat degrees are not square on the ground: a heading is a direction on the ground
        angle_rad = math.radians(angle)
    elif angle is not None:
        c = field.boundary.centroid
        src = field.to_source(c)
        a = math.radians(angle)
        tip = field.from_source(Point(src.x + 1e-4 * math.cos(a), src.y + 1e-4 * math.sin(a)))
        angle_rad = math.atan2(tip.y - c.y, tip.x - c.x)
    ab_line = None
    if ab is not None:
        x1, y1, x2, y2 = _common.parse_floats(ab, 4, "--ab")
        pa = _common.source_xy(field, x1, y1, "--ab point A")
        pb = _common.source_xy(field, x2, y2, "--ab point B")
        ab_line = ABLine.from_points(pa, pb)
    options = CoverageOptions(
        headland_passes=headland_passes,
        work=WorkKind(work.value),
        objective=Objective(objective.value),
        angle_rad=angle_rad,
        edge=edge,
        ab_line=ab_line,
        entry=_common.source_point(field, entry, "--entry") if entry else None,
        exit=_common.source_point(field, exit_, "--exit") if exit_ else None,
        allow_outside=allow_outside,
        square_corners=not round_corners,
        **_common.planning_options(reproducible, end_overlap, mop_up),
    )
    plan = plan_coverage(field, machine, options)
    if output is not None:
        from agriplan.coverage.export import plan_to_geojson

        plan_to_geojson(plan, output)
    if csv_path is not None:
        from agriplan.coverage.export import plan_to_csv

        plan_to_csv(plan, csv_path, spacing_m=options.waypoint_spacing_m, compass=compass)
    if plot is not None:
        from agriplan.viz.coverage import plot_plan

        plot_plan(plan, plot)
    m = plan.metrics
    if as_json:
        payload = {"field": field.name, "angle_deg": round(math.degrees(plan.angle_rad) % 180.0, 3)}
        payload.update(m.as_dict())
        typer.echo(json.dumps(payload, ensure_ascii=False, default=str))
        return
    con = _common.console
    con.print(
        f"[bold]{field.name}[/]: {m.field_area_m2 / 10_000:.2f} ha, {len(plan.cells)} cell(s), "
        f"direction {math.degrees(plan.angle_rad) % 180.0:.1f} deg, ordering: {plan.strategy}"
    )
    con.print(
        f"  coverage {100 * m.coverage_ratio:.2f} %, overlap {m.overlap_area_m2:.0f} m2, "
        f"outside {m.outside_area_m2:.2f} m2"
    )
    con.print(
        f"  working {m.working_length_m:.0f} m, non-working {m.nonworking_length_m:.0f} m, "
        f"{m.turns} turns, {m.tracks} tracks, about {m.estimated_time_s / 60:.0f} min"
    )
    sharp = m.sharp_corners
    if sharp:
        remedy = "a smaller turning radius" if machine.can_reverse else "--reverse, or a smaller R,"
        con.print(
            f"  [yellow]warning[/]: {sharp} sharp corner(s) where no manoeuvre of radius "
            f"{machine.turn_radius_m:g} m fits: the route changes heading on the spot there "
            f"(kind sharp_corner in the GeoJSON); {remedy} lets the planner drive more of them"
        )
    skipped = getattr(m, "skipped_area_m2", 0.0)
    if skipped >= 1.0:
        con.print(
            f"  [yellow]warning[/]: {skipped:.0f} m2 left unplanned: cells with no room for a "
            f"track, or cut off by a neck narrower than the {machine.width_m:g} m implement "
            "(plan such a part as its own field)"
        )
    given_up = getattr(m, "given_up_m", 0.0)
    if given_up >= 1.0:
        remedy = "" if machine.can_reverse else "; --reverse lets the machine back out of it"
        con.print(
            f"  [yellow]warning[/]: {given_up:.0f} m of the cells' work given up to keep the "
            "route drivable, where tracks led into a dead end too narrow to turn in (kind "
            f"unworked in the GeoJSON){remedy}"
        )
    crs = field.source_crs.to_string() if field.source_crs is not None else "local metres"
    if output is not None:
        con.print(f"  wrote {output} ({crs})")
    if csv_path is not None:
        heading = "a compass bearing" if compass else "counter-clockwise from east"
        con.print(f"  wrote {csv_path} (x, y in {crs}; heading_deg {heading}; speed km/h)")
    if plot is not None:
        con.print(f"  wrote {plot}")


def cover_paper(
    out: Annotated[
        Path | None,
        typer.Option("--out", metavar="DIR", help="Write each case's plan figure into DIR."),
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the cases as one JSON list.")
    ] = False,
) -> None:
    """The coverage seed's convex field (Taïx et al., Fig. 5): its claims beside our plans.

    The seed gives no figures for it, only what its planner does: it covers the W-area and the
    T-areas, the S-edge decides how many T-areas there are, harvest works them first and
    ploughing last, and the cheaper of the Hamiltonian and geometric orders is kept. Each case
    is planned as the seed plans it (T-areas at the track ends), 3 m implement, R 5 m.

    Example: agriplan cover-paper --out out/cover-paper
    """
    from agriplan.coverage.paper import run_paper_cases

    folder = _common.output_dir(out) if out is not None else None
    results = run_paper_cases()
    if folder is not None:
        from agriplan.viz.coverage import plot_plan

        for k, r in enumerate(results):
            plot_plan(r.plan, folder / f"case{k}.png", title=f"{r.case.name} (seed B, Fig. 5)")
    if as_json:
        rows = [
            {
                "case": r.case.name,
                "s_edge": r.case.edge,
                "work": r.case.work.value,
                "t_areas_seed": r.case.t_areas,
                "t_areas": r.t_areas,
                "coverage_ratio": r.coverage,
                "coverage_bound": r.bound,
                "overlap_share": r.overlap_share,
                "turns": r.plan.metrics.turns,
                "costs": r.costs,
                "strategy": r.strategy,
                "planning_time_s": r.seconds,
                "claims": r.claims,
            }
            for r in results
        ]
        typer.echo(json.dumps(rows, ensure_ascii=False))
        return
    from rich.table import Table

    table = Table(title="seed B's convex field: the seed's claims beside our plans")
    for column in ("case", "T-areas seed / ours", "coverage % (bound)", "overlap %", "turns"):
        table.add_column(column, justify="left" if column == "case" else "right")
    table.add_column("Hamiltonian / geometric cost, kept", justify="right")
    table.add_column("claims held", justify="right")
    for r in results:
        hamiltonian = min(v for k, v in r.costs.items() if k not in ("geometric", "boustrophedon"))
        geometric = r.costs.get("geometric", float("nan"))
        table.add_row(
            r.case.name,
            f"{r.case.t_areas} / {r.t_areas}",
            f"{100 * r.coverage:.2f} ({100 * r.bound:.2f})",
            f"{100 * r.overlap_share:.2f}",
            str(r.plan.metrics.turns),
            f"{hamiltonian:.0f} / {geometric:.0f}, {r.strategy}",
            f"{sum(r.claims.values())} of {len(r.claims)}",
        )
    con = _common.console
    con.print(table)
    for r in results:
        for claim, ok in r.claims.items():
            if not ok:
                con.print(f"  [yellow]not borne out[/] ({r.case.name}): {claim}")
    if folder is not None:
        con.print(f"  wrote {len(results)} figures into {folder}")


def register(app: typer.Typer) -> None:
    """Add ``agriplan cover`` and ``agriplan cover-paper`` to the root app."""
    app.command("cover", no_args_is_help=True)(cover)
    app.command("cover-paper")(cover_paper)
