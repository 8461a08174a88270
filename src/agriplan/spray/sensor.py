"""The ultrasonic distance sensor that looks up from the nozzle carriage to the canopy.

A reading is the distance to the first echo: the nearest leaf or bunch surface inside the beam's
cone. Where most of the beam's footprint falls on a no-leaf spot the sound passes through and the
sensor returns its maximum range (the paper's "maximum value"); beyond the maximum range it
returns the maximum range too; closer than the minimum range (the blind zone) it returns the
minimum range. Gaussian noise is added to every echo.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from agriplan.errors import InvalidInputError
from agriplan.spray._checks import check_number
from agriplan.spray.canopy import Canopy

__all__ = ["DEFAULT_SAMPLE_PERIOD_S", "UltrasonicSensor"]

DEFAULT_SAMPLE_PERIOD_S = 0.060
"""The paper's sampling interval, seconds."""


@dataclass(frozen=True)
class UltrasonicSensor:
    """An ultrasonic range finder.

    Parameters
    ----------
    sample_period_s : float
        Time between readings, seconds (paper: 60 ms).
    beam_half_angle_rad : float
        Half opening angle of the beam cone, radians (default 8°).
    min_range_m, max_range_m : float
        Blind zone and maximum range, metres (default 0.05 m and 1.0 m).
    noise_sd_m : float
        Standard deviation of the range noise, metres (default 1 mm).
    min_echo_share : float
        Share of the footprint that must be leaf for an echo (default 0.5); below it the sound
        passes through a no-leaf spot and the reading is ``max_range_m``.
    """

    sample_period_s: float = DEFAULT_SAMPLE_PERIOD_S
    beam_half_angle_rad: float = math.radians(8.0)
    min_range_m: float = 0.05
    max_range_m: float = 1.0
    noise_sd_m: float = 0.001
    min_echo_share: float = 0.5

    def __post_init__(self) -> None:
        check_number(
            "sample_period_s",
            self.sample_period_s,
            low=0.0,
            low_open=True,
            hint="seconds, e.g. 0.06",
        )
        check_number(
            "beam_half_angle_rad",
            self.beam_half_angle_rad,
            low=0.0,
            high=math.radians(60.0),
            hint="radians, up to 60°",
        )
        check_number("min_range_m", self.min_range_m, low=0.0, hint="metres")
        check_number("max_range_m", self.max_range_m, low=0.0, low_open=True, hint="metres")
        if self.max_range_m <= self.min_range_m:
            raise InvalidInputError(
                f"max_range_m ({self.max_range_m}) must exceed min_range_m ({self.min_range_m})"
            )
        check_number("noise_sd_m", self.noise_sd_m, low=0.0, hint="metres")
        check_number("min_echo_share", self.min_echo_share, low=0.0, high=1.0, hint="a share 0..1")

    def read(
        self, canopy: Canopy, x_m: float, y_m: float, z_m: float, rng: np.random.Generator
    ) -> float:
        """One reading from a sensor at ``(x_m, y_m, z_m)`` looking straight up, metres."""
        axis_distance = float(canopy.height_at(x_m, y_m)) - z_m
        radius = max(axis_distance, self.min_range_m) * math.tan(self.beam_half_angle_rad)
        reach = math.ceil(radius / canopy.cell_m)
        row, col = (int(v) for v in canopy.index_of(x_m, y_m))
        rows, cols = canopy.height_m.shape
        r0, r1 = max(row - reach, 0), min(row + reach + 1, rows)
        c0, c1 = max(col - reach, 0), min(col + reach + 1, cols)
        dy = canopy.y0_m + canopy.cell_m * np.arange(r0, r1) - y_m
        dx = canopy.x0_m + canopy.cell_m * np.arange(c0, c1) - x_m
        inside = dx[None, :] ** 2 + dy[:, None] ** 2 <= max(radius, 0.5 * canopy.cell_m) ** 2
        if not inside.any():
            inside[min(row - r0, inside.shape[0] - 1), min(col - c0, inside.shape[1] - 1)] = True
        leaf = inside & ~canopy.no_leaf[r0:r1, c0:c1]
        if leaf.sum() < self.min_echo_share * inside.sum() or not leaf.any():
            return self.max_range_m
        nearest = float(canopy.height_m[r0:r1, c0:c1][leaf].min()) - z_m
        if self.noise_sd_m > 0:
            nearest += float(rng.normal(0.0, self.noise_sd_m))
        if nearest >= self.max_range_m:
            return self.max_range_m
        return max(nearest, self.min_range_m)
