"""agriplan records add|list|totals|residue|export, run through the CLI on the bundled example."""

from __future__ import annotations

import json
from datetime import date
from pathlib import Path

import geopandas as gpd
import numpy as np
import pandas as pd
import pyogrio
import pytest
import rasterio
import shapely
from shapely.geometry import box
from typer.testing import CliRunner

from agriplan.cli.main import app
from agriplan.records import open_store, read_applications_csv

from ._builders import make_record

runner = CliRunner()


@pytest.fixture
def db(tmp_path: Path, examples: Path) -> Path:
    path = tmp_path / "records.gpkg"
    csv = examples / "records" / "applications.csv"
    fields = examples / "records" / "jojo_blocks.geojson"
    result = runner.invoke(
        app, ["records", "add", str(csv), "--db", str(path), "--fields", str(fields)]
    )
    assert result.exit_code == 0, result.output
    assert "added 100 records (ids 1-100)" in result.output
    return path


def _json(args: list[str]):
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    return json.loads(result.output)


def test_list_json_is_one_object_per_record(db: Path, examples: Path) -> None:
    rows = _json(
        [
            "records",
            "list",
            "--db",
            str(db),
            "--field",
            "2019-a-3",
            "--start",
            "2025-01-01",
            "--json",
        ]
    )
    assert isinstance(rows, list) and len(rows) == 5
    assert [r["product"] for r in rows] == [
        "Topas",
        "Folicur 430 SC",
        "Cantus WDG",
        "Topas",
        "Cantus WDG",
    ]
    assert all(r["field_id"] == "2019-a-3" and r["time_utc"].startswith("2025-") for r in rows)
    assert rows[0]["ingredients"] == [
        {"name": "penconazole", "concentration": 200.0, "unit": "g/L"}
    ]
    assert rows[0]["geometry_wkt"].startswith("MULTIPOLYGON")
    source = [
        r
        for r in read_applications_csv(examples / "records" / "applications.csv")
        if r.field_id == "2019-a-3" and r.time.year == 2025
    ]
    assert [r["dose_per_ha"] for r in rows] == [r.dose_per_ha for r in source]
    table = runner.invoke(app, ["records", "list", "--db", str(db), "--ingredient", "boscalid"])
    assert table.exit_code == 0 and "40 records" in table.output


def test_totals_json_matches_the_library(db: Path, examples: Path) -> None:
    regions = examples / "records" / "jojo_regions.geojson"
    rows = _json(
        [
            "records",
            "totals",
            "--db",
            str(db),
            "--by",
            "region,season",
            "--regions",
            str(regions),
            "--json",
        ]
    )
    with open_store(db, create=False) as store:
        want = store.totals(("region", "season"), regions=regions)
    assert len(rows) == len(want) == 12
    got = pd.DataFrame(rows)
    assert got["amount_kg"].tolist() == pytest.approx(want["amount_kg"].tolist())
    assert set(got.columns) >= {
        "region",
        "season",
        "ingredient",
        "amount_kg",
        "area_ha",
        "kg_per_ha",
    }


def test_residue_json_and_raster(db: Path, tmp_path: Path) -> None:
    tif = tmp_path / "boscalid.tif"
    args = [
        "records",
        "residue",
        "--db",
        str(db),
        "--field",
        "2019-a-3",
        "--start",
        "2025-01-01",
        "--harvest",
        "2025-09-10",
        "--ingredient",
        "boscalid",
        "--raster",
        str(tif),
        "--json",
    ]
    payload = _json(args)
    (res,) = payload["residues"]
    assert res["ingredient"] == "boscalid" and res["mrl_mg_per_kg"] == 5.0
    assert res["exceeds_mrl"] is True and res["safe_date"] > "2025-09-10"
    with rasterio.open(tif) as src:
        band = src.read(1, masked=True)
        assert src.crs.to_epsg() == 27700 and np.isnan(src.nodata)
        assert band.max() == pytest.approx(res["residue_mg_per_kg"], rel=1e-6)
    # the map covers the ground the block's records cover, no data elsewhere
    with open_store(db, create=False) as store:
        sprayed = shapely.union_all(
            [r.sprayed_area for r in store.query(field="2019-a-3", start=date(2025, 1, 1))]
        )
    centres = _centres(tif)
    on = shapely.contains_xy(sprayed, *centres)
    edge = shapely.dwithin(sprayed.boundary, shapely.points(*centres), 0.01)
    assert np.array_equal(band.mask.ravel()[~edge], ~on[~edge])
    assert (band.compressed() > 0).all()  # every sprayed cell holds boscalid


