"""The mission's event log: what happened, when, where, with how much battery left."""

from __future__ import annotations

import enum
from dataclasses import asdict, dataclass
from typing import Any

__all__ = ["Event", "EventKind"]


class EventKind(enum.StrEnum):
    """Kinds of events in the log."""

    MISSION_START = "mission_start"
    LEG_START = "leg_start"
    LEG_END = "leg_end"
    LOW_BATTERY = "low_battery"
    DOCKED = "docked"
    CHARGED = "charged"
    RESUMED = "resumed"
    REPLANNED = "replanned"
    COST_CHANGE = "cost_change"
    CHANGE_AFTER_END = "change_after_end"  # scheduled after the mission ended: never happened
    SKIPPED = "skipped"
    ABORTED = "aborted"
    STRANDED = "stranded"
    MISSION_END = "mission_end"


@dataclass(frozen=True)
class Event:
    """One entry of the log.

    Attributes
    ----------
    t_s : float
        Mission time, seconds from the start.
    x_m, y_m : float
        Robot position (cell centre), metres.
    battery_pct : float
        State of charge, percent of the capacity.
    kind : EventKind
        What happened.
    leg : int
        Index of the route leg being driven (-1 before the first, ``len(route) - 1`` for the
        final run home).
    detail : str
        Free text (path cost, docking error, the cost change's name).
    """

    t_s: float
    x_m: float
    y_m: float
    battery_pct: float
    kind: EventKind
    leg: int
    detail: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The event as a plain dict (``kind`` as its string value)."""
        d = asdict(self)
        d["kind"] = str(self.kind)
        return d
