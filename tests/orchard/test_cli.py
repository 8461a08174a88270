"""The orchard commands end to end, through the root app."""

from __future__ import annotations

import json
import math

import pytest
from typer.testing import CliRunner

from agriplan.cli.main import app
from tests.lonlat_fields import write_lonlat_square

runner = CliRunner()
DESIGN_X = [1, 5, 5, 7, 7, 9, 9, 11, 11, 13, 13, 15, 15, 17, 17, 19, 19, 21]  # DESIGN.md
DESIGN_Y = [1, 5, 31, 31, 5, 5, 31, 31, 5, 5, 31, 31]


def test_route_json_paper_map():
    res = runner.invoke(app, ["orchard", "route", "--paper-map", "--json"])
    assert res.exit_code == 0, res.output
    pts = json.loads(res.stdout)
    assert [p[0] for p in pts[: len(DESIGN_X)]] == DESIGN_X
    assert [p[1] for p in pts[: len(DESIGN_Y)]] == DESIGN_Y


def test_route_table_generated():
    res = runner.invoke(
        app, ["orchard", "route", "--rows", "2", "--row-length", "10", "--row-spacing", "4"]
    )
    assert res.exit_code == 0, res.output
    assert "waypoints" in res.stdout


def test_route_needs_a_layout():
    res = runner.invoke(app, ["orchard", "route"])
    assert res.exit_code == 1
    assert "no layout given" in res.stderr


def test_two_layouts_are_refused():
    res = runner.invoke(app, ["orchard", "route", "--paper-map", "--rows", "3"])
    assert res.exit_code == 1
    assert "give one layout" in res.stderr


