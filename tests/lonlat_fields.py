"""A square field in lon/lat degrees written as GeoJSON, for tests of the CRS a command reads."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any


def write_lonlat_square(
    path: Path, lon0: float, lat0: float, d: float, properties: dict[str, Any] | None = None
) -> Path:
    """Write a field ``d`` degrees square with its south-west corner at (lon0, lat0)."""
    ring = [[lon0, lat0], [lon0 + d, lat0], [lon0 + d, lat0 + d], [lon0, lat0 + d], [lon0, lat0]]
    feature = {
        "type": "Feature",
        "properties": properties or {},
        "geometry": {"type": "Polygon", "coordinates": [ring]},
    }
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [feature]}))
    return path
