"""Commands: agriplan orchard route | simulate | paper-cases."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, cast

import typer

from agriplan.cli import _common
from agriplan.errors import InvalidInputError

if TYPE_CHECKING:
    from pyproj import CRS

    from agriplan.grid import CostMap
    from agriplan.mission.route import Route
    from agriplan.orchard.layout import OrchardLayout

__all__ = ["register"]

orchard_app = typer.Typer(
    name="orchard",
    help=(
        "Orchard missions: the row route, battery, return to the dock, recharge, resume.\n\n"
        "Example: agriplan orchard simulate --paper-map --battery-wh 300 --out out/orchard"
    ),
    no_args_is_help=True,
    context_settings={"help_option_names": ["-h", "--help"]},
)

RowsOpt = Annotated[int | None, typer.Option("--rows", metavar="N", help="Number of tree rows.")]
RowLengthOpt = Annotated[
    float | None, typer.Option("--row-length", metavar="M", help="Row length, metres.")
]
RowSpacingOpt = Annotated[
    float | None,
    typer.Option("--row-spacing", metavar="M", help="Distance between rows, metres."),
]
TreeSpacingOpt = Annotated[
    float,
    typer.Option("--tree-spacing", metavar="M", help="Tree spacing in a row, metres (0: solid)."),
]
OrientationOpt = Annotated[
    float,
    typer.Option(
        "--orientation",
        metavar="DEG",
        help="Row direction, degrees counter-clockwise from east (90: rows along y).",
    ),
]
LayoutOpt = Annotated[
    Path | None,
    typer.Option(
        "--layout",
        metavar="FILE",
        help="Surveyed rows or tree/post points: GeoJSON or CSV (lon/lat or x/y metres).",
    ),
]
PaperOpt = Annotated[
    bool,
    typer.Option(
        "--paper-map",
        help="The seed's map: tree lines at x = 6n, y 6-30, dock (1,1), 1 m cells.",
    ),
]
DockOpt = Annotated[
    str | None,
    typer.Option(
        "--dock",
        metavar="X,Y",
        help="Dock position in the --layout file's CRS (lon,lat degrees for a lon/lat file); "
        "local metres for --rows and --paper-map.",
    ),
]
SimDockOpt = Annotated[
    str | None,
    typer.Option(
        "--dock",
        metavar="X,Y",
        help="Dock position in the CRS of the --layout or --field file (lon,lat degrees for a "
        "lon/lat file); local metres for --rows and --paper-map; with --route alone, the "
        "route's metres. Default: the layout's dock, or the route's first point.",
    ),
]
_REGION_CRS = (
    "Coordinates in the CRS of the --layout or --field file (lon,lat degrees for a lon/lat "
    "file) unless a GeoJSON declares its crs; local metres for --rows and --paper-map; with "
    "--route alone, the route's metres."
)
SideOpt = Annotated[
    float | None,
    typer.Option(
        "--side-offset",
        metavar="M",
        help="Distance of the side passes from a row, metres (default 1, or spacing / 4).",
    ),
]
TurnOpt = Annotated[
    float,
    typer.Option("--turn-offset", metavar="M", help="Turn this far beyond the row ends, metres."),
]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")]


def _layout(
    rows: int | None,
    row_length: float | None,
    row_spacing: float | None,
    tree_spacing: float,
    orientation: float,
    layout: Path | None,
    paper_map: bool,
    dock: str | None,
) -> OrchardLayout | None:
    generated = any(v is not None for v in (rows, row_length, row_spacing))
    chosen = sum((generated, layout is not None, paper_map))
    if chosen > 1:
        raise InvalidInputError(
            "give one layout: --rows/--row-length/--row-spacing, --layout FILE or --paper-map"
        )
    dock_xy = _common.parse_xy(dock, "--dock") if dock is not None else None
    if paper_map:
        from agriplan.orchard.paper import paper_layout

        lay = paper_layout()
        return lay.with_dock(dock_xy) if dock_xy is not None else lay
    if layout is not None:
        from agriplan.orchard.files import read_layout

        return read_layout(layout, dock_xy=dock_xy)
    if generated:
        missing = [
            f
            for f, v in (
                ("--rows", rows),
                ("--row-length", row_length),
                ("--row-spacing", row_spacing),
            )
            if v is None
        ]
        if missing:
            raise InvalidInputError(
                f"a generated orchard needs {', '.join(missing)} as well "
                "(e.g. --rows 10 --row-length 50 --row-spacing 4)"
            )
        from agriplan.orchard.layout import generated_layout

        return generated_layout(
            cast(int, rows),
            cast(float, row_length),
            cast(float, row_spacing),
            tree_spacing_m=tree_spacing,
            orientation_rad=math.radians(orientation),
            dock_xy_m=dock_xy,
        )
    return None


@orchard_app.command("route")
def route_cmd(
    rows: RowsOpt = None,
    row_length: RowLengthOpt = None,
    row_spacing: RowSpacingOpt = None,
    tree_spacing: TreeSpacingOpt = 0.0,
    orientation: OrientationOpt = 90.0,
    layout: LayoutOpt = None,
    paper_map: PaperOpt = False,
    dock: DockOpt = None,
    side_offset: SideOpt = None,
    turn_offset: TurnOpt = 1.0,
    as_json: JsonOpt = False,
) -> None:
    """Print the seed's row route (left side, right side, gap centre) as waypoints in metres.

    Example: agriplan orchard route --paper-map --json
    """
    from agriplan.orchard.route import row_route

    lay = _layout(rows, row_length, row_spacing, tree_spacing, orientation, layout, paper_map, dock)
    if lay is None:
        raise InvalidInputError(
            "no layout given: pass --paper-map, --layout FILE or --rows/--row-length/--row-spacing"
        )
    _note_left_out(lay)
    route = row_route(lay, side_offset_m=side_offset, turn_offset_m=turn_offset)
    pts = [[_num(x), _num(y)] for x, y in route.points_m]
    if as_json:
        typer.echo(json.dumps(pts))
        return
    from rich.table import Table

    from agriplan.geo.crs import crs_label

    frame = f"; x, y in {crs_label(lay.crs)}" if lay.crs is not None else ""
    table = Table(title=f"{lay.name}: {len(pts)} waypoints, {route.length_m:.1f} m{frame}")
    for col in ("#", "x (m)", "y (m)", "leg to next"):
        table.add_column(col, justify="right")
    for i, (x, y) in enumerate(pts):
        kind = "" if i == len(pts) - 1 else ("work" if route.working[i] else "move")
        table.add_row(str(i), f"{x:.3f}", f"{y:.3f}", kind)
    _common.console.print(table)


def _num(v: float) -> float | int:
    return int(v) if float(v).is_integer() and abs(v) < 1e12 else round(float(v), 4)


def _open_map(route: Route, cell_size: float, margin: float = 5.0) -> CostMap:
    """Open ground (cost 1) around a route."""
    import numpy as np

    from agriplan.grid import CostMap

    xmin, ymin = route.points_m.min(axis=0) - margin
    xmax, ymax = route.points_m.max(axis=0) + margin
    w = math.ceil((xmax - xmin) / cell_size)
    h = math.ceil((ymax - ymin) / cell_size)
    return CostMap(np.ones((h, w)), origin_xy_m=(float(xmin), float(ymin)), cell_size_m=cell_size)


def _read_route(path: Path, crs: CRS | None, source_crs: CRS | None = None) -> Route:
    """A route from a CSV of waypoints (x, y in ``source_crs``, the field file's, else metres
    of the map) or a coverage plan's GeoJSON, projected to ``crs``."""
    from agriplan.mission import route_from_csv, route_from_geojson

    suffix = path.suffix.lower()
    if suffix == ".csv":
        return route_from_csv(path, source_crs=source_crs, crs=crs)
    if suffix in (".geojson", ".json"):
        return route_from_geojson(path, crs=crs)
    raise InvalidInputError(f"--route {path}: give a .csv of x,y or a coverage plan .geojson")


