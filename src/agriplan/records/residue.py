"""Residue prediction from spray records: deposit, decay, MRL, earliest safe harvest, PHI.

The model is the simple calculation seed (A) points at, made explicit:

* deposit of one application, mg/kg: ``C0 = rate_g_per_ha · f_int · 1000 / (m · 10 000)`` with
  ``rate_g_per_ha`` the active ingredient per hectare, ``f_int`` the crop's interception fraction
  at the growth stage, and ``m`` the crop mass in kg/m² (so ``m · 10 000`` kg/ha);
* decay, first-order (SFO): ``C(t) = C0 · 0.5^(t / t½)``; or double first-order in parallel
  (DFOP): ``C(t) = C0 · (g · 0.5^(t / t½) + (1 - g) · 0.5^(t / t½slow))``;
* several applications add up (each decays from its own time);
* the earliest safe harvest date is the first day on which the residue is at most the MRL (from
  the start of that day, or from the last application when it falls on that day), and never
  before the label's pre-harvest interval (PHI) after the last application has passed.

Applications add up where they overlap: :func:`predict_residue` splits the sprayed ground into
zones covered by the same records and reports the worst zone; :func:`residue_raster` maps the
residue place by place. It is a screening model
(the whole intercepted dose is spread over the harvested mass), not a substitute for residue trials.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from datetime import UTC, date, datetime, time, timedelta
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry.base import BaseGeometry

from agriplan._atomic import replaced_whole
from agriplan.errors import InvalidInputError, InvalidRecordError
from agriplan.records.catalog import Catalog, DecayModel, Substance, default_catalog
from agriplan.records.model import ApplicationRecord

__all__ = [
    "DEFAULT_HORIZON_DAYS",
    "GEOTIFF_NODATA",
    "MIN_ZONE_PIECE_M2",
    "Deposit",
    "PhiViolation",
    "ResidueResult",
    "check_phi",
    "decay_fraction",
    "deposits",
    "initial_deposit_mg_per_kg",
    "overlap_zones",
    "predict_residue",
    "residue_at",
    "residue_raster",
    "safe_harvest_date",
    "write_residue_geojson",
    "write_residue_geotiff",
]

#: Overlap pieces smaller than this are rounding slivers, not overlaps, m².
MIN_ZONE_PIECE_M2 = 0.01
#: No-data value of the residue GeoTIFF: cells off the field.
GEOTIFF_NODATA = math.nan
#: How far ahead the safe harvest date is searched, days.
DEFAULT_HORIZON_DAYS = 3650
_DAY_S = 86_400.0


@dataclass(frozen=True)
class Deposit:
    """One application's initial residue of one active ingredient on the crop.

    Attributes
    ----------
    record_id : int or None
        The record it comes from.
    time : datetime
        Application time (UTC).
    ingredient : str
        Active ingredient.
    initial_mg_per_kg : float
        Residue right after the application, mg/kg.
    """

    record_id: int | None
    time: datetime
    ingredient: str
    initial_mg_per_kg: float


@dataclass(frozen=True)
class ResidueResult:
    """Predicted residue of one active ingredient on one crop.

    Attributes
    ----------
    ingredient, crop : str
        What and on what.
    at : datetime
        When ``residue_mg_per_kg`` is evaluated (UTC).
    residue_mg_per_kg : float
        Predicted residue at ``at``, mg/kg.
    mrl_mg_per_kg : float
        Maximum residue level, mg/kg; ``mrl_is_default`` when none was listed (EU default 0.01).
    safe_date : date or None
        First day with the residue at most the MRL (None: not within the horizon).
    phi_date : date or None
        First day the label's PHI allows after the last application (None: no PHI known).
    earliest_harvest : date or None
        The later of ``safe_date`` and ``phi_date``.
    half_life_days : float
        Half-life used, days (``half_life_is_default`` when the catalogue default was used).
    n_applications : int
        Applications that carried this ingredient.
    area_over_mrl_m2 : float
        Sprayed ground where the residue at ``at`` is above the MRL, m².
    """

    ingredient: str
    crop: str
    at: datetime
    residue_mg_per_kg: float
    mrl_mg_per_kg: float
    mrl_is_default: bool
    safe_date: date | None
    phi_date: date | None
    earliest_harvest: date | None
    half_life_days: float
    half_life_is_default: bool
    n_applications: int
    area_over_mrl_m2: float = 0.0

    @property
    def exceeds_mrl(self) -> bool:
        """True when the residue at ``at`` is above the MRL."""
        return self.residue_mg_per_kg > self.mrl_mg_per_kg

    def to_dict(self) -> dict[str, Any]:
        """Plain values (dates as ISO strings) for JSON."""
        out: dict[str, Any] = {}
        for key, value in self.__dict__.items():
            out[key] = value.isoformat() if isinstance(value, date | datetime) else value
        out["exceeds_mrl"] = self.exceeds_mrl
        return out


@dataclass(frozen=True)
class PhiViolation:
    """A harvest date that comes before an application's pre-harvest interval has passed."""

    record_id: int | None
    product: str
    applied: date
    phi_days: int
    harvest: date
    earliest: date


