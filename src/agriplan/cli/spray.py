"""Commands: agriplan spray uniformity | experiment | follow | card.

Lengths on this command line are millimetres and nozzle speeds mm/s, as in the paper (Ogawa et
al.); angles are degrees. They are converted to metres, m/s and radians here.
"""

from __future__ import annotations

import json
import math
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from agriplan.cli import _common

if TYPE_CHECKING:
    from agriplan.spray.experiment import SprayExperiment
    from agriplan.spray.follower import FollowResult

__all__ = ["register"]

spray_app = typer.Typer(
    name="spray",
    help=(
        "Spraying robot: spray uniformity of card photos (GLCM ASM/IDM/CON, coverage, CV), the "
        "paper's robot-vs-person and canopy-following experiments.\n\n"
        "Example: agriplan spray uniformity examples/spray/robot_card.png --json"
    ),
    no_args_is_help=True,
    context_settings={"help_option_names": ["-h", "--help"]},
)

SeedOpt = Annotated[
    int, typer.Option("--seed", help="Random seed (same seed, same result).", min=0)
]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print the results as JSON.")]
_CARD_SUFFIXES = (".png", ".tif", ".tiff", ".bmp")


@spray_app.command("uniformity")
def uniformity(
    images: Annotated[
        list[Path], typer.Argument(help="PNG, JPEG or TIFF photos of spray cards or papers.")
    ],
    as_json: JsonOpt = False,
    channel: Annotated[
        str, typer.Option(help="Channel of a colour image: green, red, blue or luma.")
    ] = "green",
    distance: Annotated[
        list[int] | None,
        typer.Option("--distance", help="GLCM distance, pixels (repeat for several; default 1)."),
    ] = None,
    angle: Annotated[
        list[float] | None,
        typer.Option(
            "--angle", help="GLCM angle, degrees, 0 = right, 90 = up (repeat; default 0)."
        ),
    ] = None,
    levels: Annotated[int, typer.Option(help="Grey levels of the GLCM, 2..256.")] = 256,
    threshold: Annotated[
        float | None,
        typer.Option(help="Grey level 0..255 at or below which a pixel is sprayed (default Otsu)."),
    ] = None,
    width_px: Annotated[
        int | None,
        typer.Option(
            "--width-px",
            metavar="PX",
            help="Resample every image to this many pixels across (area mean) before the "
            "analysis, so photos from different cameras compare; default: each image as it is.",
        ),
    ] = None,
    plot: Annotated[
        Path | None,
        typer.Option(
            "--plot",
            metavar="FIGURE.png",
            help="Draw each image beside its grey-level profiles (cf. Fig. 9) into a figure.",
        ),
    ] = None,
    profile_axis: Annotated[
        str,
        typer.Option(
            "--profile-axis",
            help="Profiles of --plot along the rows (horizontal) or down the columns (vertical).",
        ),
    ] = "horizontal",
    csv_path: Annotated[
        Path | None,
        typer.Option(
            "--csv",
            metavar="TABLE.csv",
            help="Write the figures, settings and working size of each image, one row per image.",
        ),
    ] = None,
) -> None:
    """GLCM ASM, IDM, CON, coverage (%) and column/row CV (%) of each image, one row per image.

    The texture figures depend on the pixel size: crop the photos to the card and give
    --width-px to analyse them all at the same width (e.g. that of the smallest photo). Every
    figure is computed on the working image, whose size the table shows (px, columns × rows).
    JPEG compression smooths flat areas and raises ASM and IDM: prefer PNG or TIFF photos.

    Examples:

        agriplan spray uniformity examples/spray/robot_card.png examples/spray/person_card.png

        agriplan spray uniformity examples/spray/person_card.png --distance 1 --distance 2
        --angle 0 --angle 90 --json

        agriplan spray uniformity examples/spray/robot_card.png examples/spray/brick.png
        --width-px 256 --plot out/spray/uniformity.png --csv out/spray/uniformity.csv
    """
    import warnings

    from agriplan.errors import InvalidInputError
    from agriplan.spray.uniformity import analyse_image_file, parse_profile_axis
    from agriplan.viz._files import figure_path, make_folder

    distances = tuple(distance or [1])
    for a in angle or []:
        if not math.isfinite(a):
            raise InvalidInputError(f"--angle must be a finite number of degrees, got {a:g}")
    angles = tuple(math.radians(a) for a in (angle or [0.0]))
    axis = parse_profile_axis(profile_axis)
    if plot is not None:
        from agriplan.viz.spray import MAX_UNIFORMITY_PANELS

        if len(images) > MAX_UNIFORMITY_PANELS:
            raise InvalidInputError(
                f"--plot draws at most {MAX_UNIFORMITY_PANELS} images, got {len(images)}; "
                "plot them in several runs"
            )
        plot = figure_path(plot)
    if csv_path is not None:
        if csv_path.suffix.lower() != ".csv":
            raise InvalidInputError(f"--csv file {csv_path} must end in .csv: change the suffix")
        make_folder(csv_path.parent, "folder")
    reports = [
        analyse_image_file(
            path,
            channel=channel,
            distances_px=distances,
            angles_rad=angles,
            levels=levels,
            threshold=threshold,
            width_px=width_px,
        )
        for path in images
    ]
    sizes = sorted({(r.cols, r.rows) for r in reports}, reverse=True)
    with _common.report_warnings():
        if len({c for c, _ in sizes}) > 1:  # at one width the pixel size is the same
            listed = ", ".join(f"{c} × {r} px" for c, r in sizes)
            warnings.warn(
                f"the images differ in size ({listed}); ASM, IDM and CON depend on the pixel "
                "size, so compare them at one width: add --width-px "
                f"{min(c for c, _ in sizes)}",
                stacklevel=1,
            )
    if csv_path is not None:
        from dataclasses import replace

        from agriplan.spray.uniformity import write_reports_csv

        named = [replace(r, source=str(p)) for p, r in zip(images, reports, strict=True)]
        write_reports_csv(named, csv_path)
    if plot is not None:
        _plot_uniformity(images, reports, plot, axis, channel, width_px)
    if as_json:
        typer.echo(
            json.dumps(
                [{"file": str(p), **r.as_dict()} for p, r in zip(images, reports, strict=True)]
            )
        )
        return
    from rich import box
    from rich.table import Table

    scale = (
        "each image at its own size"
        if width_px is None
        else f"every image resampled to {width_px} px across"
    )
    table = Table(
        title=f"Spray uniformity: GLCM d={list(distances)} px, angle={list(angle or [0.0])}°, "
        f"{levels} levels, {scale} (px = columns × rows analysed); cov % = share at or below "
        "grey thr; CV of column / row means",
        box=box.SIMPLE_HEAD,
    )
    table.add_column("image", overflow="fold", min_width=16)
    for name in ("px", "ASM", "IDM", "CON", "cov %", "thr", "CVcol%", "CVrow%"):
        table.add_column(name, justify="right", no_wrap=True)
    for path, r in zip(images, reports, strict=True):
        table.add_row(
            path.name,
            f"{r.cols}×{r.rows}",
            f"{r.asm:.5f}",
            f"{r.idm:.4f}",
            f"{r.con:.2f}",
            f"{r.coverage_pct:.1f}",
            f"{r.threshold:.0f}",
            _fmt(r.cv_columns_pct),
            _fmt(r.cv_rows_pct),
        )
    _common.console.print(table)
    for written in (csv_path, plot):
        if written is not None:
            _common.console.print(f"wrote {written}")


