"""Commands: agriplan records add|list|totals|residue|export."""

from __future__ import annotations

import json
from datetime import date, datetime
from pathlib import Path
from typing import Annotated, Any

import typer

from agriplan.cli import _common
from agriplan.errors import InvalidInputError

__all__ = ["register"]

_DEFAULT_DB = "agriplan-records.gpkg"
_RASTER_SUFFIXES = {".tif": "tif", ".tiff": "tif", ".geojson": "geojson", ".json": "geojson"}

DbOpt = Annotated[Path, typer.Option("--db", help="Record store to read, a GeoPackage file.")]
NewDbOpt = Annotated[
    Path, typer.Option("--db", help="Record store, a GeoPackage file (created when missing).")
]
ProductsOpt = Annotated[
    list[Path] | None,
    typer.Option("--products", help="Extra catalogue file (TOML or CSV) of products; repeatable."),
]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")]
FieldOpt = Annotated[str | None, typer.Option("--field", help="Only this field id.")]
PlotOpt = Annotated[str | None, typer.Option("--plot", help="Only this plot id.")]
CropOpt = Annotated[str | None, typer.Option("--crop", help="Only this crop, e.g. grapes.")]
ProductOpt = Annotated[
    str | None, typer.Option("--product", help="Only this product (name or registration number).")
]
IngredientOpt = Annotated[
    str | None, typer.Option("--ingredient", help="Only products holding this active ingredient.")
]
SourceOpt = Annotated[
    str | None, typer.Option("--source", help="Only records from simulation, mission or import.")
]
StartOpt = Annotated[
    str | None,
    typer.Option("--start", help="From this date (YYYY-MM-DD, UTC) or ISO time with a zone."),
]
EndOpt = Annotated[
    str | None,
    typer.Option("--end", help="Up to this date (YYYY-MM-DD, whole day, UTC) or ISO time."),
]
TouchingOpt = Annotated[
    str | None,
    typer.Option(
        "--touching", help="Only records touching this WKT polygon or polygon file (store CRS, m)."
    ),
]
AllOpt = Annotated[
    bool, typer.Option("--all", help="Also show records that a correction has replaced.")
]


def _when(text: str | None, what: str) -> date | datetime | None:
    if text is None:
        return None
    value = text.strip()
    try:
        if len(value) == 10:
            return date.fromisoformat(value)
        return datetime.fromisoformat(value.replace("Z", "+00:00"))
    except ValueError:
        raise InvalidInputError(
            f"{what} {text!r} is not a date; write 2025-06-01 or 2025-06-01T08:00:00+02:00"
        ) from None


def _geometry(text: str | None) -> Any:
    if text is None:
        return None
    import shapely

    path = Path(text)
    try:
        is_file = len(text) < 1024 and path.is_file()
    except OSError:  # a WKT string too long for a file name
        is_file = False
    if is_file:
        import geopandas as gpd

        layer = gpd.read_file(path)
        return shapely.union_all(layer.geometry.to_numpy())
    try:
        return shapely.from_wkt(text)
    except shapely.errors.GEOSException:
        raise InvalidInputError(
            f"--touching {text!r} is neither a file nor WKT like "
            "'POLYGON ((0 0, 10 0, 10 10, 0 0))'"
        ) from None


def _catalog(products: list[Path] | None) -> Any:
    from agriplan.records.catalog import load_catalog

    return load_catalog(*(products or []))


def _filters(store: Any, catalog: Any, **given: Any) -> dict[str, Any]:
    out = {k: v for k, v in given.items() if v is not None}
    if "ingredient" in out:
        key = str(out["ingredient"]).strip().lower()
        stored = set(store.distinct("ingredient"))
        if key not in stored:
            catalog.known_ingredient(key)  # raises, listing the known ones, when unknown
        out["ingredient"] = key
    if "product" in out:
        known = {p.lower() for p in store.distinct("product")} | set(catalog.products)
        regs = {p.product.registration_number.lower() for p in catalog.products.values()}
        if out["product"].strip().lower() not in known | regs:
            catalog.label(out["product"])  # raises, listing the known ones
    for key in ("start", "end"):
        if key in out:
            out[key] = _when(out[key], f"--{key}")
    if "touching" in out:
        out["touching"] = _geometry(out["touching"])
    return out


