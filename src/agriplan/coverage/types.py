"""Value types of the coverage planner: options, tracks, segments, cell plans and plans.

Everything here is a frozen dataclass or a :class:`enum.StrEnum`. Geometry is shapely, in the
planning CRS (metres); headings are radians, counter-clockwise from the +x axis (east).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from functools import cached_property
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, TypeVar

from shapely.geometry import LineString, Point, Polygon

from agriplan.errors import InvalidInputError

if TYPE_CHECKING:
    from agriplan.geo.field import Field
    from agriplan.machine import Machine

__all__ = [
    "DEFAULT_EFFORT_S",
    "EDGE_TYPES",
    "MOP_UP_LABEL",
    "REPRODUCIBLE_SOLUTIONS",
    "ABLine",
    "CellPlan",
    "CoverageMetrics",
    "CoverageOptions",
    "CoveragePlan",
    "Objective",
    "Pose",
    "Remainder",
    "Segment",
    "SegmentKind",
    "Strategy",
    "Track",
    "TrackRole",
    "WorkKind",
    "checked_inputs",
    "parse_enum",
]

E = TypeVar("E", bound=enum.StrEnum)

MOP_UP_LABEL = "mop-up"
"""Label of the work segments of mop-up passes (:mod:`agriplan.coverage.mopup`)."""

EDGE_TYPES = ("p1", "p2", "p3", "p4", "p5", "p6", "p7")
"""The seven edge types of the characteristic-point graph (Taïx et al.).

