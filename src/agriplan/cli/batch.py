"""Commands: agriplan batch cover (plan every parcel of a register, one table row each)."""

from __future__ import annotations

import json
import statistics
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from agriplan.cli import _common
from agriplan.cli._common import (
    CrsOpt,
    FieldArg,
    MachineFileOpt,
    RepairOpt,
    TurnRadiusOpt,
    WhereOpt,
    WidthOpt,
)

__all__ = ["register"]

if TYPE_CHECKING:
    from agriplan.batch import BatchRow


def cover_all(
    field_file: FieldArg,
    width: WidthOpt = None,
    turn_radius: TurnRadiusOpt = None,
    machine_file: MachineFileOpt = None,
    reverse: _common.ReverseOpt = None,
    reproducible: _common.ReproducibleOpt = False,
    end_overlap: _common.EndOverlapOpt = 1.0,
    mop_up: _common.MopUpOpt = None,
    where: WhereOpt = None,
    headland_passes: _common.HeadlandPassesOpt = None,
    min_area: Annotated[
        float,
        typer.Option(
            "--min-area",
            metavar="HA",
            help="Plan only parcels of at least this area, hectares (smaller ones: skipped).",
        ),
    ] = 0.0,
    workers: Annotated[
        int,
        typer.Option("--workers", "-j", metavar="N", help="Worker processes (1 = this process)."),
    ] = 1,
    output: Annotated[
        Path | None,
        typer.Option(
            "-o",
            "--output",
            metavar="TABLE.csv",
            help="Write the table as CSV, one row per parcel.",
        ),
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the rows as a JSON list on stdout.")
    ] = False,
    crs: CrsOpt = None,
    repair: RepairOpt = False,
) -> None:
    """Plan the coverage of every parcel of a file and report each: planned or not (and why).

    Lengths in metres, areas in hectares (table) or m² (CSV/JSON metrics), times in seconds.

    Example:

        agriplan batch cover examples/fields/dk_parcels.geojson --width 3 --turn-radius 5
        --min-area 0.5 -o out/dk_table.csv
    """
    from rich.progress import Progress

    from agriplan.batch import PlanStatus, plan_many, write_rows_csv
    from agriplan.coverage import CoverageOptions
    from agriplan.errors import InvalidInputError
    from agriplan.geo.read import select_fields

    if min_area < 0:
        raise InvalidInputError(f"--min-area must be 0 or more hectares, got {min_area}")
    machine = _common.machine_from_options(width, turn_radius, machine_file, can_reverse=reverse)
    options = CoverageOptions(
        headland_passes=headland_passes,
        **_common.planning_options(reproducible, end_overlap, mop_up),
    )
    _common.output_file(output, (".csv",), "-o")
    fields = _common.load_fields(field_file, crs=crs, repair=repair)
    chosen = select_fields(fields, where=_common.parse_where(where) or None, label=str(field_file))
    if not any(f.area_ha >= min_area for _, f in chosen):
        raise InvalidInputError(
            f"no parcel of {field_file} has at least {min_area} ha: lower --min-area"
        )
    with Progress(console=_common.err_console, transient=True) as progress:
        task = progress.add_task("planning", total=sum(f.area_ha >= min_area for _, f in chosen))
        rows = plan_many(
            chosen,
            machine,
            options,
            workers=workers,
            min_area_ha=min_area,
            on_row=lambda _row: progress.advance(task),
        )
    if output is not None:
        write_rows_csv(rows, output)
    if as_json:
        typer.echo(json.dumps([r.as_flat_dict() for r in rows], default=str))
        return
    _print_table(rows)
    planned = [r for r in rows if r.status is PlanStatus.PLANNED]
    con = _common.console
    counts = {s: sum(r.status is s for r in rows) for s in PlanStatus}
    con.print(", ".join(f"{n} {s}" for s, n in counts.items() if n))
    if planned:
        cov = statistics.median(r.metrics["coverage_ratio"] for r in planned)
        secs = statistics.median(r.seconds for r in planned)
        con.print(f"median coverage {100 * cov:.2f} %, median planning time {secs:.2f} s")


def _print_table(rows: list[BatchRow]) -> None:
    from rich.table import Table

    from agriplan.batch import PlanStatus

    ids = any(r.parcel_id for r in rows)
    crops = any(r.crop for r in rows)
    table = Table(
        "#",
        "field",
        *(["id"] if ids else []),
        *(["crop"] if crops else []),
        "ha",
        "obst.",
        "status",
        "cover %",
        "overlap m²",
        "outside m²",
        "off-tool m",
        "cells",
        "sharp",
        "unplanned m²",
        "s",
    )
    for r in rows:
        m = r.metrics
        figures = (
            [
                f"{100 * m['coverage_ratio']:.2f}",
                f"{m['overlap_area_m2']:.0f}",
                f"{m['outside_area_m2']:.2f}",
                f"{m['nonworking_length_m']:.0f}",
                str(m["cells"]),
                str(m.get("sharp_corners", 0)),
                f"{m.get('skipped_area_m2', 0.0):.0f}",
            ]
            if m
            else [""] * 7
        )
        table.add_row(
            str(r.index),
            r.field,
            *([r.parcel_id] if ids else []),
            *([r.crop] if crops else []),
            f"{r.area_ha:.2f}",
            str(r.obstacles),
            str(r.status),
            *figures,
            f"{r.seconds:.2f}" if r.status is not PlanStatus.SKIPPED else "",
        )
    _common.console.print(table)
    for r in rows:
        if r.reason:
            _common.console.print(f"#{r.index} {r.field} ({r.status}): {r.reason}", markup=False)
        for warning in _warnings(r):
            _common.console.print(f"#{r.index} {r.field} (planned): {warning}", markup=False)


def _warnings(row: BatchRow) -> list[str]:
    """What a planned row's figures say the user must look at (as ``cover`` warns)."""
    m = row.metrics
    out = []
    if m.get("sharp_corners"):
        out.append(
            f"{m['sharp_corners']} sharp corner(s) where no manoeuvre of the turning radius "
            "fits: the route changes heading on the spot there (reversing, or a smaller "
            "turning radius, lets the planner drive more of them)"
        )
    if m.get("skipped_area_m2", 0.0) >= 1.0:
        out.append(
            f"{m['skipped_area_m2']:.0f} m² left unplanned (no room for a track, or behind a "
            "neck narrower than the implement)"
        )
    if m.get("given_up_m", 0.0) >= 1.0:
        out.append(
            f"{m['given_up_m']:.0f} m of work given up to keep the route drivable (tracks into "
            "a dead end too narrow to turn in)"
        )
    return out


def register(app: typer.Typer) -> None:
    """Add the batch commands to the root app."""
    batch = typer.Typer(
        name="batch",
        help="Run a planner over many inputs at once (a whole parcel register), one row each.",
        no_args_is_help=True,
    )
    batch.command("cover")(cover_all)
    app.add_typer(batch, name="batch")