def _plot_uniformity(
    images: list[Path],
    reports: list[Any],
    plot: Path,
    axis: Any,
    channel: str,
    width_px: int | None,
) -> None:
    """The --plot figure: each image read again and brought to the working size of its report."""
    from agriplan.spray.image import grey_channel, read_image
    from agriplan.spray.uniformity import resample_to_width
    from agriplan.viz.spray import plot_uniformity

    cards = []
    for path, report in zip(images, reports, strict=True):
        grey = grey_channel(read_image(path), channel)
        cards.append((report, grey if width_px is None else resample_to_width(grey, width_px)))
    plot_uniformity(cards, plot, axis=axis)


def _fmt(value: float) -> str:
    return "n/a" if not math.isfinite(value) else f"{value:.2f}"


@spray_app.command("experiment")
def experiment(
    out: Annotated[
        Path, typer.Option("--out", help="Folder for images, figures and results.json.")
    ],
    seed: SeedOpt = 0,
    units: Annotated[
        int, typer.Option(help="Unit areas the robot sprays along the row.", min=1)
    ] = 3,
    distance: Annotated[
        float, typer.Option(help="Nozzle-paper distance of the card test, mm.")
    ] = 300.0,
    speed: Annotated[float, typer.Option(help="Nozzle speed of the card test, mm/s.")] = 200.0,
    nozzle: Annotated[str, typer.Option(help="Nozzle: hollow-cone or flat-fan.")] = "hollow-cone",
    db: Annotated[
        Path | None,
        typer.Option(
            "--db", help="Record store (GeoPackage) to append one record per unit area to."
        ),
    ] = None,
    product: Annotated[
        str | None,
        typer.Option(help="Product name from the catalogue, for the records (e.g. Topas)."),
    ] = None,
    dose: Annotated[
        float | None,
        typer.Option(
            help="Product dose for the records, in the product's unit per ha (L/ha or kg/ha)."
        ),
    ] = None,
    field_id: Annotated[
        str, typer.Option(help="Field id written in the records.")
    ] = "trellis-test",
    start: Annotated[
        str | None,
        typer.Option(
            help="Start time of the run, ISO 8601 with time zone (default: now, minus the run)."
        ),
    ] = None,
    as_json: JsonOpt = False,
) -> None:
    """Robot vs person on flat paper (ASM, IDM, CON; Fig. 9) and canopy following (Fig. 11).

    The card test runs at 300 mm and 200 mm/s (see --distance, --speed).

    The follower runs at 50, 100 and 200 mm/s over a generated canopy with bunches.

    Writes the card PNGs, the two figures, profiles.csv and results.json into --out.

    --db (with --product and --dose) appends one application record per sprayed unit area.

    The records' polygons are in the paper's local frame, metres, with no CRS.

    Examples:

        agriplan spray experiment --out out/spray --seed 1

        agriplan spray experiment --out out/spray --db out/records.gpkg --product Topas --dose 0.25
    """
    from agriplan.errors import InvalidInputError
    from agriplan.spray.deposit import Nozzle, parse_nozzle_kind
    from agriplan.spray.experiment import CardSettings, run_spray_experiment
    from agriplan.viz.spray import plot_cards, plot_following, plot_profiles

    if db is not None and (product is None or dose is None):
        raise InvalidInputError(
            "--db needs --product and --dose for the application records; give both"
        )
    when = _parse_start(start)
    settings = CardSettings(
        distance_m=_common.positive(distance, "--distance", "mm") / 1000.0,
        speed_mps=_common.positive(speed, "--speed", "mm/s") / 1000.0,
        nozzle=Nozzle(kind=parse_nozzle_kind(nozzle)),
    )
    out = _common.output_dir(out)
    result = run_spray_experiment(seed=seed, units=units, settings=settings)
    _save_png(out / "robot_card.png", result.robot.image)
    _save_png(out / "person_card.png", result.person.image)
    plot_cards([("robot", result.robot.image), ("person", result.person.image)], out / "cards.png")
    plot_profiles(
        [("robot", result.robot.profile), ("person", result.person.profile)],
        out / "fig9_profiles.png",
    )
    plot_following(result.following.canopy, result.following.runs, out / "fig11_following.png")
    with (out / "profiles.csv").open("w", encoding="utf-8") as handle:
        handle.write("pixel,robot_grey,person_grey\n")
        for i, (a, b) in enumerate(zip(result.robot.profile, result.person.profile, strict=True)):
            handle.write(f"{i},{a:.2f},{b:.2f}\n")
    if when is None:
        total = result.units[-1].end_s if result.units else 0.0
        when = datetime.fromtimestamp(math.floor(datetime.now(UTC).timestamp() - total - 1.0), UTC)
    payload = _experiment_payload(result, when)
    if db is not None:
        ids = _write_records(result, db, product or "", float(dose or 0.0), field_id, when)
        payload["records"] = {"db": str(db), "ids": ids}
    (out / "results.json").write_text(json.dumps(payload, indent=2), encoding="utf-8")
    if as_json:
        typer.echo(json.dumps(payload))
        return
    _print_experiment(result, out, payload)


