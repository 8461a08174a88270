"""Shuttle coverage of a strip too narrow to turn in, by a machine that may reverse.

A strip narrower than any turn (a dead-end arm, a neck between two parts of a field) cannot
be worked track after track with turns. A machine that may reverse works it as drivers do:
in along a track with the tool down, back out along the same track with the tool up, a short
manoeuvre sideways at the mouth onto the next track, and in again. All tracks start at one
end of the strip (its mouth); :func:`plan_shuttle_cell` plans either end.
"""

from __future__ import annotations

import math

from shapely.geometry import LineString, Polygon
from shapely.geometry.polygon import orient

from agriplan.coverage.layout import TrackFrame
from agriplan.coverage.route import RouteBuilder
from agriplan.coverage.tracks import layout_tracks
from agriplan.coverage.types import (
    CellPlan,
    Pose,
    Remainder,
    Segment,
    SegmentKind,
    Strategy,
    Track,
    TrackRole,
)
from agriplan.machine import Machine

__all__ = ["long_axis", "plan_shuttle_cell"]


def long_axis(cell: Polygon) -> float:
    """Direction of the longer side of the cell's minimum rotated rectangle, radians."""
    xy = list(cell.minimum_rotated_rectangle.exterior.coords)
    (x0, y0), (x1, y1), (x2, y2) = xy[0][:2], xy[1][:2], xy[2][:2]
    if math.hypot(x1 - x0, y1 - y0) >= math.hypot(x2 - x1, y2 - y1):
        return math.atan2(y1 - y0, x1 - x0) % math.pi
    return math.atan2(y2 - y1, x2 - x1) % math.pi


def plan_shuttle_cell(
    cell: Polygon,
    machine: Machine,
    region: Polygon,
    *,
    angle_rad: float | None = None,
    from_far_end: bool = False,
    last_first: bool = False,
) -> CellPlan | None:
    """Work ``cell`` in shuttles: every track in forward, back out in reverse.

    Parameters
    ----------
    cell : Polygon
        The strip, planning CRS (metres).
    machine : Machine
        Must be allowed to reverse.
    region : Polygon
        Where the machine may drive (the manoeuvres at the mouth).
    angle_rad : float, optional
        Track direction; default the strip's long axis.
    from_far_end : bool
        Start every track at the strip's high end along the tracks instead of its low end.
    last_first : bool
        Work the tracks from the last across the strip to the first (the mirror-image way).

    Returns
    -------
    CellPlan or None
        None when the machine may not reverse, a track would not cross the strip in one piece,
        or a move between tracks does not fit inside ``region``.
    """
    if not machine.can_reverse or cell.is_empty:
        return None
    angle = long_axis(cell) if angle_rad is None else float(angle_rad)
    c = cell.centroid
    frame = TrackFrame(c.x, c.y, angle)
    local = orient(frame.to_local(cell), 1.0)
    layout = layout_tracks(local, local, machine.width_m, Remainder.SHIFT)
    if not layout.lines or not layout.single_piece:
        return None
    builder = RouteBuilder(machine, frame.to_local(region))
    tracks: list[Track] = []
    order = list(enumerate(layout.lines))
    for k, line in order[::-1] if last_first else order:
        inward = LineString(list(line.coords)[::-1]) if from_far_end else line
        (x0, y0), (x1, y1) = inward.coords[0][:2], inward.coords[-1][:2]
        heading = math.atan2(y1 - y0, x1 - x0)
        if not builder.connect_to(Pose(x0, y0, heading), SegmentKind.TRANSIT, "shuttle"):
            return None
        builder.work(inward, k)
        back = LineString(list(inward.coords)[::-1])
        builder.segments.append(
            Segment(SegmentKind.TRANSIT, back, heading, heading, False, True, None, "shuttle-back")
        )
        builder.pose = Pose(x0, y0, heading)
        tracks.append(Track(frame.to_world(line), k, TrackRole.WORKING, 0))
    segments = tuple(frame.segments_to_world(builder.segments))
    cost = sum(s.length_m for s in segments if s.kind is not SegmentKind.WORK)
    return CellPlan(
        cell=cell,
        headlands=(),
        tracks=tuple(tracks),
        segments=segments,
        start=segments[0].start,
        end=segments[-1].end,
        strategy=Strategy.SHUTTLE,
        cost=cost,
        angle_rad=angle,
        headland_passes=0,
        strategy_costs={Strategy.SHUTTLE.value: cost},
        working_area=cell,
    )
