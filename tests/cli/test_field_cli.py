"""agriplan field info | plot | convert, through typer's runner and the installed command."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from agriplan.cli import _common
from agriplan.cli import field as field_cli
from agriplan.cli._common import AgriplanGroup
from agriplan.geo import read_field, read_fields

runner = CliRunner()


@pytest.fixture(scope="module")
def app() -> typer.Typer:
    # The field commands on a root group of their own, so these tests do not depend on the
    # other command families; the subprocess tests below use the real root.
    root = typer.Typer(cls=AgriplanGroup, pretty_exceptions_enable=False)

    @root.callback()
    def _root() -> None:
        """agriplan (test root)."""

    field_cli.register(root)
    return root


@pytest.fixture(scope="module")
def fields_dir(examples: Path) -> Path:
    return examples / "fields"


def test_info_json_matches_the_library(app, fields_dir: Path) -> None:
    result = runner.invoke(app, ["field", "info", str(fields_dir / "dk_parcels.geojson"),
                                 "--id", "4", "--json"])  # fmt: skip
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    field = read_field(fields_dir / "dk_parcels.geojson", id=4)
    assert data["area_ha"] == pytest.approx(field.area_ha)
    assert data["obstacles"] == len(field.obstacles) == 1
    assert data["properties"]["crop"] == "Vinterraps"
    assert "EPSG:32632" in data["crs_used"] and "EPSG:4326" in data["crs_read"]


def test_info_text(app, fields_dir: Path) -> None:
    result = runner.invoke(app, ["field", "info", str(fields_dir / "ee_field_130.wkt")])
    assert result.exit_code == 0, result.output
    assert "1.9882 ha" in result.stdout
    assert "concave vertices" in result.stdout
    assert "UTM zone 34N" in result.stdout


def test_info_lists_a_many_parcel_file(app, fields_dir: Path) -> None:
    result = runner.invoke(app, ["field", "info", str(fields_dir / "at_parcels.geojson")])
    assert result.exit_code == 0, result.output
    assert "6 fields" in result.stdout
    for src_index in (0, 2, 4, 17, 35, 48):
        assert f" {src_index} " in result.stdout
    listing = runner.invoke(app, ["field", "info", str(fields_dir / "at_parcels.geojson"),
                                  "--json"])  # fmt: skip
    rows = json.loads(listing.stdout)["fields"]
    assert [r["properties"]["src_index"] for r in rows] == [0, 2, 4, 17, 35, 48]


def test_info_lists_register_ids_and_crops(app, tmp_path: Path) -> None:
    """A Danish-style register: its field numbers (Marknr, floats read back whole) and crops
    (Afgroede) are the table's columns, and --id picks by field number."""
    import geopandas as gpd
    from shapely.geometry import box

    path = tmp_path / "Marker.gpkg"
    gpd.GeoDataFrame(
        {"Marknr": ["1-0", "7-0"], "Afgroede": ["Poppel", "Vårbyg"], "FS": [115102010.0, 2.0]},
        geometry=[box(554_000, 6_258_000, 554_100, 6_258_100), box(554_200, 6_258_000,
                                                                    554_300, 6_258_100)],
        crs=25832,
    ).to_file(path)  # fmt: skip
    listing = runner.invoke(app, ["field", "info", str(path)])
    assert listing.exit_code == 0, listing.output
    header = next(line for line in listing.stdout.splitlines() if "ha" in line.split())
    assert "Marknr" in header and "crop" in header
    assert "Vårbyg" in listing.stdout and " 7-0 " in listing.stdout
    one = runner.invoke(app, ["field", "info", str(path), "--id", "7-0", "--json"])
    assert one.exit_code == 0, one.output
    assert json.loads(one.stdout)["properties"]["Afgroede"] == "Vårbyg"


def test_info_where_several_matches_lists_them(app, fields_dir: Path) -> None:
    result = runner.invoke(app, ["field", "info", str(fields_dir / "dk_parcels.geojson"),
                                 "--where", "crop=Poppel", "--json"])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert [r["index"] for r in json.loads(result.stdout)["fields"]] == [0, 2]


