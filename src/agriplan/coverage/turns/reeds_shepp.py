"""Reeds-Shepp curves: shortest paths of bounded curvature for a machine that may reverse.

The CSC and CCC families (L+S+L+, L+S+R+, L+R-L+, L+R-L-, L+R+L- and their time-flipped,
reflected and backward forms; Reeds and Shepp 1990, formulas 8.1-8.4). The CCCC, CCSC and
CCSCC families are not included, so the result is the shortest path among those families,
which is the true Reeds-Shepp optimum for most U-turn and connection geometries but not all.
Every candidate is checked by driving it; one that misses the goal is dropped. The formulas,
that check and the dropping of words found twice run compiled (:func:`_words`).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

from agriplan.coverage.turns.curve import Curve, advance_compiled, mod2pi_compiled, pose_pair
from agriplan.coverage.types import Pose

__all__ = ["reeds_shepp_candidates", "reeds_shepp_path"]

_TWO_PI = 2.0 * math.pi
_N_BASES = 5
_LETTER = {1.0: "L", 0.0: "S", -1.0: "R"}
_SAME_M = 1e-6


@njit(cache=True)
def _base(k: int, x: float, y: float, phi: float) -> tuple[bool, float, float, float, int]:
    """Base formula ``k`` (LSL, LSR, L|R|L, L|RL, LR|L) at the normalised goal (x, y, phi):
    whether it exists, its three lengths and its middle letter's steer (0 S, -1 R)."""
    if k == 0:  # L+ S+ L+
        px, py = x - math.sin(phi), y - 1.0 + math.cos(phi)
        u, t = math.hypot(px, py), math.atan2(py, px)
        if 0.0 <= t <= math.pi:
            v = mod2pi_compiled(phi - t)
            if v <= math.pi:
                return True, t, u, v, 0
        return False, 0.0, 0.0, 0.0, 0
    if k == 1:  # L+ S+ R+
        px, py = x + math.sin(phi), y - 1.0 - math.cos(phi)
        u1, t1 = math.hypot(px, py), math.atan2(py, px)
        u1 = u1 * u1
        if u1 >= 4.0:
            u = math.sqrt(u1 - 4.0)
            t = mod2pi_compiled(t1 + math.atan2(2.0, u))
            return True, t, u, mod2pi_compiled(t - phi), 0
        return False, 0.0, 0.0, 0.0, 0
    px, py = x - math.sin(phi), y - 1.0 + math.cos(phi)
    u1, theta = math.hypot(px, py), math.atan2(py, px)
    if u1 > 4.0:
        return False, 0.0, 0.0, 0.0, -1
    if k == 2:  # L+ R- L+
        a = math.acos(0.25 * u1)
        t = mod2pi_compiled(a + theta + math.pi / 2)
        u = mod2pi_compiled(math.pi - 2 * a)
        return True, t, -u, mod2pi_compiled(phi - t - u), -1
    if k == 3:  # L+ R- L-
        a = math.acos(0.25 * u1)
        t = mod2pi_compiled(a + theta + math.pi / 2)
        u = mod2pi_compiled(math.pi - 2 * a)
        return True, t, -u, -mod2pi_compiled(-phi + t + u), -1
    # L+ R+ L-
    if u1 < 1e-9:
        return False, 0.0, 0.0, 0.0, -1
    u = math.acos(max(-1.0, min(1.0, 1 - u1 * u1 * 0.125)))
    s = 2 * math.sin(u) / u1
    if abs(s) > 1:
        return False, 0.0, 0.0, 0.0, -1
    a = math.asin(s)
    t = mod2pi_compiled(-a + theta + math.pi / 2)
    return True, t, u, -mod2pi_compiled(t - u - phi), -1