def _print_frame(frame: Any, title: str, as_json: bool) -> None:
    if as_json:
        typer.echo(frame.to_json(orient="records", date_format="iso", indent=2))
        return
    from rich.table import Table

    table = Table(title=title)
    for col in frame.columns:
        table.add_column(str(col), justify="right" if frame[col].dtype.kind in "fi" else "left")
    for row in frame.itertuples(index=False):
        table.add_row(*(_number(v) if isinstance(v, float) else str(v) for v in row))
    _common.console.print(table)


def _number(value: float) -> str:
    """Four significant digits, but every whole digit of values from 1000 up (m², kg, ...)."""
    if value != value:
        return "-"
    return f"{value:.0f}" if abs(value) >= 1000 else f"{value:.4g}"


def add(
    csv_file: Annotated[Path, typer.Argument(help="CSV of applications (see records.importing).")],
    db: NewDbOpt = Path(_DEFAULT_DB),
    products: ProductsOpt = None,
    fields: Annotated[
        Path | None,
        typer.Option("--fields", help="Polygon layer of field boundaries: refuse sprays outside."),
    ] = None,
    field_id_column: Annotated[
        str, typer.Option("--field-id-column", help="Column of --fields holding the field id.")
    ] = "field_id",
    crs: Annotated[
        str | None, typer.Option("--crs", help="CRS of rows without one, e.g. EPSG:25832.")
    ] = None,
    tolerance_m: Annotated[
        float, typer.Option("--tolerance-m", help="How far a spray may reach over its field, m.")
    ] = 1.0,
) -> None:
    """Import a CSV of applications into the store, as one transaction (all rows or none).

    Example: agriplan records add examples/records/applications.csv --db out/records.gpkg
    """
    from agriplan.records.importing import read_applications_csv, read_field_boundaries
    from agriplan.records.store import open_store

    catalog = _catalog(products)
    records = read_applications_csv(csv_file, catalog=catalog, crs=crs)
    boundaries = None
    if fields is not None:
        boundaries = read_field_boundaries(fields, field_id_column, crs=records[0].crs)
    with open_store(db) as store:
        ids = store.append(records, boundaries=boundaries, tolerance_m=tolerance_m)
        total = len(store)
    which = f"record (id {ids[0]})" if len(ids) == 1 else f"records (ids {ids[0]}-{ids[-1]})"
    _common.console.print(f"added {len(ids)} {which} to {db}; it holds {total} current")


