"""Residue model against closed forms: deposit, decay, sums, safe harvest date, PHI, raster."""

from __future__ import annotations

import math
from datetime import UTC, date, datetime, time, timedelta
from pathlib import Path

import numpy as np
import pytest
import rasterio
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import box

from agriplan.errors import InvalidInputError, InvalidRecordError
from agriplan.records import load_catalog
from agriplan.records.catalog import DecayModel, Substance
from agriplan.records.residue import (
    Deposit,
    check_phi,
    decay_fraction,
    deposits,
    initial_deposit_mg_per_kg,
    predict_residue,
    residue_at,
    residue_raster,
    safe_harvest_date,
    write_residue_geojson,
    write_residue_geotiff,
)

from ._builders import MIX, T0, make_record

CATALOG_TOML = """
[defaults]
mrl_mg_per_kg = 0.01
half_life_days = 10.0

[[substance]]
name = "alpha"
half_life_days = 7.0
mrl_mg_per_kg = { grapes = 2.0 }

[[substance]]
name = "beta"
half_life_days = 5.0
decay = "dfop"
slow_half_life_days = 30.0
fast_fraction = 0.8

[[crop]]
name = "grapes"
mass_kg_per_m2 = 1.0
interception = [{ bbch = [0, 59], fraction = 0.5 }, { bbch = [60, 99], fraction = 0.8 }]

[[product]]
name = "Mix 350"
registration_number = "XX-0001"
ingredients = [{ name = "alpha", concentration = 250, unit = "g/L" },
               { name = "beta", concentration = 100, unit = "g/L" }]
max_dose_per_ha = 10
phi_days = { grapes = 21 }
"""


@pytest.fixture
def catalog(tmp_path: Path):
    path = tmp_path / "test_catalog.toml"
    path.write_text(CATALOG_TOML)
    return load_catalog(path, include_default=False)


def test_initial_deposit_by_hand() -> None:
    # 0.2 L/ha x 200 g/L = 40 g/ha; 85 % intercepted = 34 g/ha = 34 000 mg on 10 000 kg/ha
    assert initial_deposit_mg_per_kg(40.0, 0.85, 1.0) == pytest.approx(3.4)
    assert initial_deposit_mg_per_kg(500.0, 0.5, 4.0) == pytest.approx(500 * 0.5 * 1000 / 40_000)
    with pytest.raises(InvalidRecordError, match="interception in"):
        initial_deposit_mg_per_kg(1.0, 1.5, 1.0)


@settings(max_examples=50, deadline=None)
@given(t=st.floats(0, 400), h=st.floats(0.5, 200))
def test_sfo_decay_is_the_closed_form(t: float, h: float) -> None:
    sub = Substance("x", h)
    assert float(decay_fraction(t, sub)) == pytest.approx(0.5 ** (t / h), rel=1e-12)
    assert float(decay_fraction(-t - 1e-3, sub)) == 0.0  # nothing before the application


@settings(max_examples=50, deadline=None)
@given(t=st.floats(0, 400), h1=st.floats(0.5, 20), h2=st.floats(20, 300), g=st.floats(0, 1))
def test_dfop_decay_is_the_closed_form(t: float, h1: float, h2: float, g: float) -> None:
    sub = Substance("x", h1, decay=DecayModel.DFOP, slow_half_life_days=h2, fast_fraction=g)
    want = g * math.exp(-math.log(2) / h1 * t) + (1 - g) * math.exp(-math.log(2) / h2 * t)
    assert float(decay_fraction(t, sub)) == pytest.approx(want, rel=1e-12)


def test_applications_add_up() -> None:
    sub = Substance("alpha", 7.0)
    items = [Deposit(1, T0, "alpha", 10.0), Deposit(2, T0 + timedelta(days=3), "alpha", 4.0)]
    at = T0 + timedelta(days=10)
    assert residue_at(items, sub, at) == pytest.approx(10 * 0.5 ** (10 / 7) + 4 * 0.5 ** (7 / 7))
    assert residue_at(items, sub, T0 + timedelta(days=1)) == pytest.approx(10 * 0.5 ** (1 / 7))


def _closed_form_safe_date(items: list[Deposit], h: float, mrl: float) -> date:
    """SFO: sum C_i 0.5^((t - t_i)/h) = MRL solved for t, then the first day from it."""
    last = max(d.time for d in items)
    ref = last.timestamp() / 86_400.0
    weight = sum(
        d.initial_mg_per_kg * 2 ** ((d.time.timestamp() / 86_400.0 - ref) / h) for d in items
    )
    t_star = ref + h * math.log2(weight / mrl)  # days since the epoch
    if t_star <= ref:
        return last.date()
    moment = datetime.fromtimestamp(t_star * 86_400.0, tz=UTC)
    day = moment.date()
    midnight = datetime.combine(day, time.min, tzinfo=UTC)
    return day if midnight >= moment else day + timedelta(days=1)