@njit(cache=True)
def _words(
    x0: float, y0: float, h0: float, x1: float, y1: float, h1: float, radius: float
) -> npt.NDArray[np.float64]:
    """Every base formula under every time-flip, reflection and reversal, in that nesting:
    rows of three steers, three lengths in metres, and 1 where the word drives to the goal
    (0 too where it is a word of an earlier row again)."""
    dx, dy = x1 - x0, y1 - y0
    c, s = math.cos(h0), math.sin(h0)
    x = (c * dx + s * dy) / radius
    y = (-s * dx + c * dy) / radius
    phi = h1 - h0
    xb = x * math.cos(phi) + y * math.sin(phi)
    yb = x * math.sin(phi) - y * math.cos(phi)
    out = np.zeros((8 * _N_BASES, 7))
    row = 0
    for k in range(_N_BASES):
        for backward in (False, True):
            px, py = (xb, yb) if backward else (x, y)
            for flip in (False, True):
                for reflect in (False, True):
                    qx = -px if flip else px
                    qy = -py if reflect else py
                    qphi = -phi if flip != reflect else phi
                    ok, t, u, v, mid = _base(k, qx, qy, qphi)
                    if ok:
                        steers = [1, mid, -1 if k == 1 else 1]  # LSL, LSR, LRL
                        lengths = [t, u, v]
                        for j in range(3):
                            if flip:
                                lengths[j] = -lengths[j]
                            if reflect:
                                steers[j] = -steers[j]
                        if backward:
                            steers = [steers[2], steers[1], steers[0]]
                            lengths = [lengths[2], lengths[1], lengths[0]]
                        xe, ye, he = x0, y0, h0
                        for j in range(3):
                            out[row, j] = steers[j]
                            out[row, 3 + j] = lengths[j] * radius
                            xe, ye, he = advance_compiled(
                                xe, ye, he, steers[j], out[row, 3 + j], radius
                            )
                        hit = math.hypot(xe - x1, ye - y1) < 1e-6 * max(1.0, radius)
                        aligned = abs(mod2pi_compiled(he - h1 + math.pi) - math.pi) < 1e-6
                        out[row, 6] = 1.0 if hit and aligned else 0.0
                    row += 1
    # a word found again under another transform is kept once, where it was found first
    for i in range(row):
        if out[i, 6] == 0.0:
            continue
        for j in range(i + 1, row):
            if out[j, 6] != 0.0 and _same(out, i, j):
                out[j, 6] = 0.0
    return out


@njit(cache=True, inline="always")
def _same(out: npt.NDArray[np.float64], i: int, j: int) -> bool:
    """Whether rows ``i`` and ``j`` are one word: the same steers, lengths within 1e-6 m."""
    for c in range(3):
        if out[i, c] != out[j, c] or abs(out[i, 3 + c] - out[j, 3 + c]) > _SAME_M:
            return False
    return True


def reeds_shepp_candidates(
    start: Pose, goal: Pose, radius_m: float, *, forward_dubins: bool = True
) -> list[Curve]:
    """Reeds-Shepp curves (CSC and CCC families) from ``start`` to ``goal``, shortest first.

    Parameters
    ----------
    start, goal : Pose
        Poses, metres and radians.
    radius_m : float
        Minimum turning radius, metres (> 0).
    forward_dubins : bool
        Also give the shortest forward-only (Dubins) path; a caller that has the Dubins paths
        already leaves it out.
    """
    if radius_m <= 0:
        raise ValueError("Reeds-Shepp curves need a turning radius > 0")
    table = _words(*pose_pair(start, goal, radius_m))
    found: list[tuple[float, Curve]] = []
    for a, b, c, ta, tb, tc, _ in table[table[:, 6] > 0].tolist():
        prims = ((int(a), ta), (int(b), tb), (int(c), tc))
        word = _LETTER[a] + _LETTER[b] + _LETTER[c]
        curve = Curve(start, radius_m, prims, f"reeds-shepp:{word}")
        found.append((abs(ta) + abs(tb) + abs(tc), curve))
    # forward-only (Dubins) paths and their time reversals are Reeds-Shepp paths too; they
    # cover degenerate cases where the closed forms above lose a word to rounding
    from agriplan.coverage.turns.dubins import dubins_candidates

    for fwd in dubins_candidates(start, goal, radius_m)[:1] if forward_dubins else []:
        curve = Curve(start, radius_m, fwd.primitives, "reeds-shepp:" + fwd.label.split(":")[-1])
        found.append((curve.length_m, curve))
    for back in dubins_candidates(goal, start, radius_m)[:1]:
        word = back.label.split(":")[-1][::-1]
        backwards = tuple((st, -length) for st, length in reversed(back.primitives))
        curve = Curve(start, radius_m, backwards, f"reeds-shepp:{word}")
        found.append((curve.length_m, curve))
    found.sort(key=lambda pair: pair[0])
    return [curve for _, curve in found]


def reeds_shepp_path(start: Pose, goal: Pose, radius_m: float) -> Curve:
    """The shortest curve of :func:`reeds_shepp_candidates`."""
    curves = reeds_shepp_candidates(start, goal, radius_m)
    if not curves:  # pragma: no cover - CSC always has a solution
        raise RuntimeError("no Reeds-Shepp word found")
    return curves[0]