p1 work a track; p2 pass to the next track; p3 jump to the track after next; p4 jump to any
other track; p5 leave a track for a point inside a T-area; p6 pass to the next track inside a
T-area; p7 pass from one T-area to another.
"""


class WorkKind(enum.StrEnum):
    """Kind of farm work: decides when the headlands (T-areas) are worked.

    ``harvest`` works the headlands first (the machine needs worked ground to turn on),
    ``plough`` works them last (turns would spoil ploughed headland). ``spray`` works them
    first, as sprayers usually do, so the boom is never switched on over turned ground.
    """

    HARVEST = "harvest"
    PLOUGH = "plough"
    SPRAY = "spray"

    @property
    def headlands_first(self) -> bool:
        """Whether the T-areas are worked before the W-area."""
        return self is not WorkKind.PLOUGH


class Objective(enum.StrEnum):
    """What the driving direction and the track order minimise.

    ``manoeuvres``: number of tracks and turns; ``length``: total path length;
    ``nonworking``: distance driven with the tool off.
    """

    MANOEUVRES = "manoeuvres"
    LENGTH = "length"
    NONWORKING = "nonworking"


class SegmentKind(enum.StrEnum):
    """Type of a path segment: tool working, turning between tracks, or transit."""

    WORK = "work"
    TURN = "turn"
    TRANSIT = "transit"


class Remainder(enum.StrEnum):
    """Where the remainder of the W-area width goes when it is not a whole number of tracks.

    ``spread``: all tracks overlap a little (equal spacing below the working width);
    ``shift``: tracks one width apart, the last one shifted onto the far edge.
    """

    SPREAD = "spread"
    SHIFT = "shift"


class Strategy(enum.StrEnum):
    """Which track-ordering strategy produced the route."""

    EXACT = "exact"
    ORTOOLS = "ortools"
    GEOMETRIC = "geometric"
    BOUSTROPHEDON = "boustrophedon"
    SHUTTLE = "shuttle"
    """A strip too narrow to turn in, worked in and back out (:mod:`agriplan.coverage.shuttle`)."""
    STRIP = "strip"
    """A strip too narrow to turn in, worked along its length (:mod:`agriplan.coverage.strip`)."""


class TrackRole(enum.StrEnum):
    """Where a track lies: in the working area or in a T-area (headland)."""

    WORKING = "working"
    HEADLAND = "headland"


def parse_enum(kind: type[E], value: object, what: str) -> E:
    """Turn a string (or enum member) into ``kind``; an unknown value lists the valid ones."""
    if isinstance(value, kind):
        return value
    try:
        return kind(str(value).strip().lower())
    except ValueError:
        valid = ", ".join(m.value for m in kind)
        raise InvalidInputError(f"unknown {what} {value!r}: choose one of {valid}") from None


@dataclass(frozen=True)
class Pose:
    """A position and heading: metres, radians counter-clockwise from east."""

    x: float
    y: float
    heading: float

    @property
    def xy(self) -> tuple[float, float]:
        return (self.x, self.y)


@dataclass(frozen=True)
class ABLine:
    """A guidance line: a point on it and its heading (radians, counter-clockwise from east).

    Build it from two points with :meth:`from_points`.
    """

    x: float
    y: float
    heading: float

    @classmethod
    def from_points(cls, a: tuple[float, float], b: tuple[float, float]) -> ABLine:
        if not all(math.isfinite(float(v)) for v in (*a, *b)):
            raise InvalidInputError(
                f"the AB line's points {a} and {b} must be finite coordinates in the planning CRS"
            )
        dx, dy = b[0] - a[0], b[1] - a[1]
        if math.hypot(dx, dy) < 1e-9:
            raise InvalidInputError(
                f"the AB line's two points {a} and {b} coincide: give two distinct points"
            )
        return cls(float(a[0]), float(a[1]), math.atan2(dy, dx))


DEFAULT_EFFORT_S = 1.7
"""Planning time a field planned in cells aims at by default, seconds: the plan is then completed
and checked, so the hardest register parcels finish in about 2 s."""
REPRODUCIBLE_SOLUTIONS = 50
"""Solutions after which an OR-Tools search stops when the plan has no deadlines."""


@dataclass(frozen=True)
class CoverageOptions:
    """Options of the coverage planner (all SI: metres, radians, seconds).

    Parameters
    ----------
    headland_passes : int or None
        Number of headland passes (T-area width in track widths); None chooses the fewest
        that let the turns fit inside the field.
    headland_all_around : bool or None
        True: headland passes along every edge (closed rings); False: T-areas only where the
        tracks end; None (default): whichever is cheaper in the objective.
    work : WorkKind
        Kind of farm work (decides whether T-areas are worked first or last).
    objective : Objective
        What the direction search and the track order minimise.
    angle_rad : float or None
        Fixed driving direction, radians counter-clockwise from east (mod pi).
    edge : int or None
        Fixed direction: parallel to boundary edge ``edge`` (edge i runs from exterior vertex i
        to i+1 of the boundary as given).
    ab_line : ABLine or None
        Fixed guidance line: tracks parallel to it and aligned on it.
    entry, exit : tuple or Polygon or None
        Entry and exit point (x, y) or area (I-area, O-area) in the planning CRS.
    edge_costs : mapping str -> float
        Overrides of the graph edge costs by type ``p1``..``p7`` (in the objective's units:
        metres for ``length``/``nonworking``, manoeuvres for ``manoeuvres``). ``p2``, ``p3`` and
        ``p4`` replace the cost of every move between W-area tracks of that type and ``p5``
        the cost of entering (harvest, spray) or leaving (plough) the W-area from a T-area.
        ``p1`` (working a track), ``p6`` and ``p7`` (moves inside and between T-areas, which
        are worked pass after pass) do not change the order: they are accepted for
        completeness and only add a constant.
    remainder : Remainder
        Spread or shift the remainder of the W-area width.
    ordering_time_limit_s : float
        Time limit of the OR-Tools search for large instances, seconds.
    exact_max_tracks : int
        Largest number of W-area tracks solved exactly (Held-Karp dynamic programme).
    waypoint_spacing_m : float
        Default spacing of exported waypoints, metres.
    angle_samples : int
        Number of angles of the continuous direction scan over [0, pi).
    ordering : Strategy or None
        Force one track-ordering strategy (``boustrophedon`` gives the plain baseline order);
        None runs the exact or OR-Tools search and the geometric strategy and keeps the cheaper.
    allow_outside : bool
        Keep the turns of the single-cell plan even where the implement sweeps outside the
        field boundary (no turn fits there). By default those are driven as safe transits
        (the multi-cell planner), and a field where that fails too raises
        :class:`~agriplan.errors.InfeasiblePlanError` saying what would make it plannable.
    overlap_weight : float
        In the direction search under the ``length`` and ``nonworking`` objectives, what one
        metre of working over ground already worked (overlap) costs, in metres of driving
        (0 ignores overlap; the default 2 counts the driving and the seed or chemical).
    square_corners : bool
        A machine that may reverse works the headland corners square (straight into the
        corner, reverse, round the corner with the tool lifted, reverse down the next side)
        instead of rounding them with the turning radius; ignored for forward-only machines.
    effort_s : float or None
        Planning time aimed at on a field planned in cells, seconds: its fall-backs and the
        mending of sharp corners stop in time for it (a large field may take longer), so the
        plan of a hard field can differ a little from run to run on a loaded machine. None
        plans without deadlines: every fall-back runs, the OR-Tools searches stop after a set
        number of solutions instead of a time, and a field gets the same plan on every run
        (slower on hard fields).
    end_overlap : float
        Where a track meets the headland obliquely, the share of its end that reaches over
        the headland's edge, as section control's overlap setting: 1 (default) ends the track
        where its far corner meets the headland and leaves no gap; 0.5 ends it at its centre
        line (small gaps and overlaps alike); 0 ends it where its near corner does and works
        no ground twice there (small gaps instead).
    mop_up : bool or None
        Work the larger gaps a route leaves (wedges between cells, corners of odd parts) with
        straight passes after it, where the machine reaches them and can drive on after
        (:mod:`agriplan.coverage.mopup`). None (default): on plans of several cells only (a
        plan of one cell leaves crescents at its corners, worth little per metre driven: on
        the 37 near-convex parcels +0.15 % coverage for +48 % non-working length); True: on
        every plan; False: never.
    """

    headland_passes: int | None = None
    headland_all_around: bool | None = None
    work: WorkKind = WorkKind.HARVEST
    objective: Objective = Objective.NONWORKING
    angle_rad: float | None = None
    edge: int | None = None
    ab_line: ABLine | None = None
    entry: tuple[float, float] | Polygon | None = None
    exit: tuple[float, float] | Polygon | None = None
    edge_costs: Mapping[str, float] = field(default_factory=dict)
    remainder: Remainder = Remainder.SHIFT
    ordering_time_limit_s: float = 0.05
    exact_max_tracks: int = 13
    waypoint_spacing_m: float = 1.0
    angle_samples: int = 90
    ordering: Strategy | None = None
    allow_outside: bool = False
    overlap_weight: float = 2.0
    square_corners: bool = True
    effort_s: float | None = DEFAULT_EFFORT_S
    end_overlap: float = 1.0
    mop_up: bool | None = None

    def __reduce__(self) -> tuple[type[CoverageOptions], tuple[object, ...]]:
        """Pickled with the edge costs as a plain dict (a read-only view is not picklable), so
        that the options reach worker processes; unpickling checks them again."""
        values = tuple(
            dict(self.edge_costs) if f.name == "edge_costs" else getattr(self, f.name)
            for f in fields(self)
        )
        return (type(self), values)

    @property
    def solution_limit(self) -> int | None:
        """Solutions after which the OR-Tools searches stop: None (they stop at their time
        limit) unless the plan has no deadlines (``effort_s`` None)."""
        return REPRODUCIBLE_SOLUTIONS if self.effort_s is None else None

    def __post_init__(self) -> None:
        object.__setattr__(self, "work", parse_enum(WorkKind, self.work, "work kind"))
        object.__setattr__(self, "objective", parse_enum(Objective, self.objective, "objective"))
        object.__setattr__(self, "remainder", parse_enum(Remainder, self.remainder, "remainder"))
        if self.headland_passes is not None:
            if isinstance(self.headland_passes, bool) or not isinstance(self.headland_passes, int):
                raise InvalidInputError(
                    f"headland_passes must be a whole number, got {self.headland_passes!r}"
                )
            if not 0 <= self.headland_passes <= 50:
                raise InvalidInputError(
                    f"headland_passes must be between 0 and 50, got {self.headland_passes}"
                )
        fixed = [n for n in ("angle_rad", "edge", "ab_line") if getattr(self, n) is not None]
        if len(fixed) > 1:
            raise InvalidInputError(f"give at most one of angle, edge and AB line, got {fixed}")
        if self.angle_rad is not None and not math.isfinite(self.angle_rad):
            raise InvalidInputError(f"angle must be a finite number, got {self.angle_rad!r}")
        if self.edge is not None and (
            isinstance(self.edge, bool) or not isinstance(self.edge, int)
        ):
            raise InvalidInputError(
                f"edge must be a whole number (an edge index), got {self.edge!r}"
            )
        costs = dict(self.edge_costs)
        bad = sorted(set(costs) - set(EDGE_TYPES))
        if bad:
            raise InvalidInputError(
                f"unknown edge types {bad}: valid ones are {', '.join(EDGE_TYPES)}"
            )
        for key, value in costs.items():
            if not isinstance(value, int | float) or not math.isfinite(value) or value < 0:
                raise InvalidInputError(f"edge cost {key} must be a number >= 0, got {value!r}")
        object.__setattr__(self, "edge_costs", MappingProxyType(costs))
        for name in ("entry", "exit"):
            value = getattr(self, name)
            if value is None or isinstance(value, Polygon):
                continue
            try:
                x, y = (float(v) for v in value)  # type: ignore[union-attr]
            except (TypeError, ValueError):
                raise InvalidInputError(
                    f"{name} must be a point (x, y) or a polygon, got {value!r}"
                ) from None
            object.__setattr__(self, name, (x, y))
        if self.effort_s is not None and not (
            isinstance(self.effort_s, int | float)
            and math.isfinite(self.effort_s)
            and self.effort_s > 0
        ):
            raise InvalidInputError(
                f"effort_s must be a number of seconds > 0, or None to plan without deadlines, "
                f"got {self.effort_s!r}"
            )
        share = self.end_overlap
        if isinstance(share, bool) or not (isinstance(share, int | float) and 0 <= share <= 1):
            raise InvalidInputError(
                f"end_overlap must be a share between 0 and 1 (1 leaves no gap at the track "
                f"ends, 0 no overlap), got {self.end_overlap!r}"
            )
        if self.mop_up is not None and not isinstance(self.mop_up, bool):
            raise InvalidInputError(
                f"mop_up must be true, false or None (plans of several cells), got {self.mop_up!r}"
            )
        if not (math.isfinite(self.ordering_time_limit_s) and self.ordering_time_limit_s > 0):
            raise InvalidInputError(
                f"ordering_time_limit_s must be > 0 seconds, got {self.ordering_time_limit_s!r}"
            )
        if not (math.isfinite(self.waypoint_spacing_m) and self.waypoint_spacing_m > 0):
            raise InvalidInputError(
                f"waypoint spacing must be > 0 metres, got {self.waypoint_spacing_m!r}"
            )
        if not 1 <= self.exact_max_tracks <= 16:
            raise InvalidInputError(
                f"exact_max_tracks must be between 1 and 16, got {self.exact_max_tracks}"
            )
        if self.ordering is not None:
            object.__setattr__(self, "ordering", parse_enum(Strategy, self.ordering, "ordering"))
            if self.ordering in (Strategy.SHUTTLE, Strategy.STRIP):
                raise InvalidInputError(
                    f"ordering '{self.ordering.value}' is not a track order (the planner uses it "
                    "by itself for strips too narrow to turn in): use exact, ortools, geometric "
                    "or boustrophedon"
                )
        if not isinstance(self.allow_outside, bool):
            raise InvalidInputError(
                f"allow_outside must be true or false, got {self.allow_outside!r}"
            )
        if (
            isinstance(self.overlap_weight, bool)
            or not isinstance(self.overlap_weight, int | float)
            or not 0.0 <= self.overlap_weight <= 100.0
        ):
            raise InvalidInputError(
                f"overlap_weight must be a number between 0 and 100, got {self.overlap_weight!r}"
            )
        if not isinstance(self.square_corners, bool):
            raise InvalidInputError(
                f"square_corners must be true or false, got {self.square_corners!r}"
            )
        if not 4 <= self.angle_samples <= 3600:
            raise InvalidInputError(
                f"angle_samples must be between 4 and 3600, got {self.angle_samples}"
            )


@dataclass(frozen=True)
class Track:
    """A straight pass to be worked, in the planning CRS.

    ``index`` counts the W-area tracks across the field (0 = first external track); headland
    passes carry ``role=HEADLAND``, their pass number in ``index`` and their T-area in ``area``.
    """

    line: LineString
    index: int
    role: TrackRole = TrackRole.WORKING
    area: int = 0

    @property
    def length_m(self) -> float:
        return float(self.line.length)


@dataclass(frozen=True)
class Segment:
    """A piece of the continuous path.

    Attributes
    ----------
    kind : SegmentKind
        work, turn or transit.
    geometry : shapely.LineString
        Path of the machine's reference point, metres.
    start_heading, end_heading : float
        Heading of travel at both ends, radians (the direction the machine faces; for a
        reversing segment the machine moves opposite to it).
    tool_on : bool
        Whether the implement works along the segment.
    reverse : bool
        Whether the machine drives backwards along the segment.
    track : int or None
        Index (into the plan's tracks) of the track a work segment works.
    label : str
        Turn type (``u``, ``omega``, ``fishtail``, ``dubins:LSL``, ``reeds-shepp``...) or "".
    """

    kind: SegmentKind
    geometry: LineString
    start_heading: float
    end_heading: float
    tool_on: bool
    reverse: bool = False
    track: int | None = None
    label: str = ""

    @property
    def length_m(self) -> float:
        return float(self.geometry.length)

    @property
    def start(self) -> Pose:
        x, y = self.geometry.coords[0][:2]
        return Pose(x, y, self.start_heading)

    @property
    def end(self) -> Pose:
        x, y = self.geometry.coords[-1][:2]
        return Pose(x, y, self.end_heading)


@dataclass(frozen=True)
class CellPlan:
    """The plan of one cell: its headlands, tracks and ordered segments.

    ``strategy`` names the ordering strategy that won and ``cost`` its cost (objective units).
    ``strategy_costs`` holds the cost every strategy reached.
    """

    cell: Polygon
    headlands: tuple[Polygon, ...]
    tracks: tuple[Track, ...]
    segments: tuple[Segment, ...]
    start: Pose
    end: Pose
    strategy: Strategy
    cost: float
    angle_rad: float
    headland_passes: int
    strategy_costs: Mapping[str, float] = field(default_factory=dict)
    working_area: Polygon | None = None


@dataclass(frozen=True)
class CoverageMetrics:
    """Figures of a coverage plan. Areas m², lengths m, times s."""

    field_area_m2: float
    covered_area_m2: float
    coverage_ratio: float
    overlap_area_m2: float
    outside_area_m2: float
    working_length_m: float
    nonworking_length_m: float
    total_length_m: float
    turns: int
    tracks: int
    estimated_time_s: float
    planning_time_s: float = 0.0
    strategy: str = ""
    sharp_corners: int = 0
    """Places where the path turns faster than the turning radius allows
    (:mod:`agriplan.coverage.drivable`): the machine would have to stop and turn there."""
    mop_up_passes: int = 0
    """Passes over the gaps the route left (:mod:`agriplan.coverage.mopup`)."""

    def as_dict(self) -> dict[str, Any]:
        from dataclasses import asdict

        return asdict(self)


@dataclass(frozen=True)
class CoveragePlan:
    """A complete coverage plan of a field.

    ``cells`` are the polygons planned one by one (one for a single-cell field); ``segments``
    the continuous path in order; ``strategy`` the ordering strategy that won (per cell,
    joined with ``+`` when cells differ).
    """

    field: Field
    machine: Machine
    options: CoverageOptions
    cells: tuple[Polygon, ...]
    headlands: tuple[Polygon, ...]
    tracks: tuple[Track, ...]
    segments: tuple[Segment, ...]
    metrics: CoverageMetrics
    strategy: str
    angle_rad: float = 0.0
    cell_plans: tuple[CellPlan, ...] = ()

    @cached_property
    def unworked(self) -> tuple[Polygon, ...]:
        """The parts of the field the route leaves unworked, largest first
        (:func:`agriplan.coverage.metrics.unworked_area`), worked out once per plan."""
        from agriplan.coverage.metrics import unworked_area

        return tuple(unworked_area(self.field, self.machine, self.segments))

    @property
    def start(self) -> Point:
        return Point(self.segments[0].geometry.coords[0]) if self.segments else Point()

    @property
    def end(self) -> Point:
        return Point(self.segments[-1].geometry.coords[-1]) if self.segments else Point()


def checked_inputs(
    field: object, machine: object, options: object = None
) -> tuple[Field, Machine, CoverageOptions]:
    """The field, machine and options of a planner call, checked (None options: defaults)."""
    from agriplan.geo.field import Field
    from agriplan.machine import Machine

    if not isinstance(field, Field):
        raise InvalidInputError(f"field must be an agriplan Field, got {type(field).__name__}")
    if not isinstance(machine, Machine):
        raise InvalidInputError(
            f"machine must be an agriplan Machine, got {type(machine).__name__}"
        )
    if options is None:
        return field, machine, CoverageOptions()
    if not isinstance(options, CoverageOptions):
        raise InvalidInputError(f"options must be CoverageOptions, got {type(options).__name__}")
    return field, machine, options
