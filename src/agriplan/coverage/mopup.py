"""Mop-up: extra straight passes over the ground a route leaves unworked.

Narrow wedges between cells, strips a cell's tracks stop short of and corners of odd parts
stay unworked after the cells are planned. Where such a gap is big enough, a straight pass
along its long axis, kept where the whole working width stays inside the field and off the
obstacles, works most of it. The passes are chained after the route's last work, nearest
first, before the route's transit to the field's exit if it has one. Each is reached by one
manoeuvre of the turning radius, or (in a plan without deadlines) by a transit followed with
manoeuvres; never through a sharp corner. A forward-only machine can neither line up with a
pass that starts nearer than the turning radius to the border nor turn away from one that
ends nearer: such an end is shortened. A pass that ends where the machine could not drive on
from (a dead end too narrow to turn in) is left out.

Lengths in metres, areas in square metres, headings in radians counter-clockwise from east.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from agriplan.coverage.cells import polygons_of
from agriplan.coverage.drivable import DRIVE_TOLERANCE_M, sharp_corners
from agriplan.coverage.driving import transit_segments
from agriplan.coverage.metrics import robust_union, swept_area
from agriplan.coverage.route import sampling_step
from agriplan.coverage.transit import TransitGraph
from agriplan.coverage.types import MOP_UP_LABEL, Pose, Segment, SegmentKind
from agriplan.errors import UnreachableError
from agriplan.machine import Machine

__all__ = ["Pass", "gap_passes", "mop_up"]

MIN_GAIN_WIDTHS2 = 0.5
"""A mop-up pass must work at least this many square widths of unworked ground (4.5 m² for a
3 m implement): smaller gaps are not worth a transit."""
MIN_EFFICIENCY = 0.2
"""A mop-up pass must work unworked ground over at least this share of the area it sweeps."""
_MIN_PASS_M = 0.5
_STEP_M = 0.25
"""Sampling step along a pass, metres."""
_CROSS = 15
"""Samples across the working width."""
_BRIDGE = 8
"""Samples of worked ground (2 m) a pass runs across between two unworked stretches."""


def _axis(piece: Polygon) -> np.ndarray:
    """Unit vector along the longer side of the piece's minimum rotated rectangle."""
    xy = np.asarray(piece.minimum_rotated_rectangle.exterior.coords)
    sides = np.diff(xy[:3], axis=0)
    long = sides[int(np.argmax(np.hypot(*sides.T)))]
    return long / np.hypot(*long)


@dataclass(frozen=True)
class Pass:
    """A mop-up pass from ``a`` to ``b`` (x, y arrays, metres) that works ``gain_m2`` of
    unworked ground."""

    a: np.ndarray
    b: np.ndarray
    gain_m2: float

    def driven(self, forward: bool) -> Segment:
        """The pass as a work segment, driven from ``a`` (forward) or from ``b``."""
        a, b = (self.a, self.b) if forward else (self.b, self.a)
        h = math.atan2(b[1] - a[1], b[0] - a[0])
        line = LineString([a, b])
        return Segment(SegmentKind.WORK, line, h, h, True, False, None, MOP_UP_LABEL)


def _runs(mask: np.ndarray, bridge: int) -> list[tuple[int, int]]:
    """Index ranges [i, j) of the True runs of ``mask``, across False gaps up to ``bridge``."""
    idx = np.flatnonzero(mask)
    if len(idx) == 0:
        return []
    breaks = np.flatnonzero(np.diff(idx) > bridge + 1)
    starts = np.r_[idx[0], idx[breaks + 1]]
    stops = np.r_[idx[breaks], idx[-1]] + 1
    return list(zip(starts.tolist(), stops.tolist(), strict=True))


