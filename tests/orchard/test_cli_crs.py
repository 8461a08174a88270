"""orchard simulate reads --dock, --events and --terrain in the layout file's CRS."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from pyproj import Transformer
from typer.testing import CliRunner

from agriplan.cli.main import app
from agriplan.orchard import read_layout

runner = CliRunner()


@pytest.fixture(scope="module")
def riseholme(examples):
    path = examples / "vineyards" / "riseholme" / "vineyard_poles_and_rows.geojson"
    return path, read_layout(path)


def _simulate(path, out, *extra):
    args = ["orchard", "simulate", "--layout", str(path), "--cell-size", "0.25"]
    return runner.invoke(app, [*args, "--battery-wh", "220", "--out", str(out), "--json", *extra])


def _branch_utm(lay):
    """A 1 x 1.6 m box in the gap between the 5th and 6th rows, planning metres."""
    mids = sorted((r.centroid for r in lay.rows), key=lambda c: c.x)[4:6]  # rows run along y
    cx, cy = (mids[0].x + mids[1].x) / 2, (mids[0].y + mids[1].y) / 2
    return [(cx - 0.5, cy - 0.8), (cx + 0.5, cy - 0.8), (cx + 0.5, cy + 0.8), (cx - 0.5, cy + 0.8)]


def _geojson(path, ring, at_s=100, crs=None):
    doc = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {"at_s": at_s, "set": "inf", "name": "fallen branch"},
                "geometry": {"type": "Polygon", "coordinates": [[*ring, ring[0]]]},
            }
        ],
    }
    if crs is not None:
        doc["crs"] = {"type": "name", "properties": {"name": crs}}
    path.write_text(json.dumps(doc))
    return path


def _events(out):
    return json.loads((out / "events.json").read_text())


def test_a_lonlat_branch_acts_as_the_same_branch_in_utm(tmp_path, riseholme):
    path, lay = riseholme
    utm = _branch_utm(lay)
    to_ll = Transformer.from_crs(lay.crs, "EPSG:4326", always_xy=True)
    ll = [list(to_ll.transform(x, y)) for x, y in utm]
    a = _simulate(path, tmp_path / "ll", "--events", str(_geojson(tmp_path / "ll.geojson", ll)))
    crs = lay.crs.to_string()
    utm_file = _geojson(tmp_path / "utm.geojson", [list(p) for p in utm], crs=crs)
    b = _simulate(path, tmp_path / "utm", "--events", str(utm_file))
    none = _simulate(path, tmp_path / "none")
    assert a.exit_code == b.exit_code == none.exit_code == 0, a.output + b.output
    ma, mb, m0 = (json.loads(r.stdout) for r in (a, b, none))
    assert ma["changes_applied"] == 1 and ma["replans"] >= 1 and m0["replans"] == 0
    changed = [e["detail"] for e in _events(tmp_path / "ll") if e["kind"] == "cost_change"]
    same = [e["detail"] for e in _events(tmp_path / "utm") if e["kind"] == "cost_change"]
    assert changed == same and changed[0].startswith("fallen branch: ")
    assert ma["distance_total_m"] == pytest.approx(mb["distance_total_m"])


def test_a_branch_after_the_end_is_a_warning_and_an_event(tmp_path, riseholme):
    path, lay = riseholme
    to_ll = Transformer.from_crs(lay.crs, "EPSG:4326", always_xy=True)
    ll = [list(to_ll.transform(x, y)) for x, y in _branch_utm(lay)]
    events = _geojson(tmp_path / "late.geojson", ll, at_s=1e6)
    res = _simulate(path, tmp_path / "o", "--events", str(events))
    assert res.exit_code == 0, res.output
    metrics = json.loads(res.stdout)
    assert metrics["changes_applied"] == 0 and metrics["changes_after_end"] == 1
    assert "warning: --events: fallen branch at 1000000.0 s never happened" in res.stderr
    late = [e for e in _events(tmp_path / "o") if e["kind"] == "change_after_end"]
    assert len(late) == 1 and late[0]["t_s"] == pytest.approx(metrics["time_total_s"])


def test_a_branch_off_the_map_is_one_line_naming_the_crs(tmp_path, riseholme):
    path, lay = riseholme
    to_ll = Transformer.from_crs(lay.crs, "EPSG:4326", always_xy=True)
    ll = [list(to_ll.transform(x + 500, y)) for x, y in _branch_utm(lay)]
    res = _simulate(path, tmp_path / "o", "--events", str(_geojson(tmp_path / "e.geojson", ll)))
    assert res.exit_code == 1
    (line,) = res.stderr.strip().splitlines()
    assert "change 'fallen branch' covers no cell of the map" in line
    assert "EPSG:4326" in line and "lon,lat degrees, the layout file's CRS" in line
    assert not (tmp_path / "o").exists()  # refused before anything is written


def test_utm_metres_for_a_lonlat_layout_are_refused(tmp_path, riseholme):
    path, lay = riseholme
    (x0, y0), _, (x1, y1), _ = _branch_utm(lay)
    events = tmp_path / "e.json"
    events.write_text(json.dumps([{"at_s": 100, "rect": [x0, y0, x1, y1], "set": "inf"}]))
    res = _simulate(path, tmp_path / "o", "--events", str(events))
    assert res.exit_code == 1
    assert "no lon/lat degrees" in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_a_lonlat_dock_is_where_the_robot_starts(tmp_path, riseholme):
    path, lay = riseholme
    dock = (-0.52448, 53.268)
    res = _simulate(path, tmp_path / "o", "--dock", f"{dock[0]},{dock[1]}")
    assert res.exit_code == 0, res.output
    expected = Transformer.from_crs("EPSG:4326", lay.crs, always_xy=True).transform(*dock)
    start = _events(tmp_path / "o")[0]
    assert math.dist((start["x_m"], start["y_m"]), expected) <= 0.25 * math.sqrt(2) / 2 + 1e-6


@pytest.mark.parametrize(
    ("dock", "says"),
    [
        ("665085,5904950", "is no position in"),
        ("53.268,-0.52448", "from the rows, outside the map"),
    ],
)
def test_a_dock_in_the_wrong_crs_is_one_line(tmp_path, riseholme, dock, says):
    path, _ = riseholme
    res = _simulate(path, tmp_path / "o", "--dock", dock)
    assert res.exit_code == 1
    (line,) = res.stderr.strip().splitlines()
    assert says in line and "EPSG:4326" in line and "lon,lat degrees" in line


def test_route_command_takes_the_dock_in_the_layouts_crs(riseholme):
    path, lay = riseholme
    res = runner.invoke(
        app, ["orchard", "route", "--layout", str(path), "--dock", "-0.52448,53.268", "--json"]
    )
    assert res.exit_code == 0, res.output
    first = json.loads(res.stdout)[0]
    expected = Transformer.from_crs("EPSG:4326", lay.crs, always_xy=True).transform(
        -0.52448, 53.268
    )
    np.testing.assert_allclose(first, expected, atol=1e-3)


def test_help_says_which_crs_each_coordinate_option_uses():
    res = runner.invoke(app, ["orchard", "simulate", "--help"], env={"COLUMNS": "200"})
    text = " ".join(res.stdout.replace("│", " ").split())  # rich's panel borders
    for flag in ("--dock", "--events", "--terrain"):
        assert flag in text
    assert text.count("CRS of the --layout or --field file") >= 3


def test_terrain_off_the_map_is_refused(tmp_path):
    mud = tmp_path / "mud.json"
    mud.write_text(json.dumps([{"rect": [500, 500, 510, 510], "add": 2, "name": "mud"}]))
    res = runner.invoke(
        app,
        ["orchard", "simulate", "--paper-map", "--battery-wh", "300", "--terrain", str(mud),
         "--out", str(tmp_path / "o")],
    )  # fmt: skip
    assert res.exit_code == 1
    assert "region 'mud' covers no cell of the map" in res.stderr
    assert "coordinates read in local metres" in res.stderr
