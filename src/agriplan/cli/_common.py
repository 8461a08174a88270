"""Helpers every command module shares: consoles, the one-line error, option parsing."""

from __future__ import annotations

import math
import sys
import warnings
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.console import Console
from rich.markup import escape
from typer.core import TyperGroup

from agriplan.errors import AgriplanError, InvalidInputError, InvalidMachineError
from agriplan.machine import Machine

if TYPE_CHECKING:
    from agriplan.geo.field import Field

__all__ = [
    "AgriplanGroup",
    "CrsOpt",
    "EnergyOpt",
    "FieldArg",
    "HeadlandPassesOpt",
    "IdOpt",
    "IdlePowerOpt",
    "IndexOpt",
    "MachineFileOpt",
    "RepairOpt",
    "ReverseOpt",
    "TransitSpeedOpt",
    "TurnRadiusOpt",
    "TurnSpeedOpt",
    "WhereOpt",
    "WidthOpt",
    "WorkSpeedOpt",
    "console",
    "err_console",
    "load_field",
    "load_fields",
    "machine_from_options",
    "output_dir",
    "output_file",
    "parse_floats",
    "parse_where",
    "parse_xy",
    "positive",
    "report_warnings",
    "source_point",
    "source_xy",
]

# Tables piped to a file or a CI log are not cut to 80 columns.
PIPED_WIDTH = 160
console = Console(width=None if sys.stdout.isatty() else PIPED_WIDTH)
err_console = Console(stderr=True, highlight=False, soft_wrap=True)


def _error_line(message: str) -> None:
    """Print one red ``error:`` line on stderr (whitespace and line breaks folded)."""
    err_console.print(f"[bold red]error:[/] {escape(' '.join(message.split()))}", markup=True)


class AgriplanGroup(TyperGroup):
    """Root command group: an AgriplanError becomes one red line on stderr and exit code 1; a
    usage error (an unknown option, a value out of range) one line and exit code 2."""

    def invoke(self, ctx: Any) -> Any:
        try:
            return super().invoke(ctx)
        except AgriplanError as err:
            _error_line(str(err))
            raise typer.Exit(1) from None

    def main(
        self,
        args: Sequence[str] | None = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        windows_expand_args: bool = True,
        **extra: Any,
    ) -> Any:
        run = (args, prog_name, complete_var, False, windows_expand_args)
        if not standalone_mode:
            return super().main(*run, **extra)
        try:
            code = super().main(*run, **extra)
        except typer.TyperException as err:  # usage errors: unknown option, value out of range
            ctx = getattr(err, "ctx", None)
            where = f" (see {ctx.command_path} -h)" if ctx is not None else ""
            message = str(getattr(err, "format_message", err.__str__)())
            if message.strip():  # empty where the help was shown instead (no arguments given)
                _error_line(message + where)
            sys.exit(int(getattr(err, "exit_code", 2)))
        except typer.Abort:
            _error_line("aborted")
            sys.exit(1)
        sys.exit(code if isinstance(code, int) else 0)


def parse_floats(text: str, count: int, what: str) -> tuple[float, ...]:
    """Parse ``count`` comma-separated numbers, e.g. ``"10.5,20"``."""
    parts = [p.strip() for p in text.split(",")]
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != count:
        example = ",".join(["10"] * count)
        raise InvalidInputError(
            f"{what} must be {count} comma-separated numbers like {example}, got {text!r}"
        )
    return values


def parse_xy(text: str, what: str = "point") -> tuple[float, float]:
    """Parse ``"X,Y"`` into two floats."""
    x, y = parse_floats(text, 2, what)
    return x, y


SWAPPED_FAR_M = 10_000.0
"""A lon/lat point this far from its field, whose swap lies closer, is taken as lat,lon."""


def source_point(field: Field, text: str, what: str) -> tuple[float, float]:
    """Parse ``"X,Y"`` given in the field file's CRS into the planning CRS (:func:`source_xy`)."""
    x, y = parse_xy(text, what)
    return source_xy(field, x, y, what)