def _passes_along(
    piece: Polygon,
    gaps: BaseGeometry,
    free: BaseGeometry,
    d: np.ndarray,
    width_m: float,
    min_gain_m2: float,
) -> list[Pass]:
    """Passes along direction ``d`` over ``piece``, one working width apart across it.

    Each line across the piece is sampled every :data:`_STEP_M`: where its reference point may
    drive (``free``, no break bridged) and how much of the working width is unworked."""
    n = np.array([-d[1], d[0]])
    xy = np.asarray(piece.exterior.coords)
    along, across = xy @ d, xy @ n
    lo, hi = float(across.min()), float(across.max())
    count = max(1, math.ceil((hi - lo) / width_m))
    offsets = (lo + hi) / 2 + (np.arange(count) - (count - 1) / 2) * width_m
    t = np.arange(float(along.min()) - width_m, float(along.max()) + width_m, _STEP_M)
    t += 0.5 * _STEP_M  # the centres of steps along the line
    s = ((np.arange(_CROSS) + 0.5) / _CROSS - 0.5) * width_m
    out: list[Pass] = []
    for c in offsets:
        centre = c * n + t[:, None] * d
        drivable = shapely.contains_xy(free, centre[:, 0], centre[:, 1])
        pts = centre[:, None, :] + s[None, :, None] * n
        unworked = shapely.contains_xy(gaps, pts[..., 0], pts[..., 1]).mean(axis=1)
        for f0, f1 in _runs(drivable, 0):
            share = unworked[f0:f1]
            for i, j in _runs(share >= MIN_EFFICIENCY, _BRIDGE):
                a, b = float(t[f0 + i]), float(t[f0 + j - 1])
                gain = float(share[i:j].sum()) * _STEP_M * width_m
                if b - a >= _MIN_PASS_M and gain >= min_gain_m2:
                    out.append(Pass(c * n + a * d, c * n + b * d, gain))
    return out


def gap_passes(
    gaps: BaseGeometry,
    free: BaseGeometry,
    width_m: float,
    min_gain_m2: float,
    deadline: float = math.inf,
) -> list[Pass]:
    """Straight passes over the unworked ``gaps``.

    Each gap of at least ``min_gain_m2`` gets passes one working width apart across it, along
    its long axis or across it, whichever works more (less ``min_gain_m2`` a pass). A pass
    runs where its reference point may drive (``free``) and unworked ground fills at least
    :data:`MIN_EFFICIENCY` of its width (shorter breaks bridged), and is kept if it works at
    least ``min_gain_m2`` (as sampled).
    Gaps are taken largest first, none after ``deadline`` (a :func:`time.perf_counter` time).
    """
    out: list[Pass] = []
    pieces = sorted(polygons_of(gaps, min_area_m2=min_gain_m2), key=lambda p: -p.area)
    for piece in pieces:
        if time.perf_counter() >= deadline:
            break
        # the free region and the gaps about the piece: the passes over it stay within
        x0, y0, x1, y1 = piece.bounds
        reach = 2.0 * width_m
        around = shapely.box(x0 - reach, y0 - reach, x1 + reach, y1 + reach)
        near_free = free.intersection(around)
        near_gaps = gaps.intersection(around)
        shapely.prepare(near_free)
        shapely.prepare(near_gaps)
        d = _axis(piece)
        ways = [
            _passes_along(piece, near_gaps, near_free, axis, width_m, min_gain_m2)
            for axis in (d, np.array([-d[1], d[0]]))
        ]
        # each pass costs a transit: worth min_gain_m2 of work
        out.extend(max(ways, key=lambda way: sum(p.gain_m2 - min_gain_m2 for p in way)))
    return out


def _end_pose(seg: Segment) -> Pose:
    x, y = seg.geometry.coords[-1]
    return Pose(x, y, seg.end_heading)


def _sharp_after(here: Segment, rest: Sequence[Segment], radius_m: float) -> bool:
    """Whether driving ``rest`` after ``here`` adds a sharp corner. Corners inside ``here``
    (left by the route where no manoeuvre fits) are not this drive's. A new corner within a
    turning radius of one of them is merged into it, so a corner of ``here`` that ``rest``
    makes sharper by as much as a corner of its own would be counts as new."""
    before = sharp_corners([here], radius_m)
    after = sharp_corners([here, *rest], radius_m)
    if len(after) != len(before):
        return True
    new = 2.0 * math.acos(radius_m / (radius_m + DRIVE_TOLERANCE_M))  # as drivable.py's cut
    return any(a[2] > b[2] + new for a, b in zip(after, before, strict=True))