def initial_deposit_mg_per_kg(
    rate_g_per_ha: float, interception: float, mass_kg_per_m2: float
) -> float:
    """Residue right after an application, mg/kg.

    Parameters
    ----------
    rate_g_per_ha : float
        Active ingredient applied per hectare, g/ha.
    interception : float
        Fraction of the spray the crop intercepts, in (0, 1].
    mass_kg_per_m2 : float
        Crop mass per ground area, kg/m².

    Examples
    --------
    >>> initial_deposit_mg_per_kg(40.0, 0.85, 1.0)  # 0.2 L/ha of a 200 g/L product on grapes
    3.4
    """
    if rate_g_per_ha < 0 or not 0 < interception <= 1 or mass_kg_per_m2 <= 0:
        raise InvalidRecordError(
            "deposit needs rate_g_per_ha >= 0, interception in (0, 1] and mass_kg_per_m2 > 0"
        )
    return round(rate_g_per_ha * interception * 1000.0 / (mass_kg_per_m2 * 10_000.0), 12)


def decay_fraction(t_days: npt.ArrayLike, substance: Substance) -> npt.NDArray[np.float64]:
    """Share of a deposit left ``t_days`` after the application (0 before it)."""
    t = np.asarray(t_days, dtype=np.float64)
    fast = np.power(0.5, np.maximum(t, 0.0) / substance.half_life_days)
    if substance.decay is DecayModel.DFOP:
        assert substance.slow_half_life_days is not None
        slow = np.power(0.5, np.maximum(t, 0.0) / substance.slow_half_life_days)
        g = substance.fast_fraction
        fast = g * fast + (1.0 - g) * slow
    return np.where(t < 0.0, 0.0, fast)


def deposits(
    records: Iterable[ApplicationRecord],
    *,
    catalog: Catalog | None = None,
    crop: str | None = None,
) -> list[Deposit]:
    """Initial deposits of every active ingredient of every record, oldest first."""
    cat = catalog or default_catalog()
    out: list[Deposit] = []
    for rec in records:
        params = cat.crop(crop or rec.crop)
        f = params.interception_for(rec.crop_stage)
        for name, rate in rec.rates_g_per_ha().items():
            c0 = initial_deposit_mg_per_kg(rate, f, params.mass_kg_per_m2)
            out.append(Deposit(rec.id, rec.time, name, c0))
    out.sort(key=lambda d: d.time)
    return out


def _aware(value: datetime | date, what: str) -> datetime:
    if isinstance(value, datetime):
        if value.tzinfo is None or value.tzinfo.utcoffset(value) is None:
            raise InvalidRecordError(f"{what} {value.isoformat()} has no time zone; add one")
        return value.astimezone(UTC)
    return datetime.combine(value, time.min, tzinfo=UTC)