def test_plot_writes_a_png(app, fields_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "ee.png"
    result = runner.invoke(app, ["field", "plot", str(fields_dir / "ee_field_130.wkt"),
                                 "-o", str(out)])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    many = tmp_path / "dk.png"
    result = runner.invoke(app, ["field", "plot", str(fields_dir / "dk_parcels.geojson"),
                                 "-o", str(many)])  # fmt: skip
    assert result.exit_code == 0 and many.stat().st_size > 1000


def test_convert_all_parcels_and_crs(app, fields_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "nl.gpkg"
    result = runner.invoke(app, ["field", "convert", str(fields_dir / "nl_parcels.geojson"),
                                 str(out), "--crs", "EPSG:28992"])  # fmt: skip
    assert result.exit_code == 0, result.output
    converted = read_fields(out)
    reference = read_fields(fields_dir / "nl_parcels_epsg28992.geojson")
    assert [f.source_crs.to_epsg() for f in converted] == [28992] * 6
    for a, b in zip(converted, reference, strict=True):
        assert a.area_ha == pytest.approx(b.area_ha, rel=1e-4)  # copies made independently


def test_convert_one_parcel_to_agopengps(app, fields_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "north"
    result = runner.invoke(app, ["field", "convert", str(fields_dir / "dk_parcels.geojson"),
                                 str(out), "--id", "61"])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert (out / "Field.txt").is_file() and (out / "Boundary.txt").is_file()
    want = read_field(fields_dir / "dk_parcels.geojson", id=61)
    assert read_field(out).area_ha == pytest.approx(want.area_ha, rel=1e-6)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["info", "missing.geojson"], "does not exist"),
        (["info", "{dir}/dk_parcels.geojson", "--id", "999"], "has id '999'"),
        (["info", "{dir}/dk_parcels.geojson", "--where", "crop"], "--where must be KEY=VALUE"),
        (["info", "{dir}/README.md"], "unknown field file format '.md'"),
        (["convert", "{dir}/ee_field_130.wkt", "{tmp}/x.dxf"], "unknown field file format"),
        (["convert", "{dir}/ee_field_130.wkt", "{tmp}/x.kml", "--crs", "EPSG:3301"], "KML"),
        (["info", "{dir}/ee_field_130.wkt", "--crs", "EPSG:0"], "not a coordinate reference"),
        (["plot", "{dir}/ee_field_130.wkt", "-o", "{tmp}/x.txt"], "must end in .png"),
        (
            ["plot", "{dir}/ee_field_130.wkt", "-o", "{dir}/README.md/x.png"],
            "is a file, not a folder",
        ),
    ],
)
def test_errors_are_one_line_exit_1(app, fields_dir, tmp_path, args, message) -> None:
    args = [a.format(dir=fields_dir, tmp=tmp_path) for a in args]
    result = runner.invoke(app, ["field", *args])
    assert result.exit_code == 1, result.output
    assert message in result.stderr
    assert result.stderr.startswith("error: ")
    assert len(result.stderr.strip().splitlines()) == 1
    assert "Traceback" not in result.output


def test_repair_warns_on_stderr(app, tmp_path: Path) -> None:
    path = tmp_path / "bow.wkt"
    path.write_text("POLYGON ((0 0, 100 100, 100 0, 0 100, 0 0))")
    bad = runner.invoke(app, ["field", "info", str(path), "--crs", "EPSG:25832"])
    assert bad.exit_code == 1 and "crosses itself at (50, 50)" in bad.stderr
    fixed = runner.invoke(app, ["field", "info", str(path), "--crs", "EPSG:25832", "--repair",
                                "--json"])  # fmt: skip
    assert fixed.exit_code == 0, fixed.output
    assert "warning:" in fixed.stderr and "make_valid" in fixed.stderr
    assert json.loads(fixed.stdout)["area_ha"] == pytest.approx(0.25)


