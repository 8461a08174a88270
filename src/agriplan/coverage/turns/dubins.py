"""Dubins curves: shortest forward-only paths of bounded curvature between two poses.

The six words LSL, RSR, LSR, RSL, RLR, LRL in closed form (Shkel and Lumelsky, 2001). Every
candidate is checked by driving it: a word whose end misses the goal is dropped. The words and
that check run compiled (:func:`_words`): turn searches ask for them tens of thousands of
times a field.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

from agriplan.coverage.turns.curve import Curve, advance_compiled, mod2pi_compiled, pose_pair
from agriplan.coverage.types import Pose

__all__ = ["dubins_candidates", "dubins_path"]

WORDS = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")
"""The six words, in the order of the rows of :func:`_words`."""
_STEERS = tuple(tuple({"L": 1, "S": 0, "R": -1}[c] for c in word) for word in WORDS)
_LABELS = tuple(f"dubins:{word}" for word in WORDS)
_END_TOL = 1e-6
_TWO_PI = 2.0 * math.pi


@njit(cache=True, inline="always")
def _snap(value: float) -> float:
    """An arc of (almost) a full turn is no arc."""
    return 0.0 if value > _TWO_PI - 1e-9 else value


@njit(cache=True, inline="always")
def _put(out: npt.NDArray[np.float64], k: int, t: float, p: float, q: float) -> None:
    """Row ``k``: the word exists, with lengths ``t``, ``p``, ``q`` (in turning radii)."""
    out[k, 0], out[k, 1], out[k, 2], out[k, 3] = t, p, q, 1.0


@njit(cache=True)
def _words(
    x0: float, y0: float, h0: float, x1: float, y1: float, h1: float, radius: float
) -> npt.NDArray[np.float64]:
    """The six words from (x0, y0, h0) to (x1, y1, h1): rows of the three lengths in metres
    and a last column 1 where the word exists and drives to the goal, 0 where it does not."""
    out = np.zeros((6, 4))
    dx, dy = x1 - x0, y1 - y0
    d = math.hypot(dx, dy) / radius
    phi = math.atan2(dy, dx) if d > 1e-12 else 0.0
    a, b = mod2pi_compiled(h0 - phi), mod2pi_compiled(h1 - phi)
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    cab = math.cos(a - b)
    tmp = 2 + d * d - 2 * cab + 2 * d * (sa - sb)
    if tmp >= -1e-10:
        p = math.sqrt(max(tmp, 0.0))
        th = math.atan2(cb - ca, d + sa - sb)
        _put(out, 0, mod2pi_compiled(-a + th), p, mod2pi_compiled(b - th))
    tmp = 2 + d * d - 2 * cab + 2 * d * (sb - sa)
    if tmp >= -1e-10:
        p = math.sqrt(max(tmp, 0.0))
        th = math.atan2(ca - cb, d - sa + sb)
        _put(out, 1, mod2pi_compiled(a - th), p, mod2pi_compiled(-b + th))
    tmp = -2 + d * d + 2 * cab + 2 * d * (sa + sb)
    if tmp >= -1e-10:
        p = math.sqrt(max(tmp, 0.0))
        th = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        _put(out, 2, mod2pi_compiled(-a + th), p, mod2pi_compiled(-b + th))
    tmp = -2 + d * d + 2 * cab - 2 * d * (sa + sb)
    if tmp >= -1e-10:
        p = math.sqrt(max(tmp, 0.0))
        th = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        _put(out, 3, mod2pi_compiled(a - th), p, mod2pi_compiled(b - th))
    tmp = (6.0 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8.0
    if abs(tmp) <= 1 + 1e-10:
        tmp = max(-1.0, min(1.0, tmp))
        p = mod2pi_compiled(_TWO_PI - math.acos(tmp))
        t = mod2pi_compiled(a - math.atan2(ca - cb, d - sa + sb) + p / 2.0)
        _put(out, 4, t, p, mod2pi_compiled(a - b - t + p))
    tmp = (6.0 - d * d + 2 * cab + 2 * d * (sb - sa)) / 8.0
    if abs(tmp) <= 1 + 1e-10:
        tmp = max(-1.0, min(1.0, tmp))
        p = mod2pi_compiled(_TWO_PI - math.acos(tmp))
        t = mod2pi_compiled(-a - math.atan2(ca - cb, d + sa - sb) + p / 2.0)
        _put(out, 5, t, p, mod2pi_compiled(b - a - t + p))
    for k in range(6):
        if out[k, 3] == 0.0:
            continue
        # arcs of (almost) a full turn are none; lengths to metres; drive the word to check it
        x, y, h = x0, y0, h0
        for j in range(3):
            steer = _STEER_TABLE[k, j]
            value = out[k, j] if (j == 1 and steer == 0) else _snap(out[k, j])
            out[k, j] = value * radius
            x, y, h = advance_compiled(x, y, h, steer, out[k, j], radius)
        err = math.hypot(x - x1, y - y1) / max(radius, 1.0)
        herr = abs(mod2pi_compiled(h - h1 + math.pi) - math.pi)
        if not (err < _END_TOL * 1e3 and herr < 1e-6):
            out[k, 3] = 0.0
    return out


_STEER_TABLE = np.array(_STEERS, dtype=np.int64)


def dubins_candidates(start: Pose, goal: Pose, radius_m: float) -> list[Curve]:
    """Every Dubins word joining ``start`` to ``goal``, shortest first.

    Parameters
    ----------
    start, goal : Pose
        Poses in metres and radians.
    radius_m : float
        Minimum turning radius, metres (> 0).

    Returns
    -------
    list of Curve
        The valid words (at most six), by increasing length.
    """
    if radius_m <= 0:
        raise ValueError("Dubins curves need a turning radius > 0")
    table = _words(*pose_pair(start, goal, radius_m)).tolist()
    found = [(abs(t) + abs(p) + abs(q), k, t, p, q) for k, (t, p, q, ok) in enumerate(table) if ok]
    found.sort(key=lambda row: row[0])  # stable: words of one length keep their order
    curves = []
    for _, k, t, p, q in found:
        s = _STEERS[k]
        curves.append(Curve(start, radius_m, ((s[0], t), (s[1], p), (s[2], q)), _LABELS[k]))
    return curves


def dubins_path(start: Pose, goal: Pose, radius_m: float) -> Curve:
    """The shortest Dubins curve from ``start`` to ``goal`` (see :func:`dubins_candidates`)."""
    curves = dubins_candidates(start, goal, radius_m)
    if not curves:  # pragma: no cover - one word always exists
        raise RuntimeError("no Dubins word found")
    return curves[0]
