"""Turns a machine can drive: U, bulb (omega), fishtail, Dubins and Reeds-Shepp curves.

:func:`connect` picks, among the candidate manoeuvres between two poses, the cheapest one
that stays inside the allowed region; every candidate has curvature 0 or 1/R.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

from agriplan.coverage.turns.classic import u_or_fishtail
from agriplan.coverage.turns.curve import Curve, advance, mod2pi, sample_primitives, wrap_angle
from agriplan.coverage.turns.dubins import dubins_candidates, dubins_path
from agriplan.coverage.turns.reeds_shepp import reeds_shepp_candidates, reeds_shepp_path
from agriplan.coverage.types import Pose

__all__ = [
    "GEAR_CHANGE_COST_M",
    "REVERSE_COST",
    "Curve",
    "advance",
    "candidates",
    "connect",
    "dubins_candidates",
    "dubins_path",
    "mod2pi",
    "reeds_shepp_candidates",
    "reeds_shepp_path",
    "sample_primitives",
    "turn_label",
    "u_or_fishtail",
    "wrap_angle",
]

GEAR_CHANGE_COST_M = 5.0
"""Cost of stopping and changing between forward and reverse, in metres of driving."""
REVERSE_COST = 2.0
"""What a metre driven backwards costs in metres driven forwards: a driver reverses slowly,
looking over the shoulder, so a long reverse leg is taken only where it saves a long way
round."""


def turn_label(curve: Curve) -> str:
    """Name a Dubins word by the manoeuvre it is (``omega`` for a 180-degree CCC)."""
    word = curve.label.split(":")[-1]
    if not (curve.label.startswith("dubins:") and word in ("RLR", "LRL")):
        return curve.label
    r = curve.radius_m
    turned = sum(steer * length / r for steer, length in curve.primitives if steer and r > 0)
    return "omega" if abs(wrap_angle(turned - math.pi)) < 1e-6 else curve.label


def candidates(start: Pose, goal: Pose, radius_m: float, can_reverse: bool) -> list[Curve]:
    """Every candidate manoeuvre from ``start`` to ``goal``, cheapest first.

    The cost is the length, each metre backwards counted :data:`REVERSE_COST` times, plus
    :data:`GEAR_CHANGE_COST_M` per change of direction.
    """
    if radius_m <= 0:
        return [_pivot(start, goal)]
    out: list[Curve] = []
    classic = u_or_fishtail(start, goal, radius_m)
    if classic is not None and (classic.label == "u" or can_reverse):
        out.append(classic)
    for curve in dubins_candidates(start, goal, radius_m):
        label = turn_label(curve)
        out.append(curve if label == curve.label else replace(curve, label=label))
    if can_reverse:
        # the forward Reeds-Shepp words are Dubins words already in the list: kept once
        seen = {_shape(c) for c in out}
        for curve in reeds_shepp_candidates(start, goal, radius_m, forward_dubins=False):
            shape = _shape(curve)
            if shape not in seen:
                seen.add(shape)
                out.append(curve)
    out.sort(key=_cost)
    return out


def _shape(curve: Curve) -> tuple[tuple[int, float], ...]:
    return tuple((steer, round(length, 6)) for steer, length in curve.primitives)


def _cost(curve: Curve) -> float:
    return (
        curve.length_m
        + (REVERSE_COST - 1.0) * curve.reverse_length_m
        + GEAR_CHANGE_COST_M * curve.gear_changes
    )


def _pivot(start: Pose, goal: Pose) -> Curve:
    """Zero-radius machine: turn on the spot, drive straight, turn on the spot."""
    dx, dy = goal.x - start.x, goal.y - start.y
    dist = math.hypot(dx, dy)
    bearing = math.atan2(dy, dx) if dist > 1e-12 else start.heading
    a1 = wrap_angle(bearing - start.heading)
    a2 = wrap_angle(goal.heading - bearing)
    prims = ((1, a1), (0, dist), (1, a2))
    return Curve(start, 0.0, tuple(p for p in prims if abs(p[1]) > 1e-12), "pivot")


def connect(
    start: Pose,
    goal: Pose,
    radius_m: float,
    can_reverse: bool,
    fits: Callable[[Curve], bool],
) -> tuple[Curve, bool]:
    """The cheapest candidate that ``fits``; else the cheapest one.

    Returns
    -------
    (Curve, bool)
        The manoeuvre and whether it fits.
    """
    cands = candidates(start, goal, radius_m, can_reverse)
    for curve in cands:
        if fits(curve):
            return curve, True
    return cands[0], False
