"""Application records from a simulated mission: one record per stretch driven spraying.

A mission knows where its implement worked (the ``work`` stretches of its trajectory) and
when; with the product, the dose and the spray width, each stretch becomes an
:class:`~agriplan.records.model.ApplicationRecord` (a line with a width, in the map's CRS).
"""

from __future__ import annotations

from collections.abc import Mapping
from datetime import datetime, timedelta
from typing import Any

import shapely

from agriplan.geo.read import CROP_KEYS, property_key
from agriplan.grid import CostMap
from agriplan.mission.results import MissionResult, SegmentKind
from agriplan.records.model import ApplicationRecord, Product, Source

__all__ = ["CROP_KEYS", "crop_from_properties", "mission_records"]


def crop_from_properties(properties: Mapping[str, Any]) -> tuple[str, str] | None:
    """The crop a field's properties name (:data:`agriplan.geo.read.CROP_KEYS`, any case),
    with the property it came from; None without one.

    Examples
    --------
    >>> crop_from_properties({"Marknr": "1-0", "Afgroede": "Vårbyg"})
    ('Vårbyg', 'Afgroede')
    >>> crop_from_properties({"crop": " "}) is None
    True
    """
    cleaned = {
        k: v
        for k, v in properties.items()
        if v is not None and str(v).strip().lower() not in ("", "nan", "none", "null")
    }
    key = property_key([cleaned], CROP_KEYS)
    return (str(cleaned[key]).strip(), key) if key is not None else None


def mission_records(
    result: MissionResult,
    costmap: CostMap,
    *,
    product: Product,
    dose_per_ha: float,
    width_m: float,
    water_rate_l_per_ha: float,
    start: datetime,
    crs: str | None,
    field_id: str,
    crop: str,
    machine: str = "orchard robot",
    operator: str = "simulation",
) -> list[ApplicationRecord]:
    """One record per ``work`` stretch of ``result`` (stretches of a single cell are skipped).

    Parameters
    ----------
    result : MissionResult
    costmap : CostMap
        The map the mission ran on (turns cells into metres).
    product, dose_per_ha : Product, float
        What was sprayed and its dose in ``product.dose_unit`` per hectare.
    width_m : float
        Sprayed width across the path, metres.
    water_rate_l_per_ha : float
        Spray mix per hectare, L/ha; a stretch's volume is this times its area.
    start : datetime
        Time-zone-aware time of the mission's start; each record's time is ``start`` plus the
        stretch's mission time.
    crs : str or None
        CRS of the map's metres (None: local metres).
    field_id, crop, machine, operator : str

    Raises
    ------
    InvalidRecordError
        A record that fails its checks (dose out of range, naive time, ...).
    """
    records = []
    for seg in result.segments:
        if seg.kind is not SegmentKind.WORK or len(seg.cells) < 2:
            continue
        xy = [costmap.cell_to_world(int(x), int(y)) for x, y in seg.cells]
        line = shapely.LineString(xy)
        area_ha = line.length * width_m / 10_000.0
        records.append(
            ApplicationRecord(
                time=start + timedelta(seconds=seg.start_s),
                machine=machine,
                operator=operator,
                field_id=field_id,
                plot_id=f"leg-{seg.leg}",
                crop=crop,
                geometry=line,
                width_m=width_m,
                crs=crs,
                product=product,
                dose_per_ha=dose_per_ha,
                volume_l=water_rate_l_per_ha * area_ha,
                water_rate_l_per_ha=water_rate_l_per_ha,
                source=Source.MISSION,
                note=f"mission leg {seg.leg}, {seg.start_s:.0f}-{seg.end_s:.0f} s",
            )
        )
    return records