def residue_at(items: Sequence[Deposit], substance: Substance, when: datetime | date) -> float:
    """Sum of the decayed deposits of ``substance`` at ``when`` (a date: its 00:00 UTC), mg/kg."""
    at = _aware(when, "residue time")
    mine = [d for d in items if d.ingredient == substance.name]
    if not mine:
        return 0.0
    t = np.array([(at - d.time).total_seconds() / _DAY_S for d in mine])
    c0 = np.array([d.initial_mg_per_kg for d in mine])
    return float(np.sum(c0 * decay_fraction(t, substance)))


def safe_harvest_date(
    items: Sequence[Deposit],
    substance: Substance,
    mrl_mg_per_kg: float,
    *,
    horizon_days: int = DEFAULT_HORIZON_DAYS,
) -> date | None:
    """First day (UTC) on which the residue is at most the MRL, from the last application on.

    A day counts from its 00:00 UTC, or from the last application when that falls on the day.
    None when the residue stays above the MRL for ``horizon_days``.
    """
    mine = [d for d in items if d.ingredient == substance.name]
    if not mine:
        return None
    last = max(d.time for d in mine)
    days = np.arange(horizon_days + 1)
    midnights = (
        np.array(
            [datetime.combine(last.date(), time.min, tzinfo=UTC).timestamp()], dtype=np.float64
        )
        + days * _DAY_S
    )
    moments = np.maximum(midnights, last.timestamp())
    t0 = np.array([d.time.timestamp() for d in mine])
    c0 = np.array([d.initial_mg_per_kg for d in mine])
    ages = (moments[:, None] - t0[None, :]) / _DAY_S
    total = (decay_fraction(ages, substance) * c0[None, :]).sum(axis=1)
    ok = np.nonzero(total <= mrl_mg_per_kg * (1.0 + 1e-12))[0]
    if ok.size == 0:
        return None
    return last.date() + timedelta(days=int(ok[0]))


def check_phi(
    records: Iterable[ApplicationRecord],
    harvest: date,
    *,
    catalog: Catalog | None = None,
    crop: str | None = None,
) -> list[PhiViolation]:
    """Applications whose pre-harvest interval has not passed by ``harvest``.

    The interval counts whole days: an application on day D with a PHI of N days allows harvest
    from day D + N on. Products without a PHI for the crop are not checked.
    """
    cat = catalog or default_catalog()
    out = []
    for rec in records:
        label = cat.label(rec.product.name)
        phi = label.phi_days.get((crop or rec.crop).lower())
        if phi is None:
            continue
        earliest = rec.time.date() + timedelta(days=phi)
        if harvest < earliest:
            out.append(
                PhiViolation(rec.id, rec.product.name, rec.time.date(), phi, harvest, earliest)
            )
    return out


def _phi_date(
    records: Sequence[ApplicationRecord], ingredient: str, crop: str, cat: Catalog
) -> date | None:
    best: date | None = None
    for rec in records:
        if ingredient not in rec.rates_g_per_ha():
            continue
        try:
            phi = cat.label(rec.product.name).phi_days.get(crop)
        except InvalidRecordError:
            phi = None
        if phi is None:
            continue
        d = rec.time.date() + timedelta(days=phi)
        best = d if best is None or d > best else best
    return best


def overlap_zones(
    records: Sequence[ApplicationRecord], *, min_piece_m2: float = MIN_ZONE_PIECE_M2
) -> list[tuple[BaseGeometry, tuple[int, ...]]]:
    """Split the sprayed ground into zones covered by the same records.

    Pieces smaller than ``min_piece_m2`` (slivers where adjacent passes meet, from rounding) are
    left out, so that two passes side by side do not count as an overlap.

    Returns
    -------
    list of (geometry, indices)
        Each zone (in the records' CRS) with the indices into ``records`` of the applications
        that cover it; ground no record covers is left out.
    """
    areas = np.empty(len(records), dtype=object)
    areas[:] = [r.sprayed_area for r in records]
    if len(areas) == 1:
        return [(areas[0], (0,))]
    edges = shapely.get_parts(shapely.union_all(shapely.boundary(areas)))  # noded line work
    pieces = shapely.get_parts(shapely.polygonize(edges))
    pieces = pieces[shapely.area(pieces) >= min_piece_m2]
    inside = shapely.point_on_surface(pieces)
    piece_idx, area_idx = shapely.STRtree(areas).query(inside, predicate="within")
    cover: dict[int, list[int]] = {}
    for p, a in zip(piece_idx.tolist(), area_idx.tolist(), strict=True):
        cover.setdefault(p, []).append(a)
    zones: dict[tuple[int, ...], list[BaseGeometry]] = {}
    for p, idx in cover.items():
        zones.setdefault(tuple(sorted(idx)), []).append(pieces[p])
    return [(shapely.union_all(g), key) for key, g in sorted(zones.items())]