def _parse_start(start: str | None) -> datetime | None:
    from agriplan.errors import InvalidInputError

    if start is None:
        return None
    try:
        when = datetime.fromisoformat(start)
    except ValueError:
        raise InvalidInputError(
            f"--start {start!r} is not an ISO 8601 time like 2026-06-01T09:00:00+02:00"
        ) from None
    if when.tzinfo is None:
        raise InvalidInputError(f"--start {start!r} has no time zone; add one, e.g. +00:00")
    return when


def _save_png(path: Path, image: Any) -> None:
    from PIL import Image

    Image.fromarray(image).save(path)


def _tracking(run: FollowResult) -> dict[str, float]:
    e = run.error
    return {
        "speed_mm_s": round(run.speed_mps * 1000, 3),
        "samples_per_s2": run.samples_per_step,
        "mean_mm": e.mean_m * 1000,
        "rms_mm": e.rms_m * 1000,
        "max_mm": e.max_abs_m * 1000,
        "within_30mm_pct": e.share_within * 100,
        "horizontal_steps": int(run.step_horizontal.sum()),
        "max_range_readings": int((~run.reading_used).sum()),
    }


def _experiment_payload(result: SprayExperiment, start: datetime) -> dict[str, Any]:
    import dataclasses
    from datetime import timedelta

    from agriplan.spray.experiment import seed_findings

    s = result.settings
    return {
        "seed": result.seed,
        "setting": {
            "distance_mm": s.distance_m * 1000,
            "speed_mm_s": s.speed_mps * 1000,
            "line_spacing_mm": s.line_spacing_m * 1000,
            "flow_l_per_min": s.flow_l_per_min,
        },
        "uniformity": {
            card.operator: card.report.as_dict() for card in (result.robot, result.person)
        },
        "robot_more_uniform": {
            "asm_higher": result.robot.report.asm > result.person.report.asm,
            "idm_higher": result.robot.report.idm > result.person.report.idm,
            "con_lower": result.robot.report.con < result.person.report.con,
        },
        "seed_findings": [dataclasses.asdict(f) for f in seed_findings(result)],
        "following": {
            "y_m": result.following.y_m,
            "runs": [_tracking(r) for r in result.following.runs],
        },
        "units": [
            {
                "index": u.index,
                "start": (start + timedelta(seconds=u.start_s)).isoformat(),
                "end": (start + timedelta(seconds=u.end_s)).isoformat(),
                "polygon_wkt": u.polygon.wkt,
                "area_m2": u.area_m2,
                "volume_l": u.volume_l,
                "water_rate_l_per_ha": u.water_rate_l_per_ha,
            }
            for u in result.units
        ],
    }