@settings(max_examples=60, deadline=None)
@given(
    h=st.floats(1.0, 60.0),
    doses=st.lists(st.floats(0.05, 50.0), min_size=1, max_size=4),
    gaps_h=st.lists(st.floats(0.0, 500.0), min_size=4, max_size=4),
    mrl=st.floats(0.01, 5.0),
)
def test_safe_harvest_date_is_the_first_day_under_the_mrl(
    h: float, doses: list[float], gaps_h: list[float], mrl: float
) -> None:
    times = [T0 + timedelta(hours=sum(gaps_h[: i + 1])) for i in range(len(doses))]
    items = [Deposit(i, t, "alpha", c) for i, (t, c) in enumerate(zip(times, doses, strict=False))]
    sub = Substance("alpha", h)
    want = _closed_form_safe_date(items, h, mrl)
    # stay clear of a crossing within a second of midnight, where float rounding decides
    last = max(times)
    weight = sum(
        c * 2 ** ((t - last).total_seconds() / 86_400 / h)
        for t, c in zip(times, doses, strict=False)
    )
    crossing = last + timedelta(days=h * math.log2(weight / mrl)) if weight > mrl else last
    assume(
        abs((crossing - datetime.combine(crossing.date(), time.min, tzinfo=UTC)).total_seconds())
        > 1
    )
    got = safe_harvest_date(items, sub, mrl)
    assert got == want
    start = datetime.combine(got, time.min, tzinfo=UTC)
    assert residue_at(items, sub, max(start, last)) <= mrl * (1 + 1e-9)
    if got > last.date():  # the day before was still over the MRL
        before = max(start - timedelta(days=1), last)
        assert residue_at(items, sub, before) > mrl


def test_no_safe_date_within_the_horizon() -> None:
    items = [Deposit(1, T0, "alpha", 100.0)]
    assert safe_harvest_date(items, Substance("alpha", 100.0), 0.01, horizon_days=30) is None


def test_phi_check_counts_whole_days(catalog) -> None:
    rec = make_record(time=datetime(2024, 8, 1, 18, tzinfo=UTC), id=4)
    assert [v.record_id for v in check_phi([rec], date(2024, 8, 21), catalog=catalog)] == [4]
    (v,) = check_phi([rec], date(2024, 8, 21), catalog=catalog)
    assert (v.phi_days, v.earliest) == (21, date(2024, 8, 22))
    assert check_phi([rec], date(2024, 8, 22), catalog=catalog) == []


def test_predict_residue_with_a_user_catalogue(catalog) -> None:
    # 2 L/ha of Mix 350 at BBCH 75 (80 % intercepted) on 1 kg/m² grapes:
    # alpha 500 g/ha -> 500 * 0.8 * 1000 / 10 000 = 40 mg/kg; beta 200 g/ha -> 16 mg/kg
    rec = make_record(
        time=datetime(2024, 7, 1, 6, tzinfo=UTC), crop_stage="BBCH 75", dose_per_ha=2.0
    )
    at = datetime(2024, 7, 15, 6, tzinfo=UTC)
    alpha, beta = predict_residue([rec], catalog=catalog, at=at)
    assert alpha.ingredient == "alpha" and alpha.residue_mg_per_kg == pytest.approx(40 * 0.25)
    assert beta.residue_mg_per_kg == pytest.approx(
        16 * (0.8 * 0.5 ** (14 / 5) + 0.2 * 0.5 ** (14 / 30))
    )
    # alpha <= 2 mg/kg when 40 * 0.5^(t/7) <= 2: t >= 7 log2(20) = 30.25 d -> 07-31 12:00 -> 08-01
    assert alpha.safe_date == date(2024, 8, 1)
    assert alpha.phi_date == date(2024, 7, 22) and alpha.earliest_harvest == date(2024, 8, 1)
    assert alpha.mrl_is_default is False and alpha.exceeds_mrl
    assert beta.mrl_mg_per_kg == 0.01 and beta.mrl_is_default
    assert beta.safe_date > alpha.safe_date  # the slow phase holds it above 0.01 mg/kg longer
    with pytest.raises(InvalidRecordError, match="several crops"):
        predict_residue([rec, make_record(crop="apples")], catalog=catalog)
    with pytest.raises(InvalidRecordError, match="unknown active ingredient 'gamma'"):
        predict_residue([rec], catalog=catalog, ingredients=["gamma"])


