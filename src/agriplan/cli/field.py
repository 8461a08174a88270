"""Commands: agriplan field info | plot | convert."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from agriplan.cli import _common
from agriplan.cli._common import CrsOpt, FieldArg, IdOpt, IndexOpt, RepairOpt, WhereOpt

if TYPE_CHECKING:
    from agriplan.geo.summary import FieldSummary

__all__ = ["register"]

field_app = typer.Typer(
    name="field",
    help=(
        "Read, check, describe, plot and convert field files.\n\n"
        "Example: agriplan field info examples/fields/dk_parcels.geojson --id 3"
    ),
    no_args_is_help=True,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _selected(index: int | None, id_: str | None, where: list[str] | None) -> bool:
    return index is not None or id_ is not None or bool(where)


@field_app.command("info")
def info(
    file: FieldArg,
    index: IndexOpt = None,
    id_: IdOpt = None,
    where: WhereOpt = None,
    crs: CrsOpt = None,
    repair: RepairOpt = False,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the figures as one JSON object.")
    ] = False,
) -> None:
    """Describe a field: area (ha), perimeter (m), vertices, concave vertices, obstacles, CRSs.

    A file of several parcels and no --index/--id/--where is listed as a table, a row each.

    Examples:

        agriplan field info examples/fields/dk_parcels.geojson --id 3

        agriplan field info examples/fields/dk_parcels.geojson --where crop=Poppel --json
    """
    from agriplan.geo.read import select_fields
    from agriplan.geo.summary import summarize

    fields = _common.load_fields(file, crs, repair)
    pairs = list(enumerate(fields))
    if _selected(index, id_, where):
        pairs = select_fields(
            fields, index=index, id=id_, where=_common.parse_where(where), label=file.name
        )
    summaries = [(k, summarize(f)) for k, f in pairs]
    if len(summaries) == 1:
        summary = summaries[0][1]
        if as_json:
            typer.echo(json.dumps(summary.to_dict(), ensure_ascii=False, default=str))
            return
        _print_one(summary)
        return
    if as_json:
        payload = {
            "file": str(file),
            "fields": [{"index": k, **s.to_dict()} for k, s in summaries],
        }
        typer.echo(json.dumps(payload, ensure_ascii=False, default=str))
        return
    _print_table(file, summaries, len(fields))


def _print_one(s: FieldSummary) -> None:
    from rich.table import Table

    table = Table(show_header=False, box=None, pad_edge=False)
    table.add_column(style="bold")
    table.add_column()
    rows = [
        ("field", s.name),
        ("area", f"{s.area_ha:.4f} ha"),
    ]
    if s.geodesic_area_ha is not None:
        rows.append(("area (geodesic)", f"{s.geodesic_area_ha:.4f} ha"))
    rows += [
        ("workable area", f"{s.workable_ha:.4f} ha"),
        ("perimeter", f"{s.perimeter_m:.1f} m"),
        ("vertices", str(s.vertices)),
        ("concave vertices", str(s.concave_vertices)),
        (
            "obstacles",
            f"{s.obstacles} ({s.obstacle_area_ha:.4f} ha)",
        ),
        ("CRS read", s.crs_read),
        ("CRS used", s.crs_used),
    ]
    for key, value in s.properties.items():
        rows.append((key, str(value)))
    for key, value in rows:
        table.add_row(key, value)
    _common.console.print(table)


def _cell(value: object) -> str:
    """A property as a table cell: whole numbers read as float print without ``.0``."""
    if value is None:
        return ""
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


def _print_table(file: Path, summaries: list[tuple[int, FieldSummary]], total: int) -> None:
    from rich.table import Table

    from agriplan.geo.read import CROP_KEYS, id_property, property_key

    rows = [s for _, s in summaries]
    props = [s.properties for s in rows]
    key = id_property(props)  # the property --id matches
    crop_key = property_key(props, CROP_KEYS)
    shown = f"{len(rows)} of {total}" if len(rows) != total else f"{total}"
    table = Table(
        title=f"{file.name}: {shown} fields (pick one with --index, --id or --where)",
        title_justify="left",
    )
    columns = ["index"] + ([key] if key else ["name"])
    columns += ["ha", "perim. m", "vertices", "concave", "obst."] + (["crop"] if crop_key else [])
    for column in columns:
        left = column in ("name", "crop")
        table.add_column(
            column,
            justify="left" if left else "right",
            no_wrap=True,
            overflow="ellipsis",
            max_width=(40 if column == "name" else 20) if left else None,
            min_width=None if left else max(len(column), 6),
        )
    for k, s in summaries:
        cells = [str(k), _cell(s.properties.get(key)) if key else s.name]
        cells += [
            f"{s.area_ha:.3f}",
            f"{s.perimeter_m:.0f}",
            str(s.vertices),
            str(s.concave_vertices),
            str(s.obstacles),
        ]
        if crop_key:
            cells.append(_cell(s.properties.get(crop_key)))
        table.add_row(*cells)
    _common.console.print(table)
    zones = {s.crs_used for s in rows}
    _common.console.print(
        f"CRS read: {rows[0].crs_read}; CRS used: "
        + (rows[0].crs_used if len(zones) == 1 else "the UTM zone of each field")
    )


@field_app.command("plot")
def plot(
    file: FieldArg,
    output: Annotated[
        Path,
        typer.Option("-o", "--output", help="Image to write (.png, .svg, .pdf)."),
    ] = Path("field.png"),
    index: IndexOpt = None,
    id_: IdOpt = None,
    where: WhereOpt = None,
    crs: CrsOpt = None,
    repair: RepairOpt = False,
    layout: Annotated[
        str,
        typer.Option(
            "--layout",
            help="Several fields: auto (one map when close together, else a panel each), "
            "map or grid.",
        ),
    ] = "auto",
) -> None:
    """Plot a field (boundary green, obstacles brown, axes in metres) to an image.

    Without --index/--id/--where every parcel of the file is drawn (see --layout).

    Example:

        agriplan field plot examples/fields/ee_field_130.wkt -o out/field/ee_field_130.png
    """
    from agriplan.viz.field import save_field_plot

    if _selected(index, id_, where):
        target = _common.load_field(file, index, id_, where, crs, repair)
        save_field_plot(target, output)
    else:
        fields = _common.load_fields(file, crs, repair)
        save_field_plot(fields[0] if len(fields) == 1 else fields, output, layout=layout)
    _common.console.print(f"wrote {output}")


@field_app.command("convert")
def convert(
    file: FieldArg,
    output: Annotated[
        Path,
        typer.Argument(
            help="Output, format from the suffix: .geojson .gpkg .shp .zip .kml .wkt .csv .gml, "
            "or a folder name without suffix for AgOpenGPS.",
            show_default=False,
        ),
    ],
    out_crs: Annotated[
        str | None,
        typer.Option(
            "--crs", help="CRS to write in (default: the CRS of the input), e.g. EPSG:4326."
        ),
    ] = None,
    in_crs: Annotated[
        str | None,
        typer.Option(
            "--in-crs",
            help="CRS of the input when the file names none (WKT, CSV, ...), e.g. EPSG:25832; "
            "'local' for local metres.",
        ),
    ] = None,
    index: IndexOpt = None,
    id_: IdOpt = None,
    where: WhereOpt = None,
    repair: RepairOpt = False,
) -> None:
    """Convert a field file to another format (by suffix), optionally to another CRS.

    Every parcel is converted unless --index/--id/--where picks one; obstacles are kept.

    Examples:

        agriplan field convert examples/fields/dk_parcels.geojson out/field/dk.gpkg

        agriplan field convert examples/fields/ee_field_130.wkt out/field/ee.geojson --crs EPSG:3301
    """
    from agriplan.geo.write import write_fields

    if _selected(index, id_, where):
        fields = [_common.load_field(file, index, id_, where, in_crs, repair)]
    else:
        fields = _common.load_fields(file, in_crs, repair)
    _common.output_dir(output.parent, "output")  # the examples write into out/field/
    with _common.report_warnings():
        write_fields(fields, output, crs=out_crs)
    _common.console.print(f"wrote {len(fields)} field(s) to {output}")


def register(app: typer.Typer) -> None:
    """Add the field commands to the root app."""
    app.add_typer(field_app, name="field")