def source_xy(field: Field, x: float, y: float, what: str) -> tuple[float, float]:
    """A point given in the field file's CRS, in the planning CRS.

    Raises
    ------
    InvalidInputError
        The numbers are no position in the field file's CRS (UTM metres given for a lon/lat
        file, say); the message names that CRS.
    """
    from shapely.geometry import Point

    crs = field.source_crs
    geographic = crs is not None and crs.is_geographic
    p = field.from_source(Point(x, y))
    if (geographic and not (abs(x) <= 180 and abs(y) <= 90)) or not (
        math.isfinite(p.x) and math.isfinite(p.y)
    ):
        name = crs.to_string() if crs is not None else "the planning CRS"
        unit = "longitude,latitude in degrees" if geographic else "X,Y in its units"
        raise InvalidInputError(
            f"{what} {x:.10g},{y:.10g} is no position in the field file's CRS {name}: "
            f"give it as {unit}"
        )
    if geographic and abs(y) <= 180 and abs(x) <= 90:
        swapped = field.from_source(Point(y, x))
        far, near = (field.boundary.distance(q) for q in (p, swapped))
        if far > SWAPPED_FAR_M and near < SWAPPED_FAR_M:
            raise InvalidInputError(
                f"{what} {x:.10g},{y:.10g} lies {far / 1000:.0f} km from the field, but "
                f"{y:.10g},{x:.10g} lies within {near / 1000:.1f} km of it: give longitude "
                "first (lon,lat)"
            )
    return float(p.x), float(p.y)


def output_file(path: Path | None, suffixes: tuple[str, ...], flag: str) -> Path | None:
    """Check an output file's suffix and create its folder before any work is done (None
    passes), as figure files are.

    Raises
    ------
    InvalidInputError
        The suffix is not one of ``suffixes``, or the folder cannot be made.
    """
    if path is None:
        return None
    if path.suffix.lower() not in suffixes:
        raise InvalidInputError(
            f"{flag} {path} must end in {' or '.join(suffixes)}: change the file name"
        )
    output_dir(path.parent, flag)
    return path


def positive(value: float, flag: str, unit: str) -> float:
    """Check a flag's value in its command-line unit: a finite number above 0.

    Raises
    ------
    InvalidInputError
        ``value`` is zero, negative, infinite or NaN; the message names ``flag`` and ``unit``.
    """
    if not (math.isfinite(value) and value > 0):
        raise InvalidInputError(f"{flag} must be a positive number of {unit}, got {value:g}")
    return value


def output_dir(path: Path, flag: str = "--out") -> Path:
    """Create the folder a command writes into (``--out DIR``) and return it.

    Raises
    ------
    InvalidInputError
        ``path`` is a file or cannot be created.
    """
    from agriplan.viz._files import make_folder

    return make_folder(path, f"{flag} folder")


# --- Fields and machines, read the same way by every command -------------------------------

