"""Tests of the agriplan cover command."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from agriplan.cli.main import app

runner = CliRunner()


@pytest.fixture(scope="module")
def field_file(tmp_path_factory):
    import geopandas as gpd
    from shapely.geometry import box

    path = tmp_path_factory.mktemp("f") / "field.geojson"
    gpd.GeoDataFrame(
        {"id": [1]}, geometry=[box(500_000, 6_000_000, 500_180, 6_000_110)], crs=32632
    ).to_file(path)
    return path


def test_cover_json_and_outputs(field_file, tmp_path) -> None:
    out, wp, png = tmp_path / "p.geojson", tmp_path / "p.csv", tmp_path / "p.png"
    res = runner.invoke(
        app,
        [
            "cover",
            str(field_file),
            "--width",
            "3",
            "--turn-radius",
            "5",
            "--work",
            "plough",
            "--edge",
            "0",
            "--entry",
            "500010,6000010",
            "-o",
            str(out),
            "--csv",
            str(wp),
            "--plot",
            str(png),
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["coverage_ratio"] > 0.99
    # edge 0 of a shapely box runs from (maxx, miny) to (maxx, maxy): north
    assert data["angle_deg"] == pytest.approx(90.0, abs=1e-6)
    assert out.exists() and wp.exists() and png.exists()


def test_cover_ab_line_and_angle(field_file) -> None:
    res = runner.invoke(
        app,
        ["cover", str(field_file), "--width", "3", "--turn-radius", "5", "--angle", "90", "--json"],
    )
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["angle_deg"] == pytest.approx(90.0, abs=1e-6)
    res = runner.invoke(
        app,
        [
            "cover",
            str(field_file),
            "--width",
            "3",
            "--turn-radius",
            "5",
            "--ab",
            "500000,6000000,500010,6000010",
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["angle_deg"] == pytest.approx(45.0, abs=1e-6)


def test_cover_drives_safe_transits_where_turns_leave_the_field_unless_allowed(tmp_path) -> None:
    import geopandas as gpd
    from shapely.geometry import box

    path = tmp_path / "narrow.geojson"
    gpd.GeoDataFrame(
        {"id": [1]}, geometry=[box(500_000, 6_000_000, 500_200, 6_000_030)], crs=32632
    ).to_file(path)
    args = ["cover", str(path), "--width", "12", "--turn-radius", "6", "--json"]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    safe = json.loads(res.output)
    assert safe["outside_area_m2"] < 0.05 and safe["coverage_ratio"] > 0.9
    res = runner.invoke(app, [*args, "--allow-outside"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["outside_area_m2"] > 1.0


def test_cover_errors_are_one_line(field_file) -> None:
    res = runner.invoke(
        app, ["cover", str(field_file), "--width", "3", "--turn-radius", "5", "--entry", "0,0"]
    )
    assert res.exit_code == 1
    assert "outside the field" in res.output
    res = runner.invoke(
        app,
        [
            "cover",
            str(field_file),
            "--width",
            "3",
            "--turn-radius",
            "5",
            "--angle",
            "10",
            "--edge",
            "1",
        ],
    )
    assert res.exit_code == 1 and "only one of --angle, --edge and --ab" in res.output
    res = runner.invoke(app, ["cover", str(field_file), "--turn-radius", "5"])
    assert res.exit_code == 1 and "--width" in res.output


def test_cover_angle_on_a_lon_lat_field_is_a_direction_on_the_ground(field_file, tmp_path) -> None:
    """In a lon/lat file a degree of longitude is shorter than one of latitude: --angle 30 must
    still drive at 30 degrees on the ground (in the UTM frame it is planned in)."""
    import geopandas as gpd

    wgs84 = tmp_path / "field_wgs84.geojson"
    gpd.read_file(field_file).to_crs(4326).to_file(wgs84)
    res = runner.invoke(
        app,
        ["cover", str(wgs84), "--width", "3", "--turn-radius", "5", "--angle", "30", "--json"],
    )
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["angle_deg"] == pytest.approx(30.0, abs=1e-6)


@pytest.mark.parametrize(
    ("flag", "name", "expected"),
    [
        ("-o", "plan.txt", ".geojson"),
        ("--csv", "plan.geojson", ".csv"),
        ("--plot", "p.gif", ".png"),
    ],
)
def test_cover_checks_output_names_before_planning(
    field_file, tmp_path, monkeypatch, flag, name, expected
) -> None:
    from agriplan import coverage

    def no_planning(*args, **kwargs):
        raise AssertionError("planned before the output names were checked")

    monkeypatch.setattr(coverage, "plan_coverage", no_planning)
    args = ["cover", str(field_file), "--width", "3", "--turn-radius", "5", flag]
    res = runner.invoke(app, [*args, str(tmp_path / name)])
    assert res.exit_code == 1
    assert expected in res.output
    assert len(res.output.strip().splitlines()) == 1 and not (tmp_path / name).exists()


@pytest.mark.parametrize("flag", ["--ab", "--entry", "--exit"])
def test_cover_points_in_another_crs_than_the_file_are_one_line_errors(
    field_file, tmp_path, flag
) -> None:
    """UTM metres typed for a lon/lat file are no position in it: one line naming its CRS."""
    import geopandas as gpd

    wgs84 = tmp_path / "field_wgs84.geojson"
    gpd.read_file(field_file).to_crs(4326).to_file(wgs84)
    value = "500010,6000010,500100,6000100" if flag == "--ab" else "500010,6000010"
    res = runner.invoke(
        app, ["cover", str(wgs84), "--width", "3", "--turn-radius", "5", flag, value]
    )
    assert res.exit_code == 1
    assert "EPSG:4326" in res.output and "longitude,latitude" in res.output
    assert "Traceback" not in res.output and len(res.output.strip().splitlines()) == 1
    # the same position in lon/lat plans
    lon, lat = gpd.GeoSeries.from_xy([500010], [6000010], crs=32632).to_crs(4326).iloc[0].coords[0]
    if flag == "--ab":
        lon2, lat2 = gpd.GeoSeries.from_xy([500100], [6000100], crs=32632).to_crs(4326)[0].coords[0]
        value = f"{lon!r},{lat!r},{lon2!r},{lat2!r}"
    else:
        value = f"{lon!r},{lat!r}"
    res = runner.invoke(
        app, ["cover", str(wgs84), "--width", "3", "--turn-radius", "5", flag, value, "--json"]
    )
    assert res.exit_code == 0, res.output
    if flag == "--ab":
        assert json.loads(res.stdout)["angle_deg"] == pytest.approx(45.0, abs=0.05)


def test_cover_reverse_works_corners_square_unless_told_to_round_them(field_file) -> None:
    def metrics(*extra: str) -> dict:
        args = ["cover", str(field_file), "--width", "3", "--turn-radius", "5", "--json"]
        res = runner.invoke(app, [*args, *extra])
        assert res.exit_code == 0, res.output
        return json.loads(res.stdout)

    forward, square, rounded = (
        metrics(),
        metrics("--reverse"),
        metrics("--reverse", "--round-corners"),
    )
    # a rectangle's four corners, rounded: (1 - pi/4)(R + w/2)^2 = 9.1 m2 each at least
    assert forward["coverage_ratio"] < 0.998 and rounded["coverage_ratio"] < 0.998
    assert square["coverage_ratio"] > 0.9995
    assert square["outside_area_m2"] < 0.05


def test_cover_warns_of_sharp_corners_and_marks_them_in_the_geojson(tmp_path, monkeypatch) -> None:
    import geopandas as gpd
    from shapely.geometry import box

    from agriplan.coverage import driving

    # a dead-end arm 6 m wide: a forward-only machine turning on 5 m cannot turn round in it;
    # with no tracks given up for it (the planner's last resort) the turn on the spot stays
    monkeypatch.setattr(driving, "MAX_DROPPED", 0)
    x, y = 500_000, 6_000_000
    field = box(x, y, x + 120, y + 80).union(box(x - 60, y + 20, x + 0.5, y + 26))
    path = tmp_path / "arm.geojson"
    gpd.GeoDataFrame({"id": [1]}, geometry=[field], crs=32632).to_file(path)
    args = ["cover", str(path), "--width", "3", "--turn-radius", "5"]
    out = tmp_path / "plan.geojson"
    # one run (the planner's time budget may make two runs differ)
    metrics = json.loads(runner.invoke(app, [*args, "--json", "-o", str(out)]).stdout)
    feats = json.loads(out.read_text())["features"]
    text = runner.invoke(app, args)
    assert text.exit_code == 0, text.output
    sharp = metrics["sharp_corners"]
    assert sharp > 0
    assert "sharp corner(s) where no manoeuvre of radius 5 m fits" in " ".join(text.output.split())
    corners = [f for f in feats if f["properties"]["kind"] == "sharp_corner"]
    assert len(corners) == sharp
    assert all(f["geometry"]["type"] == "Point" for f in corners)
    assert all(f["properties"]["excess_deg"] > 0 for f in corners)


def test_cover_warns_of_a_part_it_leaves_out(tmp_path) -> None:
    import geopandas as gpd
    import shapely
    from shapely.geometry import box

    # a 1200 m2 part joined by a neck 2 m wide: a 3 m implement cannot pass it
    x, y = 500_000, 6_000_000
    parts = [box(x, y, x + 100, y + 60), box(x + 99, y + 29, x + 111, y + 31)]
    field = shapely.union_all([*parts, box(x + 110, y + 10, x + 140, y + 50)])
    path = tmp_path / "neck.geojson"
    gpd.GeoDataFrame({"id": [1]}, geometry=[field], crs=32632).to_file(path)
    res = runner.invoke(app, ["cover", str(path), "--width", "3", "--turn-radius", "5"])
    assert res.exit_code == 0, res.output
    text = " ".join(res.output.split())
    left = int(text.split(" m2 left unplanned")[0].split()[-1])
    assert 1100 <= left <= 1300
    assert "neck narrower than the 3 m implement" in text


def test_cover_warns_of_work_given_up_in_a_dead_end(tmp_path) -> None:
    import geopandas as gpd
    from shapely.geometry import box

    # a 6 m corridor 40 m long off the field: too narrow for a forward turn of R 5 m
    x, y = 500_000, 6_000_000
    field = box(x, y, x + 60, y + 40).union(box(x + 60, y + 17, x + 100, y + 23))
    path = tmp_path / "corridor.geojson"
    gpd.GeoDataFrame({"id": [1]}, geometry=[field], crs=32632).to_file(path)
    res = runner.invoke(
        app, ["cover", str(path), "--width", "3", "--turn-radius", "5", "--reproducible"]
    )
    assert res.exit_code == 0, res.output
    text = " ".join(res.output.split())
    given = int(text.split(" m of the cells' work given up")[0].split()[-1])
    assert 30 <= given <= 45  # about the corridor's 40 m track
    assert "a dead end too narrow to turn in" in text
    assert "--reverse lets the machine back out of it" in text


def test_cover_reproducible_gives_the_same_waypoints_twice(tmp_path) -> None:
    import geopandas as gpd
    import shapely
    from shapely.geometry import box

    # an L-shaped field: planned in cells, where deadlines could cut the fall-backs short
    path = tmp_path / "l.geojson"
    shape = shapely.union_all([box(0, 0, 120, 40), box(0, 0, 40, 110)])
    gpd.GeoDataFrame(
        {"id": [1]}, geometry=[shapely.affinity.translate(shape, 500_000, 6_000_000)], crs=32632
    ).to_file(path)
    csvs = [tmp_path / "a.csv", tmp_path / "b.csv"]
    for out in csvs:
        args = ["cover", str(path), "--width", "3", "--turn-radius", "5", "--reproducible"]
        res = runner.invoke(app, [*args, "--csv", str(out)])
        assert res.exit_code == 0, res.output
    assert csvs[0].read_text() == csvs[1].read_text()
    assert len(csvs[0].read_text().splitlines()) > 100


def test_cover_end_overlap_lowers_the_overlap(tmp_path) -> None:
    import geopandas as gpd
    from shapely import affinity
    from shapely.geometry import Polygon

    # a parallelogram: every track ends obliquely on the headland
    path = tmp_path / "lean.geojson"
    shape = affinity.translate(Polygon([(0, 0), (150, 0), (185, 60), (35, 60)]), 500_000, 6e6)
    gpd.GeoDataFrame({"id": [1]}, geometry=[shape], crs=32632).to_file(path)
    # without deadlines: on a loaded machine the two plans could otherwise differ in more
    args = ["cover", str(path), "--width", "3", "--turn-radius", "5", "--angle", "0", "--json"]
    args.append("--reproducible")
    full = runner.invoke(app, args)
    half = runner.invoke(app, [*args, "--end-overlap", "0.5"])
    assert full.exit_code == 0 and half.exit_code == 0, full.output + half.output
    a, b = json.loads(full.stdout), json.loads(half.stdout)
    assert b["overlap_area_m2"] < 0.5 * a["overlap_area_m2"]
    assert a["coverage_ratio"] - 0.01 < b["coverage_ratio"] < a["coverage_ratio"]


@pytest.mark.parametrize("share", ["1.5", "-0.2"])
def test_cover_end_overlap_outside_zero_to_one_is_one_clear_line(field_file, share) -> None:
    args = ["cover", str(field_file), "--width", "3", "--turn-radius", "5"]
    res = runner.invoke(app, [*args, "--end-overlap", share])
    assert res.exit_code != 0
    assert "--end-overlap must be a share between 0 and 1" in res.output
    assert "Traceback" not in res.output


def test_cover_no_mop_up_leaves_the_gaps(tmp_path) -> None:
    import geopandas as gpd
    from shapely import affinity
    from shapely.geometry import Polygon

    # a notched field: its cells leave wedges that mop-up passes work
    path = tmp_path / "notch.geojson"
    notch = Polygon([(0, 0), (140, 0), (140, 90), (80, 90), (70, 40), (60, 90), (0, 90)])
    gpd.GeoDataFrame(
        {"id": [1]}, geometry=[affinity.translate(notch, 500_000, 6e6)], crs=32632
    ).to_file(path)
    args = ["cover", str(path), "--width", "3", "--turn-radius", "5", "--reproducible"]
    mopped = runner.invoke(app, [*args, "--json"])
    bare = runner.invoke(app, [*args, "--no-mop-up", "--json"])
    assert mopped.exit_code == 0 and bare.exit_code == 0, mopped.output + bare.output
    a, b = json.loads(mopped.stdout), json.loads(bare.stdout)
    assert a["coverage_ratio"] > b["coverage_ratio"] + 0.003
    assert a["mop_up_passes"] > 0 and b["mop_up_passes"] == 0


def test_cover_makes_the_output_folders_or_says_why_before_planning(
    field_file, tmp_path, monkeypatch
) -> None:
    from agriplan import coverage

    args = ["cover", str(field_file), "--width", "3", "--turn-radius", "5"]
    out = tmp_path / "new" / "plan.geojson"
    res = runner.invoke(app, [*args, "-o", str(out), "--csv", str(tmp_path / "wp" / "w.csv")])
    assert res.exit_code == 0, res.output
    assert out.exists() and (tmp_path / "wp" / "w.csv").exists()

    def no_planning(*a, **k):
        raise AssertionError("planned before the output folders were checked")

    monkeypatch.setattr(coverage, "plan_coverage", no_planning)
    (tmp_path / "a_file").write_text("")
    res = runner.invoke(app, [*args, "--csv", str(tmp_path / "a_file" / "w.csv")])
    assert res.exit_code == 1 and len(res.output.strip().splitlines()) == 1


def test_cover_a_lat_lon_point_for_a_lon_lat_file_is_a_one_line_error(field_file, tmp_path):
    import geopandas as gpd

    wgs84 = tmp_path / "field_wgs84.geojson"
    frame = gpd.read_file(field_file).to_crs(4326)
    frame.to_file(wgs84)
    c = frame.geometry.iloc[0].centroid
    args = ["cover", str(wgs84), "--width", "3", "--turn-radius", "5", "--entry"]
    res = runner.invoke(app, [*args, f"{c.y!r},{c.x!r}"])  # latitude first
    assert res.exit_code == 1 and "give longitude first" in res.output
    assert len(res.output.strip().splitlines()) == 1
    assert runner.invoke(app, [*args, f"{c.x!r},{c.y!r}", "--json"]).exit_code == 0