@orchard_app.command("simulate")
def simulate_cmd(
    out: Annotated[Path, typer.Option("--out", metavar="DIR", help="Folder for logs and figures.")],
    battery_wh: Annotated[
        float, typer.Option("--battery-wh", metavar="WH", help="Battery capacity, Wh.")
    ],
    rows: RowsOpt = None,
    row_length: RowLengthOpt = None,
    row_spacing: RowSpacingOpt = None,
    tree_spacing: TreeSpacingOpt = 0.0,
    orientation: OrientationOpt = 90.0,
    layout: LayoutOpt = None,
    paper_map: PaperOpt = False,
    dock: SimDockOpt = None,
    route_file: Annotated[
        Path | None,
        typer.Option(
            "--route",
            metavar="FILE",
            help=(
                "Drive this route instead: a coverage plan GeoJSON, or a CSV of x,y metres "
                "(or the lon/lat waypoints cover --csv writes, with --field); tool_on is kept."
            ),
        ),
    ] = None,
    field_file: Annotated[
        Path | None,
        typer.Option(
            "--field",
            metavar="FILE",
            help="Field the --route runs on (any field file; pick one with --index, --id or "
            "--where): outside the boundary and on obstacles is impassable.",
        ),
    ] = None,
    index: _common.IndexOpt = None,
    field_id: _common.IdOpt = None,
    where: _common.WhereOpt = None,
    crs: _common.CrsOpt = None,
    policy: Annotated[
        str, typer.Option("--policy", help="Return policy: proactive | random.")
    ] = "proactive",
    seed: Annotated[int, typer.Option("--seed", metavar="N", help="Random seed.")] = 0,
    events: Annotated[
        Path | None,
        typer.Option(
            "--events",
            metavar="FILE",
            help="Scheduled cost changes, a JSON list or GeoJSON: at_s (seconds), rect, polygon "
            "or a GeoJSON geometry, set or add (cost). " + _REGION_CRS,
        ),
    ] = None,
    terrain: Annotated[
        Path | None,
        typer.Option(
            "--terrain",
            metavar="FILE",
            help="Terrain cost regions known from the start (the format of --events, no at_s). "
            + _REGION_CRS,
        ),
    ] = None,
    reserve: Annotated[
        float, typer.Option("--reserve", metavar="PCT", help="Battery reserve, percent.")
    ] = 10.0,
    recharge: Annotated[
        str, typer.Option("--recharge", help="Recharge model: fixed | cccv.")
    ] = "fixed",
    recharge_time: Annotated[
        float, typer.Option("--recharge-time", metavar="S", help="Fixed recharge time, seconds.")
    ] = 600.0,
    charge_power: Annotated[
        float, typer.Option("--charge-power", metavar="W", help="CC-CV charging power, W.")
    ] = 500.0,
    cell_size: Annotated[
        float | None,
        typer.Option("--cell-size", metavar="M", help="Grid cell, metres (paper map: 1)."),
    ] = None,
    inflate: Annotated[
        float | None,
        typer.Option(
            "--inflate",
            metavar="M",
            help="Clearance from rows, metres (default half width); with --field, from the "
            "field edge and obstacles (default 0).",
        ),
    ] = None,
    sensor_range: Annotated[
        float, typer.Option("--sensor-range", metavar="M", help="Range to notice changes, metres.")
    ] = 3.0,
    width: _common.WidthOpt = None,
    machine_file: _common.MachineFileOpt = None,
    work_speed: _common.WorkSpeedOpt = None,
    transit_speed: _common.TransitSpeedOpt = None,
    energy: _common.EnergyOpt = None,
    idle_power: _common.IdlePowerOpt = None,
    side_offset: SideOpt = None,
    turn_offset: TurnOpt = 1.0,
    as_json: JsonOpt = False,
    gif: Annotated[bool, typer.Option("--gif", help="Also write an animated GIF.")] = False,
    db: Annotated[
        Path | None,
        typer.Option(
            "--db",
            metavar="FILE.gpkg",
            help="Record store: append one application record per working stretch "
            "(needs --product and --dose).",
        ),
    ] = None,
    product: Annotated[
        str | None,
        typer.Option("--product", help="Product sprayed on the working legs, for --db."),
    ] = None,
    dose: Annotated[
        float | None,
        typer.Option(
            "--dose", metavar="PER_HA", help="Dose in the product's unit per ha (L or kg)."
        ),
    ] = None,
    water_rate: Annotated[
        float,
        typer.Option("--water-rate", metavar="L_PER_HA", help="Spray mix per hectare, L/ha."),
    ] = 200.0,
    crop: Annotated[
        str | None,
        typer.Option(
            "--crop",
            help="Crop of the --db records, e.g. grapes (default: the --field's crop property: "
            "crop, Afgroede, gewas or SNAR_BEZEICHNUNG; needed when there is none).",
        ),
    ] = None,
    start: Annotated[
        str | None,
        typer.Option(
            "--start",
            metavar="ISO8601",
            help="Mission start with time zone, e.g. 2026-06-01T09:00:00+02:00 "
            "(default: so that the mission ends now).",
        ),
    ] = None,
) -> None:
    """Simulate a mission with battery, return to the dock, recharge and resume.

    Writes events.csv, events.json, metrics.json, mission.png, battery.png (and mission.gif)
    into --out. A coverage plan is driven on its field with --route PLAN --field FILE (the
    dock defaults to the route's first point).

    Examples:

        agriplan orchard simulate --rows 10 --row-length 60 --row-spacing 4
        --battery-wh 200 --policy proactive --seed 1 --out out/orchard

        agriplan cover examples/fields/dk_parcels.geojson --id 11 --width 3 --turn-radius 5
        -o plan.geojson

        agriplan orchard simulate --route plan.geojson --field
        examples/fields/dk_parcels.geojson --id 11 --battery-wh 3000 --out out/plan
    """
    import matplotlib

    matplotlib.use("Agg")
    from rich.markup import escape
    from rich.progress import Progress

    from agriplan.geo.crs import crs_label
    from agriplan.grid import CostMap
    from agriplan.mission import (
        Battery,
        MissionConfig,
        check_on_map,
        make_recharge,
        parse_policy,
        read_changes,
        read_regions,
        simulate_mission,
        with_regions,
        write_events_csv,
        write_events_json,
        write_metrics_json,
    )
    from agriplan.mission.events import EventKind
    from agriplan.orchard.raster import layout_costmap
    from agriplan.orchard.route import row_route
    from agriplan.viz.mission import animate_mission, plot_battery, plot_mission

    pol = parse_policy(policy)
    sprayed = _spray_product(db, product, dose)
    lay = _layout(rows, row_length, row_spacing, tree_spacing, orientation, layout, paper_map, dock)
    if field_file is not None and lay is not None:
        raise InvalidInputError(
            "give --field (with --route) or an orchard layout (--paper-map, --layout, --rows), "
            "not both"
        )
    if field_file is not None and route_file is None:
        raise InvalidInputError(
            "--field needs --route FILE: the coverage plan GeoJSON (or CSV of x,y) to drive on it"
        )
    machine = _common.machine_from_options(
        width if width is not None else ("0.6" if machine_file is None else None),
        "0" if machine_file is None else None,
        machine_file,
        work_speed_kmh=work_speed,
        transit_speed_kmh=transit_speed,
        energy_wh_per_m=energy,
        idle_power_w=idle_power,
        name="orchard robot",
    )
    if not (math.isfinite(reserve) and 0 <= reserve < 100):
        raise InvalidInputError(f"--reserve must be a percentage in [0, 100), got {reserve!r}")
    if paper_map and cell_size is not None and cell_size != 1.0:
        raise InvalidInputError(
            f"--paper-map has 1 m cells, got --cell-size {cell_size:g}: drop --cell-size "
            "or use --rows/--row-length/--row-spacing"
        )
    cs = _common.positive(cell_size if cell_size is not None else 0.5, "--cell-size", "metres")
    if paper_map:
        cs = 1.0
    field = (
        _common.load_field(field_file, index=index, id=field_id, where=where, crs=crs)
        if field_file is not None
        else None
    )
    crop_name = _mission_crop(crop, field, lay) if db is not None else None
    if lay is not None:
        _note_left_out(lay)
    if route_file is not None:
        frame = field.crs if field is not None else (lay.crs if lay is not None else None)
        route = _read_route(route_file, frame, field.source_crs if field is not None else None)
        if route.crs is None and frame is not None:  # a CSV of x,y in the map's frame
            route = dataclasses.replace(route, crs=frame)
    elif lay is None:
        raise InvalidInputError(
            "no layout or route given: pass --paper-map, --layout FILE, "
            "--rows/--row-length/--row-spacing, or --route FILE"
        )
    else:
        route = row_route(lay, side_offset_m=side_offset, turn_offset_m=turn_offset)
    if lay is not None:
        source_crs, plan_crs, owner = lay.source_crs, lay.crs, "the layout file's CRS"
    elif field is not None:
        source_crs, plan_crs, owner = field.source_crs, field.crs, "the field file's CRS"
    else:
        source_crs, plan_crs, owner = None, route.crs, "the route's metres"
    hint = _coordinates_hint(source_crs, plan_crs, owner)
    terrain_regions = (
        read_regions(terrain, source_crs=source_crs, to_crs=plan_crs) if terrain is not None else ()
    )
    changes = (
        read_changes(events, source_crs=source_crs, to_crs=plan_crs) if events is not None else ()
    )
    if lay is not None:
        infl = inflate if inflate is not None else machine.width_m / 2
        costmap = layout_costmap(lay, cs, inflate_m=infl, regions=terrain_regions)
        dock_xy = lay.dock_xy_m
    else:
        if field is not None:
            base = CostMap.from_field(field, cs, inflate_m=inflate if inflate is not None else 0.0)
        else:
            base = _open_map(route, cs)
        costmap = with_regions(base, terrain_regions)
        if dock is None:
            dock_xy = (float(route.points_m[0, 0]), float(route.points_m[0, 1]))
        elif field is not None:  # in the field file's CRS, as cover's --entry and --exit
            dock_xy = _common.source_xy(field, *_common.parse_xy(dock, "--dock"), "--dock")
        else:
            dock_xy = _common.parse_xy(dock, "--dock")
    check_on_map(costmap, terrain_regions, f"--terrain {terrain} region", hint)
    check_on_map(costmap, [c.region for c in changes], f"--events {events} change", hint)
    config = MissionConfig(
        battery=Battery(battery_wh, reserve_fraction=reserve / 100.0),
        policy=pol,
        recharge=make_recharge(recharge, seconds=recharge_time, power_w=charge_power),
        seed=seed,
        changes=changes,
        sensor_range_m=sensor_range,
    )
    out = _common.output_dir(out)
    # Only on a terminal: redirected stderr gets nothing but the error line, if any.
    quiet = not _common.err_console.is_terminal
    with Progress(transient=True, console=_common.err_console, disable=quiet) as bar:
        task = bar.add_task("simulating", total=1.0)
        result = simulate_mission(
            costmap,
            route,
            machine,
            config,
            dock_xy_m=dock_xy,
            progress=lambda f: bar.update(task, completed=f),
        )
    for e in result.events:
        if e.kind is EventKind.CHANGE_AFTER_END:
            _common.err_console.print(
                f"[yellow]warning:[/] --events: {escape(e.detail)}", markup=True
            )
    write_events_csv(result, out / "events.csv")
    write_events_json(result, out / "events.json")
    write_metrics_json(result, out / "metrics.json")
    if db is not None and sprayed is not None and crop_name is not None:
        name = field.name if field is not None else (lay.name if lay is not None else "route")
        ids, stored_in = _record_mission(
            result,
            costmap,
            db,
            sprayed,
            float(dose or 0.0),
            water_rate,
            machine.width_m,
            start,
            plan_crs,
            name,
            crop_name,
        )
        _common.err_console.print(
            f"{len(ids)} application records (crop {crop_name.lower()!r}) appended to {db}, "
            "stored in "
            f"{crs_label(stored_in)}"
            + (
                ""
                if _same_crs(stored_in, plan_crs)
                else f" (the mission ran in {crs_label(plan_crs)})"
            )
        )
    regions = [*terrain_regions, *(c.region for c in config.changes)]
    plot_mission(result, costmap, layout=lay, regions=regions, path=out / "mission.png")
    plot_battery(result, path=out / "battery.png")
    if gif:
        animate_mission(result, costmap, out / "mission.gif", layout=lay)
    m = result.metrics
    if as_json:
        summary = json.loads((out / "metrics.json").read_text())
        summary.pop("planning_s_per_leg")  # the full list stays in metrics.json
        typer.echo(json.dumps(summary))
        return
    from rich.table import Table

    table = Table(title=f"mission ({pol}, seed {seed}) -> {out}")
    table.add_column("metric")
    table.add_column("value", justify="right")
    rows_out: list[tuple[str, Any]] = [
        ("distance working / total (m)", f"{m.distance_working_m:.1f} / {m.distance_total_m:.1f}"),
        ("energy used / charged (Wh)", f"{m.energy_used_wh:.1f} / {m.energy_charged_wh:.1f}"),
        ("time total (min)", f"{m.time_total_s / 60:.1f}"),
        ("dock trips", m.dock_trips),
        ("replans", m.replans),
        ("route points visited", f"{m.points_visited} / {m.points_total}"),
        ("planning per leg, median (ms)", f"{m.planning_s_median * 1000:.3f}"),
        ("lowest battery (%)", f"{m.min_battery_pct:.1f}"),
        ("stranded", "yes" if m.stranded else "no"),
        ("completed", "yes" if m.completed else "no"),
    ]
    if config.changes:
        late = f"{m.changes_applied} / {m.changes_after_end}"
        rows_out.insert(5, ("cost changes happened / after the end", late))
    for k, v in rows_out:
        table.add_row(k, str(v))
    _common.console.print(table)


