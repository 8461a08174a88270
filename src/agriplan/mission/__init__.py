"""agriplan.mission: battery, recharge, docking and the event-driven mission simulator.

A mission drives a :class:`Route` on a grid :class:`~agriplan.grid.CostMap` with D* Lite,
returns to the dock when the battery asks for it (``proactive`` or the seed's ``random``
policy), recharges, comes back to the stored point and resumes.
"""

from agriplan.mission.battery import Battery, InvalidBatteryError, move_energy_wh
from agriplan.mission.docking import DockingModel, DockingResult, InvalidDockingError
from agriplan.mission.events import Event, EventKind
from agriplan.mission.recharge import (
    CcCvRecharge,
    FixedTimeRecharge,
    RechargeKind,
    RechargeModel,
    make_recharge,
)
from agriplan.mission.regions import (
    CostRegion,
    InvalidRegionError,
    cells_in,
    check_on_map,
    with_regions,
)
from agriplan.mission.results import (
    MissionMetrics,
    MissionResult,
    PathSegment,
    SegmentKind,
    write_events_csv,
    write_events_json,
    write_metrics_json,
)
from agriplan.mission.route import InvalidRouteError, Route, route_from_csv, route_from_geojson
from agriplan.mission.schedule import ScheduledChange, read_changes, read_regions
from agriplan.mission.simulator import (
    MissionConfig,
    ReturnPolicy,
    check_feasible,
    parse_policy,
    simulate_mission,
)

__all__ = [
    "Battery",
    "CcCvRecharge",
    "CostRegion",
    "DockingModel",
    "DockingResult",
    "Event",
    "EventKind",
    "FixedTimeRecharge",
    "InvalidBatteryError",
    "InvalidDockingError",
    "InvalidRegionError",
    "InvalidRouteError",
    "MissionConfig",
    "MissionMetrics",
    "MissionResult",
    "PathSegment",
    "RechargeKind",
    "RechargeModel",
    "ReturnPolicy",
    "Route",
    "ScheduledChange",
    "SegmentKind",
    "cells_in",
    "check_feasible",
    "check_on_map",
    "make_recharge",
    "move_energy_wh",
    "parse_policy",
    "read_changes",
    "read_regions",
    "route_from_csv",
    "route_from_geojson",
    "simulate_mission",
    "with_regions",
    "write_events_csv",
    "write_events_json",
    "write_metrics_json",
]