def test_residue_raster_adds_overlaps(tmp_path: Path, catalog) -> None:
    t = datetime(2024, 7, 1, 6, tzinfo=UTC)
    left = make_record(time=t, geometry=box(0, 0, 20, 10), crop_stage="BBCH 75", id=1)
    right = make_record(time=t, geometry=box(10, 0, 30, 10), crop_stage="BBCH 75", id=2)
    at = t + timedelta(days=7)
    grid, transform = residue_raster(
        [left, right], "alpha", at=at, catalog=catalog, cell_m=1.0, bounds=(0, 0, 40, 10)
    )
    one = 40.0 * 0.5  # 40 mg/kg after one half-life
    assert grid.shape == (10, 40)
    assert np.allclose(grid[:, :10], one) and np.allclose(grid[:, 10:20], 2 * one)
    assert np.allclose(grid[:, 20:30], one) and np.isnan(grid[:, 30:]).all()  # no record there
    field, _ = residue_raster(
        [left, right], "alpha", at=at, catalog=catalog, cell_m=1.0, bounds=box(0, 0, 40, 10)
    )
    assert np.array_equal(field[:, :30], grid[:, :30]) and (field[:, 30:] == 0.0).all()
    out = write_residue_geotiff(tmp_path / "alpha.tif", grid, transform, "EPSG:25832")
    with rasterio.open(out) as src:
        assert src.crs.to_epsg() == 25832 and src.res == (1.0, 1.0)
        assert np.allclose(src.read(1)[:, :30], grid[:, :30].astype(np.float32))
        assert src.bounds == (0.0, 0.0, 40.0, 10.0)
    with pytest.raises(InvalidRecordError, match="positive number of metres"):
        residue_raster([left], "alpha", at=at, catalog=catalog, cell_m=0)
    with pytest.raises(InvalidRecordError, match="minx < maxx"):
        residue_raster([left], "alpha", at=at, catalog=catalog, bounds=(10, 0, 0, 10))
    with pytest.raises(InvalidRecordError, match="empty or area-less"):
        residue_raster([left], "alpha", at=at, catalog=catalog, bounds=box(0, 0, 0, 10))


@pytest.fixture(scope="module")
def shared_catalog(tmp_path_factory: pytest.TempPathFactory):
    path = tmp_path_factory.mktemp("catalog") / "test_catalog.toml"
    path.write_text(CATALOG_TOML)
    return load_catalog(path, include_default=False)


_corner = st.integers(0, 24)
_size = st.integers(1, 12)


@settings(max_examples=25, deadline=None)
@given(
    spray=st.tuples(_corner, _corner, _size, _size),
    field=st.none() | st.tuples(_corner, _corner, _size, _size),
)
def test_geotiff_declares_nodata_off_the_field(
    tmp_path_factory: pytest.TempPathFactory, shared_catalog, spray, field
) -> None:
    t = datetime(2024, 7, 1, 6, tzinfo=UTC)
    sprayed = box(spray[0], spray[1], spray[0] + spray[2], spray[1] + spray[3])
    rec = make_record(time=t, geometry=sprayed, crop_stage="BBCH 75")
    ground = (
        None if field is None else box(field[0], field[1], field[0] + field[2], field[1] + field[3])
    )
    grid, transform = residue_raster(
        [rec], "alpha", at=t + timedelta(days=7), catalog=shared_catalog, bounds=ground
    )
    out = tmp_path_factory.mktemp("tif") / "alpha.tif"
    write_residue_geotiff(out, grid, transform, "EPSG:25832")
    with rasterio.open(out) as src:
        assert src.nodata is not None and math.isnan(src.nodata)
        band = src.read(1, masked=True)
        rows, cols = np.indices(band.shape)
        x, y = src.xy(rows.ravel(), cols.ravel())  # cell centres
    # oracle: point-in-polygon of each cell centre; cell edges lie on whole metres, centres never
    on_field = shapely.contains_xy(ground if ground is not None else sprayed, x, y)
    in_spray = shapely.contains_xy(sprayed, x, y)
    expected = np.where(in_spray, 20.0, 0.0)  # 40 mg/kg after one half-life
    assert np.array_equal(band.mask.ravel(), ~on_field)
    assert np.array_equal(band.filled(-1.0).ravel(), np.where(on_field, expected, -1.0))


def test_raster_files_are_replaced_whole(tmp_path: Path, catalog, monkeypatch) -> None:
    import geopandas as gpd

    t = datetime(2024, 7, 1, 6, tzinfo=UTC)
    rec = make_record(time=t, geometry=box(0, 0, 20, 10), crop_stage="BBCH 75")
    grid, transform = residue_raster([rec], "alpha", at=t, catalog=catalog)
    tif = write_residue_geotiff(tmp_path / "alpha.tif", grid, transform, "EPSG:25832")
    geojson = write_residue_geojson(tmp_path / "alpha.geojson", grid, transform, "EPSG:25832")
    before = {p.name: p.read_bytes() for p in (tif, geojson)}
    assert len(gpd.read_file(geojson)) == 200  # every sprayed 1 m cell
    with pytest.raises(rasterio.errors.CRSError):
        write_residue_geotiff(tif, grid * 2, transform, "not a CRS")

    def broken(self, path, **kwargs):
        Path(path).write_text('{"type": "FeatureCollection", "feat')
        raise OSError("disk full")

    monkeypatch.setattr(gpd.GeoDataFrame, "to_file", broken)
    with pytest.raises(OSError, match="disk full"):
        write_residue_geojson(geojson, grid * 2, transform, "EPSG:25832")
    assert {p.name: p.read_bytes() for p in (tif, geojson)} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([*before, "test_catalog.toml"])
    with pytest.raises(InvalidInputError, match=r"folder .* does not exist"):
        write_residue_geotiff(tmp_path / "no" / "a.tif", grid, transform, None)
    with pytest.raises(InvalidRecordError, match="non-empty 2-D array"):
        write_residue_geotiff(tif, grid[0], transform, None)


