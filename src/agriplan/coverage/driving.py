"""Driving the machine where a cell plan or a route needs it: transits between two poses that
keep the turning radius inside the free region, manoeuvres that leave the field replaced by
such transits, and sharp corners mended by working a little less.

Lengths metres, angles radians, times seconds.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np
import shapely
from shapely import ops
from shapely.geometry import LineString
from shapely.geometry.base import BaseGeometry

from agriplan.coverage.check import JOIN_TOLERANCE_M
from agriplan.coverage.drivable import sharp_corner_segments, sharp_corners
from agriplan.coverage.metrics import swept_area
from agriplan.coverage.route import curve_inside, sample_curve
from agriplan.coverage.transit import TransitGraph, shortest_transit
from agriplan.coverage.turns.curve import Curve
from agriplan.coverage.types import (
    CellPlan,
    Pose,
    Segment,
    SegmentKind,
)
from agriplan.errors import UnreachableError
from agriplan.machine import Machine

__all__ = [
    "DRIVABLE_BUDGET_S",
    "DRIVABLE_MIN_S",
    "MAX_TRIM_M",
    "MIN_WORK_M",
    "TRIM_STEPS",
    "chain_segments",
    "curve_segments",
    "drive_along",
    "make_drivable",
    "mending_budget",
    "repair_manoeuvres",
    "reverse_segments",
    "transit_segments",
]

DRIVABLE_BUDGET_S = 0.5
"""Most planning time given to driving sharp corners out of a route (:func:`make_drivable`),
seconds."""
DRIVABLE_MIN_S = 0.1
"""Least planning time given to it, even past
:data:`~agriplan.coverage.multicell.MENDING_SHARE` of the time aimed at."""


def reverse_segments(segments: Sequence[Segment]) -> tuple[Segment, ...]:
    """The same path driven the other way: order and lines reversed, headings turned by pi."""
    out = []
    for s in reversed(segments):
        out.append(
            replace(
                s,
                geometry=LineString(list(s.geometry.coords)[::-1]),
                start_heading=s.end_heading + math.pi,
                end_heading=s.start_heading + math.pi,
            )
        )
    return tuple(out)


def curve_segments(curve: Curve, kind: SegmentKind, step: float) -> list[Segment]:
    """A manoeuvre sampled into segments that end at its own end pose."""
    return sample_curve(curve, curve.end, kind, curve.label, step)


def _headings(line: LineString) -> tuple[float, float]:
    xy = np.asarray(line.coords)
    d = np.diff(xy, axis=0)
    d = d[np.hypot(d[:, 0], d[:, 1]) > 1e-9]
    if len(d) == 0:
        return 0.0, 0.0
    return math.atan2(d[0, 1], d[0, 0]), math.atan2(d[-1, 1], d[-1, 0])


_FREE_CACHE: dict[int, tuple[TransitGraph, BaseGeometry]] = {}


def _prepared_free(tg: TransitGraph) -> BaseGeometry:
    """Where manoeuvres of ``tg``'s transits may drive (its ``clear`` region, or the free
    region grown by 1e-6 m), prepared, built once per graph."""
    hit = _FREE_CACHE.get(id(tg))
    if hit is not None and hit[0] is tg:
        return hit[1]
    free = tg.clear if tg.clear is not None else tg.free.buffer(1e-6)
    shapely.prepare(free)
    if len(_FREE_CACHE) >= 4:
        _FREE_CACHE.clear()
    _FREE_CACHE[id(tg)] = (tg, free)
    return free


def transit_segments(
    tg: TransitGraph, a: Pose, b: Pose, machine: Machine, step: float, *, direct: bool = False
) -> list[Segment]:
    """Segments from pose ``a`` to pose ``b`` inside the free region (corners the turning
    radius cannot drive are left where no manoeuvre fits: :mod:`agriplan.coverage.drivable`
    finds them).

    With ``direct`` only one manoeuvre of the turning radius (Dubins or Reeds-Shepp) joins
    them, or :class:`~agriplan.errors.UnreachableError` is raised where none fits inside."""
    from agriplan.coverage.turns import connect

    r = machine.turn_radius_m
    if math.hypot(a.x - b.x, a.y - b.y) < JOIN_TOLERANCE_M:
        return []
    free = _prepared_free(tg)

    def fits(curve: Curve) -> bool:
        return curve_inside(curve, free, step)

    if r > 0:
        curve, ok = connect(a, b, r, machine.can_reverse, fits)
        if ok:
            segs = curve_segments(curve, SegmentKind.TRANSIT, step)
            if segs:
                segs[-1] = _end_at(segs[-1], b)
                segs[0] = _start_at(segs[0], a)
                return segs
        if direct:
            raise UnreachableError("no single manoeuvre of the turning radius fits inside")
    line = shortest_transit(tg, (a.x, a.y), (b.x, b.y), turn_radius_m=r)
    if r > 0 and line.length > 1e-6:
        segs = drive_along(line, a, b, r, machine.can_reverse, fits, step)
    else:
        g0, g1 = _headings(line)
        segs = [Segment(SegmentKind.TRANSIT, line, g0, g1, False, False, None, "transit")]
    segs = [s for s in segs if s.geometry.length > 1e-9]
    if not segs:
        return []
    return chain_segments(segs, a, b)


def drive_along(
    line: LineString,
    a: Pose,
    b: Pose,
    r: float,
    can_reverse: bool,
    fits: Callable[[Curve], bool],
    step: float,
) -> list[Segment]:
    """Follow the transit polyline from pose ``a`` to pose ``b`` with manoeuvres that fit.

    Poses are taken along the line every R/2 or so (tangent headings; a machine that may
    reverse may also face backwards); from each pose the farthest one a manoeuvre (Dubins, or
    Reeds-Shepp with reversing) reaches inside the free region is driven to. Where none fits
    the line itself is followed to the next pose (that corner stays sharp).
    """
    from agriplan.coverage.turns import connect

    spacing = max(0.5, 0.5 * r)
    n = max(1, math.ceil(line.length / spacing))
    poses = [a]
    for k in range(1, n):
        d = line.length * k / n
        p = line.interpolate(d)
        q = line.interpolate(min(d + 0.05, line.length))
        o = line.interpolate(max(d - 0.05, 0.0))
        poses.append(Pose(p.x, p.y, math.atan2(q.y - o.y, q.x - o.x)))
    poses.append(b)
    dist = [0.0] + [line.length * k / n for k in range(1, n)] + [line.length]
    segs: list[Segment] = []
    i = 0
    last = len(poses) - 1
    while i < last:
        tries = sorted({last, *(i + 2**k for k in range(12) if i + 2**k < last)}, reverse=True)
        for j in tries:
            # a machine that may reverse may also back along the line (facing the other way)
            goals = [poses[j]]
            if can_reverse and j < last:
                goals.append(Pose(poses[j].x, poses[j].y, poses[j].heading + math.pi))
            found = None
            for goal in goals:
                curve, ok = connect(poses[i], goal, r, can_reverse, fits)
                if ok:
                    found = (curve, goal)
                    break
            if found is not None:
                segs.extend(curve_segments(found[0], SegmentKind.TRANSIT, step))
                i = j
                poses[i] = found[1]
                break
        else:
            piece = ops.substring(line, dist[i], dist[i + 1])
            g0, g1 = _headings(piece)
            segs.append(Segment(SegmentKind.TRANSIT, piece, g0, g1, False, False, None, "transit"))
            i += 1
            if i < last:
                poses[i] = Pose(poses[i].x, poses[i].y, g1)
    return segs


def _start_at(seg: Segment, pose: Pose) -> Segment:
    coords = list(seg.geometry.coords)
    coords[0] = (pose.x, pose.y)
    return replace(seg, geometry=LineString(coords))


def _end_at(seg: Segment, pose: Pose) -> Segment:
    coords = list(seg.geometry.coords)
    coords[-1] = (pose.x, pose.y)
    return replace(seg, geometry=LineString(coords))


def chain_segments(segs: list[Segment], a: Pose, b: Pose) -> list[Segment]:
    """Snap the ends of consecutive segments together (rounding of sampled curves)."""
    out = [_start_at(segs[0], a)]
    for s in segs[1:]:
        end = out[-1].geometry.coords[-1]
        out.append(_start_at(s, Pose(end[0], end[1], s.start_heading)))
    out[-1] = _end_at(out[-1], b)
    return out


def make_drivable(
    segments: Sequence[Segment],
    tg: TransitGraph,
    machine: Machine,
    step: float,
    budget_s: float = math.inf,
    *,
    free_ends: tuple[bool, bool] = (False, False),
) -> list[Segment]:
    """The route with the sharp corners of its manoeuvres and transits driven out, working a
    little less where that is what it takes.

    Each run of non-work segments holding a sharp corner (:mod:`agriplan.coverage.drivable`:
    where no manoeuvre of the turning radius fits) is driven again with the tool lifted
    earlier on the work before it and/or lowered later on the work after it, as little as
    gives a drivable connection (:func:`_drivable_run`). Where none does, the work that leads
    into the dead end is given up: up to :data:`MAX_DROPPED` consecutive work segments around
    the run and :data:`MAX_DROPPED_M` metres, the fewest metres first, joined by a drivable
    transit; the route's first (last) work is given up only where ``free_ends[0]``
    (``free_ends[1]``) says the route may start (end) elsewhere, and it then starts (ends)
    with the work after (before) the run; at each end that happens once. A run none of that
    mends stays as it was (and is counted in the metrics), and so do the runs not reached
    within ``budget_s`` seconds. Kinks inside work segments are left as they are.
    """
    deadline = time.perf_counter() + budget_s
    out = list(segments)
    ends = free_ends
    hopeless: set[tuple[float, ...]] = set()
    while time.perf_counter() <= deadline:
        runs = [
            run for run in _sharp_runs(out, machine.turn_radius_m) if _key(out, run) not in hopeless
        ]
        if not runs:
            break
        dropped = False
        for lo, hi in sorted(runs, reverse=True):  # from the end: earlier indices stay valid
            before = out[lo - 1] if lo > 0 else None
            after = out[hi + 1] if hi + 1 < len(out) else None
            fix = _drivable_run(before, after, out[lo : hi + 1], tg, machine, step, deadline)
            if fix is not None:
                out[lo - (before is not None) : hi + 1 + (after is not None)] = fix
                continue
            shorter = _dropped_work(out, lo, tg, machine, step, deadline, ends)
            if shorter is not None:
                # work is given up at a free end once (MAX_DROPPED_M at most), not again
                ends = (ends[0] and shorter[0] is out[0], ends[1] and shorter[-1] is out[-1])
                out, dropped = shorter, True
                break  # indices moved: find the runs again
            hopeless.add(_key(out, (lo, hi)))
        if not dropped:
            break
    return out


def _sharp_runs(out: Sequence[Segment], r: float) -> set[tuple[int, int]]:
    """First and last index of each run of non-work segments holding a sharp corner."""
    runs = set()
    for a, b in sharp_corner_segments(out, r):
        i = a if out[a].kind is not SegmentKind.WORK else b
        if out[i].kind is SegmentKind.WORK:
            continue
        lo, hi = i, i
        while lo > 0 and out[lo - 1].kind is not SegmentKind.WORK:
            lo -= 1
        while hi + 1 < len(out) and out[hi + 1].kind is not SegmentKind.WORK:
            hi += 1
        runs.add((lo, hi))
    return runs


def _key(out: Sequence[Segment], run: tuple[int, int]) -> tuple[float, ...]:
    """Where a run starts and ends (what identifies it once indices have moved)."""
    a, b = out[run[0]].start, out[run[1]].end
    return tuple(round(v, 3) for v in (a.x, a.y, b.x, b.y))


MAX_DROPPED = 3
"""Most consecutive work segments given up to reach a drivable connection."""
MAX_DROPPED_M = 80.0
"""Most metres of work given up for one connection (what trimming both ends may give up): a
dead end that costs more stays, to be driven by hand, rather than lose that much work."""


def _dropped_work(
    out: list[Segment],
    lo: int,
    tg: TransitGraph,
    machine: Machine,
    step: float,
    deadline: float,
    free_ends: tuple[bool, bool],
) -> list[Segment] | None:
    """The route without the fewest metres of work around the run of non-work segments that
    starts at ``out[lo]`` whose removal gives a drivable connection across, or None; at a
    free end (``free_ends``: start, end) the route may instead start after, or end before,
    the work given up."""
    work = [i for i, s in enumerate(out) if s.kind is SegmentKind.WORK]
    p = sum(1 for i in work if i < lo)  # position in ``work`` of the work just after the run
    first = 0 if free_ends[0] else 1  # the first work that may be given up ...
    last = len(work) - (1 if free_ends[1] else 2)  # ... and the last
    windows = [
        (i, j)
        for i in range(max(first, p - MAX_DROPPED), p + 1)
        for j in range(max(i, p - 1), min(i + MAX_DROPPED, last + 1))
        if j - i + 1 < len(work)  # some work stays
    ]
    lost = {ij: sum(out[work[k]].length_m for k in range(ij[0], ij[1] + 1)) for ij in windows}
    for i, j in sorted((ij for ij in windows if lost[ij] <= MAX_DROPPED_M), key=lost.__getitem__):
        if time.perf_counter() > deadline:
            return None
        if i == 0:
            return out[work[j + 1] :]
        if j == len(work) - 1:
            return out[: work[i - 1] + 1]
        before, after = out[work[i - 1]], out[work[j + 1]]
        fix = _joined(before, after, tg, machine, step)
        if fix is not None:
            return [*out[: work[i - 1]], *fix, *out[work[j + 1] + 1 :]]
    return None


def mending_budget(until: float) -> float:
    """Seconds :func:`make_drivable` may take to finish by ``until`` (a
    :func:`time.perf_counter` time), within :data:`DRIVABLE_MIN_S` and :data:`DRIVABLE_BUDGET_S`;
    unbounded when ``until`` is infinite."""
    if math.isinf(until):
        return math.inf  # no deadline: every sharp corner is tried
    return max(DRIVABLE_MIN_S, min(DRIVABLE_BUDGET_S, until - time.perf_counter()))


MAX_TRIM_M = 40.0
"""Most work given up at each end of a connection to make it drivable, metres."""
TRIM_STEPS = 5
"""Bisection steps of the trim length (to MAX_TRIM_M / 2**5 = 1.25 m)."""
MIN_WORK_M = 1.0
"""Shortest work segment a trim may leave, metres."""
_TRIM_SHARES = ((1.0, 1.0), (0.0, 1.0), (1.0, 0.0))


def _drivable_run(
    before: Segment | None,
    after: Segment | None,
    run: Sequence[Segment],
    tg: TransitGraph,
    machine: Machine,
    step: float,
    deadline: float,
) -> list[Segment] | None:
    """``before``, a drivable connection, ``after``: trimmed as little as it takes.

    Both ends, then only the work after, then only the work before, are trimmed by a length
    found by bisection up to :data:`MAX_TRIM_M`; the way that gives up the least work wins.
    None when no trim makes the connection drivable or the deadline (a
    :func:`time.perf_counter` time) passed.
    """
    r = machine.turn_radius_m

    def attempt(cut_before: float, cut_after: float) -> list[Segment] | None:
        head = _trimmed(before, 0.0, cut_before) if before is not None else None
        tail = _trimmed(after, cut_after, 0.0) if after is not None else None
        if (before is not None and head is None) or (after is not None and tail is None):
            return None
        a = head.end if head is not None else run[0].start
        b = tail.start if tail is not None else run[-1].end
        try:
            link = transit_segments(tg, a, b, machine, step)
        except UnreachableError:
            return None  # from the trimmed ends the way runs through a neck too narrow
        if _sharp_near(head, link, tail, r):
            return None
        return [s for s in (head, *link, tail) if s is not None]

    best: tuple[float, list[Segment]] | None = None
    for share_before, share_after in _TRIM_SHARES:
        if (share_before and before is None) or (share_after and after is None):
            continue
        room = [
            seg.length_m - MIN_WORK_M
            for seg, share in ((before, share_before), (after, share_after))
            if seg is not None and share
        ]
        lo, hi = 0.0, min(MAX_TRIM_M, *room)
        if hi <= 0:
            continue
        found = None
        for k in range(TRIM_STEPS + 1):
            if time.perf_counter() > deadline:
                return best[1] if best else None
            d = hi if k == 0 else 0.5 * (lo + hi)
            got = attempt(share_before * d, share_after * d)
            if got is not None:
                found, hi = got, d
            elif k == 0:
                break
            else:
                lo = d
        lost = (share_before + share_after) * hi
        if found is not None and (best is None or lost < best[0]):
            best = (lost, found)
    return best[1] if best else None


def _joined(
    before: Segment, after: Segment, tg: TransitGraph, machine: Machine, step: float
) -> list[Segment] | None:
    """``before``, a transit, ``after``; None when no drivable transit joins them."""
    try:
        link = transit_segments(tg, before.end, after.start, machine, step)
    except UnreachableError:
        return None
    if _sharp_near(before, link, after, machine.turn_radius_m):
        return None
    return [before, *link, after]


def _sharp_near(
    before: Segment | None, link: list[Segment], after: Segment | None, r: float
) -> bool:
    """Whether a connection, with the last and first R of the work either side, holds a
    sharp corner."""
    near = list(link)
    if before is not None:
        near.insert(0, _trimmed(before, max(0.0, before.length_m - r), 0.0) or before)
    if after is not None:
        near.append(_trimmed(after, 0.0, max(0.0, after.length_m - r)) or after)
    return bool(sharp_corners(near, r))


def _trimmed(seg: Segment, from_start_m: float, from_end_m: float) -> Segment | None:
    """``seg`` without its first and last metres (None when under :data:`MIN_WORK_M` is left)."""
    length = seg.length_m
    if not (from_start_m or from_end_m):
        return seg
    if length - from_start_m - from_end_m < MIN_WORK_M:
        return None
    line = ops.substring(seg.geometry, from_start_m, length - from_end_m)
    h0, h1 = _headings(line)
    turn = math.pi if seg.reverse else 0.0
    return replace(
        seg,
        geometry=line,
        start_heading=h0 + turn if from_start_m else seg.start_heading,
        end_heading=h1 + turn if from_end_m else seg.end_heading,
    )


def _violates(segs: Sequence[Segment], workable: BaseGeometry, half: float) -> bool:
    # swept_area repairs the strip of an arc as tight as half the width (it folds over itself)
    swept = np.array(swept_area(segs, 2.0 * half), dtype=object)
    return bool((shapely.area(shapely.difference(swept, workable)) > 0.01).any())


def repair_manoeuvres(
    cp: CellPlan, tg: TransitGraph, workable: BaseGeometry, machine: Machine, step: float
) -> tuple[CellPlan, int]:
    """Replace the manoeuvres of a cell plan that leave the workable area by safe transits.

    Runs of non-work segments between two work segments are redone when any part of the
    implement's strip along them leaves the workable area (off the field or over an obstacle).
    Returns the plan and the number of runs replaced.
    """
    half = 0.5 * machine.width_m
    prepared = workable.buffer(1e-6)
    shapely.prepare(prepared)
    out: list[Segment] = []
    run: list[Segment] = []
    fixed = 0

    def flush() -> None:
        nonlocal fixed
        if not run:
            return
        if _violates(run, prepared, half):
            a, b = run[0].start, run[-1].end
            out.extend(transit_segments(tg, a, b, machine, step))
            fixed += 1
        else:
            out.extend(run)
        run.clear()

    for seg in cp.segments:
        if seg.kind is SegmentKind.WORK:
            flush()
            out.append(seg)
        else:
            run.append(seg)
    flush()
    if not fixed:
        return cp, 0
    return replace(cp, segments=tuple(out)), fixed