def test_simulate_writes_logs_and_figures(tmp_path):
    out = tmp_path / "m"
    res = runner.invoke(
        app,
        [
            "orchard",
            "simulate",
            "--paper-map",
            "--battery-wh",
            "250",
            "--seed",
            "2",
            "--out",
            str(out),
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    metrics = json.loads(res.stdout)
    assert metrics["stranded"] is False and metrics["completed"] is True
    assert metrics["dock_trips"] >= 1
    for name in ("events.csv", "events.json", "metrics.json", "mission.png", "battery.png"):
        assert (out / name).stat().st_size > 0
    events = json.loads((out / "events.json").read_text())
    assert events[0]["kind"] == "mission_start" and events[-1]["kind"] == "mission_end"


def test_simulate_rejects_a_too_small_battery(tmp_path):
    res = runner.invoke(
        app, ["orchard", "simulate", "--paper-map", "--battery-wh", "20", "--out", str(tmp_path)]
    )
    assert res.exit_code == 1
    assert "use a battery of at least" in res.stderr


@pytest.mark.parametrize(
    ("flag", "value", "match"),
    [
        ("--policy", "lazy", "unknown return policy"),
        ("--recharge", "solar", "unknown recharge model"),
        ("--reserve", "150", "--reserve must be a percentage"),
    ],
)
def test_simulate_bad_options(tmp_path, flag, value, match):
    res = runner.invoke(
        app,
        [
            "orchard",
            "simulate",
            "--paper-map",
            "--battery-wh",
            "250",
            "--out",
            str(tmp_path),
            flag,
            value,
        ],
    )
    assert res.exit_code == 1
    assert match in res.stderr


def test_simulate_route_csv_with_events(tmp_path):
    route = tmp_path / "r.csv"
    route.write_text("x,y\n1,1\n20,1\n20,15\n1,15\n")
    events = tmp_path / "e.json"
    events.write_text(json.dumps([{"at_s": 0, "rect": [9, 0, 11, 8], "set": "inf"}]))
    res = runner.invoke(
        app,
        [
            "orchard",
            "simulate",
            "--route",
            str(route),
            "--battery-wh",
            "500",
            "--cell-size",
            "1",
            "--events",
            str(events),
            "--out",
            str(tmp_path / "o"),
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    metrics = json.loads(res.stdout)
    assert metrics["replans"] >= 1 and metrics["completed"] is True


def test_paper_cases_command(tmp_path):
    res = runner.invoke(
        app, ["orchard", "paper-cases", "--out", str(tmp_path), "--repeats", "1", "--json"]
    )
    assert res.exit_code == 0, res.output
    rec = json.loads(res.stdout)
    assert len(rec) == 16
    assert {r["figure"] for r in rec} == {"11", "12", "13", "14"}
    assert rec[0]["paper_s"] == pytest.approx(4.650598)
    for fig in ("11", "12", "13", "14"):
        assert (tmp_path / f"fig{fig}.png").exists()


def test_terrain_regions_cost_energy(tmp_path):
    route = tmp_path / "r.csv"
    route.write_text("x,y\n1,5\n25,5\n")
    mud = tmp_path / "mud.json"
    # mud across the whole strip: the robot cannot go around it and pays for it
    mud.write_text(json.dumps([{"rect": [10, -20, 14, 30], "add": 3, "name": "mud"}]))
    base = [
        "orchard",
        "simulate",
        "--route",
        str(route),
        "--battery-wh",
        "500",
        "--cell-size",
        "1",
        "--energy",
        "1",
        "--idle-power",
        "0",
        "--json",
    ]
    plain = runner.invoke(app, [*base, "--out", str(tmp_path / "a")])
    muddy = runner.invoke(app, [*base, "--terrain", str(mud), "--out", str(tmp_path / "b")])
    assert plain.exit_code == 0 and muddy.exit_code == 0, muddy.output
    e0 = json.loads(plain.stdout)["energy_used_wh"]
    e1 = json.loads(muddy.stdout)["energy_used_wh"]
    # the map starts 5 m before the route (x = -4), so cell centres sit at k + 0.5 m and the
    # mud holds the 4 centres 10.5 .. 13.5; out and home again: 2 x 4 cells x 3 extra x 1 Wh/m
    assert e1 - e0 == pytest.approx(2 * 4 * 3.0, rel=1e-6)


# --- a route driven on its field (--field) ---------------------------------------------------

# a 40 x 20 m field with a 10 x 10 m pond in the middle (a hole of the boundary), local metres
FIELD_WKT = "POLYGON ((0 0, 40 0, 40 20, 0 20, 0 0), (15 5, 25 5, 25 15, 15 15, 15 5))"


def _simulate_route(tmp_path, points, *extra):
    route = tmp_path / "route.csv"
    route.write_text("x,y\n" + "".join(f"{x},{y}\n" for x, y in points))
    return runner.invoke(
        app,
        [
            "orchard",
            "simulate",
            "--route",
            str(route),
            "--battery-wh",
            "300",
            "--out",
            str(tmp_path / "o"),
            "--json",
            *extra,
        ],
    )


def test_field_makes_the_obstacles_and_the_outside_impassable(tmp_path):
    field = tmp_path / "field.wkt"
    field.write_text(FIELD_WKT)
    points = [(5, 10), (35, 10)]  # straight through the pond
    open_ground = _simulate_route(tmp_path, points)
    on_field = _simulate_route(tmp_path, points, "--field", str(field), "--crs", "local")
    assert open_ground.exit_code == 0 and on_field.exit_code == 0, on_field.output
    assert json.loads(open_ground.stdout)["distance_working_m"] == pytest.approx(30.0)
    driven = json.loads(on_field.stdout)["distance_working_m"]
    # around the pond: at least the straight lines past its corners (5,10)-(15,15)-(25,15)-
    # (35,10), and at most the 8-connected path of the same turns plus a cell of slack
    assert 2 * math.hypot(10, 5) + 10 - 1e-9 <= driven <= 10 * math.sqrt(2) + 20 + 0.5


def test_field_route_point_in_the_pond_is_refused(tmp_path):
    field = tmp_path / "field.wkt"
    field.write_text(FIELD_WKT)
    res = _simulate_route(tmp_path, [(5, 10), (20, 10)], "--field", str(field), "--crs", "local")
    assert res.exit_code == 1
    assert "impassable" in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_field_picks_one_parcel_with_the_usual_selectors(tmp_path, examples):
    parcels = examples / "fields" / "dk_parcels.geojson"
    res = _simulate_route(tmp_path, [(0, 0), (1, 1)], "--field", str(parcels))
    assert res.exit_code == 1 and "choose one with --index" in res.stderr


def test_field_needs_a_route_and_no_layout(tmp_path):
    field = tmp_path / "field.wkt"
    field.write_text(FIELD_WKT)
    base = ["orchard", "simulate", "--battery-wh", "300", "--out", str(tmp_path / "o")]
    res = runner.invoke(app, [*base, "--field", str(field), "--crs", "local"])
    assert res.exit_code == 1 and "--field needs --route" in res.stderr
    res = runner.invoke(app, [*base, "--field", str(field), "--paper-map"])
    assert res.exit_code == 1 and "not both" in res.stderr


# --- bad output folders and flags: one line, exit 1 ------------------------------------------


@pytest.mark.parametrize("command", ["simulate", "paper-cases"])
def test_out_that_is_a_file_is_one_line(tmp_path, command):
    taken = tmp_path / "taken"
    taken.write_text("")
    extra = ["--paper-map", "--battery-wh", "300"] if command == "simulate" else []
    res = runner.invoke(app, ["orchard", command, *extra, "--out", str(taken)])
    assert res.exit_code == 1
    assert res.stderr.strip().splitlines() == [
        f"error: --out folder {taken} is a file, not a folder: give a folder path"
    ]


def test_infeasible_mission_error_is_the_only_stderr_line(tmp_path):
    res = runner.invoke(
        app, ["orchard", "simulate", "--paper-map", "--battery-wh", "20", "--out", str(tmp_path)]
    )
    assert res.exit_code == 1
    lines = res.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: the route passes")


def test_paper_map_refuses_another_cell_size(tmp_path):
    args = ["orchard", "simulate", "--paper-map", "--battery-wh", "300", "--cell-size", "0.5"]
    res = runner.invoke(app, [*args, "--out", str(tmp_path)])
    assert res.exit_code == 1 and "--paper-map has 1 m cells" in res.stderr


def test_machine_option_help_shows_the_toml_table():
    res = runner.invoke(app, ["orchard", "simulate", "--help"], env={"COLUMNS": "200"})
    assert "[machine] width_m" in res.stdout


def test_error_text_in_brackets_is_printed_as_is(tmp_path):
    events = tmp_path / "e.json"
    events.write_text(json.dumps([{"at_s": 5, "rect": [1, 2, 3], "set": "inf"}]))
    args = ["orchard", "simulate", "--paper-map", "--battery-wh", "300", "--events", str(events)]
    res = runner.invoke(app, [*args, "--out", str(tmp_path / "o")])
    assert res.exit_code == 1
    assert "rect must be [x0, y0, x1, y1] in metres, got [1, 2, 3]" in res.stderr


def test_route_of_a_surveyed_vineyard_names_its_planning_crs(examples):
    layout = examples / "vineyards" / "riseholme" / "vineyard_poles_and_rows.geojson"
    res = runner.invoke(app, ["orchard", "route", "--layout", str(layout)], env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    # Riseholme (Lincoln, UK, about 0.5 W) lies in UTM zone 30N
    assert "x, y in EPSG:32630" in res.stdout


def test_field_dock_is_given_in_the_field_files_crs(tmp_path):
    from pyproj import Transformer

    from agriplan.geo import read_field

    lon0, lat0, d = 11.80, 55.60, 0.001  # a field of about 63 x 111 m in Denmark, lon/lat
    field_file = write_lonlat_square(tmp_path / "f.geojson", lon0, lat0, d)
    planning = read_field(field_file).crs
    to_plan = Transformer.from_crs("EPSG:4326", planning, always_xy=True)
    dock_lonlat = (lon0 + 0.2 * d, lat0 + 0.2 * d)
    dock_xy = to_plan.transform(*dock_lonlat)
    route = [to_plan.transform(lon0 + f * d, lat0 + 0.5 * d) for f in (0.3, 0.7)]
    res = _simulate_route(
        tmp_path, route, "--field", str(field_file), "--dock", "{:.7f},{:.7f}".format(*dock_lonlat)
    )
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["crs"] == planning.to_string()  # the frame of x_m, y_m
    start = json.loads((tmp_path / "o" / "events.json").read_text())[0]
    # the robot starts at the dock, projected like the field (to within half a 0.5 m cell)
    assert math.dist((start["x_m"], start["y_m"]), dock_xy) <= 0.5 * math.sqrt(2) / 2 + 1e-6
