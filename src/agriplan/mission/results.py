"""What a mission gives back: the event log, the trajectory, the paths driven, the metrics.

Writers turn them into files: the event log as CSV and JSON, the metrics as JSON.
"""

from __future__ import annotations

import csv
import enum
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from agriplan.mission.events import Event
from agriplan.mission.route import Route

__all__ = [
    "MissionMetrics",
    "MissionResult",
    "PathSegment",
    "SegmentKind",
    "write_events_csv",
    "write_events_json",
    "write_metrics_json",
]


class SegmentKind(enum.StrEnum):
    """What the robot was doing on a stretch of its trajectory."""

    WORK = "work"  # a working leg of the route
    MOVE = "move"  # a non-working leg of the route (turns, transfers)
    RETURN = "return"  # low battery: to the dock
    RESUME = "resume"  # recharged: back to the stored point
    HOME = "home"  # route done: to the dock


@dataclass(frozen=True, eq=False)
class PathSegment:
    """A stretch of driving of one kind.

    Attributes
    ----------
    kind : SegmentKind
    cells : numpy.ndarray
        (n, 2) int64 cells (x, y) visited in order, start included.
    leg : int
        Route leg it belongs to.
    start_s, end_s : float
        Mission time when the stretch began and ended, seconds.
    """

    kind: SegmentKind
    cells: npt.NDArray[np.int64]
    leg: int
    start_s: float = 0.0
    end_s: float = 0.0


@dataclass(frozen=True)
class MissionMetrics:
    """Summary figures of a mission (SI units).

    Attributes
    ----------
    distance_working_m, distance_moving_m, distance_return_m, distance_resume_m, distance_home_m
        Distance on working legs, on non-working route legs, to the dock on low battery, back
        from the dock to the stored point, and home at the end, metres.
    distance_total_m : float
    energy_used_wh, energy_charged_wh : float
        Energy drawn from and put back into the battery, Wh.
    energy_docking_wh : float
        The part of ``energy_used_wh`` spent on the IR docking manoeuvres, Wh.
    time_total_s, time_driving_s, time_docking_s, time_charging_s : float
        Seconds.
    dock_trips : int
        Returns to the dock on low battery.
    replans : int
        D* Lite repairs after a sensed cost change.
    changes_applied : int
        Scheduled cost changes that happened during the mission.
    changes_after_end : int
        Scheduled cost changes timed after the mission ended (they never happened; each has a
        ``change_after_end`` event in the log).
    points_total, points_visited, points_skipped : int
        Route points: all, reached, left out because a change made them unreachable.
    planning_s_per_leg : tuple of float
        Planning time of each route leg (first plan plus repairs), seconds.
    planning_s_returns : tuple of float
        Planning time of each return path, seconds.
    min_battery_pct : float
        Lowest state of charge seen, percent.
    docking_attempts : int
        IR docking approaches in all.
    docking_max_error_m : float
        Largest final lateral docking error, metres.
    completed : bool
        Every reachable route point visited and the robot home.
    stranded : bool
        The battery ran empty away from the dock.
    """

    distance_working_m: float
    distance_moving_m: float
    distance_return_m: float
    distance_resume_m: float
    distance_home_m: float
    distance_total_m: float
    energy_used_wh: float
    energy_charged_wh: float
    energy_docking_wh: float
    time_total_s: float
    time_driving_s: float
    time_docking_s: float
    time_charging_s: float
    dock_trips: int
    replans: int
    changes_applied: int
    changes_after_end: int
    points_total: int
    points_visited: int
    points_skipped: int
    planning_s_per_leg: tuple[float, ...]
    planning_s_returns: tuple[float, ...]
    min_battery_pct: float
    docking_attempts: int
    docking_max_error_m: float
    completed: bool
    stranded: bool

    @property
    def planning_s_median(self) -> float:
        """Median planning time per leg, seconds (NaN without legs)."""
        if not self.planning_s_per_leg:
            return math.nan
        return float(np.median(self.planning_s_per_leg))

    def to_dict(self) -> dict[str, Any]:
        """Plain dict, with the median and maximum planning times added."""
        d = asdict(self)
        d["planning_s_per_leg"] = list(self.planning_s_per_leg)
        d["planning_s_returns"] = list(self.planning_s_returns)
        d["planning_s_median"] = self.planning_s_median
        d["planning_s_max"] = max(self.planning_s_per_leg, default=math.nan)
        return d


@dataclass(frozen=True, eq=False)
class MissionResult:
    """Everything a mission produced.

    Attributes
    ----------
    events : tuple of Event
        The log, in time order.
    metrics : MissionMetrics
    t_s : numpy.ndarray
        (n,) sample times of the trajectory, seconds (one sample per grid step and event).
    xy_m : numpy.ndarray
        (n, 2) positions, metres.
    energy_wh : numpy.ndarray
        (n,) battery energy, Wh.
    segments : tuple of PathSegment
        The paths driven, in order, by kind.
    route : Route
    dock_xy_m : tuple of float
    capacity_wh : float
    """

    events: tuple[Event, ...]
    metrics: MissionMetrics
    t_s: npt.NDArray[np.float64]
    xy_m: npt.NDArray[np.float64]
    energy_wh: npt.NDArray[np.float64]
    segments: tuple[PathSegment, ...]
    route: Route
    dock_xy_m: tuple[float, float]
    capacity_wh: float

    def event_rows(self) -> list[dict[str, Any]]:
        """The log as a list of plain dicts."""
        return [e.to_dict() for e in self.events]


_FIELDS = ("t_s", "x_m", "y_m", "battery_pct", "kind", "leg", "detail")


def _clean(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_events_csv(result: MissionResult, path: str | Path) -> Path:
    """Write the event log as CSV (columns t_s, x_m, y_m, battery_pct, kind, leg, detail)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=_FIELDS)
        writer.writeheader()
        for row in result.event_rows():
            writer.writerow(
                {k: (f"{v:.3f}" if isinstance(v, float) else v) for k, v in row.items()}
            )
    return path


def write_events_json(result: MissionResult, path: str | Path) -> Path:
    """Write the event log as a JSON list of objects."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rows = [{k: _clean(v) for k, v in r.items()} for r in result.event_rows()]
    path.write_text(json.dumps(rows, indent=1), encoding="utf-8")
    return path


def write_metrics_json(result: MissionResult, path: str | Path) -> Path:
    """Write the metrics as a JSON object (non-finite numbers as null).

    Beside the metrics, ``crs`` names the CRS of the event log's x_m, y_m (the route's planning
    CRS, e.g. ``"EPSG:32632"``; null for local metres).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    d: dict[str, Any] = {
        k: ([_clean(x) for x in v] if isinstance(v, list) else _clean(v))
        for k, v in result.metrics.to_dict().items()
    }
    crs = result.route.crs
    d["crs"] = None if crs is None else crs.to_string()
    path.write_text(json.dumps(d, indent=1), encoding="utf-8")
    return path
