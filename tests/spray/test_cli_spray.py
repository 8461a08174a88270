"""The agriplan spray commands."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from agriplan.cli.main import app

runner = CliRunner()


def _run(*args: str):
    return runner.invoke(app, list(args))


def test_uniformity_table_and_json(examples):
    cards = [
        str(examples / "spray" / name)
        for name in ("robot_card.png", "person_card.png", "brick.png")
    ]
    table = _run("spray", "uniformity", *cards)
    assert table.exit_code == 0, table.output
    assert "robot_card.png" in table.output and "brick.png" in table.output
    result = _run("spray", "uniformity", *cards, "--json")
    rows = json.loads(result.stdout)
    assert "warning: the images differ in size (512 × 512 px, 256 × 256 px)" in result.stderr
    assert "add --width-px 256" in result.stderr
    assert [r["source"] for r in rows] == ["robot_card.png", "person_card.png", "brick.png"]
    robot, person = rows[0], rows[1]
    assert (
        robot["asm"] > person["asm"]
        and robot["idm"] > person["idm"]
        and robot["con"] < person["con"]
    )
    options = _run(
        "spray",
        "uniformity",
        cards[2],
        "--json",
        "--distance",
        "1",
        "--distance",
        "2",
        "--angle",
        "0",
        "--angle",
        "90",
        "--levels",
        "8",
        "--threshold",
        "100",
    )
    assert options.exit_code == 0, options.output
    assert json.loads(options.output)[0]["threshold"] == 100


def test_uniformity_at_one_width_with_csv_and_plot(tmp_path, examples):
    from PIL import Image

    robot = examples / "spray" / "robot_card.png"
    card = np.asarray(Image.open(robot))
    finer = tmp_path / "robot_x4.png"  # the same card seen by a camera with 4 × 4 more pixels
    Image.fromarray(np.kron(card, np.ones((4, 4, 1), dtype=np.uint8))).save(finer)
    table, figure = tmp_path / "out" / "u.csv", tmp_path / "out" / "u.png"
    args = ["spray", "uniformity", str(robot), str(finer), "--width-px", "256"]
    result = _run(*args, "--csv", str(table), "--plot", str(figure))
    assert result.exit_code == 0, result.output
    assert result.stderr == ""  # same working size: no warning
    text = " ".join(result.stdout.split())
    assert "every image resampled to 256 px across" in text and "256×256" in text
    assert f"wrote {table}" in text and f"wrote {figure}" in text
    frame = pd.read_csv(table)
    assert list(frame["source"]) == [str(robot), str(finer)]
    assert list(frame["input_cols"]) == [256, 1024] and list(frame["cols"]) == [256, 256]
    assert frame["con"][0] == pytest.approx(frame["con"][1], rel=1e-12)  # the block means
    rows = json.loads(_run(*args, "--json").stdout)
    assert frame["asm"].tolist() == [r["asm"] for r in rows]
    with Image.open(figure) as image:
        assert image.size[1] > 2 * 3.0 * 100  # a row of panels per image
    native = _run("spray", "uniformity", str(robot), str(finer), "--json")
    con = [r["con"] for r in json.loads(native.stdout)]
    assert con[1] < con[0] / 2 and "add --width-px 256" in native.stderr


def test_uniformity_bad_image(tmp_path):
    bad = tmp_path / "card.png"
    bad.write_text("not a picture")
    result = _run("spray", "uniformity", str(bad))
    assert result.exit_code == 1
    assert "card.png is not an image" in result.output


def test_experiment_writes_results_and_records(tmp_path):
    out = tmp_path / "spray"
    db = tmp_path / "records.gpkg"
    result = _run(
        "spray",
        "experiment",
        "--out",
        str(out),
        "--seed",
        "2",
        "--units",
        "2",
        "--db",
        str(db),
        "--product",
        "Topas",
        "--dose",
        "0.25",
        "--json",
    )
    assert result.exit_code == 0, result.output
    for name in (
        "robot_card.png",
        "person_card.png",
        "fig9_profiles.png",
        "fig11_following.png",
        "profiles.csv",
        "results.json",
    ):
        assert (out / name).is_file()
    payload = json.loads((out / "results.json").read_text())
    assert all(payload["robot_more_uniform"].values())
    assert [r["speed_mm_s"] for r in payload["following"]["runs"]] == [50, 100, 200]
    assert len(payload["units"]) == 2 and len(payload["records"]["ids"]) == 2

    from agriplan.records import open_store

    with open_store(db, create=False) as store:
        records = store.query(field="trellis-test")
    assert len(records) == 2
    volumes = sorted(u["volume_l"] for u in payload["units"])
    assert sorted(r.volume_l for r in records) == pytest.approx(volumes)
    assert {r.product.name for r in records} == {"Topas"}
    assert all(r.area_m2 == pytest.approx(1.5) for r in records)


def test_experiment_db_needs_product_and_dose(tmp_path):
    result = _run("spray", "experiment", "--out", str(tmp_path), "--db", str(tmp_path / "r.gpkg"))
    assert result.exit_code == 1
    assert "--db needs --product and --dose" in result.output


def test_follow_and_card(tmp_path, examples):
    result = _run("spray", "follow", "--speed", "50", "--speed", "200", "--seed", "1", "--json")
    assert result.exit_code == 0, result.output
    runs = json.loads(result.output)["runs"]
    assert [r["samples_per_s2"] for r in runs] == [20, 5]
    csv_run = _run(
        "spray",
        "follow",
        "--canopy",
        str(examples / "spray" / "canopy_profile.csv"),
        "--out",
        str(tmp_path / "f.png"),
    )
    assert csv_run.exit_code == 0, csv_run.output
    assert (tmp_path / "f.png").is_file()
    fast = _run("spray", "follow", "--speed", "2000")
    assert fast.exit_code == 1 and "exceeds the manipulator's limit" in fast.output
    card = _run(
        "spray", "card", str(tmp_path / "p.png"), "--operator", "person", "--nozzle", "flat-fan"
    )
    assert card.exit_code == 0, card.output
    assert (tmp_path / "p.png").is_file()
    bad = _run("spray", "card", str(tmp_path / "q.png"), "--operator", "drone")
    assert (
        bad.exit_code == 1 and "unknown operator 'drone'; choose one of robot, person" in bad.output
    )


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["experiment", "--out", "{tmp}/o", "--distance", "-3"],
            "--distance must be a positive number of mm, got -3",
        ),
        (
            ["experiment", "--out", "{tmp}/o", "--speed", "nan"],
            "--speed must be a positive number of mm/s, got nan",
        ),
        (["experiment", "--out", "{tmp}/taken"], "--out folder {tmp}/taken is a file"),
        (["follow", "--speed", "0"], "--speed must be a positive number of mm/s, got 0"),
        (["follow", "--target", "-300"], "--target must be a positive number of mm"),
        (["follow", "--target", "5000"], "target distance 5000 mm lies outside the sensor's range"),
        (["follow", "--canopy", "{examples}/spray/brick.png"], "brick.png is not a readable CSV"),
        (["follow", "--out", "{tmp}/f.txt"], "figure file {tmp}/f.txt must end in .png"),
        (["follow", "--out", "{tmp}/taken/f.png"], "folder {tmp}/taken is a file"),
        (["card", "{tmp}/c.txt"], "card image file {tmp}/c.txt must end in .png, .tif or .bmp"),
        (["card", "{tmp}/taken/c.png"], "card folder {tmp}/taken is a file"),
        (["card", "{tmp}/c.png", "--angle", "200"], "--angle must be a full spray angle"),
        (["card", "{tmp}/c.png", "--spacing", "0"], "--spacing must be a positive number of mm"),
        (
            ["uniformity", "{tmp}/taken", "--angle", "nan"],
            "--angle must be a finite number of degrees",
        ),
        (["uniformity", "{tmp}/one.png"], "one.png: the image is 1 × 1 pixels"),
        (
            ["uniformity", "{examples}/spray/brick.png", "--width-px", "1"],
            "width_px must be at least 2",
        ),
        (
            ["uniformity", "{examples}/spray/brick.png", "--csv", "{tmp}/u.txt"],
            "--csv file {tmp}/u.txt must end in .csv",
        ),
        (
            ["uniformity", "{examples}/spray/brick.png", "--plot", "{tmp}/u.txt"],
            "figure file {tmp}/u.txt must end in .png",
        ),
        (
            ["uniformity", "{examples}/spray/brick.png", "--csv", "{tmp}/taken/u.csv"],
            "folder {tmp}/taken is a file",
        ),
        (
            ["uniformity", "{examples}/spray/brick.png", "--profile-axis", "diagonal"],
            "unknown profile axis 'diagonal'",
        ),
        (
            ["uniformity", *["{examples}/spray/brick.png"] * 25, "--plot", "{tmp}/u.png"],
            "--plot draws at most 24 images, got 25",
        ),
    ],
)
def test_bad_input_is_one_line_in_the_flag_unit(tmp_path, examples, args, message):
    from PIL import Image

    (tmp_path / "taken").write_text("")
    Image.new("L", (1, 1)).save(tmp_path / "one.png")
    fill = {"tmp": tmp_path, "examples": examples}
    result = _run("spray", *[a.format(**fill) for a in args])
    assert result.exit_code == 1, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert message.format(**fill) in lines[0]
    assert "Traceback" not in result.output


def test_help_examples_run_as_pasted(examples, monkeypatch):
    monkeypatch.chdir(examples.parent)
    help_text = runner.invoke(app, ["spray", "uniformity", "--help"], env={"COLUMNS": "200"})
    assert "examples/spray/person_card.png --distance 1 --distance 2" in help_text.output
    uniformity = _run(
        "spray", "uniformity", "examples/spray/person_card.png", "--distance", "1",
        "--distance", "2", "--angle", "0", "--angle", "90", "--json",
    )  # fmt: skip
    assert uniformity.exit_code == 0, uniformity.output


def test_uniformity_at_one_width_does_not_warn_of_other_heights(tmp_path, examples):
    from PIL import Image

    card = np.asarray(Image.open(examples / "spray" / "robot_card.png"))
    wide, tall = tmp_path / "wide.png", tmp_path / "tall.png"
    Image.fromarray(card[:128]).save(wide)  # 256 x 128 and 128 x 256 px: other shapes
    Image.fromarray(card[:, :128]).save(tall)
    assert "differ in size" in _run("spray", "uniformity", str(wide), str(tall)).stderr
    result = _run("spray", "uniformity", str(wide), str(tall), "--width-px", "128")
    assert result.exit_code == 0, result.output
    assert result.stderr == ""