def list_(
    db: DbOpt = Path(_DEFAULT_DB),
    field: FieldOpt = None,
    plot: PlotOpt = None,
    crop: CropOpt = None,
    product: ProductOpt = None,
    ingredient: IngredientOpt = None,
    source: SourceOpt = None,
    start: StartOpt = None,
    end: EndOpt = None,
    touching: TouchingOpt = None,
    all_: AllOpt = False,
    products: ProductsOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """List records (current ones; --all adds replaced ones), oldest first.

    Example: agriplan records list --db out/records.gpkg --field 2019-a-3 --start 2025-01-01 --json
    """
    from agriplan.records.store import open_store

    with open_store(db, create=False) as store:
        filters = _filters(
            store,
            _catalog(products),
            field=field,
            plot=plot,
            crop=crop,
            product=product,
            ingredient=ingredient,
            source=source,
            start=start,
            end=end,
            touching=touching,
        )
        gdf = store.to_geodataframe(include_superseded=all_, **filters).reset_index()
    if as_json:
        rows = []
        for rec in gdf.to_dict(orient="records"):
            geom = rec.pop("geometry")
            rec["time_utc"] = rec.pop("time").isoformat().replace("+00:00", "Z")
            rec["ingredients"] = json.loads(rec["ingredients"])
            rec["geometry_wkt"] = geom.wkt
            rows.append(
                {k: (None if isinstance(v, float) and v != v else v) for k, v in rec.items()}
            )
        typer.echo(json.dumps(rows, indent=2, default=str))
        return
    cols = ["id", "time", "field_id", "plot_id", "crop", "product", "dose_per_ha", "dose_unit"]
    cols += ["area_m2", "source", "replaces"]
    frame = gdf[cols].copy()
    frame["time"] = frame["time"].dt.strftime("%Y-%m-%dT%H:%MZ")
    frame["replaces"] = [("" if v is None or v != v else str(int(v))) for v in frame["replaces"]]
    _print_frame(frame, f"{len(frame)} records in {db}", False)


def totals(
    db: DbOpt = Path(_DEFAULT_DB),
    by: Annotated[
        str,
        typer.Option(
            "--by",
            help="Comma-separated: field, plot, crop, product, machine, operator, source, "
            "season, region (needs --regions); empty for totals over all.",
        ),
    ] = "field,season",
    regions: Annotated[
        Path | None, typer.Option("--regions", help="Polygon layer of regions for --by region.")
    ] = None,
    region_name: Annotated[
        str | None, typer.Option("--region-name", help="Column of --regions with the names.")
    ] = None,
    season_start_month: Annotated[
        int, typer.Option("--season-start-month", help="First month of a season (1-12).")
    ] = 1,
    field: FieldOpt = None,
    crop: CropOpt = None,
    product: ProductOpt = None,
    ingredient: IngredientOpt = None,
    start: StartOpt = None,
    end: EndOpt = None,
    products: ProductsOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Totals of each active ingredient: kg in all, sprayed ha and kg/ha, per group.

    Example: agriplan records totals --db out/records.gpkg --by region,season
    --regions examples/records/jojo_regions.geojson
    """
    from agriplan.records.store import open_store

    keys = [k.strip() for k in by.split(",") if k.strip()]
    with open_store(db, create=False) as store:
        filters = _filters(
            store,
            _catalog(products),
            field=field,
            crop=crop,
            product=product,
            ingredient=ingredient,
            start=start,
            end=end,
        )
        frame = store.totals(
            keys,
            regions=regions,
            region_name=region_name,
            season_start_month=season_start_month,
            **filters,
        )
    _print_frame(frame, f"active ingredient totals by {', '.join(keys) or 'all'}", as_json)


def residue(
    db: DbOpt = Path(_DEFAULT_DB),
    field: FieldOpt = None,
    plot: PlotOpt = None,
    crop: CropOpt = None,
    start: Annotated[
        str | None,
        typer.Option("--start", help="Count applications from this date, YYYY-MM-DD (UTC)."),
    ] = None,
    at: Annotated[
        str | None,
        typer.Option("--at", help="When, YYYY-MM-DD (00:00 UTC); default --harvest, else now."),
    ] = None,
    harvest: Annotated[
        str | None,
        typer.Option("--harvest", help="Planned harvest date, YYYY-MM-DD: check PHI and MRL."),
    ] = None,
    ingredient: Annotated[
        str | None,
        typer.Option("--ingredient", help="Only this active ingredient (needed for --raster)."),
    ] = None,
    raster: Annotated[
        Path | None,
        typer.Option("--raster", help="Write the residue map of --ingredient: .tif or .geojson."),
    ] = None,
    cell_m: Annotated[float, typer.Option("--cell-m", help="Raster cell size, m.")] = 1.0,
    fields: Annotated[
        Path | None,
        typer.Option(
            "--fields",
            help="Polygon layer of field boundaries: the --raster covers the records' fields "
            "(0 where unsprayed); default: the ground the records cover.",
        ),
    ] = None,
    field_id_column: Annotated[
        str, typer.Option("--field-id-column", help="Column of --fields holding the field id.")
    ] = "field_id",
    products: ProductsOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Predict residues (mg/kg, worst spot), the MRL, the earliest safe harvest, the PHI check.

    Applications add up where they overlap; the table shows the worst spot of the field.

    --raster writes the map of --ingredient; cells off the field are no data (NaN in the GeoTIFF,
    left out of the GeoJSON).

    Example: agriplan records residue --db out/records.gpkg --field 2019-a-3 --start 2025-01-01
    --at 2025-08-20 --harvest 2025-09-10
    """
    from agriplan.records.residue import (
        check_phi,
        predict_residue,
        residue_raster,
        write_residue_geojson,
        write_residue_geotiff,
    )
    from agriplan.records.store import open_store

    if raster is not None:
        if ingredient is None:
            raise InvalidInputError("--raster needs --ingredient (one map per active ingredient)")
        if raster.suffix.lower() not in _RASTER_SUFFIXES:
            raise InvalidInputError(f"--raster {raster.name}: use a .tif or .geojson file name")
    elif fields is not None:
        raise InvalidInputError("--fields is for the --raster map; give --raster too")
    catalog = _catalog(products)
    when = _when(at, "--at") or _when(harvest, "--harvest")
    with open_store(db, create=False) as store:
        filters = _filters(store, catalog, field=field, plot=plot, crop=crop, start=start)
        records = store.query(**filters)
        crs = None if store.crs is None else store.crs.to_string()
    if not records:
        raise InvalidInputError("no records match; check --field, --plot, --crop and --start")
    ground = None if fields is None else _field_ground(records, fields, field_id_column, crs)
    names = [ingredient] if ingredient else None
    results = predict_residue(records, catalog=catalog, crop=crop, at=when, ingredients=names)
    violations = []
    if harvest is not None:
        day = _when(harvest, "--harvest")
        day = day.date() if isinstance(day, datetime) else day
        assert day is not None
        violations = check_phi(records, day, catalog=catalog, crop=crop)
    if raster is not None and ingredient is not None:
        grid, transform = residue_raster(
            records,
            ingredient,
            at=when or datetime.now().astimezone(),
            catalog=catalog,
            crop=crop,
            cell_m=cell_m,
            bounds=ground,
        )
        if _RASTER_SUFFIXES[raster.suffix.lower()] == "tif":
            write_residue_geotiff(raster, grid, transform, crs, description=f"{ingredient} mg/kg")
        else:
            write_residue_geojson(raster, grid, transform, crs)
    if as_json:
        payload = {
            "residues": [r.to_dict() for r in results],
            "phi_violations": [
                {k: (v.isoformat() if isinstance(v, date) else v) for k, v in p.__dict__.items()}
                for p in violations
            ],
        }
        typer.echo(json.dumps(payload, indent=2))
        return
    import pandas as pd

    frame = pd.DataFrame(
        [
            {
                "ingredient": r.ingredient,
                "sprays": r.n_applications,
                "mg/kg": r.residue_mg_per_kg,
                "MRL mg/kg": r.mrl_mg_per_kg,
                "over": "YES" if r.exceeds_mrl else "no",
                "m² over": round(r.area_over_mrl_m2, 1),
                "under MRL from": r.safe_date or "> 10 years",
                "PHI from": r.phi_date or "no PHI",
                "harvest from": r.earliest_harvest or "-",
                "t½ d": r.half_life_days,
            }
            for r in results
        ]
    )
    at_text = results[0].at.strftime("%Y-%m-%d %H:%M UTC")
    _print_frame(frame, f"residue on {results[0].crop} at {at_text}", False)
    for p in violations:
        _common.console.print(
            f"[bold red]PHI not respected:[/] record {p.record_id} ({p.product}, {p.applied}) "
            f"needs {p.phi_days} days: harvest from {p.earliest}, not {p.harvest}"
        )
    if raster is not None:
        _common.console.print(f"wrote {raster}")


def _field_ground(records: list[Any], fields: Path, id_column: str, crs: str | None) -> Any:
    """The union of the boundaries, from ``fields``, of the fields the records name."""
    import shapely

    from agriplan.records.importing import read_field_boundaries

    boundaries = read_field_boundaries(fields, id_column, crs=crs)
    named = sorted({r.field_id for r in records})
    missing = [f for f in named if f not in boundaries]
    if missing:
        raise InvalidInputError(
            f"--fields {fields.name} has no boundary for field {', '.join(map(repr, missing))} "
            f"in column {id_column!r}; check the file or --field-id-column"
        )
    return shapely.union_all([boundaries[f] for f in named])


def export(
    out: Annotated[Path, typer.Argument(help="Output file: .geojson, .gpkg or .csv.")],
    db: DbOpt = Path(_DEFAULT_DB),
    field: FieldOpt = None,
    crop: CropOpt = None,
    product: ProductOpt = None,
    ingredient: IngredientOpt = None,
    start: StartOpt = None,
    end: EndOpt = None,
    all_: AllOpt = False,
    products: ProductsOpt = None,
) -> None:
    """Export records to GeoJSON (WGS84), GeoPackage or CSV (WKT geometry, store CRS).

    Example: agriplan records export out/records.geojson --db out/records.gpkg --field 2019-a-3
    """
    from agriplan.records.store import open_store

    with open_store(db, create=False) as store:
        filters = _filters(
            store,
            _catalog(products),
            field=field,
            crop=crop,
            product=product,
            ingredient=ingredient,
            start=start,
            end=end,
        )
        path = store.export(out, include_superseded=all_, **filters)
        n = len(store.query(include_superseded=all_, **filters))
    _common.console.print(f"wrote {n} records to {path}")


def register(app: typer.Typer) -> None:
    """Add the records commands to the root app."""
    sub = typer.Typer(
        name="records",
        help=(
            "Spray records in a GeoPackage: import, list, totals, residue, export.\n\n"
            "Example: agriplan records add examples/records/applications.csv --db out/records.gpkg"
        ),
        no_args_is_help=True,
        context_settings={"help_option_names": ["-h", "--help"]},
    )
    sub.command("add")(add)
    sub.command("list")(list_)
    sub.command("totals")(totals)
    sub.command("residue")(residue)
    sub.command("export")(export)
    app.add_typer(sub, name="records")