def predict_residue(
    records: Iterable[ApplicationRecord],
    *,
    catalog: Catalog | None = None,
    crop: str | None = None,
    at: datetime | date | None = None,
    ingredients: Sequence[str] | None = None,
    horizon_days: int = DEFAULT_HORIZON_DAYS,
    spatial: bool = True,
) -> list[ResidueResult]:
    """Residue of each active ingredient of ``records`` on their crop, MRL and safe harvest date.

    With ``spatial`` (the default) the applications add up only where they overlap: the sprayed
    ground is split into zones covered by the same records (:func:`overlap_zones`), and the result
    is that of the worst zone (highest residue at ``at``, latest safe date). Without it, every
    record is taken to have landed on the same plants.

    Parameters
    ----------
    records : iterable of ApplicationRecord
        Applications on one crop (give ``crop`` to override theirs), in one CRS.
    catalog : Catalog, optional
        Substances, crops and labels (default: the shipped example catalogue).
    at : date or aware datetime, optional
        When to evaluate the residue (default: now).
    ingredients : sequence of str, optional
        Only these active ingredients.
    horizon_days : int
        How far ahead to search for the safe date, days.
    spatial : bool
        Add applications up only where they overlap.

    Returns
    -------
    list of ResidueResult
        One per active ingredient, in name order.
    """
    cat = catalog or default_catalog()
    recs = list(records)
    if not recs:
        raise InvalidRecordError("no records to predict a residue from; check the query filters")
    crops = {r.crop for r in recs}
    if crop is None and len(crops) > 1:
        raise InvalidRecordError(
            f"the records are on several crops ({', '.join(sorted(crops))}); pick one with crop="
        )
    crop_name = (crop or recs[0].crop).strip().lower()
    when = _aware(at, "at") if at is not None else datetime.now(UTC)
    per_record = [deposits([r], catalog=cat, crop=crop_name) for r in recs]
    names = sorted({d.ingredient for items in per_record for d in items})
    if ingredients is not None:
        wanted = [cat.known_ingredient(i) for i in ingredients]
        missing = [i for i in wanted if i not in names]
        if missing:
            raise InvalidRecordError(
                f"no record holds {', '.join(missing)}; the records hold {', '.join(names)}"
            )
        names = wanted
    if spatial:
        zones = overlap_zones(recs)
    else:
        zones = [(shapely.union_all([r.sprayed_area for r in recs]), tuple(range(len(recs))))]
    out = []
    for name in names:
        sub = cat.substance(name)
        mrl, is_default = cat.mrl(name, crop_name)
        worst, safe, over_m2 = 0.0, None, 0.0
        never = False
        for geom, idx in zones:
            items = [d for i in idx for d in per_record[i] if d.ingredient == name]
            if not items:
                continue
            value = residue_at(items, sub, when)
            worst = max(worst, value)
            over_m2 += float(geom.area) if value > mrl else 0.0
            day = safe_harvest_date(items, sub, mrl, horizon_days=horizon_days)
            never = never or day is None
            safe = day if safe is None or (day is not None and day > safe) else safe
        safe = None if never else safe
        phi = _phi_date(recs, name, crop_name, cat)
        earliest = None if safe is None else (max(safe, phi) if phi is not None else safe)
        out.append(
            ResidueResult(
                ingredient=name,
                crop=crop_name,
                at=when,
                residue_mg_per_kg=worst,
                mrl_mg_per_kg=mrl,
                mrl_is_default=is_default,
                safe_date=safe,
                phi_date=phi,
                earliest_harvest=earliest,
                half_life_days=sub.half_life_days,
                half_life_is_default=sub.half_life_is_default,
                n_applications=sum(
                    1 for items in per_record for d in items if d.ingredient == name
                ),
                area_over_mrl_m2=over_m2,
            )
        )
    return out