def _write_records(
    result: SprayExperiment,
    db: Path,
    product_name: str,
    dose: float,
    field_id: str,
    start: datetime,
) -> list[int]:
    from datetime import timedelta

    from agriplan.records import ApplicationRecord, Source, open_store
    from agriplan.records.catalog import default_catalog

    product = default_catalog().product(product_name)
    records = [
        ApplicationRecord(
            time=start + timedelta(seconds=u.start_s),
            machine="spray-robot",
            operator="simulation",
            field_id=field_id,
            plot_id=f"unit-{u.index}",
            crop="grapes",
            geometry=u.polygon,
            crs=None,
            product=product,
            dose_per_ha=dose,
            volume_l=u.volume_l,
            water_rate_l_per_ha=u.water_rate_l_per_ha,
            source=Source.SIMULATION,
            note=f"agriplan spray experiment, seed {result.seed}, unit {u.index}",
        )
        for u in result.units
    ]
    with open_store(db) as store:
        return list(store.append(records))


def _print_tracking(title: str, rows: list[dict[str, Any]]) -> None:
    """The tracking errors of the follower, one row per speed (rows from :func:`_tracking`)."""
    from rich.table import Table

    table = Table(title=title)
    for name in (
        "speed mm/s",
        "readings per S/2",
        "mean mm",
        "RMS mm",
        "max mm",
        "within ±30 mm %",
    ):
        table.add_column(name, justify="right")
    for row in rows:
        table.add_row(
            f"{row['speed_mm_s']:.0f}",
            str(row["samples_per_s2"]),
            f"{row['mean_mm']:.1f}",
            f"{row['rms_mm']:.1f}",
            f"{row['max_mm']:.1f}",
            f"{row['within_30mm_pct']:.0f}",
        )
    _common.console.print(table)