def _centres(tif: Path) -> tuple[np.ndarray, np.ndarray]:
    with rasterio.open(tif) as src:
        rows, cols = np.indices(src.shape)
        x, y = src.xy(rows.ravel(), cols.ravel())
    return np.asarray(x), np.asarray(y)


def test_residue_raster_over_the_field_boundary(db: Path, tmp_path: Path, examples: Path) -> None:
    blocks = examples / "records" / "jojo_blocks.geojson"
    tif = tmp_path / "boscalid.tif"
    args = ["records", "residue", "--db", str(db), "--field", "2019-a-3", "--start", "2025-01-01"]
    args += ["--at", "2025-09-10", "--ingredient", "boscalid", "--raster", str(tif)]
    result = runner.invoke(app, [*args, "--fields", str(blocks)])
    assert result.exit_code == 0, result.output
    block = gpd.read_file(blocks).set_index("field_id").geometry["2019-a-3"]
    centres = _centres(tif)
    on = shapely.contains_xy(block, *centres)
    edge = shapely.dwithin(block.boundary, shapely.points(*centres), 0.01)
    with rasterio.open(tif) as src:
        band = src.read(1, masked=True)
    assert np.array_equal(band.mask.ravel()[~edge], ~on[~edge])
    assert (band.compressed() == 0).any() and band.max() > 5.0  # unsprayed corners are 0
    renamed = tmp_path / "renamed.geojson"
    gpd.read_file(blocks).rename(columns={"field_id": "block"}).to_file(renamed)
    for extra, message in [
        (["--fields", str(renamed)], "has no column 'field_id'"),
        (["--fields", str(renamed), "--field-id-column", "variety"], "has no boundary for field"),
    ]:
        failed = runner.invoke(app, [*args, *extra])
        assert failed.exit_code == 1 and message in " ".join(failed.output.split())
    alone = runner.invoke(app, [*args[:6], "--fields", str(blocks)])
    assert alone.exit_code == 1 and "--fields is for the --raster map" in alone.output
    wrong = runner.invoke(app, [*args[:-1], str(tmp_path / "map.txt")])
    assert wrong.exit_code == 1 and "use a .tif or .geojson" in wrong.output


