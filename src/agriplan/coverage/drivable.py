"""Where a path turns faster than the machine can: the places it would have to stop and turn.

A machine of minimum turning radius R changes its heading by at most s / R over a distance s.
A path is a chain of polylines (sampled arcs and straights), its pieces cut to at most R / 10
(a long piece is a straight, not the chord of an arc); at each vertex the heading of the
direction the machine faces (the direction of travel, turned by pi on a reversing segment) may
change by at most the mean length of the two pieces meeting there over R, which an arc of
radius R sampled that finely meets exactly. A stretch of path that turns (one way) by an
excess e beyond what its length allows can only be driven by cutting it with an arc of radius
R, which passes about R (1 / cos(e / 2) - 1) from it; where that is more than
:data:`DRIVE_TOLERANCE_M` (the cross-track precision of RTK guidance) the stretch holds a
*sharp corner*: the machine would have to stop and turn there. The excess is accumulated along
the path (a maximum-sum scan each way), so a tight arc sampled finely is found as surely as a
kink; corners closer together than R count as one.

Lengths metres, angles radians.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from agriplan.coverage.types import Segment

__all__ = ["DRIVE_TOLERANCE_M", "sharp_corner_segments", "sharp_corners"]

DRIVE_TOLERANCE_M = 0.05
"""Largest distance by which driving a corner with the turning radius may pass beside it, metres."""
_MIN_PIECE_M = 1e-3


def _thinned(xy: np.ndarray) -> np.ndarray:
    """The points of a polyline without those within a millimetre of the previous one kept
    (the direction of so short a piece is rounding)."""
    return xy[_kept(np.ascontiguousarray(xy, dtype=np.float64), _MIN_PIECE_M)]


@njit(cache=True)
def _kept(xy: np.ndarray, min_piece: float) -> np.ndarray:
    """Compiled loop of :func:`_thinned`: indices of the points kept (the last point ends the
    polyline in place of the last kept one)."""
    keep = np.empty(len(xy), dtype=np.int64)
    keep[0] = 0
    n = 1
    for i in range(1, len(xy)):
        j = keep[n - 1]
        if math.hypot(xy[i, 0] - xy[j, 0], xy[i, 1] - xy[j, 1]) > min_piece:
            keep[n] = i
            n += 1
    if n > 1 and keep[n - 1] != len(xy) - 1:
        keep[n - 1] = len(xy) - 1
    return keep[:n]


def _facing_pieces(
    segments: Sequence[Segment], longest_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Start point, facing heading, length and segment index of every polyline piece of the
    path, in order, pieces longer than ``longest_m`` cut into equal parts."""
    starts, heads, lengths, owners = [], [], [], []
    for i, seg in enumerate(segments):
        xy = _thinned(np.asarray(seg.geometry.coords)[:, :2])
        if len(xy) < 2:
            continue
        d = np.diff(xy, axis=0)
        n = np.hypot(d[:, 0], d[:, 1])
        parts = np.maximum(1, np.ceil(n / longest_m)).astype(int)
        first = np.repeat(np.cumsum(parts) - parts, parts)
        k = (np.arange(parts.sum()) - first) / np.repeat(parts, parts)
        starts.append(np.repeat(xy[:-1], parts, axis=0) + k[:, None] * np.repeat(d, parts, axis=0))
        h = np.arctan2(d[:, 1], d[:, 0]) + (math.pi if seg.reverse else 0.0)
        heads.append(np.repeat(h, parts))
        lengths.append(np.repeat(n / parts, parts))
        owners.append(np.full(int(parts.sum()), i))
    if not heads:
        return np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros(0, dtype=int)
    return (
        np.concatenate(starts),
        np.concatenate(heads),
        np.concatenate(lengths),
        np.concatenate(owners),
    )


def sharp_corners(
    segments: Sequence[Segment], turn_radius_m: float, tolerance_m: float = DRIVE_TOLERANCE_M
) -> list[tuple[float, float, float]]:
    """The sharp corners of a path: ``(x, y, excess heading change in radians)`` of each.

    Parameters
    ----------
    segments : sequence of Segment
        The path in order (work, turn and transit segments alike).
    turn_radius_m : float
        The machine's minimum turning radius; 0 (a machine that turns on the spot) has none.
    tolerance_m : float
        Distance by which a corner may be cut.
    """
    return [(x, y, e) for x, y, e, _, _ in _corners(segments, turn_radius_m, tolerance_m)]


def sharp_corner_segments(
    segments: Sequence[Segment], turn_radius_m: float, tolerance_m: float = DRIVE_TOLERANCE_M
) -> list[tuple[int, int]]:
    """For each sharp corner, the indices of the segments before and after its vertex (the
    same index for a corner inside one segment)."""
    return [(a, b) for _, _, _, a, b in _corners(segments, turn_radius_m, tolerance_m)]


def _corners(
    segments: Sequence[Segment], turn_radius_m: float, tolerance_m: float
) -> list[tuple[float, float, float, int, int]]:
    if turn_radius_m <= 0:
        return []
    starts, heads, lengths, owners = _facing_pieces(segments, 0.1 * turn_radius_m)
    if len(heads) < 2:
        return []
    turn = np.remainder(np.diff(heads) + math.pi, 2 * math.pi) - math.pi
    allowed = 0.5 * (lengths[:-1] + lengths[1:]) / turn_radius_m
    cut = 2.0 * math.acos(turn_radius_m / (turn_radius_m + tolerance_m))
    found = sorted(_excess_scan(turn, allowed, cut) + _excess_scan(-turn, allowed, cut))
    along = np.concatenate([[0.0], np.cumsum(lengths)])
    out: list[tuple[float, float, float, int, int]] = []
    last_at = -math.inf
    for k, excess in found:
        if along[k + 1] - last_at < turn_radius_m and out:
            out[-1] = (*out[-1][:2], max(out[-1][2], excess), *out[-1][3:])
        else:
            x, y = starts[k + 1]
            out.append((float(x), float(y), float(excess), int(owners[k]), int(owners[k + 1])))
        last_at = along[k + 1]
    return out


def _excess_scan(turn: np.ndarray, allowed: np.ndarray, cut: float) -> list[tuple[int, float]]:
    return [(int(k), float(e)) for k, e in zip(*_scan(turn, allowed, cut), strict=True)]


@njit(cache=True)
def _scan(turn: np.ndarray, allowed: np.ndarray, cut: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices where the turning (one way) accumulated beyond the allowance first exceeds
    ``cut``, with the largest excess of each such stretch (a maximum-sum scan)."""
    at = np.empty(len(turn), dtype=np.int64)
    peak = np.empty(len(turn))
    n = 0
    run = 0.0
    best = 0.0
    open_ = False
    for k in range(len(turn)):
        run = max(0.0, run + turn[k] - allowed[k])
        if open_:
            if run > best:
                best = run
            if run <= 0.0:
                peak[n - 1] = best
                open_ = False
        elif run > cut:
            at[n] = k
            peak[n] = run
            n += 1
            best = run
            open_ = True
    if open_:
        peak[n - 1] = best
    return at[:n], peak[:n]