def residue_raster(
    records: Iterable[ApplicationRecord],
    ingredient: str,
    *,
    at: datetime | date,
    catalog: Catalog | None = None,
    crop: str | None = None,
    cell_m: float = 1.0,
    bounds: tuple[float, float, float, float] | BaseGeometry | None = None,
) -> tuple[npt.NDArray[np.float64], Any]:
    """The residue of ``ingredient`` at ``at`` on a grid, mg/kg, place by place.

    Each cell (its centre) sums the decayed deposits of the records whose sprayed area covers it.
    Cells off the mapped ground are NaN (no data): the ground is the field when ``bounds`` is a
    geometry (then unsprayed parts of the field are 0 and sprayed cells beyond it NaN), and
    otherwise the ground any of ``records`` covers, whichever its product.

    Parameters
    ----------
    cell_m : float
        Cell size, metres (> 0).
    bounds : (minx, miny, maxx, maxy) or geometry, optional
        Extent in the records' CRS, or the field boundary (a polygon) the map covers; default:
        the records' extent.

    Returns
    -------
    (array, transform)
        ``array[row, col]`` (row 0 at the top, north), float64 mg/kg, NaN off the ground; the
        rasterio Affine transform.
    """
    from rasterio import features
    from rasterio.enums import MergeAlg
    from rasterio.transform import Affine

    cat = catalog or default_catalog()
    recs = list(records)
    if not math.isfinite(cell_m) or cell_m <= 0:
        raise InvalidRecordError(f"cell size {cell_m} m must be a positive number of metres")
    if not recs:
        raise InvalidRecordError("no records to map; check the query filters")
    key = cat.known_ingredient(ingredient)
    sub = cat.substance(key)
    when = _aware(at, "at")
    if bounds is None:
        b = np.array([r.sprayed_area.bounds for r in recs])
        x0, y0, x1, y1 = b[:, 0].min(), b[:, 1].min(), b[:, 2].max(), b[:, 3].max()
    elif isinstance(bounds, BaseGeometry):
        if bounds.is_empty or bounds.area <= 0.0:
            raise InvalidRecordError(
                f"the field to map is an empty or area-less {bounds.geom_type}; give its polygon"
            )
        x0, y0, x1, y1 = bounds.bounds
    else:
        x0, y0, x1, y1 = _extent(bounds)
    x0 = math.floor(x0 / cell_m) * cell_m
    y1 = math.ceil(y1 / cell_m) * cell_m
    cols = max(1, math.ceil((x1 - x0) / cell_m))
    rows = max(1, math.ceil((y1 - y0) / cell_m))
    if rows * cols > 50_000_000:
        raise InvalidRecordError(
            f"a {rows} x {cols} grid is too large; use a larger cell size than {cell_m} m"
        )
    transform = Affine(cell_m, 0.0, x0, 0.0, -cell_m, y1)
    shapes = []
    for rec in recs:
        rate = rec.rates_g_per_ha().get(key)
        if rate is None:
            continue
        params = cat.crop(crop or rec.crop)
        c0 = initial_deposit_mg_per_kg(
            rate, params.interception_for(rec.crop_stage), params.mass_kg_per_m2
        )
        age = (when - rec.time).total_seconds() / _DAY_S
        value = float(c0 * decay_fraction(age, sub))
        if value > 0.0:
            shapes.append((rec.sprayed_area, value))
    grid = np.zeros((rows, cols), dtype=np.float64)
    if shapes:
        grid = features.rasterize(
            shapes,
            out_shape=(rows, cols),
            transform=transform,
            fill=0.0,
            merge_alg=MergeAlg.add,
            dtype="float64",
        )
    ground = [bounds] if isinstance(bounds, BaseGeometry) else [r.sprayed_area for r in recs]
    inside = features.rasterize(
        [(g, 1) for g in ground], out_shape=(rows, cols), transform=transform, fill=0, dtype="uint8"
    )
    grid[inside == 0] = np.nan
    return grid, transform