@orchard_app.command("paper-cases")
def paper_cases_cmd(
    out: Annotated[Path, typer.Option("--out", metavar="DIR", help="Folder for the figures.")],
    repeats: Annotated[
        int, typer.Option("--repeats", metavar="N", help="Timing repeats (median).")
    ] = 5,
    as_json: JsonOpt = False,
) -> None:
    """The seed's Fig. 11-14 returns: path cost and planning time beside the paper's times.

    Example: agriplan orchard paper-cases --out out/orchard/paper
    """
    import matplotlib

    matplotlib.use("Agg")
    from agriplan.orchard.paper import paper_costmap, run_paper_cases
    from agriplan.viz.mission import plot_paper_case

    if repeats < 1:
        raise InvalidInputError(f"--repeats must be >= 1, got {repeats}")
    out = _common.output_dir(out)
    results = run_paper_cases(repeats=repeats)
    cm = paper_costmap()
    records: list[dict[str, Any]] = []
    labels = ("to dock", "to dock +2", "back", "back +2")
    for r in results:
        plot_paper_case(r, cm, path=out / f"fig{r.case.figure}.png")
        for j, lab in enumerate(labels):
            records.append(
                {
                    "figure": r.case.figure,
                    "start": list(r.case.start),
                    "case": lab,
                    "cost": r.cost[j],
                    "dstar_fresh_s": r.seconds_fresh[j],
                    "dstar_repair_s": None
                    if math.isnan(r.seconds_replan[j])
                    else r.seconds_replan[j],
                    "paper_s": None if math.isnan(r.case.paper_s[j]) else r.case.paper_s[j],
                }
            )
    (out / "paper_cases.json").write_text(json.dumps(records, indent=1), encoding="utf-8")
    if as_json:
        typer.echo(json.dumps(records))
        return
    from rich.table import Table

    table = Table(title="seed (C) returns on the paper's map (dock (1,1))")
    for col in ("fig", "from", "case", "cost", "D* Lite (ms)", "repair (ms)", "paper (s)"):
        table.add_column(col, justify="right")
    for rec in records:
        table.add_row(
            rec["figure"],
            str(tuple(rec["start"])),
            rec["case"],
            f"{rec['cost']:.3f}",
            f"{rec['dstar_fresh_s'] * 1000:.3f}",
            "" if rec["dstar_repair_s"] is None else f"{rec['dstar_repair_s'] * 1000:.3f}",
            "" if rec["paper_s"] is None else f"{rec['paper_s']:.3f}",
        )
    _common.console.print(table)
    _common.console.print(f"figures and paper_cases.json in {out}")


