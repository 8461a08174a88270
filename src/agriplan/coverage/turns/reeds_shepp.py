"""Reeds-Shepp curves: shortest paths of bounded curvature for a machine that may reverse.

The CSC and CCC families (L+S+L+, L+S+R+, L+R-L+, L+R-L-, L+R+L- and their time-flipped,
reflected and backward forms; Reeds and Shepp 1990, formulas 8.1-8.4). The CCCC, CCSC and
CCSCC families are not included, so the result is the shortest path among those families,
which is the true Reeds-Shepp optimum for most U-turn and connection geometries but not all.
Every candidate is checked by driving it; one that misses the goal is dropped.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from agriplan.coverage.turns.curve import Curve, mod2pi
from agriplan.coverage.types import Pose

__all__ = ["reeds_shepp_candidates", "reeds_shepp_path"]

_Base = Callable[[float, float, float], tuple[tuple[float, float, float], str] | None]


def _polar(x: float, y: float) -> tuple[float, float]:
    return math.hypot(x, y), math.atan2(y, x)


def _lsl(x: float, y: float, phi: float) -> tuple[tuple[float, float, float], str] | None:
    u, t = _polar(x - math.sin(phi), y - 1.0 + math.cos(phi))
    if 0.0 <= t <= math.pi:
        v = mod2pi(phi - t)
        if v <= math.pi:
            return (t, u, v), "LSL"
    return None


def _lsr(x: float, y: float, phi: float) -> tuple[tuple[float, float, float], str] | None:
    u1, t1 = _polar(x + math.sin(phi), y - 1.0 - math.cos(phi))
    u1 = u1 * u1
    if u1 >= 4.0:
        u = math.sqrt(u1 - 4.0)
        t = mod2pi(t1 + math.atan2(2.0, u))
        v = mod2pi(t - phi)
        return (t, u, v), "LSR"
    return None


def _ccc_base(x: float, y: float, phi: float) -> tuple[float, float] | None:
    u1, theta = _polar(x - math.sin(phi), y - 1.0 + math.cos(phi))
    if u1 <= 4.0:
        return u1, theta
    return None


def _lxrxl(x: float, y: float, phi: float) -> tuple[tuple[float, float, float], str] | None:
    base = _ccc_base(x, y, phi)
    if base is None:
        return None
    u1, theta = base
    a = math.acos(0.25 * u1)
    t = mod2pi(a + theta + math.pi / 2)
    u = mod2pi(math.pi - 2 * a)
    v = mod2pi(phi - t - u)
    return (t, -u, v), "LRL"


def _lxrl(x: float, y: float, phi: float) -> tuple[tuple[float, float, float], str] | None:
    base = _ccc_base(x, y, phi)
    if base is None:
        return None
    u1, theta = base
    a = math.acos(0.25 * u1)
    t = mod2pi(a + theta + math.pi / 2)
    u = mod2pi(math.pi - 2 * a)
    v = mod2pi(-phi + t + u)
    return (t, -u, -v), "LRL"


def _lrxl(x: float, y: float, phi: float) -> tuple[tuple[float, float, float], str] | None:
    base = _ccc_base(x, y, phi)
    if base is None or base[0] < 1e-9:
        return None
    u1, theta = base
    u = math.acos(max(-1.0, min(1.0, 1 - u1 * u1 * 0.125)))
    s = 2 * math.sin(u) / u1
    if abs(s) > 1:
        return None
    a = math.asin(s)
    t = mod2pi(-a + theta + math.pi / 2)
    v = mod2pi(t - u - phi)
    return (t, u, -v), "LRL"


_BASES: tuple[_Base, ...] = (_lsl, _lsr, _lxrxl, _lxrl, _lrxl)
_SWAP = str.maketrans("LR", "RL")
_STEER = {"L": 1, "S": 0, "R": -1}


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
    dx, dy = goal.x - start.x, goal.y - start.y
    c, s = math.cos(start.heading), math.sin(start.heading)
    x = (c * dx + s * dy) / radius_m
    y = (-s * dx + c * dy) / radius_m
    phi = goal.heading - start.heading
    xb = x * math.cos(phi) + y * math.sin(phi)
    yb = x * math.sin(phi) - y * math.cos(phi)
    found: list[Curve] = []
    seen: set[tuple[tuple[int, float], ...]] = set()
    for base in _BASES:
        for backward in (False, True):
            px, py = (xb, yb) if backward else (x, y)
            for flip in (False, True):
                for reflect in (False, True):
                    qx = -px if flip else px
                    qy = -py if reflect else py
                    qphi = -phi if flip != reflect else phi
                    res = base(qx, qy, qphi)
                    if res is None:
                        continue
                    lengths, word = res
                    if flip:
                        lengths = tuple(-v for v in lengths)  # type: ignore[assignment]
                    if reflect:
                        word = word.translate(_SWAP)
                    if backward:
                        lengths, word = lengths[::-1], word[::-1]
                    prims = tuple(
                        (_STEER[ch], float(v) * radius_m)
                        for ch, v in zip(word, lengths, strict=True)
                    )
                    key = tuple((st, round(v, 6)) for st, v in prims)
                    if key in seen:
                        continue
                    seen.add(key)
                    curve = Curve(start, radius_m, prims, f"reeds-shepp:{word}")
                    end = curve.end
                    if (
                        math.hypot(end.x - goal.x, end.y - goal.y) < 1e-6 * max(1.0, radius_m)
                        and abs(mod2pi(end.heading - goal.heading + math.pi) - math.pi) < 1e-6
                    ):
                        found.append(curve)
    # forward-only (Dubins) paths and their time reversals are Reeds-Shepp paths too; they
    # cover degenerate cases where the closed forms above lose a word to rounding
    from agriplan.coverage.turns.dubins import dubins_candidates

    for fwd in dubins_candidates(start, goal, radius_m)[:1] if forward_dubins else []:
        found.append(
            Curve(start, radius_m, fwd.primitives, "reeds-shepp:" + fwd.label.split(":")[-1])
        )
    for back in dubins_candidates(goal, start, radius_m)[:1]:
        prims = tuple((st, -length) for st, length in reversed(back.primitives))
        word = back.label.split(":")[-1][::-1]
        found.append(Curve(start, radius_m, prims, f"reeds-shepp:{word}"))
    found.sort(key=lambda cv: cv.length_m)
    return found


def reeds_shepp_path(start: Pose, goal: Pose, radius_m: float) -> Curve:
    """The shortest curve of :func:`reeds_shepp_candidates`."""
    curves = reeds_shepp_candidates(start, goal, radius_m)
    if not curves:  # pragma: no cover - CSC always has a solution
        raise RuntimeError("no Reeds-Shepp word found")
    return curves[0]