FieldArg = Annotated[
    Path,
    typer.Argument(
        help=(
            "Field file: GeoJSON, KML, Shapefile (.shp or .zip), GeoPackage, WKT, "
            "Fields2Cover GML, CSV of vertices, or an AgOpenGPS field folder."
        ),
        show_default=False,
    ),
]
IndexOpt = Annotated[
    int | None,
    typer.Option("--index", help="Pick the field at this position in the file (0-based)."),
]
HeadlandPassesOpt = Annotated[
    int | None,
    typer.Option(
        "--headland-passes",
        metavar="N",
        help="Headland (T-area) width in working widths; default: fewest in which turns fit.",
    ),
]
IdOpt = Annotated[
    str | None,
    typer.Option(
        "--id",
        help=(
            "Pick the field with this id (property id, src_index, fid or name; else a register "
            "number such as Marknr or FS_KENNUNG; or its name)."
        ),
    ),
]
WhereOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--where",
        metavar="KEY=VALUE",
        help="Pick fields by attribute, ignoring case; repeatable, e.g. --where crop=Poppel.",
    ),
]
CrsOpt = Annotated[
    str | None,
    typer.Option(
        "--crs",
        help="CRS of the input when the file names none (WKT, CSV, GeoJSON, .shp without .prj), "
        "e.g. EPSG:25832; 'local' for local metres.",
    ),
]
RepairOpt = Annotated[
    bool,
    typer.Option("--repair", help="Fix invalid polygons with make_valid and say what changed."),
]
WidthOpt = Annotated[
    str | None,
    typer.Option("--width", metavar="M", help="Working width of the implement, metres (> 0)."),
]
TurnRadiusOpt = Annotated[
    str | None,
    typer.Option(
        "--turn-radius",
        metavar="M",
        help="Minimum turning radius, metres (>= 0; 0 turns on the spot).",
    ),
]
MachineFileOpt = Annotated[
    Path | None,
    typer.Option(
        "--machine",
        metavar="FILE.toml",
        help="Machine TOML file (\\[machine] width_m, turn_radius_m, work_speed_kmh, ...); "
        "flags given as well win over it.",
    ),
]
WorkSpeedOpt = Annotated[
    str | None, typer.Option("--work-speed", metavar="KMH", help="Speed while working, km/h.")
]
TurnSpeedOpt = Annotated[
    str | None, typer.Option("--turn-speed", metavar="KMH", help="Speed while turning, km/h.")
]
TransitSpeedOpt = Annotated[
    str | None,
    typer.Option("--transit-speed", metavar="KMH", help="Speed in transit (tool up), km/h."),
]
ReverseOpt = Annotated[
    bool | None,
    typer.Option("--reverse/--no-reverse", help="Whether the machine may drive backwards."),
]
ReproducibleOpt = Annotated[
    bool,
    typer.Option(
        "--reproducible",
        help="Plan without deadlines: the same field always gives the same plan (a hard "
        "field takes a few seconds more). Default: aim at 2 s, so a hard field's plan can "
        "differ a little from run to run on a loaded machine.",
    ),
]
EndOverlapOpt = Annotated[
    float,
    typer.Option(
        "--end-overlap",
        metavar="SHARE",
        help="Where a track meets the headland obliquely, the share of its end that reaches "
        "over the headland, as section control's overlap setting: 1 leaves no gap (default), "
        "0.5 ends tracks at their centre line, 0 works no ground twice there.",
    ),
]


MopUpOpt = Annotated[
    bool | None,
    typer.Option(
        "--mop-up/--no-mop-up",
        help="Work the larger gaps the route leaves (wedges between cells, corners of odd "
        "parts) with straight passes after it (default: on plans of several cells only).",
    ),
]


def planning_options(reproducible: bool, end_overlap: float, mop_up: bool | None) -> dict[str, Any]:
    """The coverage options ``--reproducible``, ``--end-overlap`` and ``--mop-up`` set, as
    keywords of :class:`~agriplan.coverage.CoverageOptions` (the share checked)."""
    from agriplan.coverage.types import DEFAULT_EFFORT_S

    if not 0.0 <= end_overlap <= 1.0:
        raise InvalidInputError(
            f"--end-overlap must be a share between 0 and 1 (1 leaves no gap at the track "
            f"ends, 0 no overlap), got {end_overlap}"
        )
    return {
        "effort_s": None if reproducible else DEFAULT_EFFORT_S,
        "end_overlap": end_overlap,
        "mop_up": mop_up,
    }


EnergyOpt = Annotated[
    str | None,
    typer.Option("--energy", metavar="WH_PER_M", help="Energy used per metre driven, Wh/m."),
]
IdlePowerOpt = Annotated[
    str | None,
    typer.Option("--idle-power", metavar="W", help="Power drawn while standing, W."),
]