def register(app: typer.Typer) -> None:
    """Add the orchard commands to the root app."""
    app.add_typer(orchard_app, name="orchard")


def _spray_product(db: Path | None, product: str | None, dose: float | None) -> Any:
    """The product a mission with ``--db`` sprays, looked up before the mission runs."""
    if db is None:
        if product is not None or dose is not None:
            raise InvalidInputError("--product and --dose go with --db FILE.gpkg; add --db")
        return None
    if product is None or dose is None:
        raise InvalidInputError("--db needs --product and --dose for the application records")
    from agriplan.records.catalog import default_catalog

    return default_catalog().product(product)


def _record_mission(
    result: Any,
    costmap: Any,
    db: Path,
    product: Any,
    dose: float,
    water_rate: float,
    width_m: float,
    start: str | None,
    crs: CRS | None,
    field_id: str,
    crop: str,
) -> tuple[list[int], CRS | None]:
    """Append the mission's working stretches to the record store.

    Returns the new ids and the CRS the store keeps them in; warns when the store's CRS is
    another one whose area of use the records lie outside.
    """
    from datetime import UTC, datetime, timedelta

    from agriplan.records import open_store
    from agriplan.records.from_mission import mission_records

    if start is None:
        duration = timedelta(seconds=math.ceil(result.metrics.time_total_s) + 1)
        when = datetime.now(UTC).replace(microsecond=0) - duration
    else:
        try:
            when = datetime.fromisoformat(start)
        except ValueError:
            raise InvalidInputError(
                f"--start {start!r} is not an ISO 8601 time like 2026-06-01T09:00:00+02:00"
            ) from None
    records = mission_records(
        result,
        costmap,
        product=product,
        dose_per_ha=dose,
        width_m=width_m,
        water_rate_l_per_ha=water_rate,
        start=when,
        crs=crs.to_string() if crs is not None else None,
        field_id=field_id,
        crop=crop,
    )
    with open_store(db) as store:
        ids = list(store.append(records))
        stored_in = store.crs
    if records and crs is not None and stored_in is not None and not _same_crs(stored_in, crs):
        _warn_outside_area_of_use(records, crs, stored_in, db)
    return ids, stored_in