@dataclass
class _Driver:
    """Drives from the end of one segment to a pose inside the free region of ``tg``.

    With ``transits`` (a plan without deadlines), a goal that no single manoeuvre of the
    turning radius reaches is also tried along the shortest transit, followed with
    manoeuvres; with deadlines that takes time the plan does not have."""

    tg: TransitGraph
    machine: Machine
    step: float
    deadline: float = math.inf
    """No drive is tried after this :func:`time.perf_counter` time."""
    transits: bool = False
    min_gain_m2: float = 0.0
    """A pass shortened to leave room to turn must still work this much."""
    _hubs: dict[int, Pose] = field(default_factory=dict, init=False, repr=False)

    def _link(self, a: Pose, b: Pose, direct: bool) -> list[Segment]:
        return transit_segments(self.tg, a, b, self.machine, self.step, direct=direct)

    def drive(
        self, here: Segment, goal: Pose, then: Sequence[Segment] = ()
    ) -> list[Segment] | None:
        """A transit from the end of ``here`` to ``goal`` that, followed by ``then``, adds no
        sharp corner, or None."""
        start = _end_pose(here)
        for direct in (True, False) if self.transits else (True,):
            if time.perf_counter() >= self.deadline:
                return None
            try:
                segs = self._link(start, goal, direct)
            except UnreachableError:
                continue
            if not _sharp_after(here, [*segs, *then], self.machine.turn_radius_m):
                return segs
        return None

    def leg(self, here: Segment, p: Pass, forward: bool) -> list[Segment] | None:
        """The transit from the end of ``here`` into pass ``p`` and the pass, if they drive
        without a sharp corner and the machine can drive on from the pass's end (a pass
        into a dead end it cannot turn in is left out). A forward-only machine tries the
        pass as drawn and, failing that, with room to turn at its ends (:meth:`_room_to_turn`)."""
        drawn = p.driven(forward)
        ways = [drawn]
        if not self.machine.can_reverse:
            roomy = self._room_to_turn(p, drawn)
            if roomy is not None and roomy.geometry.length < drawn.geometry.length - 1e-6:
                ways.append(roomy)
        for work in ways:
            x, y = work.geometry.coords[0]
            lead = self.drive(here, Pose(x, y, work.start_heading), then=(work,))
            if lead is not None and self.can_leave(work, _end_pose(here)):
                return [*lead, work]
        return None

    def _room_to_turn(self, p: Pass, work: Segment) -> Segment | None:
        """``work`` (pass ``p`` driven one way) with each end kept at least the turning radius
        from the border of the free region ahead of it, along the pass: a forward-only
        machine can neither line up with a pass that starts nearer nor turn away from one
        that ends nearer. None when what is left is too short or works too little."""
        (ax, ay), (bx, by) = work.geometry.coords
        a, b = np.array([ax, ay]), np.array([bx, by])
        length = float(np.hypot(*(b - a)))
        d = (b - a) / length
        r = self.machine.turn_radius_m
        a = a + max(0.0, r - self._clear_run(a, -d)) * d
        b = b - max(0.0, r - self._clear_run(b, d)) * d
        kept = float((b - a) @ d)
        if kept < _MIN_PASS_M or p.gain_m2 * kept / length < self.min_gain_m2:
            return None
        return replace(work, geometry=LineString([a, b]))

    def _clear_run(self, xy: np.ndarray, d: np.ndarray) -> float:
        """How far the free region runs on from ``xy`` along ``d``, up to the turning radius
        (metres, sampled every :data:`_STEP_M`)."""
        r = self.machine.turn_radius_m
        t = np.arange(_STEP_M, r + _STEP_M, _STEP_M)
        pts = xy + t[:, None] * d
        out = ~shapely.contains_xy(self._free, pts[:, 0], pts[:, 1])
        return float(t[np.argmax(out)] - _STEP_M) if out.any() else r

    @cached_property
    def _free(self) -> BaseGeometry:
        free = self.tg.free
        shapely.prepare(free)
        return free

    def can_leave(self, here: Segment, came_from: Pose) -> bool:
        """Whether the machine can drive on from the end of ``here``: back to where it came
        from, or to the most open point of its part of the free region (not out of a dead
        end too narrow to turn in)."""
        if self.back(here, came_from) is not None:
            return True
        x, y = here.geometry.coords[-1]
        return self.back(here, self._hub_near(x, y)) is not None

    def _hub_near(self, x: float, y: float) -> Pose:
        """The centre of the widest circle inside the part of the free region nearest to
        ``(x, y)``: from there a machine that can turn round reaches every place of that part
        it can reach at all."""
        parts = self._parts
        k = int(np.argmin(shapely.distance(parts, shapely.Point(x, y))))
        if k not in self._hubs:
            cx, cy = shapely.maximum_inscribed_circle(parts[k], tolerance=1.0).coords[0]
            self._hubs[k] = Pose(cx, cy, 0.0)
        return self._hubs[k]

    @cached_property
    def _parts(self) -> np.ndarray:
        return np.array(polygons_of(self.tg.free), dtype=object)

    def back(self, here: Segment, end: Pose) -> list[Segment] | None:
        """A transit from the end of ``here`` to the point of ``end``, arriving with ``end``'s
        heading, the heading straight from ``here``, or ``here``'s own (the end is a point:
        any heading does), or None."""
        start = _end_pose(here)
        toward = math.atan2(end.y - start.y, end.x - start.x)
        for heading in (end.heading, toward, start.heading):
            back = self.drive(here, Pose(end.x, end.y, heading))
            if back is not None:
                return back
        return None


