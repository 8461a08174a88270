"""The paper's experiments: robot against person on a flat paper, and canopy following.

* :func:`spray_card` / :func:`compare_operators`: one unit area sprayed at 300 mm and 200 mm/s by
  the robot and by a person; the camera image of the paper in the middle of the unit, its ASM,
  IDM and CON and the grey-level profile across the lines (Table 2 and Fig. 9).
* :func:`canopy_following`: the follower over one canopy at 50, 100 and 200 mm/s (Fig. 11).
* :func:`spray_units`: the robot spraying unit after unit along the row, one :class:`UnitSpray`
  per stop with what an application record needs (time, the sprayed polygon in the local frame,
  the volume).
* :func:`run_spray_experiment`: all three, from one seed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
import shapely

from agriplan.errors import InvalidInputError
from agriplan.spray._checks import check_int, check_number
from agriplan.spray.canopy import Canopy, CanopyParams, generate_canopy
from agriplan.spray.course import (
    DEFAULT_LINE_SPACING_M,
    DEFAULT_NOZZLE_SPEED_MPS,
    UnitArea,
    raster_course,
    units_along_row,
)
from agriplan.spray.deposit import DepositGrid, Nozzle, deposit_on_grid, render_card
from agriplan.spray.follower import (
    PAPER_SPEEDS_MPS,
    FollowerSettings,
    FollowResult,
    follow_canopy,
)
from agriplan.spray.operator import (
    DEFAULT_FLOW_L_PER_MIN,
    PERSON_OPERATOR,
    ROBOT_OPERATOR,
    NozzleTrack,
    OperatorModel,
    drive_course,
)
from agriplan.spray.uniformity import UniformityReport, analyse_uniformity, grey_profile

__all__ = [
    "EXPERIMENT_CANOPY",
    "PAPER_READINGS_PER_STEP",
    "CardResult",
    "CardSettings",
    "FollowingExperiment",
    "SeedFinding",
    "SprayExperiment",
    "UnitSpray",
    "canopy_following",
    "compare_operators",
    "run_spray_experiment",
    "seed_findings",
    "spray_card",
    "spray_units",
]

EXPERIMENT_CANOPY = CanopyParams(length_m=2.0, width_m=0.3, bunches_per_m2=6.0)
"""The canopy of the following experiment: 2 m of trellis with bunches (the paper's Fig. 10)."""


@dataclass(frozen=True)
class CardSettings:
    """The uniformity test: a unit area sprayed on flat white paper.

    Parameters
    ----------
    distance_m : float
        Nozzle-paper distance, metres (paper: 0.30).
    speed_mps : float
        Nozzle speed, m/s (paper: 0.20).
    line_spacing_m : float
        Distance between raster lines, metres.
    flow_l_per_min : float
        Nozzle flow, L/min.
    nozzle : Nozzle
        Footprint (default a 60° hollow cone).
    unit : UnitArea
        The sprayed area (default 1.5 m × 1.0 m at the origin).
    view_m : float
        Side of the square the camera sees in the middle of the unit, metres (default 0.6).
    cell_m : float
        Deposit grid cell, metres (default 7.5 mm; the footprint's finest feature, the ring's
        width, is about 26 mm).
    dt_s : float
        Time step of the nozzle track, seconds (default 30 ms, 6 mm of travel).
    size_px : int
        Camera image side, pixels (paper: 256).
    droplet_diameter_m : float or None
        Droplet size of the grain, metres.
    camera_blur_px : float
        Camera blur, pixels.
    """

    distance_m: float = 0.30
    speed_mps: float = DEFAULT_NOZZLE_SPEED_MPS
    line_spacing_m: float = DEFAULT_LINE_SPACING_M
    flow_l_per_min: float = DEFAULT_FLOW_L_PER_MIN
    nozzle: Nozzle = field(default_factory=Nozzle)
    unit: UnitArea = field(default_factory=lambda: UnitArea(0.0, 0.0))
    view_m: float = 0.6
    cell_m: float = 0.0075
    dt_s: float = 0.03
    size_px: int = 256
    droplet_diameter_m: float | None = 150e-6
    camera_blur_px: float = 1.0

    def __post_init__(self) -> None:
        check_number("view_m", self.view_m, low=0.0, low_open=True, hint="metres")
        if self.view_m > min(self.unit.length_m, self.unit.width_m):
            raise InvalidInputError(
                f"the camera view ({self.view_m} m) is larger than the unit area "
                f"({self.unit.length_m} × {self.unit.width_m} m); lower view_m"
            )

    @property
    def view(self) -> tuple[float, float, float, float]:
        """``(min_x, min_y, max_x, max_y)`` the camera sees, metres."""
        x0, y0, x1, y1 = self.unit.bounds
        cx, cy, half = (x0 + x1) / 2.0, (y0 + y1) / 2.0, self.view_m / 2.0
        return cx - half, cy - half, cx + half, cy + half

    @property
    def nominal_rate_l_per_m2(self) -> float:
        """Mean deposit of a perfect pass: flow / (speed × line spacing), L/m²."""
        return self.flow_l_per_min / 60.0 / (self.speed_mps * self.line_spacing_m)


@dataclass(frozen=True, eq=False)
class CardResult:
    """One sprayed paper and its analysis.

    Attributes
    ----------
    operator : str
    track : NozzleTrack
    deposit : DepositGrid
        Deposit over the camera view, L/m².
    image : numpy.ndarray of uint8, shape (size_px, size_px, 3)
    report : UniformityReport
    profile : numpy.ndarray of float64, shape (size_px,)
        Grey levels across the lines through the image centre (Fig. 9).
    """

    operator: str
    track: NozzleTrack
    deposit: DepositGrid
    image: npt.NDArray[np.uint8]
    report: UniformityReport
    profile: npt.NDArray[np.float64]


def _seeds(seed: int, count: int) -> list[int]:
    children = np.random.SeedSequence(check_int("seed", seed, low=0)).spawn(count)
    return [int(c.generate_state(1)[0]) for c in children]


def spray_card(
    operator: OperatorModel, settings: CardSettings | None = None, *, seed: int = 0
) -> CardResult:
    """Spray one unit of flat paper with ``operator`` and analyse the camera image.

    Examples
    --------
    >>> card = spray_card(ROBOT_OPERATOR, seed=1)
    >>> card.image.shape, card.image.dtype.name
    ((256, 256, 3), 'uint8')
    """
    s = settings or CardSettings()
    track_seed, grain_seed = _seeds(seed, 2)
    course = raster_course(
        s.unit, line_spacing_m=s.line_spacing_m, speed_mps=s.speed_mps, distance_m=s.distance_m
    )
    track = drive_course(
        course, operator, flow_l_per_min=s.flow_l_per_min, dt_s=s.dt_s, seed=track_seed
    )
    deposit = deposit_on_grid(track, s.nozzle, bounds=s.view, cell_m=s.cell_m)
    image = render_card(
        deposit,
        view=s.view,
        size_px=s.size_px,
        half_dark_l_per_m2=s.nominal_rate_l_per_m2,
        droplet_diameter_m=s.droplet_diameter_m,
        camera_blur_px=s.camera_blur_px,
        seed=grain_seed,
    )
    report = analyse_uniformity(image, source=operator.name)
    return CardResult(operator.name, track, deposit, image, report, grey_profile(image))


def compare_operators(
    settings: CardSettings | None = None,
    *,
    seed: int = 0,
    robot: OperatorModel = ROBOT_OPERATOR,
    person: OperatorModel = PERSON_OPERATOR,
) -> tuple[CardResult, CardResult]:
    """The robot's and the person's card under the same settings (Table 2, Fig. 9)."""
    robot_seed, person_seed = _seeds(seed, 2)
    return spray_card(robot, settings, seed=robot_seed), spray_card(
        person, settings, seed=person_seed
    )


@dataclass(frozen=True, eq=False)
class FollowingExperiment:
    """The follower over one canopy at several speeds.

    Attributes
    ----------
    canopy : Canopy
    y_m : float
        The line followed across the row, metres.
    runs : tuple of FollowResult
        One per speed, in the order given.
    """

    canopy: Canopy
    y_m: float
    runs: tuple[FollowResult, ...]


def _line_through_bunches(canopy: Canopy) -> float:
    """y of the canopy row that dips furthest below its own leaf level in total."""
    heights = canopy.height_m
    dips = np.clip(np.median(heights, axis=1, keepdims=True) - heights, 0.0, None).sum(axis=1)
    return float(canopy.y_m[int(np.argmax(dips))])


def canopy_following(
    canopy: Canopy | None = None,
    *,
    speeds_mps: tuple[float, ...] = PAPER_SPEEDS_MPS,
    y_m: float | None = None,
    settings: FollowerSettings | None = None,
    seed: int = 0,
) -> FollowingExperiment:
    """Follow one canopy line at each speed (the paper's Fig. 11).

    Parameters
    ----------
    canopy : Canopy, optional
        Default :data:`EXPERIMENT_CANOPY` generated from ``seed``.
    speeds_mps : tuple of float
        Nozzle speeds, m/s (default 0.05, 0.10, 0.20).
    y_m : float, optional
        Line across the row; default the one through the most bunches.
    settings : FollowerSettings, optional
        Target distance, S/2 and the rest (default the paper's).
    seed : int
        Seed of the canopy and of the sensor noise (the same noise seed at every speed).
    """
    canopy_seed, noise_seed = _seeds(seed, 2)
    surface = canopy if canopy is not None else generate_canopy(EXPERIMENT_CANOPY, seed=canopy_seed)
    line = _line_through_bunches(surface) if y_m is None else y_m
    runs = tuple(
        follow_canopy(surface, v, y_m=line, settings=settings, seed=noise_seed) for v in speeds_mps
    )
    return FollowingExperiment(surface, line, runs)


@dataclass(frozen=True)
class UnitSpray:
    """What one sprayed unit area puts in an application record.

    Attributes
    ----------
    index : int
        Stop number along the row, from 0.
    start_s, end_s : float
        Start and end of spraying, seconds from the start of the run.
    polygon : shapely.Polygon
        The unit area in the paper's local frame, metres (x along the row, y across).
    volume_l : float
        Spray mix released, litres (flow × valve-open time).
    """

    index: int
    start_s: float
    end_s: float
    polygon: shapely.Polygon
    volume_l: float

    @property
    def area_m2(self) -> float:
        """Sprayed area, m²."""
        return float(self.polygon.area)

    @property
    def water_rate_l_per_ha(self) -> float:
        """Spray mix per hectare of the unit, L/ha."""
        return self.volume_l / (self.area_m2 / 10_000.0)


def spray_units(
    count: int,
    settings: CardSettings | None = None,
    *,
    operator: OperatorModel = ROBOT_OPERATOR,
    gap_m: float = 0.0,
    vehicle_speed_mps: float = 0.3,
    settle_s: float = 2.0,
    seed: int = 0,
) -> tuple[UnitSpray, ...]:
    """Spray ``count`` unit areas along the row, the vehicle moving on between them.

    Parameters
    ----------
    count : int
        Number of stops.
    settings : CardSettings, optional
        Unit size, speed, distance, spacing and flow (the unit's size is taken from
        ``settings.unit``).
    operator : OperatorModel
        Who sprays (default the robot).
    gap_m : float
        Unsprayed gap between units along the row, metres.
    vehicle_speed_mps : float
        Speed of the vehicle between stops, m/s.
    settle_s : float
        Standstill before spraying at each stop (the paper stops to avoid vibration), seconds.
    seed : int

    Returns
    -------
    tuple of UnitSpray
    """
    s = settings or CardSettings()
    speed = check_number("vehicle_speed_mps", vehicle_speed_mps, low=0.0, low_open=True, hint="m/s")
    settle = check_number("settle_s", settle_s, low=0.0, hint="seconds")
    units = units_along_row(count, length_m=s.unit.length_m, width_m=s.unit.width_m, gap_m=gap_m)
    out = []
    clock = 0.0
    for unit, unit_seed in zip(units, _seeds(seed, len(units)), strict=True):
        clock += settle
        course = raster_course(
            unit, line_spacing_m=s.line_spacing_m, speed_mps=s.speed_mps, distance_m=s.distance_m
        )
        track = drive_course(
            course,
            operator,
            flow_l_per_min=s.flow_l_per_min,
            dt_s=s.dt_s,
            t0_s=clock,
            seed=unit_seed,
        )
        end = clock + track.duration_s
        out.append(UnitSpray(unit.index, clock, end, unit.polygon, track.sprayed_l))
        clock = end + (unit.length_m + gap_m) / speed
    return tuple(out)


@dataclass(frozen=True, eq=False)
class SprayExperiment:
    """All of the paper's experiments from one seed."""

    robot: CardResult
    person: CardResult
    following: FollowingExperiment
    units: tuple[UnitSpray, ...]
    seed: int
    settings: CardSettings


def run_spray_experiment(
    *,
    seed: int = 0,
    settings: CardSettings | None = None,
    units: int = 3,
    speeds_mps: tuple[float, ...] = PAPER_SPEEDS_MPS,
    canopy: Canopy | None = None,
) -> SprayExperiment:
    """Robot against person on paper, canopy following at three speeds, and ``units`` unit sprays.

    Examples
    --------
    >>> exp = run_spray_experiment(seed=3, units=1)
    >>> exp.robot.report.asm > exp.person.report.asm
    True
    """
    s = settings or CardSettings()
    card_seed, follow_seed, unit_seed = _seeds(seed, 3)
    robot, person = compare_operators(s, seed=card_seed)
    following = canopy_following(canopy, speeds_mps=speeds_mps, seed=follow_seed)
    sprays = spray_units(units, s, seed=unit_seed)
    return SprayExperiment(robot, person, following, sprays, seed, s)


@dataclass(frozen=True)
class SeedFinding:
    """One of the seed's findings (Ogawa et al., §4), the figure we measured, and whether it
    holds. The seed's Table 2 values did not survive its text, so its findings are the
    comparisons it states."""

    finding: str
    seed: str
    ours: str
    holds: bool


PAPER_READINGS_PER_STEP = {0.05: 20, 0.10: 10, 0.20: 5}
"""The seed's ultrasonic readings per S/2 at 50, 100 and 200 mm/s (60 ms sampling)."""


def seed_findings(result: SprayExperiment) -> list[SeedFinding]:
    """The seed's findings checked on ``result``: the robot's card more uniform than the
    person's (ASM and IDM higher, CON lower), the readings per S/2 at its three speeds, and
    the follower losing the canopy's abrupt shapes at 200 mm/s (its error growing with speed)."""
    robot, person = result.robot.report, result.person.report
    out = [
        SeedFinding(
            f"robot {name} {'higher' if higher else 'lower'} than the person's (Table 2)",
            "robot > person" if higher else "robot < person",
            f"{fmt.format(a)} vs {fmt.format(b)}",
            (a > b) if higher else (a < b),
        )
        for name, a, b, higher, fmt in (
            ("ASM", robot.asm, person.asm, True, "{:.5f}"),
            ("IDM", robot.idm, person.idm, True, "{:.4f}"),
            ("CON", robot.con, person.con, False, "{:.3f}"),
        )
    ]
    runs = sorted(result.following.runs, key=lambda r: r.speed_mps)
    seed_counts = [PAPER_READINGS_PER_STEP.get(round(r.speed_mps, 3)) for r in runs]
    ours_counts = [r.samples_per_step for r in runs]
    speeds = "/".join(f"{1000 * r.speed_mps:.0f}" for r in runs)
    if None not in seed_counts:
        out.append(
            SeedFinding(
                f"readings per S/2 at {speeds} mm/s",
                "/".join(str(c) for c in seed_counts),
                "/".join(str(c) for c in ours_counts),
                seed_counts == ours_counts,
            )
        )
    if len(runs) >= 2:
        rms = [1000 * r.error.rms_m for r in runs]
        out.append(
            SeedFinding(
                f"canopy followed less closely at {1000 * runs[-1].speed_mps:.0f} mm/s (Fig. 11)",
                "misses abrupt large shapes at 200 mm/s",
                "RMS error " + " / ".join(f"{v:.1f}" for v in rms) + f" mm at {speeds} mm/s",
                rms[-1] > rms[0],
            )
        )
    return out