def _print_experiment(result: SprayExperiment, out: Path, payload: dict[str, Any]) -> None:
    from rich.table import Table

    s = result.settings
    table = Table(
        title=f"Spray uniformity at {s.distance_m * 1000:.0f} mm, "
        f"{s.speed_mps * 1000:.0f} mm/s (seed {result.seed})"
    )
    for name in ("operator", "ASM", "IDM", "CON", "CV across lines %", "mean grey"):
        table.add_column(name, justify="right")
    for card in (result.robot, result.person):
        r = card.report
        table.add_row(
            card.operator,
            f"{r.asm:.5f}",
            f"{r.idm:.4f}",
            f"{r.con:.3f}",
            _fmt(r.cv_columns_pct),
            f"{r.mean_grey:.1f}",
        )
    _common.console.print(table)
    _print_tracking("Canopy following (error = distance - 300 mm)", payload["following"]["runs"])
    findings = Table(
        title="The seed's findings beside ours (its Table 2 values are not in its text)"
    )
    for name in ("finding", "seed", "ours", "holds"):
        findings.add_column(name, justify="left" if name in ("finding", "ours") else "right")
    for f in payload["seed_findings"]:
        findings.add_row(f["finding"], f["seed"], f["ours"], "yes" if f["holds"] else "no")
    _common.console.print(findings)
    units = sum(u.volume_l for u in result.units)
    _common.console.print(f"{len(result.units)} unit areas sprayed, {units:.3f} L in all")
    if "records" in payload:
        _common.console.print(
            f"{len(payload['records']['ids'])} records appended to {payload['records']['db']}"
        )
    _common.console.print(
        f"wrote {out}/: robot_card.png person_card.png cards.png fig9_profiles.png "
        "fig11_following.png profiles.csv results.json"
    )