def _same_crs(a: CRS | None, b: CRS | None) -> bool:
    return (a is None and b is None) or (a is not None and b is not None and a.equals(b))


def _warn_outside_area_of_use(records: list[Any], crs: CRS, store_crs: CRS, db: Path) -> None:
    """Warn when reprojected records fall outside the area the store's CRS is made for."""
    import shapely

    from agriplan.geo.crs import WGS84, crs_label, transform_geometry

    area = store_crs.area_of_use
    if area is None:
        return
    lonlat = transform_geometry(shapely.union_all([r.geometry for r in records]), crs, WGS84)
    west, south, east, north = lonlat.bounds
    if west >= area.west and east <= area.east and south >= area.south and north <= area.north:
        return
    _common.err_console.print(
        f"[yellow]warning:[/] the records lie at lon {west:.4f}..{east:.4f}, lat "
        f"{south:.4f}..{north:.4f}, outside the area of use of {db}'s "
        f"{crs_label(store_crs)} (lon {area.west:g}..{area.east:g}, lat {area.south:g}.."
        f"{area.north:g}): keep them in a store of their own region",
        markup=True,
    )


def _mission_crop(crop: str | None, field: Any, layout: OrchardLayout | None) -> str:
    """The crop of a mission's records: ``--crop``, else the field's crop property."""
    from agriplan.records.from_mission import CROP_KEYS, crop_from_properties

    if crop is not None:
        if not crop.strip():
            raise InvalidInputError("--crop must name a crop, e.g. --crop grapes")
        return crop.strip()
    if field is not None:
        found = crop_from_properties(field.properties)
        if found is not None:
            return found[0]
        what = f"the field {field.name!r} has no crop property ({', '.join(CROP_KEYS)})"
    elif layout is not None:
        what = f"the layout {layout.name!r} names no crop"
    else:
        what = "a route alone names no crop"
    raise InvalidInputError(f"--db needs the crop sprayed: {what}; give --crop, e.g. --crop grapes")


def _coordinates_hint(source: CRS | None, planning: CRS | None, owner: str) -> str:
    """How --events and --terrain coordinates are read, for messages."""
    from agriplan.geo.crs import crs_label

    if source is not None:
        unit = "lon,lat degrees, " if source.is_geographic else ""
        return (
            f"coordinates read in {crs_label(source)}, {unit}{owner}, unless a GeoJSON "
            "declares its crs"
        )
    if planning is not None:
        return f"coordinates read in {crs_label(planning)} metres, {owner}"
    return "coordinates read in local metres"


def _note_left_out(layout: OrchardLayout) -> None:
    """Say which lines and points of a layout file were not taken as rows or trees."""
    from collections import Counter

    left = layout.properties.get("left_out") or []
    if not left:
        return
    counts = ", ".join(f"{n} x {what}" for what, n in Counter(left).most_common())
    _common.err_console.print(
        f"note: {layout.name}: left out what is no row or tree/post: {counts}",
        markup=False,
    )
