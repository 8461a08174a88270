"""Plan many fields at once: one pure, picklable function mapped over a parcel register.

Each field is planned on its own by :func:`plan_one` (no shared state), so the map runs the
same in one process or in a pool of worker processes (``concurrent.futures``). A field that
cannot be planned is a row with its reason, not a failed batch.
"""

from __future__ import annotations

import csv
import dataclasses
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

from agriplan._atomic import replaced_whole
from agriplan.errors import (
    AgriplanError,
    InfeasiblePlanError,
    InvalidInputError,
    NotSupportedError,
)
from agriplan.geo.field import Field
from agriplan.machine import Machine

__all__ = ["BatchRow", "PlanStatus", "plan_many", "plan_one", "write_rows_csv"]


class PlanStatus(StrEnum):
    """What became of one field of a batch."""

    PLANNED = "planned"
    SKIPPED = "skipped"  # left out by the batch's own rule (smaller than its minimum area)
    INFEASIBLE = "infeasible"  # valid field, but no drivable plan exists (reason says why)
    INVALID = "invalid"  # the field or the options are wrong for this field
    UNSUPPORTED = "unsupported"
    FAILED = "failed"  # an unexpected error: a bug to report, with its type and message


@dataclass(frozen=True)
class BatchRow:
    """One field of a batch: its figures, or why it was not planned.

    Areas in m² (``area_ha`` in hectares), lengths in metres, times in seconds. ``parcel_id``
    and ``crop`` are the register's own, where the field's properties hold them
    (:data:`agriplan.geo.read.REGISTER_ID_KEYS`, :data:`agriplan.geo.read.CROP_KEYS`).
    """

    field: str
    index: int
    area_ha: float
    obstacles: int
    status: PlanStatus
    parcel_id: str = ""
    crop: str = ""
    reason: str = ""
    seconds: float = 0.0
    metrics: dict[str, Any] = dataclasses.field(default_factory=dict)

    def as_flat_dict(self) -> dict[str, Any]:
        """The row as one flat mapping (metrics beside the identity columns)."""
        row = {k: v for k, v in asdict(self).items() if k != "metrics"}
        row["status"] = str(self.status)
        row.update(self.metrics)
        return row


_STATUS_OF: tuple[tuple[type[AgriplanError], PlanStatus], ...] = (
    (InfeasiblePlanError, PlanStatus.INFEASIBLE),
    (InvalidInputError, PlanStatus.INVALID),
    (NotSupportedError, PlanStatus.UNSUPPORTED),
)


def _register(fld: Field) -> tuple[str, str]:
    """The field's register id and crop, as text ("" where its properties hold none)."""
    from agriplan.geo.read import CROP_KEYS, REGISTER_ID_KEYS, property_key

    def value(keys: tuple[str, ...]) -> str:
        key = property_key([fld.properties], keys)
        v = fld.properties.get(key) if key else None
        if isinstance(v, float) and v.is_integer():
            v = int(v)
        return "" if v is None else str(v)

    return value(REGISTER_ID_KEYS), value(CROP_KEYS)


def _row(
    item: tuple[int, Field],
    status: PlanStatus,
    reason: str = "",
    seconds: float = 0.0,
    metrics: dict[str, Any] | None = None,
) -> BatchRow:
    index, fld = item
    parcel_id, crop = _register(fld)
    return BatchRow(
        field=fld.name,
        index=index,
        area_ha=round(fld.area_ha, 4),
        obstacles=len(fld.obstacles),
        status=status,
        parcel_id=parcel_id,
        crop=crop,
        reason=" ".join(reason.split()),
        seconds=seconds,
        metrics=metrics or {},
    )


def plan_one(item: tuple[int, Field], machine: Machine, options: Any = None) -> BatchRow:
    """Plan the coverage of one field and return its row (never raises for one bad field).

    Parameters
    ----------
    item : (int, Field)
        The field's position in the batch and the field.
    machine : Machine
    options : agriplan.coverage.CoverageOptions or None
    """
    from agriplan.coverage import plan_coverage

    start = time.perf_counter()

    def row(
        status: PlanStatus, reason: str = "", metrics: dict[str, Any] | None = None
    ) -> BatchRow:
        return _row(item, status, reason, time.perf_counter() - start, metrics)

    try:
        plan = plan_coverage(item[1], machine, options)
    except AgriplanError as err:
        status = next((s for kind, s in _STATUS_OF if isinstance(err, kind)), PlanStatus.FAILED)
        return row(status, str(err))
    except Exception as err:  # a bug on one parcel must not lose the other rows
        return row(PlanStatus.FAILED, f"{type(err).__name__}: {err}")
    metrics = plan.metrics.as_dict()
    metrics["cells"] = len(plan.cells)
    return row(PlanStatus.PLANNED, metrics=metrics)


def _plan_star(args: tuple[tuple[int, Field], Machine, Any]) -> BatchRow:
    return plan_one(*args)


def plan_many(
    fields: Sequence[Field] | Sequence[tuple[int, Field]],
    machine: Machine,
    options: Any = None,
    *,
    workers: int = 1,
    min_area_ha: float = 0.0,
    on_row: Callable[[BatchRow], None] | None = None,
) -> list[BatchRow]:
    """Plan every field; rows come back in the order of ``fields``.

    Parameters
    ----------
    fields : sequence of Field, or of (index, Field) pairs
        Pairs keep the fields' positions in their file (as
        :func:`agriplan.geo.select_fields` returns them); plain fields are numbered from 0.
    machine : Machine
    options : CoverageOptions or None
        The same options for every field.
    workers : int
        1 plans in this process; more runs a pool of that many worker processes.
    min_area_ha : float
        Fields smaller than this (hectares) are not planned: their rows say ``skipped``.
    on_row : callable, optional
        Called with each row as it is done (in completion order), e.g. to advance a progress bar.

    Raises
    ------
    InvalidInputError
        ``workers`` below 1, or ``min_area_ha`` negative.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidInputError(f"workers must be a whole number of at least 1, got {workers!r}")
    if not min_area_ha >= 0:
        raise InvalidInputError(f"min_area_ha must be 0 or more hectares, got {min_area_ha!r}")
    items = [f if isinstance(f, tuple) else (i, f) for i, f in enumerate(fields)]
    small = [f.area_ha < min_area_ha for _, f in items]
    jobs = [(item, machine, options) for item, s in zip(items, small, strict=True) if not s]
    if workers == 1:
        planned = _collect(map(_plan_star, jobs), on_row)
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            planned = _collect(pool.map(_plan_star, jobs), on_row)
    done = iter(planned)
    reason = f"smaller than the minimum area of {min_area_ha:g} ha"
    return [
        _row(item, PlanStatus.SKIPPED, reason) if s else next(done)
        for item, s in zip(items, small, strict=True)
    ]


def _collect(
    results: Iterable[BatchRow], on_row: Callable[[BatchRow], None] | None
) -> list[BatchRow]:
    rows = []
    for row in results:
        rows.append(row)
        if on_row is not None:
            on_row(row)
    return rows


def write_rows_csv(rows: Sequence[BatchRow], path: str | Path) -> Path:
    """Write the rows as CSV, one line per field, the union of all columns."""
    path = Path(path)
    flat = [r.as_flat_dict() for r in rows]
    columns: list[str] = []
    for row in flat:
        columns.extend(k for k in row if k not in columns)
    with replaced_whole(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns)
        writer.writeheader()
        writer.writerows(flat)
    return path