def test_list_prints_large_areas_in_full(tmp_path: Path) -> None:
    db = tmp_path / "big.gpkg"
    with open_store(db) as store:
        store.append([make_record(geometry=box(0, 0, 250, 100))])  # 25 000 m²
    result = runner.invoke(app, ["records", "list", "--db", str(db)], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    assert " 25000 " in result.output and "e+" not in result.output


def test_phi_violation_is_reported(db: Path, tmp_path: Path) -> None:
    mine = tmp_path / "mine.toml"
    mine.write_text(
        '[[product]]\nname = "Cantus WDG"\nregistration_number = "CA 30141"\n'
        'ingredients = [{ name = "boscalid", concentration = 700, unit = "g/kg" }]\n'
        "max_dose_per_ha = 3\nphi_days = { grapes = 35 }\n"
    )
    result = runner.invoke(
        app,
        [
            "records",
            "residue",
            "--db",
            str(db),
            "--field",
            "2019-a-3",
            "--start",
            "2025-01-01",
            "--harvest",
            "2025-09-01",
            "--products",
            str(mine),
        ],
    )
    assert result.exit_code == 0, result.output
    text = " ".join(result.output.split())
    assert "PHI not respected: record 92 (Cantus WDG, 2025-08-08) needs 35 days" in text
    assert "harvest from 2025-09-12, not 2025-09-01" in text


@pytest.mark.parametrize("suffix", [".geojson", ".gpkg", ".csv"])
def test_export_formats(db: Path, tmp_path: Path, suffix: str) -> None:
    out = tmp_path / f"export{suffix}"
    result = runner.invoke(
        app, ["records", "export", str(out), "--db", str(db), "--field", "2019-a-2"]
    )
    assert result.exit_code == 0, result.output
    assert "wrote 10 records" in result.output
    if suffix == ".csv":
        frame = pd.read_csv(out)
        assert len(frame) == 10 and frame["geometry_wkt"].str.startswith("MULTIPOLYGON").all()
    else:
        gdf = pyogrio.read_dataframe(out)
        assert len(gdf) == 10 and set(gdf["field_id"]) == {"2019-a-2"}
        assert gdf.crs.to_epsg() == (4326 if suffix == ".geojson" else 27700)
        fields = gpd.read_file(Path(__file__).parents[2] / "examples/records/jojo_blocks.geojson")
        block = fields.to_crs(gdf.crs).set_index("field_id").geometry["2019-a-2"]
        assert gdf.geometry.within(block.buffer(1e-5 if suffix == ".geojson" else 0.01)).all()


def test_errors_are_one_line_and_leave_the_store_alone(
    db: Path, tmp_path: Path, examples: Path
) -> None:
    def fails(args: list[str], message: str) -> None:
        result = runner.invoke(app, args)
        assert result.exit_code == 1, result.output
        assert message in " ".join(result.output.split())

    fails(
        ["records", "list", "--db", str(db), "--ingredient", "glyphosate"],
        "unknown active ingredient 'glyphosate'",
    )
    fails(["records", "list", "--db", str(db), "--product", "Roundup"], "unknown product 'Roundup'")
    fails(["records", "list", "--db", str(tmp_path / "none.gpkg")], "no record store at")
    bad = tmp_path / "bad.csv"
    text = (examples / "records" / "applications.csv").read_text().splitlines()
    bad.write_text("\n".join([*text[:5], text[5].replace(",0.2,", ",20,")]) + "\n")
    fails(
        ["records", "add", str(bad), "--db", str(db)],
        "line 6: dose 20 L/ha of 'Topas' is implausible",
    )
    fails(
        ["records", "add", str(examples / "records" / "applications.csv"), "--db", str(bad)],
        "is not a GeoPackage",
    )
    fails(["records", "totals", "--db", str(db), "--by", "region"], "need a regions layer")
    fails(["records", "list", "--db", str(db), "--start", "June"], "is not a date")
    with open_store(db, create=False) as store:
        assert len(store) == 100


def test_list_touching_a_polygon(db: Path, examples: Path) -> None:
    blocks = gpd.read_file(examples / "records" / "jojo_blocks.geojson").set_index("field_id")
    spot = blocks.geometry["2019-a-5"].representative_point().buffer(3.0)
    rows = _json(["records", "list", "--db", str(db), "--touching", spot.wkt, "--json"])
    assert {r["field_id"] for r in rows} == {"2019-a-5"} and len(rows) == 10
    with open_store(db, create=False) as store:
        want = [r.id for r in store.query(touching=spot)]
    assert [r["id"] for r in rows] == want


def test_add_one_record_says_record(db: Path, examples: Path) -> None:
    correction = examples / "records" / "correction.csv"
    result = runner.invoke(app, ["records", "add", str(correction), "--db", str(db)])
    assert result.exit_code == 0, result.output
    assert "added 1 record (id 101) to" in " ".join(result.output.split())