def test_help_has_examples(app) -> None:
    for command in ("info", "plot", "convert"):
        result = runner.invoke(app, ["field", command, "--help"])
        assert result.exit_code == 0
        assert "agriplan field " + command in result.stdout


# --- the installed command ---------------------------------------------------------------


def _agriplan() -> list[str]:
    exe = Path(sys.executable).with_name("agriplan")
    if exe.exists():
        return [str(exe)]
    found = shutil.which("agriplan")
    if found is None:
        pytest.skip("the agriplan console script is not installed")
    return [found]


def test_installed_command_info(fields_dir: Path) -> None:
    proc = subprocess.run(
        [*_agriplan(), "field", "info", str(fields_dir / "f2c_parcel.xml"), "--json"],
        capture_output=True, text=True, timeout=60, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["geodesic_area_ha"] == pytest.approx(17.2581, rel=2e-4)


def test_installed_command_error_is_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.geojson"
    bad.write_text('{"type": "FeatureCollection", "features": [')
    proc = subprocess.run(
        [*_agriplan(), "field", "info", str(bad)],
        capture_output=True, text=True, timeout=60, check=False,
    )  # fmt: skip
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: cannot read")
    assert "Traceback" not in proc.stderr and proc.stdout == ""


def test_machine_options_errors_are_one_line() -> None:
    root = typer.Typer(cls=AgriplanGroup, pretty_exceptions_enable=False)

    @root.command()
    def drive(
        width: _common.WidthOpt = None,
        turn_radius: _common.TurnRadiusOpt = None,
        machine: _common.MachineFileOpt = None,
        work_speed: _common.WorkSpeedOpt = None,
    ) -> None:
        m = _common.machine_from_options(width, turn_radius, machine, work_speed_kmh=work_speed)
        typer.echo(f"{m.width_m} {m.turn_radius_m} {m.work_speed_mps:.3f}")

    @root.callback()
    def _root() -> None:
        """test root"""

    ok = runner.invoke(root, ["drive", "--width", "3", "--turn-radius", "0", "--work-speed", "36"])
    assert ok.exit_code == 0 and ok.stdout.split() == ["3.0", "0.0", "10.000"]
    for args, message in (
        (["--width", "abc", "--turn-radius", "5"], "--width must be a number in metres"),
        (["--width", "0", "--turn-radius", "5"], "width_m must be greater than 0"),
        (["--width", "-3", "--turn-radius", "5"], "width_m must be greater than 0"),
        (["--width", "3", "--turn-radius", "-1"], "turn_radius_m must not be negative"),
        (["--width", "3"], "no --turn-radius given"),
    ):
        result = runner.invoke(root, ["drive", *args])
        assert result.exit_code == 1, result.output
        assert result.stderr.startswith("error: ") and message in result.stderr
        assert len(result.stderr.strip().splitlines()) == 1


def test_plot_layouts(app, fields_dir: Path, tmp_path: Path) -> None:
    from agriplan.viz.field import PlotLayout, _layout

    spread = read_fields(fields_dir / "nl_parcels_epsg28992.geojson")  # 200 km apart
    assert _layout(spread, "auto") is PlotLayout.GRID
    near = [f for f in spread if f.properties["src_index"] in (67, 84)][:1] * 2
    assert _layout(near, "auto") is PlotLayout.MAP
    out = str(tmp_path / "x.png")
    result = runner.invoke(app, ["field", "plot", str(fields_dir / "dk_parcels.geojson"),
                                 "-o", out, "--layout", "diagonal"])  # fmt: skip
    assert result.exit_code == 1
    assert "unknown plot layout 'diagonal'; choose one of auto, map, grid" in result.stderr


def test_convert_creates_the_output_folder(app, fields_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "new" / "folder" / "dk.gpkg"
    result = runner.invoke(app, ["field", "convert", str(fields_dir / "dk_parcels.geojson"),
                                 str(out)])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert len(read_fields(out)) == len(read_fields(fields_dir / "dk_parcels.geojson"))