def mop_up(
    segments: Sequence[Segment],
    workable: BaseGeometry,
    tg: TransitGraph,
    machine: Machine,
    *,
    back_to_end: bool,
    deadline: float = math.inf,
) -> list[Segment]:
    """The route followed by mop-up passes over the ground it leaves unworked.

    The passes (:func:`gap_passes`, over the free region of the transit graph ``tg`` of
    ``workable``) are taken nearest first from the route's end, each driven the way round
    that a transit reaches without a sharp corner and from whose end the machine can drive
    on (:class:`_Driver`; else left out).
    No pass is tried after ``deadline`` (a :func:`time.perf_counter` time). With
    ``back_to_end`` (the field has an exit) the passes come after the route's last work and
    before its transit to the exit, the route ending where it did; the last passes are
    dropped until the transit to the exit drives without a sharp corner.
    """
    width_m = machine.width_m
    min_gain = MIN_GAIN_WIDTHS2 * width_m**2
    driver = _Driver(
        tg, machine, sampling_step(machine), deadline, not math.isfinite(deadline), min_gain
    )

    route = list(segments)
    worked = [i for i, s in enumerate(route) if s.tool_on]
    if not worked or time.perf_counter() >= deadline:
        return route
    covered = robust_union(swept_area([route[i] for i in worked], width_m))
    gaps = workable.difference(covered)
    todo = gap_passes(gaps, tg.free, width_m, min_gain, deadline)
    end = _end_pose(route[-1])
    # with an exit, the passes come before the route's last transit (to the exit)
    body = route[: worked[-1] + 1] if back_to_end else route
    legs: list[list[Segment]] = []
    while todo and time.perf_counter() < deadline:
        here = legs[-1][-1] if legs else body[-1]
        x, y = here.geometry.coords[-1]
        d0 = np.array([math.hypot(p.a[0] - x, p.a[1] - y) for p in todo])
        d1 = np.array([math.hypot(p.b[0] - x, p.b[1] - y) for p in todo])
        k = int(np.argmin(np.minimum(d0, d1)))
        p = todo.pop(k)
        first = bool(d0[k] <= d1[k])
        leg = driver.leg(here, p, first) or driver.leg(here, p, not first)
        if leg is not None:
            legs.append(leg)
    if back_to_end:
        to_exit = replace(driver, deadline=math.inf)  # the route must end where it did
        while legs:
            back = to_exit.back(legs[-1][-1], end)
            if back is not None:
                legs.append(back)
                break
            legs.pop()
        if not legs:
            return route
    return body + [s for leg in legs for s in leg]