@spray_app.command("follow")
def follow(
    speed: Annotated[
        list[float] | None,
        typer.Option("--speed", help="Nozzle speed, mm/s (repeat; default 50, 100, 200)."),
    ] = None,
    canopy: Annotated[
        Path | None,
        typer.Option(
            help="Canopy profile CSV with x_m,height_m[,no_leaf] (or x_mm,height_mm); "
            "default a generated canopy."
        ),
    ] = None,
    seed: SeedOpt = 0,
    target: Annotated[float, typer.Option(help="Nozzle-canopy distance to hold, mm.")] = 300.0,
    out: Annotated[Path | None, typer.Option(help="Write the Fig. 11-like PNG here.")] = None,
    as_json: JsonOpt = False,
) -> None:
    """Run the distance follower over a canopy at each speed and print the tracking errors.

    Examples:

        agriplan spray follow --speed 50 --speed 200 --seed 2 --out out/spray/follow.png

        agriplan spray follow --canopy examples/spray/canopy_profile.csv --json
    """
    from agriplan.spray.canopy import read_canopy_csv
    from agriplan.spray.experiment import canopy_following
    from agriplan.spray.follower import FollowerSettings
    from agriplan.viz._files import figure_path

    speeds = tuple(
        _common.positive(v, "--speed", "mm/s") / 1000.0 for v in (speed or [50.0, 100.0, 200.0])
    )
    settings = FollowerSettings(target_distance_m=_common.positive(target, "--target", "mm") / 1000)
    if out is not None:
        out = figure_path(out)
    surface = read_canopy_csv(canopy) if canopy is not None else None
    result = canopy_following(surface, speeds_mps=speeds, settings=settings, seed=seed)
    runs, line = result.runs, result.y_m
    rows = [_tracking(r) for r in runs]
    if out is not None:
        from agriplan.viz.spray import plot_following

        plot_following(result.canopy, runs, out, target_distance_m=target / 1000.0)
    if as_json:
        typer.echo(json.dumps({"y_m": line, "runs": rows}))
        return
    _print_tracking(f"Canopy following along y = {line:.3f} m (target {target:.0f} mm)", rows)


@spray_app.command("card")
def card(
    out: Annotated[Path, typer.Argument(help="PNG file to write (256 × 256 RGB).")],
    operator: Annotated[str, typer.Option(help="Who sprays: robot or person.")] = "robot",
    distance: Annotated[float, typer.Option(help="Nozzle-paper distance, mm.")] = 300.0,
    speed: Annotated[float, typer.Option(help="Nozzle speed, mm/s.")] = 200.0,
    spacing: Annotated[float, typer.Option(help="Distance between spray lines, mm.")] = 100.0,
    nozzle: Annotated[str, typer.Option(help="Nozzle: hollow-cone or flat-fan.")] = "hollow-cone",
    angle: Annotated[float, typer.Option(help="Full spray angle of the nozzle, degrees.")] = 60.0,
    seed: SeedOpt = 0,
) -> None:
    """Simulate one sprayed paper and save the camera image (then try `spray uniformity` on it).

    Examples:

        agriplan spray card out/spray/person.png --operator person --seed 4
    """
    from agriplan.errors import InvalidInputError
    from agriplan.spray.deposit import Nozzle, parse_nozzle_kind
    from agriplan.spray.experiment import CardSettings, spray_card
    from agriplan.spray.operator import operator_model

    who = operator_model(operator)
    if out.suffix.lower() not in _CARD_SUFFIXES:
        raise InvalidInputError(
            f"card image file {out} must end in .png, .tif or .bmp (lossless, so the texture "
            "stays as sprayed): change the suffix"
        )
    if not (math.isfinite(angle) and 0 < angle <= 150):
        raise InvalidInputError(
            f"--angle must be a full spray angle above 0 and at most 150 degrees, got {angle:g}"
        )
    settings = CardSettings(
        distance_m=_common.positive(distance, "--distance", "mm") / 1000.0,
        speed_mps=_common.positive(speed, "--speed", "mm/s") / 1000.0,
        line_spacing_m=_common.positive(spacing, "--spacing", "mm") / 1000.0,
        nozzle=Nozzle(kind=parse_nozzle_kind(nozzle), spray_angle_rad=math.radians(angle)),
    )
    _common.output_dir(out.parent, "card")
    result = spray_card(who, settings, seed=seed)
    _save_png(out, result.image)
    r = result.report
    _common.console.print(
        f"wrote {out}: ASM {r.asm:.5f}, IDM {r.idm:.4f}, CON {r.con:.3f}, "
        f"{result.track.sprayed_l:.3f} L sprayed"
    )


def register(app: typer.Typer) -> None:
    """Add the spray commands to the root app."""
    app.add_typer(spray_app, name="spray")
