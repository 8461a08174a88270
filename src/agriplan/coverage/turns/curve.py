"""Paths made of circular arcs of one radius and straight lines: the common form of every turn.

A :class:`Curve` starts at a pose and chains primitives ``(steer, length)``: ``steer`` is +1
(left arc), -1 (right arc) or 0 (straight); ``length`` is signed, metres (negative = driving
backwards). Curvature is 0 or 1/R by construction.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import numpy.typing as npt
from numba import njit

from agriplan.coverage.types import Pose
from agriplan.errors import InvalidInputError

__all__ = [
    "Curve",
    "Primitive",
    "advance",
    "advance_compiled",
    "mod2pi",
    "mod2pi_compiled",
    "pose_pair",
    "wrap_angle",
]

TWO_PI = 2.0 * math.pi

Primitive = tuple[int, float]
"""(steer, signed length in metres): steer +1 left, -1 right, 0 straight."""


def mod2pi(angle: float) -> float:
    """Angle in [0, 2 pi)."""
    value = math.fmod(angle, TWO_PI)
    return value + TWO_PI if value < 0 else value


@njit(cache=True, inline="always")
def mod2pi_compiled(angle: float) -> float:
    """:func:`mod2pi` for compiled code (numba has no ``math.fmod``)."""
    value = np.fmod(angle, TWO_PI)
    return value + TWO_PI if value < 0 else value


def pose_pair(start: Pose, goal: Pose, radius: float) -> tuple[float, ...]:
    """``start``, ``goal`` and the radius as the seven floats compiled solvers take."""
    return (
        float(start.x),
        float(start.y),
        float(start.heading),
        float(goal.x),
        float(goal.y),
        float(goal.heading),
        float(radius),
    )


def wrap_angle(angle: float) -> float:
    """Angle in (-pi, pi]."""
    value = mod2pi(angle + math.pi) - math.pi
    return math.pi if value == -math.pi else value


def advance(pose: Pose, steer: int, length: float, radius: float) -> Pose:
    """The pose after driving one primitive from ``pose`` (closed form)."""
    x, y, th = pose.x, pose.y, pose.heading
    if steer == 0 or radius <= 0:
        if steer != 0:  # turning on the spot
            return Pose(x, y, th + steer * length)
        return Pose(x + length * math.cos(th), y + length * math.sin(th), th)
    th2 = th + steer * length / radius
    return Pose(
        x + steer * radius * (math.sin(th2) - math.sin(th)),
        y - steer * radius * (math.cos(th2) - math.cos(th)),
        th2,
    )


@dataclass(frozen=True)
class Curve:
    """A chain of arcs (radius ``radius_m``) and straights from ``start``.

    Attributes
    ----------
    start : Pose
        Start pose (metres, radians).
    radius_m : float
        Radius of every arc, metres.
    primitives : tuple of (int, float)
        (steer, signed length in metres) pieces.
    label : str
        Name of the manoeuvre (``u``, ``omega``, ``fishtail``, ``dubins:LSL``, ...).
    """

    start: Pose
    radius_m: float
    primitives: tuple[Primitive, ...]
    label: str = ""

    @property
    def length_m(self) -> float:
        """Length driven, metres (reverse pieces count positive)."""
        return float(sum(abs(length) for _, length in self.primitives))

    @property
    def reverse_length_m(self) -> float:
        return float(sum(-length for _, length in self.primitives if length < 0))

    @property
    def gear_changes(self) -> int:
        signs = [1 if length > 0 else -1 for _, length in self.primitives if abs(length) > 1e-9]
        return sum(1 for a, b in itertools.pairwise(signs) if a != b)

    @property
    def end(self) -> Pose:
        pose = self.start
        for steer, length in self.primitives:
            pose = advance(pose, steer, length, self.radius_m)
        return pose

    def pieces(self) -> list[tuple[bool, tuple[Primitive, ...]]]:
        """Split into runs of one driving direction: [(reverse, primitives), ...]."""
        runs: list[tuple[bool, list[Primitive]]] = []
        for prim in self.primitives:
            if abs(prim[1]) <= 1e-9:
                continue
            rev = prim[1] < 0
            if runs and runs[-1][0] == rev:
                runs[-1][1].append(prim)
            else:
                runs.append((rev, [prim]))
        return [(rev, tuple(p)) for rev, p in runs]

    def sample(self, step_m: float = 0.5) -> npt.NDArray[np.float64]:
        """Points along the curve every ~``step_m`` metres: array (N, 3) of x, y, heading."""
        _check_step(step_m)
        steers, lengths = self._arrays
        s = self.start
        return _sample(
            float(s.x),
            float(s.y),
            float(s.heading),
            steers,
            lengths,
            float(self.radius_m),
            float(step_m),
        )

    def marks(self) -> npt.NDArray[np.float64]:
        """The middle and the end of every primitive: array (2 * primitives, 3) of x, y,
        heading (a coarse check that rejects most manoeuvres that do not fit)."""
        steers, lengths = self._arrays
        s = self.start
        return _marks(
            float(s.x), float(s.y), float(s.heading), steers, lengths, float(self.radius_m)
        )

    @cached_property
    def _arrays(self) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.float64]]:
        steers = np.array([p[0] for p in self.primitives], dtype=np.int64)
        lengths = np.array([p[1] for p in self.primitives], dtype=np.float64)
        return steers, lengths


def sample_primitives(
    start: Pose, primitives: tuple[Primitive, ...], radius: float, step_m: float
) -> npt.NDArray[np.float64]:
    """Sample a chain of primitives; returns (N, 3) x, y, heading (radians).

    Each primitive of length L is cut into ``ceil(|L| / step_m)`` equal pieces (at least one);
    the points are its piece ends, after the start pose.
    """
    return Curve(start, radius, tuple(primitives)).sample(step_m)


def _check_step(step_m: float) -> None:
    if not (step_m > 0 and math.isfinite(step_m)):
        raise InvalidInputError(f"the sampling step must be a length > 0 metres, got {step_m!r}")


@njit(cache=True)
def _sample(
    x: float,
    y: float,
    th: float,
    steers: npt.NDArray[np.int64],
    lengths: npt.NDArray[np.float64],
    radius: float,
    step: float,
) -> npt.NDArray[np.float64]:
    """Compiled loop of :func:`sample_primitives` (the formulas of :func:`advance`)."""
    counts = np.zeros(len(lengths), dtype=np.int64)
    total = 1
    for k in range(len(lengths)):
        if abs(lengths[k]) > 1e-12:
            counts[k] = max(1, math.ceil(abs(lengths[k]) / step))
            total += counts[k]
    out = np.empty((total, 3))
    out[0, 0], out[0, 1], out[0, 2] = x, y, th
    row = 1
    for k in range(len(lengths)):
        n = counts[k]
        if n == 0:
            continue
        length, steer = lengths[k], steers[k]
        piece = length / n
        for i in range(1, n + 1):
            _pose_into(out, row, x, y, th, steer, length if i == n else i * piece, radius)
            row += 1
        x, y, th = out[row - 1, 0], out[row - 1, 1], out[row - 1, 2]
    return out


@njit(cache=True)
def _marks(
    x: float,
    y: float,
    th: float,
    steers: npt.NDArray[np.int64],
    lengths: npt.NDArray[np.float64],
    radius: float,
) -> npt.NDArray[np.float64]:
    """Compiled: the middle and end pose of every primitive (the formulas of :func:`advance`)."""
    out = np.empty((2 * len(lengths), 3))
    for k in range(len(lengths)):
        steer, length = steers[k], lengths[k]
        _pose_into(out, 2 * k, x, y, th, steer, 0.5 * length, radius)
        _pose_into(out, 2 * k + 1, x, y, th, steer, length, radius)
        x, y, th = out[2 * k + 1, 0], out[2 * k + 1, 1], out[2 * k + 1, 2]
    return out


@njit(cache=True, inline="always")
def _pose_into(
    out: npt.NDArray[np.float64],
    row: int,
    x: float,
    y: float,
    th: float,
    steer: int,
    s: float,
    radius: float,
) -> None:
    """``out[row]`` = the pose ``s`` metres along a primitive from (x, y, th)."""
    out[row, 0], out[row, 1], out[row, 2] = advance_compiled(x, y, th, steer, s, radius)


@njit(cache=True, inline="always")
def advance_compiled(
    x: float, y: float, th: float, steer: int, s: float, radius: float
) -> tuple[float, float, float]:
    """:func:`advance` for compiled code: the pose ``s`` metres along a primitive from
    (x, y, th)."""
    if steer == 0 or radius <= 0:
        if steer != 0:  # turning on the spot
            return x, y, th + steer * s
        return x + s * math.cos(th), y + s * math.sin(th), th
    th2 = th + steer * s / radius
    return (
        x + steer * radius * (math.sin(th2) - math.sin(th)),
        y - steer * radius * (math.cos(th2) - math.cos(th)),
        th2,
    )