def _extent(bounds: Any) -> tuple[float, float, float, float]:
    try:
        x0, y0, x1, y1 = (float(v) for v in bounds)
    except (TypeError, ValueError):
        raise InvalidRecordError(
            f"bounds {bounds!r} must be (minx, miny, maxx, maxy) or a field polygon"
        ) from None
    if not all(map(math.isfinite, (x0, y0, x1, y1))) or x1 <= x0 or y1 <= y0:
        raise InvalidRecordError(
            f"bounds {bounds!r} must be finite with minx < maxx and miny < maxy"
        )
    return x0, y0, x1, y1


def _check_grid(grid: Any, transform: Any) -> npt.NDArray[np.float64]:
    from rasterio.transform import Affine

    array = np.asarray(grid, dtype=np.float64)
    if array.ndim != 2 or array.size == 0:
        raise InvalidRecordError(
            f"a residue grid is a non-empty 2-D array, got shape {array.shape}; use residue_raster"
        )
    if not isinstance(transform, Affine):
        raise InvalidRecordError(
            f"transform must be a rasterio Affine, got {type(transform).__name__}; "
            "use the one residue_raster returns"
        )
    return array


def _replace_atomically(out: Path, write: Any) -> Path:
    """Write through ``write(tmp)`` to a temporary file beside ``out``, then move it into place."""
    if not out.parent.is_dir():
        raise InvalidInputError(f"cannot write {out}: folder {out.parent} does not exist")
    with replaced_whole(out) as tmp:
        write(tmp)
    return out


def write_residue_geotiff(
    path: str | os.PathLike[str],
    grid: npt.NDArray[np.float64],
    transform: Any,
    crs: str | None,
    *,
    description: str = "residue mg/kg",
) -> Path:
    """Write a residue grid as a one-band float32 GeoTIFF, mg/kg.

    Cells off the field (NaN in ``grid``, see :func:`residue_raster`) are no data: the file
    declares NaN as its nodata value, so a GIS leaves them blank. Unsprayed ground on the field
    is 0. The file is written beside ``path`` and moved into place, so it appears whole.
    """
    import rasterio

    array = _check_grid(grid, transform).astype(np.float32)

    def write(tmp: Path) -> None:
        with rasterio.open(
            tmp,
            "w",
            driver="GTiff",
            height=array.shape[0],
            width=array.shape[1],
            count=1,
            dtype="float32",
            crs=crs,
            transform=transform,
            nodata=GEOTIFF_NODATA,
            compress="deflate",
        ) as dst:
            dst.write(array, 1)
            dst.set_band_description(1, description)
            dst.update_tags(units="mg/kg")

    return _replace_atomically(Path(path), write)


def write_residue_geojson(
    path: str | os.PathLike[str],
    grid: npt.NDArray[np.float64],
    transform: Any,
    crs: str | None,
) -> Path:
    """Write the sprayed cells of a residue grid as square polygons with ``residue_mg_per_kg``.

    Cells with no residue (0) and cells off the field (NaN) are left out. The file is written
    beside ``path`` and moved into place, so it appears whole.
    """
    import geopandas as gpd
    from shapely import box

    array = _check_grid(grid, transform)
    rows, cols = np.nonzero(array > 0.0)
    size = transform.a
    x = transform.c + cols * size
    y = transform.f - rows * size
    cells = [box(a, b - size, a + size, b) for a, b in zip(x, y, strict=True)]
    df = gpd.GeoDataFrame(
        {"row": rows, "col": cols, "residue_mg_per_kg": array[rows, cols]}, geometry=cells, crs=crs
    )
    return _replace_atomically(Path(path), lambda tmp: df.to_file(tmp, driver="GeoJSON"))