def test_default_catalogue_gives_a_plausible_penconazole_case() -> None:
    # the shipped example: Topas 0.2 L/ha (40 g/ha penconazole) at BBCH 75 on grapes
    from agriplan.records import default_catalog

    cat = default_catalog()
    rec = make_record(
        product=cat.product("Topas"),
        dose_per_ha=0.2,
        crop_stage="BBCH 75",
        time=datetime(2024, 7, 18, 8, tzinfo=UTC),
    )
    (res,) = predict_residue([rec], catalog=cat, at=datetime(2024, 7, 18, 9, tzinfo=UTC))
    assert res.residue_mg_per_kg == pytest.approx(3.4 * 0.5 ** (1 / 24 / 12))
    # 3.4 * 0.5^(t/12) <= 0.2  ->  t >= 12 log2(17) = 49.05 d after 2024-07-18 08:00
    assert res.safe_date == date(2024, 9, 6)
    assert MIX.name not in cat.products


def test_passes_side_by_side_do_not_add_up(catalog) -> None:
    # ten adjacent 2.4 m strips, each 2 L/ha at BBCH 75: 40 mg/kg alpha each, one hour apart
    t = datetime(2024, 7, 1, 6, tzinfo=UTC)
    recs = [
        make_record(
            time=t + timedelta(hours=i),
            geometry=box(0, 2.4 * i, 100, 2.4 * (i + 1)),
            crop_stage="BBCH 75",
            id=i + 1,
        )
        for i in range(10)
    ]
    at = t + timedelta(days=7)
    alpha = predict_residue(recs, catalog=catalog, at=at, ingredients=["alpha"])[0]
    latest = 40.0 * 0.5 ** ((7 * 24 - 9) / 24 / 7)  # the last strip has decayed least
    assert alpha.residue_mg_per_kg == pytest.approx(latest)
    together = predict_residue(recs, catalog=catalog, at=at, ingredients=["alpha"], spatial=False)
    assert together[0].residue_mg_per_kg == pytest.approx(
        sum(40.0 * 0.5 ** ((7 * 24 - i) / 24 / 7) for i in range(10))
    )


def test_the_worst_overlap_decides(catalog) -> None:
    t = datetime(2024, 7, 1, 6, tzinfo=UTC)
    a = make_record(time=t, geometry=box(0, 0, 20, 10), crop_stage="BBCH 75", id=1)
    b = make_record(
        time=t + timedelta(days=2), geometry=box(15, 0, 40, 10), crop_stage="BBCH 75", id=2
    )
    at = t + timedelta(days=9)
    (alpha,) = predict_residue([a, b], catalog=catalog, at=at, ingredients=["alpha"])
    overlap = 40 * 0.5 ** (9 / 7) + 40 * 0.5 ** (7 / 7)
    assert alpha.residue_mg_per_kg == pytest.approx(overlap)
    assert alpha.area_over_mrl_m2 == pytest.approx(400.0)  # all 40 m x 10 m is over 2 mg/kg
    items = deposits([a, b], catalog=catalog)
    want = safe_harvest_date(items, catalog.substance("alpha"), 2.0)  # both, as in the overlap
    assert alpha.safe_date == want


@settings(max_examples=25, deadline=None)
@given(
    boxes=st.lists(
        st.tuples(st.integers(0, 40), st.integers(0, 40), st.integers(1, 30), st.integers(1, 30)),
        min_size=1,
        max_size=6,
    )
)
def test_overlap_zones_partition_the_sprayed_ground(boxes) -> None:
    from shapely import union_all

    from agriplan.records.residue import overlap_zones

    recs = [make_record(geometry=box(x, y, x + w, y + h)) for x, y, w, h in boxes]
    zones = overlap_zones(recs)
    union = union_all([r.geometry for r in recs])
    assert sum(g.area for g, _ in zones) == pytest.approx(union.area)
    for geom, idx in zones:
        p = geom.representative_point()
        assert idx == tuple(i for i, r in enumerate(recs) if r.geometry.contains(p))
