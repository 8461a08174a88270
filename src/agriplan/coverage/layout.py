"""The track frame and the layout of one cell: headlands and tracks for one direction.

Work happens in the *track frame* (origin at the cell's centroid, tracks along +x);
:class:`TrackFrame` turns geometry and poses between it and the planning CRS.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import shapely
from shapely import affinity
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

from agriplan.coverage.direction import Direction
from agriplan.coverage.headlands import HeadlandPass, Headlands, largest_polygon, make_headlands
from agriplan.coverage.tracks import TrackLayout, crosses_in_one_piece, layout_tracks
from agriplan.coverage.types import CoverageOptions, Pose, Segment
from agriplan.machine import Machine

__all__ = ["CellLayout", "TrackFrame", "make_layout"]


@dataclass(frozen=True)
class TrackFrame:
    cx: float
    cy: float
    angle: float

    def to_local(self, geom: BaseGeometry) -> BaseGeometry:
        g = affinity.translate(geom, -self.cx, -self.cy)
        return affinity.rotate(g, -self.angle, origin=(0.0, 0.0), use_radians=True)

    def to_world(self, geom: BaseGeometry) -> BaseGeometry:
        g = affinity.rotate(geom, self.angle, origin=(0.0, 0.0), use_radians=True)
        return affinity.translate(g, self.cx, self.cy)

    def segments_to_world(self, segments: Sequence[Segment]) -> list[Segment]:
        """Route segments (geometry and headings) from this frame to the planning CRS."""
        a = self.angle
        return [
            replace(
                s,
                geometry=self.to_world(s.geometry),
                start_heading=s.start_heading + a,
                end_heading=s.end_heading + a,
            )
            for s in segments
        ]

    def pose_to_local(self, pose: Pose) -> Pose:
        c, s = math.cos(self.angle), math.sin(self.angle)
        dx, dy = pose.x - self.cx, pose.y - self.cy
        return Pose(c * dx + s * dy, -s * dx + c * dy, pose.heading - self.angle)

    def point_to_local(self, x: float, y: float) -> tuple[float, float]:
        p = self.pose_to_local(Pose(x, y, 0.0))
        return p.x, p.y


@dataclass(frozen=True)
class CellLayout:
    frame: TrackFrame
    cell: Polygon  # track frame
    region: Polygon  # track frame
    headlands: Headlands
    tracks: TrackLayout


def make_layout(
    cell: Polygon,
    region: Polygon,
    machine: Machine,
    options: CoverageOptions,
    direction: Direction,
    passes: int,
    all_around: bool | None = None,
) -> CellLayout:
    c = cell.centroid
    frame = TrackFrame(c.x, c.y, direction.angle_rad)
    local = orient(_valid(frame.to_local(cell)), 1.0)
    local_region = _valid(frame.to_local(region))
    if all_around is None:
        all_around = bool(options.headland_all_around)
    if all_around:
        # rings all around do not depend on the direction: made once, turned into the frame
        centred = orient(_valid(affinity.translate(cell, -c.x, -c.y)), 1.0)
        heads = _rotated(_ring_headlands(centred.wkb, machine, passes), -direction.angle_rad)
    else:
        heads = make_headlands(local, machine, passes, all_around=False)
    anchor = None
    if direction.anchor is not None:
        anchor = frame.point_to_local(*direction.anchor)[1]
    # a cell without headlands turns in its neighbours: its tracks may sweep up to a width
    # into them too, so that an end oblique to the tracks is worked to the cell's edge
    limit = local
    if passes == 0:
        reach = local.buffer(machine.width_m, join_style="mitre")
        limit = largest_polygon(shapely.intersection(local_region, reach))
    tracks = layout_tracks(
        heads.w_area, limit, machine.width_m, options.remainder, anchor, options.end_overlap
    )
    if tracks.single_piece and not crosses_in_one_piece(local, machine.width_m):
        tracks = replace(tracks, single_piece=False)
    return CellLayout(frame, local, local_region, heads, tracks)


def _valid(poly: Polygon) -> Polygon:
    """``poly`` itself, or repaired where turning it into the frame moved a vertex that touched
    an edge across it (its largest part)."""
    if poly.is_valid:
        return poly
    return largest_polygon(shapely.make_valid(poly))


@functools.lru_cache(maxsize=32)
def _ring_headlands(cell_wkb: bytes, machine: Machine, passes: int) -> Headlands:
    """Headland rings all around a cell given as WKB (centred on its centroid)."""
    cell = shapely.from_wkb(cell_wkb)
    return make_headlands(cell, machine, passes, all_around=True)


def _rotated(heads: Headlands, angle: float) -> Headlands:
    """``heads`` turned by ``angle`` radians about the origin."""

    def turn(g: BaseGeometry) -> BaseGeometry:
        return affinity.rotate(g, angle, origin=(0.0, 0.0), use_radians=True)

    return replace(
        heads,
        t_areas=tuple(turn(t) for t in heads.t_areas),
        passes=tuple(HeadlandPass(turn(p.line), p.area, p.index, p.closed) for p in heads.passes),
        w_area=turn(heads.w_area),
    )
