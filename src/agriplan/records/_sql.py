"""SQL for the record store: filters to WHERE clauses, checks inside a write, error wording.

Private to ``agriplan.records``.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Mapping
from datetime import UTC, date, datetime, time
from pathlib import Path
from typing import Any

import shapely
from pyproj import CRS

from agriplan.errors import CRSError, InvalidRecordError, StoreError
from agriplan.records._layout import (
    INGREDIENTS,
    LAYER,
    REAL_COLUMNS,
    TEXT_COLUMNS,
    crs_text,
    format_time,
)
from agriplan.records.model import ApplicationRecord, Source

__all__ = [
    "CURRENT",
    "FILTER_KEYS",
    "SELECT",
    "SELECT_NAMES",
    "check_boundaries",
    "check_replaces",
    "parse_filters",
    "store_error",
    "time_bound",
    "where_clause",
]

FILTER_KEYS = (
    "field",
    "plot",
    "crop",
    "product",
    "ingredient",
    "source",
    "machine",
    "start",
    "end",
)


def time_bound(value: datetime | date | None, what: str, end: bool) -> str | None:
    if value is None:
        return None
    if isinstance(value, datetime):
        if value.tzinfo is None or value.tzinfo.utcoffset(value) is None:
            raise InvalidRecordError(
                f"{what} {value.isoformat()} has no time zone; give one, e.g. "
                f"{value.isoformat()}+00:00"
            )
        return format_time(value)
    if isinstance(value, date):
        moment = datetime.combine(value, time.max if end else time.min, tzinfo=UTC)
        return format_time(moment)
    raise InvalidRecordError(f"{what} must be a date or an aware datetime, got {value!r}")


CURRENT = f'NOT EXISTS (SELECT 1 FROM "{LAYER}" c WHERE c.replaces = a.fid)'
SELECT_NAMES = ("fid", "geom", "time_utc", *TEXT_COLUMNS, *REAL_COLUMNS, "replaces", "path_wkb")
SELECT = ", ".join(f"a.{c}" for c in SELECT_NAMES)


def parse_filters(values: Mapping[str, Any]) -> dict[str, Any]:
    out = {k: values.get(k) for k in FILTER_KEYS if values.get(k) is not None}
    unknown = set(values) - set(FILTER_KEYS) - {"self", "touching", "include_superseded"}
    if unknown:
        raise InvalidRecordError(
            f"unknown record filter(s) {sorted(unknown)}; known: {', '.join(FILTER_KEYS)}, touching"
        )
    if "source" in out:
        from agriplan.records.model import parse_enum

        out["source"] = str(parse_enum(Source, out["source"], "record source"))
    return out


def where_clause(filters: Mapping[str, Any], include_superseded: bool) -> tuple[str, list[Any]]:
    parts = ["1" if include_superseded else CURRENT]
    params: list[Any] = []
    simple = {
        "field": "a.field_id = ?",
        "plot": "a.plot_id = ?",
        "machine": "a.machine = ?",
        "source": "a.source = ?",
    }
    for key, clause in simple.items():
        if key in filters:
            parts.append(clause)
            params.append(str(filters[key]))
    if "crop" in filters:
        parts.append("lower(a.crop) = lower(?)")
        params.append(str(filters["crop"]).strip())
    if "product" in filters:
        parts.append("(lower(a.product) = lower(?) OR lower(a.registration_number) = lower(?))")
        params += [str(filters["product"]).strip()] * 2
    if "ingredient" in filters:
        parts.append(
            f'a.fid IN (SELECT application_fid FROM "{INGREDIENTS}" WHERE ingredient = lower(?))'
        )
        params.append(str(filters["ingredient"]).strip())
    start = time_bound(filters.get("start"), "start", end=False)
    end = time_bound(filters.get("end"), "end", end=True)
    if start is not None:
        parts.append("a.time_utc >= ?")
        params.append(start)
    if end is not None:
        parts.append("a.time_utc <= ?")
        params.append(end)
    return " AND ".join(parts), params


def check_replaces(con: sqlite3.Connection, replaced: list[int]) -> None:
    if len(set(replaced)) != len(replaced):
        raise InvalidRecordError(f"the batch corrects the same record twice: {sorted(replaced)}")
    for rid in replaced:
        row = con.execute(f'SELECT fid FROM "{LAYER}" WHERE fid = ?', (rid,)).fetchone()
        if row is None:
            raise InvalidRecordError(
                f"cannot correct record {rid}: there is no record with that id"
            )
        newer = con.execute(f'SELECT fid FROM "{LAYER}" WHERE replaces = ?', (rid,)).fetchone()
        if newer is not None:
            raise InvalidRecordError(
                f"record {rid} was already corrected by record {newer[0]}; correct record "
                f"{newer[0]} instead"
            )


def check_boundaries(
    batch: list[ApplicationRecord], boundaries: Mapping[str, Any], tolerance_m: float
) -> None:
    from agriplan.geo.field import Field

    for i, rec in enumerate(batch):
        if rec.field_id not in boundaries:
            known = ", ".join(sorted(map(str, boundaries))[:10])
            raise InvalidRecordError(
                f"item {i} of the batch names field {rec.field_id!r}, which has no boundary among "
                f"those given ({known}); check the field id"
            )
        item = boundaries[rec.field_id]
        boundary = item.boundary if isinstance(item, Field) else item
        if isinstance(item, Field) and item.crs is not None and rec.crs is not None:
            if not CRS.from_user_input(rec.crs).equals(item.crs):
                raise CRSError(
                    f"item {i} of the batch is in {rec.crs} but field {rec.field_id!r} is in "
                    f"{crs_text(item.crs)}; "
                    "give the record in the field's CRS"
                )
        beyond = shapely.difference(rec.sprayed_area, shapely.buffer(boundary, tolerance_m)).area
        if beyond > 1e-6:
            outside = shapely.difference(rec.sprayed_area, boundary).area
            raise InvalidRecordError(
                f"item {i} of the batch ({rec.time:%Y-%m-%d %H:%M}Z, field {rec.field_id!r}) has "
                f"{outside:.1f} m² outside the field boundary, reaching more than "
                f"{tolerance_m:g} m over it; check the field id and the CRS"
            )


def store_error(path: Path, err: sqlite3.Error) -> StoreError:
    text = str(err)
    if "locked" in text or "busy" in text:
        return StoreError(
            f"record store {path} is locked by another writer; wait for it to finish and retry "
            "(or raise timeout_s)"
        )
    if "not a database" in text or "malformed" in text:
        return StoreError(f"{path} is not a GeoPackage (or it is damaged): {text}")
    return StoreError(f"record store {path}: {text}")