@contextmanager
def report_warnings() -> Iterator[None]:
    """Print warnings raised inside the block as yellow ``warning:`` lines on stderr."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            yield
        finally:
            seen: set[str] = set()
            for w in caught:
                text = " ".join(str(w.message).split())
                if text not in seen:
                    seen.add(text)
                    err_console.print(f"[yellow]warning:[/] {escape(text)}", markup=True)


def parse_where(where: str | Sequence[str] | Mapping[str, Any] | None) -> dict[str, str]:
    """Turn ``["crop=winter wheat", "year=2025"]`` (or one such string) into a dict."""
    if where is None:
        return {}
    if isinstance(where, Mapping):
        return {str(k): str(v) for k, v in where.items()}
    items = [where] if isinstance(where, str) else list(where)
    result: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise InvalidInputError(
                f"--where must be KEY=VALUE such as crop=winter wheat, got {item!r}"
            )
        result[key.strip()] = value.strip()
    return result


def load_field(
    path: str | Path,
    index: int | None = None,
    id: str | None = None,
    where: str | Sequence[str] | Mapping[str, Any] | None = None,
    crs: str | None = None,
    repair: bool = False,
) -> Field:
    """Read exactly one field as every command does (see :func:`agriplan.geo.read_field`).

    Warnings (repairs, an ignored ``--crs``) are printed on stderr.
    """
    from agriplan.geo import read_field

    with report_warnings():
        return read_field(
            path, index=index, id=id, where=parse_where(where) or None, crs=crs, repair=repair
        )


def load_fields(path: str | Path, crs: str | None = None, repair: bool = False) -> list[Field]:
    """Read every field of a file as every command does (see :func:`agriplan.geo.read_fields`)."""
    from agriplan.geo import read_fields

    with report_warnings():
        return read_fields(path, crs=crs, repair=repair)


def _number(value: str | float | None, flag: str, unit: str) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool):
        raise InvalidMachineError(f"{flag} must be a number in {unit}, got {value!r}")
    if isinstance(value, int | float):
        return float(value)
    try:
        return float(str(value).strip())
    except ValueError:
        raise InvalidMachineError(
            f"{flag} must be a number in {unit}, got {value!r}: e.g. {flag} 3"
        ) from None


def machine_from_options(
    width_m: str | float | None = None,
    turn_radius_m: str | float | None = None,
    machine_file: str | Path | None = None,
    *,
    work_speed_kmh: str | float | None = None,
    turn_speed_kmh: str | float | None = None,
    transit_speed_kmh: str | float | None = None,
    can_reverse: bool | None = None,
    energy_wh_per_m: str | float | None = None,
    idle_power_w: str | float | None = None,
    name: str | None = None,
) -> Machine:
    """Build the :class:`~agriplan.machine.Machine` from CLI flags and/or a TOML file.

    Speeds come in km/h (as on the command line) and are converted to m/s. Flags win over the
    file. Without a file, ``--width`` and ``--turn-radius`` are required.

    Raises
    ------
    InvalidMachineError
        A value that is not a number, out of range, or missing.
    """
    from agriplan.machine import KMH, machine_from_toml

    overrides: dict[str, Any] = {
        "width_m": _number(width_m, "--width", "metres"),
        "turn_radius_m": _number(turn_radius_m, "--turn-radius", "metres"),
        "energy_wh_per_m": _number(energy_wh_per_m, "--energy", "Wh per metre"),
        "idle_power_w": _number(idle_power_w, "--idle-power", "watts"),
        "can_reverse": can_reverse,
        "name": name,
    }
    for key, value, flag in (
        ("work_speed_mps", work_speed_kmh, "--work-speed"),
        ("turn_speed_mps", turn_speed_kmh, "--turn-speed"),
        ("transit_speed_mps", transit_speed_kmh, "--transit-speed"),
    ):
        kmh = _number(value, flag, "km/h")
        overrides[key] = None if kmh is None else kmh * KMH
    if machine_file is not None:
        return machine_from_toml(machine_file, **overrides)
    missing = [
        flag
        for flag, key in (("--width", "width_m"), ("--turn-radius", "turn_radius_m"))
        if overrides[key] is None
    ]
    if missing:
        raise InvalidMachineError(
            f"no {' and '.join(missing)} given: pass --width and --turn-radius (metres), "
            "or --machine FILE.toml"
        )
    return Machine(**{k: v for k, v in overrides.items() if v is not None})
