"""The mission simulator: drive a route leg by leg with D* Lite, return to the dock, resume.

Event-driven and deterministic for a seed. The robot drives each leg along D* Lite's path, one
grid step at a time. Scheduled cost changes happen in the world at their time; the robot learns
of one when it comes within ``sensor_range_m`` of its cells and repairs its plans
(``update_costs`` + ``move_to`` + ``plan``, not a fresh search).

Return policies (:class:`ReturnPolicy`):

``random``
    The seed's: at the start of each charge cycle a seeded draw picks the state of charge at
    which the low-battery signal comes. Nothing stops it coming too late: the robot can strand.
``proactive``
    Before each step, return if finishing the step would leave less energy than the energy to
    the dock from the step's end (D* Lite's cost-to-dock field, kept current) plus the reserve
    and a docking allowance. From the start the robot can always get home.

On return: the shortest path to the dock, the two-IR-sensor docking, recharge, the shortest path
back to exactly the stored point, then on to where the leg was going. At the end: home to the
dock. A route that cannot be finished (an unreachable leg, or a point farther from the dock
than a full battery allows for the round trip) raises :class:`InfeasiblePlanError` before the
robot starts.
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from agriplan._options import parse_option
from agriplan.errors import InfeasiblePlanError, InvalidInputError, UnreachableError
from agriplan.grid import CostMap, DStarLite, InvalidCellError, cost_to_goal
from agriplan.machine import Machine
from agriplan.mission import _reach
from agriplan.mission.battery import Battery
from agriplan.mission.docking import DockingModel
from agriplan.mission.events import Event, EventKind
from agriplan.mission.recharge import FixedTimeRecharge, RechargeModel
from agriplan.mission.regions import cells_in, check_on_map
from agriplan.mission.results import MissionMetrics, MissionResult, PathSegment, SegmentKind
from agriplan.mission.route import Route
from agriplan.mission.schedule import ScheduledChange

__all__ = [
    "MissionConfig",
    "ReturnPolicy",
    "check_feasible",
    "parse_policy",
    "simulate_mission",
]

SQRT2 = math.sqrt(2.0)
_CHARGE_SAMPLES = 24  # trajectory samples drawn along each recharge (battery figure)


class ReturnPolicy(enum.StrEnum):
    """When the robot heads for the dock."""

    PROACTIVE = "proactive"
    RANDOM = "random"


def parse_policy(value: ReturnPolicy | str) -> ReturnPolicy:
    """Turn ``"proactive"`` / ``"random"`` into a :class:`ReturnPolicy`."""
    return parse_option(ReturnPolicy, value, "return policy")


@dataclass(frozen=True)
class MissionConfig:
    """How a mission is run.

    Attributes
    ----------
    battery : Battery
        Capacity and reserve.
    policy : ReturnPolicy
        ``proactive`` (default) or ``random``.
    recharge : RechargeModel
        Time to recharge at the dock.
    docking : DockingModel
        The two-IR-sensor docking model.
    seed : int
        Seed of every random draw (signal level, sensor noise), >= 0.
    changes : tuple of ScheduledChange
        Cost changes during the mission.
    sensor_range_m : float
        Distance at which the robot notices a changed cell, metres (at least 1.5 cells is used).
    random_signal_fractions : tuple of float
        Range of the state of charge (fractions) the ``random`` policy draws its signal from.
    max_dock_trips : int
        Safety limit on returns; the mission is aborted beyond it.
    """

    battery: Battery
    policy: ReturnPolicy = ReturnPolicy.PROACTIVE
    recharge: RechargeModel = field(default_factory=FixedTimeRecharge)
    docking: DockingModel = field(default_factory=DockingModel)
    seed: int = 0
    changes: tuple[ScheduledChange, ...] = ()
    sensor_range_m: float = 3.0
    random_signal_fractions: tuple[float, float] = (0.1, 0.5)
    max_dock_trips: int = 1000

    def __post_init__(self) -> None:
        if not isinstance(self.battery, Battery):
            raise InvalidInputError(f"battery must be a Battery, got {type(self.battery).__name__}")
        object.__setattr__(self, "policy", parse_policy(self.policy))
        if not (math.isfinite(self.sensor_range_m) and self.sensor_range_m >= 0):
            raise InvalidInputError(
                f"sensor_range_m must be >= 0 metres, got {self.sensor_range_m!r}"
            )
        lo, hi = self.random_signal_fractions
        if not (0 <= lo <= hi <= 1):
            raise InvalidInputError(
                f"random_signal_fractions must satisfy 0 <= low <= high <= 1, got {(lo, hi)!r}"
            )
        if (
            isinstance(self.seed, bool)
            or not isinstance(self.seed, int | np.integer)
            or self.seed < 0
        ):
            raise InvalidInputError(f"seed must be a whole number >= 0, got {self.seed!r}")
        object.__setattr__(self, "changes", tuple(sorted(self.changes, key=lambda c: c.at_s)))


# --------------------------------------------------------------------------- feasibility


def _cells_of(
    costmap: CostMap, route: Route, dock_xy_m: tuple[float, float]
) -> tuple[tuple[int, int], list[tuple[int, int]]]:
    dock = costmap.world_to_cell(*dock_xy_m)
    if not costmap.passable(*dock):
        raise InfeasiblePlanError(
            f"the dock ({dock_xy_m[0]:.2f}, {dock_xy_m[1]:.2f}) m lies "
            f"{'outside the map' if not costmap.in_bounds(*dock) else 'on an impassable cell'}: "
            "move the dock onto open ground"
        )
    targets = []
    for i, (x, y) in enumerate(route.points_m):
        c = costmap.world_to_cell(float(x), float(y))
        if not costmap.passable(*c):
            where = "outside the map" if not costmap.in_bounds(*c) else "on an impassable cell"
            raise InfeasiblePlanError(
                f"route point {i} ({x:.2f}, {y:.2f}) m lies {where} (cell {c}): move it onto "
                "open ground or lower the row inflation"
            )
        targets.append(c)
    return dock, targets


def _energy_per_cost(costmap: CostMap, machine: Machine) -> float:
    """Wh per unit of grid cost, idle power included as a bound (length <= cost / min cost)."""
    cs = costmap.cell_size_m
    idle = machine.idle_power_w / 3600.0 / min(machine.transit_speed_mps, machine.work_speed_mps)
    return cs * (machine.energy_wh_per_m + idle / max(costmap.min_cost, 1e-12))


def check_feasible(
    costmap: CostMap,
    route: Route,
    machine: Machine,
    battery: Battery,
    dock_xy_m: tuple[float, float],
    *,
    docking: DockingModel | None = None,
) -> list[npt.NDArray[np.int64]]:
    """Check before the start that the route can be finished; return the planned leg paths.

    Every leg (dock to the first point, point to point, last point home) must be reachable, and
    from every step of it the robot must be able, on a full battery, to come from the dock, take
    that step and go back to the dock with the reserve and a docking allowance left.

    Raises
    ------
    InfeasiblePlanError
        Naming the unreachable leg or the farthest point and the capacity that would do.
    """
    dock, targets = _cells_of(costmap, route, dock_xy_m)
    legs = []
    stops = [dock, *targets, dock]
    for i in range(len(stops) - 1):
        a, b = stops[i], stops[i + 1]
        if a == b:
            legs.append(np.array([a], dtype=np.int64))
            continue
        try:
            legs.append(DStarLite(costmap, a, b).plan().cells)
        except UnreachableError:
            what = f"route point {i - 1}" if i > 0 else "the dock"
            to = f"route point {i}" if i < len(targets) else "the dock"
            (ax, ay), (bx, by) = costmap.cell_to_world(*a), costmap.cell_to_world(*b)
            raise InfeasiblePlanError(
                f"leg {i} from {what} ({ax:.2f}, {ay:.2f}) m to {to} ({bx:.2f}, {by:.2f}) m "
                "cannot be driven: impassable cells separate them; move the point or clear the map"
            ) from None
    e_cost = _energy_per_cost(costmap, machine)
    to_dock = cost_to_goal(costmap, dock) * e_cost
    from_dock = _reach.cost_from(costmap, dock) * e_cost
    dock_wh = _docking_wh(docking or DockingModel(), machine)
    allowance = battery.reserve_wh + dock_wh
    worst, worst_cell = -math.inf, dock
    cost = costmap.cost
    for path in legs:
        if len(path) < 2:
            continue
        xs, ys = path[:, 0], path[:, 1]
        step_len = np.where((np.diff(xs) != 0) & (np.diff(ys) != 0), SQRT2, 1.0)
        step_wh = step_len * cost[ys[1:], xs[1:]] * e_cost
        need = from_dock[ys[:-1], xs[:-1]] + step_wh + to_dock[ys[1:], xs[1:]]
        k = int(np.argmax(need))
        if need[k] > worst:
            worst, worst_cell = float(need[k]), (int(xs[k]), int(ys[k]))
    if worst + allowance > battery.capacity_wh:
        x, y = costmap.cell_to_world(*worst_cell)
        raise InfeasiblePlanError(
            f"the route passes ({x:.2f}, {y:.2f}) m, a round trip of {worst:.1f} Wh from the dock; "
            f"a full battery of {battery.capacity_wh:.1f} Wh less the reserve and docking "
            f"({allowance:.1f} Wh) cannot reach it and come back: use a battery of at least "
            f"{worst + allowance:.0f} Wh or move the dock closer"
        )
    return legs


def _docking_wh(docking: DockingModel, machine: Machine) -> float:
    """Energy allowance for one docking: twice the nominal manoeuvre (retries, noise)."""
    return 2.0 * (
        docking.nominal_distance_m * machine.energy_wh_per_m
        + machine.idle_power_w * docking.nominal_time_s / 3600.0
    )


# --------------------------------------------------------------------------- simulation


class _Stranded(Exception):
    pass


class _Nav:
    """A D* Lite planner to one goal, repaired in place; a fresh search confirms a failed repair."""

    def __init__(self, known: CostMap, start: tuple[int, int], goal: tuple[int, int]) -> None:
        self.goal = goal
        self.dstar = DStarLite(known, start, goal)

    def update(self, cells: npt.NDArray[np.int64], costs: npt.NDArray[np.float64]) -> None:
        self.dstar.update_costs(cells, costs)

    def plan(self, pos: tuple[int, int], known: CostMap) -> npt.NDArray[np.int64]:
        self.dstar.move_to(pos)
        try:
            return self.dstar.plan().cells
        except UnreachableError:
            # Only a fresh search on the same map may declare the goal unreachable.
            fresh = DStarLite(known, pos, self.goal)
            cells = fresh.plan().cells
            self.dstar = fresh
            return cells


class _Sim:
    """One run's mutable state; built and used only inside :func:`simulate_mission`."""

    def __init__(
        self,
        costmap: CostMap,
        route: Route,
        machine: Machine,
        config: MissionConfig,
        dock: tuple[int, int],
        targets: list[tuple[int, int]],
    ) -> None:
        self.machine = machine
        self.cfg = config
        self.cap = config.battery.capacity_wh
        self.reserve = config.battery.reserve_wh
        self.rng = np.random.default_rng(int(config.seed))
        self.cs = costmap.cell_size_m
        self.origin = costmap.origin_xy_m
        self.world = np.array(costmap.cost, dtype=np.float64)
        self.known = CostMap(costmap.cost, costmap.origin_xy_m, costmap.cell_size_m)
        self.dock = dock
        self.targets = targets
        self.route = route
        self.e_cost = _energy_per_cost(costmap, machine)
        self.dock_wh = _docking_wh(config.docking, machine)
        self.range_cells = max(config.sensor_range_m / self.cs, 1.5)
        self.pending = list(config.changes)  # not yet happened
        self.unseen: list[tuple[str, npt.NDArray[np.int64], npt.NDArray[np.float64]]] = []
        self.t = 0.0
        self.energy = self.cap
        self.pos = dock
        self.leg = -1
        self.events: list[Event] = []
        self.ts: list[float] = [0.0]
        self.xy: list[tuple[float, float]] = [self._xy(dock)]
        self.es: list[float] = [self.cap]
        self.segments: list[PathSegment] = []
        self.seg_cells: list[tuple[int, int]] = []
        self.seg_start_s = 0.0
        self.seg_kind: SegmentKind | None = None
        self.dist = dict.fromkeys(SegmentKind, 0.0)
        self.t_drive = self.t_dock = self.t_charge = 0.0
        self.used = self.charged = 0.0
        self.trips = self.replans = 0
        self.applied = 0
        self.visited = self.skipped = 0
        self.plan_legs: list[float] = []
        self.plan_returns: list[float] = []
        self.dock_attempts = 0
        self.dock_used = 0.0
        self.dock_err = 0.0
        self.min_e = self.cap
        self.progress_since_resume = True
        self.stranded = False
        self.aborted = False
        self.planners: list[_Nav] = []
        self.dock_planner = _Nav(self.known, dock, dock)
        self.to_dock = cost_to_goal(self.known, dock) * self.e_cost
        self.signal = self._draw_signal()

    # -- helpers
    def _xy(self, c: tuple[int, int]) -> tuple[float, float]:
        return (self.origin[0] + (c[0] + 0.5) * self.cs, self.origin[1] + (c[1] + 0.5) * self.cs)

    def _where(self, c: tuple[int, int]) -> str:
        """A cell as its centre in metres, for the event log's details."""
        x, y = self._xy(c)
        return f"({x:.2f}, {y:.2f}) m"

    def _draw_signal(self) -> float:
        lo, hi = self.cfg.random_signal_fractions
        return float(self.rng.uniform(lo, hi)) * self.cap

    def log(self, kind: EventKind, detail: str = "") -> None:
        x, y = self._xy(self.pos)
        self.events.append(
            Event(
                round(self.t, 6),
                x,
                y,
                round(float(100.0 * self.energy / self.cap), 4),
                kind,
                self.leg,
                detail,
            )
        )

    def _sample(self) -> None:
        self.ts.append(self.t)
        self.xy.append(self._xy(self.pos))
        self.es.append(self.energy)

    def _begin(self, kind: SegmentKind) -> None:
        self._end()
        self.seg_kind = kind
        self.seg_cells = [self.pos]
        self.seg_start_s = self.t

    def _end(self) -> None:
        if self.seg_kind is not None and len(self.seg_cells) > 1:
            self.segments.append(
                PathSegment(
                    self.seg_kind,
                    np.asarray(self.seg_cells, np.int64),
                    self.leg,
                    start_s=self.seg_start_s,
                    end_s=self.t,
                )
            )
        self.seg_kind = None
        self.seg_cells = []

    # -- world changes and sensing
    def _happen(self) -> None:
        while self.pending and self.pending[0].at_s <= self.t:
            ch = self.pending.pop(0)
            cm = CostMap(self.world, self.origin, self.cs)
            cells = cells_in(cm, ch.region.geometry)
            # The change spares the dock and the cell the robot stands on (a branch falls
            # beside it, not on it), so the world and the robot's map never disagree there.
            keep = ~((cells[:, 0] == self.pos[0]) & (cells[:, 1] == self.pos[1]))
            keep &= ~((cells[:, 0] == self.dock[0]) & (cells[:, 1] == self.dock[1]))
            cells = cells[keep]
            self.applied += 1
            if len(cells) == 0:
                self.log(
                    EventKind.COST_CHANGE,
                    f"{ch.region.name}: 0 cells (it covers only the dock or the robot's cell)",
                )
                continue
            new = ch.region.apply(self.world, cells)
            self.world[cells[:, 1], cells[:, 0]] = new
            self.unseen.append((ch.region.name, cells, new))
            self.log(EventKind.COST_CHANGE, f"{ch.region.name}: {len(cells)} cells")

    def log_late(self) -> None:
        """Log the scheduled changes the mission ended before, so none vanishes unreported."""
        self._happen()  # those due while the robot docked at the end still happen
        for ch in self.pending:
            self.log(
                EventKind.CHANGE_AFTER_END,
                f"{ch.region.name} at {ch.at_s:.1f} s never happened: the mission ended at "
                f"{self.t:.1f} s",
            )

    def _sense(self) -> bool:
        """Apply the unseen changes within range to the known map and planners."""
        if not self.unseen:
            return False
        px, py = self.pos
        seen = False
        keep = []
        for name, cells, new in self.unseen:
            d2 = (cells[:, 0] - px) ** 2 + (cells[:, 1] - py) ** 2
            if float(d2.min()) > self.range_cells**2:
                keep.append((name, cells, new))
                continue
            mask = ~((cells[:, 0] == px) & (cells[:, 1] == py))
            c, v = cells[mask], new[mask]
            if len(c) == 0:
                continue
            self.known = self.known.with_cells(c, v)
            live = {id(p): p for p in [*self.planners, self.dock_planner]}
            for p in live.values():
                p.update(c, v)
            seen = True
        self.unseen = keep
        if seen:
            self.to_dock = cost_to_goal(self.known, self.dock) * self.e_cost
        return seen

    # -- driving
    def _plan(self, planner: _Nav) -> tuple[npt.NDArray[np.int64], float]:
        t0 = time.perf_counter()
        cells = planner.plan(self.pos, self.known)
        return cells, time.perf_counter() - t0

    def drive(
        self,
        goal: tuple[int, int],
        kind: SegmentKind,
        planner: _Nav | None = None,
        check: bool = False,
    ) -> tuple[str, float]:
        """Drive to ``goal``; return ("arrived" | "return", planning seconds)."""
        if self.pos == goal:
            return "arrived", 0.0
        if planner is None:
            planner = _Nav(self.known, self.pos, goal)
        owned = all(p is not planner for p in self.planners)
        if owned:
            self.planners.append(planner)
        try:
            cells, secs = self._plan(planner)
            self._begin(kind)
            speed = (
                self.machine.work_speed_mps
                if kind is SegmentKind.WORK
                else self.machine.transit_speed_mps
            )
            i = 0
            while self.pos != goal:
                self._happen()
                if self._sense():
                    cells, s2 = self._plan(planner)
                    secs += s2
                    i = 0
                    self.replans += 1
                    left = f"to {self._where(goal)}, {len(cells) - 1} steps left"
                    self.log(EventKind.REPLANNED, left)
                nx, ny = int(cells[i + 1][0]), int(cells[i + 1][1])
                diag = nx != self.pos[0] and ny != self.pos[1]
                length = SQRT2 if diag else 1.0
                c = self.world[ny, nx]
                d_wh = length * c * self.cs * self.machine.energy_wh_per_m
                dt = length * self.cs / speed
                d_wh += self.machine.idle_power_w * dt / 3600.0
                if check and self._should_return((nx, ny), d_wh):
                    self._end()
                    return "return", secs
                self.pos = (nx, ny)
                i += 1
                self.t += dt
                self.t_drive += dt
                self.energy -= d_wh
                self.used += d_wh
                self.dist[kind] += length * self.cs
                self.seg_cells.append(self.pos)
                self.progress_since_resume = self.progress_since_resume or check
                if self.energy < self.min_e:
                    self.min_e = self.energy
                self._sample()
                if self.energy < 0:
                    self.energy = 0.0
                    self.stranded = True
                    self._end()
                    self.log(EventKind.STRANDED, "battery empty")
                    raise _Stranded
            self._end()
            return "arrived", secs
        finally:
            if owned:
                self.planners.remove(planner)

    def _should_return(self, nxt: tuple[int, int], d_wh: float) -> bool:
        if self.cfg.policy is ReturnPolicy.RANDOM:
            return self.energy < self.signal
        after = self.energy - d_wh
        return after < self.to_dock[nxt[1], nxt[0]] + self.reserve + self.dock_wh

    def go_dock(self, kind: SegmentKind) -> None:
        try:
            _, secs = self.drive(self.dock, kind, planner=self.dock_planner)
        except (UnreachableError, InvalidCellError):
            self.stranded = True
            self.log(EventKind.STRANDED, "the dock cannot be reached on the known map")
            raise _Stranded from None
        if kind is SegmentKind.RETURN:
            self.plan_returns.append(secs)
        res = self.cfg.docking.simulate(self.rng)
        self.t += res.time_s
        self.t_dock += res.time_s
        d_wh = (
            res.distance_m * self.machine.energy_wh_per_m
            + self.machine.idle_power_w * res.time_s / 3600.0
        )
        self.energy -= d_wh
        self.used += d_wh
        self.dock_used += d_wh
        self.dock_attempts += res.attempts
        self.dock_err = max(self.dock_err, abs(res.lateral_error_m))
        self._sample()
        self.log(
            EventKind.DOCKED,
            f"lateral error {res.lateral_error_m * 1000:.1f} mm, "
            f"{res.attempts} attempt(s), {res.time_s:.1f} s",
        )
        if self.energy < 0:
            self.energy = 0.0
            self.stranded = True
            self.log(EventKind.STRANDED, "battery empty while docking")
            raise _Stranded

    def recharge(self) -> None:
        dt = float(self.cfg.recharge.time_to_full_s(self.energy, self.cap))
        self.charged += self.cap - self.energy
        curve = getattr(self.cfg.recharge, "energy_after_s", None)
        if curve is not None and dt > 0:
            e0, t0 = self.energy, self.t
            for k in range(1, _CHARGE_SAMPLES):
                self.t = t0 + dt * k / _CHARGE_SAMPLES
                self.energy = float(curve(dt * k / _CHARGE_SAMPLES, e0, self.cap))
                self._sample()
            self.t = t0
        self.t += dt
        self.t_charge += dt
        self.energy = self.cap
        self._sample()
        self.log(EventKind.CHARGED, f"{dt:.0f} s")
        self.signal = self._draw_signal()

    def round_trip(self) -> bool:
        """Low battery at the current cell: dock, recharge, come back. False to abort."""
        stored = self.pos
        self.log(EventKind.LOW_BATTERY, f"stored point {self._where(stored)}")
        if not self.progress_since_resume or self.trips >= self.cfg.max_dock_trips:
            self.aborted = True
            self.log(EventKind.ABORTED, "no progress possible on one charge; going home")
            self.go_dock(SegmentKind.HOME)
            self.recharge()
            return False
        self.trips += 1
        self.go_dock(SegmentKind.RETURN)
        self.recharge()
        try:
            self.drive(stored, SegmentKind.RESUME)
        except (UnreachableError, InvalidCellError):
            gone = f"stored point {self._where(stored)} cannot be reached any more"
            self.log(EventKind.SKIPPED, gone)
            return True
        self.progress_since_resume = False
        self.log(EventKind.RESUMED, f"at stored point {self._where(stored)}")
        return True

    def run(self, progress: Callable[[float], None] | None) -> None:
        self.log(EventKind.MISSION_START, f"{len(self.targets)} route points")
        n = len(self.targets)
        for k, goal in enumerate(self.targets):
            self.leg = k
            kind = SegmentKind.WORK if (k > 0 and self.route.working[k - 1]) else SegmentKind.MOVE
            self.log(EventKind.LEG_START, f"to {self._where(goal)}")
            secs = 0.0
            reached = False
            try:
                planner = _Nav(self.known, self.pos, goal) if self.pos != goal else None
            except InvalidCellError:
                planner = None
                self.skipped += 1
                self.log(EventKind.SKIPPED, f"route point {k} {self._where(goal)} is blocked")
                continue
            if planner is not None:
                self.planners.append(planner)
            try:
                while True:
                    try:
                        status, s = self.drive(goal, kind, planner=planner, check=True)
                    except (UnreachableError, InvalidCellError):  # walled in, or blocked
                        self.skipped += 1
                        where = self._where(goal)
                        self.log(EventKind.SKIPPED, f"route point {k} {where} cannot be reached")
                        break
                    secs += s
                    if status == "arrived":
                        reached = True
                        break
                    if not self.round_trip():
                        break
            finally:
                if planner is not None:
                    self.planners.remove(planner)
            self.plan_legs.append(secs)
            if self.aborted:
                break
            if reached:
                self.visited += 1
                self.log(EventKind.LEG_END, f"at {self._where(goal)}")
            if progress is not None:
                progress((k + 1) / n)
        if not self.aborted:
            self.leg = n
            self.go_dock(SegmentKind.HOME)
        self.log_late()
        self.log(EventKind.MISSION_END, "stranded" if self.stranded else "home")


def simulate_mission(
    costmap: CostMap,
    route: Route,
    machine: Machine,
    config: MissionConfig,
    *,
    dock_xy_m: tuple[float, float] | None = None,
    progress: Callable[[float], None] | None = None,
) -> MissionResult:
    """Run one mission.

    Parameters
    ----------
    costmap : CostMap
        The map at the start (the robot knows it).
    route : Route
        Waypoints in the map's metres.
    machine : Machine
        Speeds (``work_speed_mps`` on working legs, ``transit_speed_mps`` otherwise) and energy.
    config : MissionConfig
        Battery, policy, recharge, docking, seed, scheduled changes.
    dock_xy_m : tuple of float or None
        Dock position, metres; default the route's first point.
    progress : callable or None
        Called with the share of route points done (0..1) after each leg.

    Returns
    -------
    MissionResult

    Raises
    ------
    InfeasiblePlanError
        Before the start, when the route cannot be finished on this map and battery.
    InvalidRegionError
        A scheduled change covers no cell of the map.
    """
    if not isinstance(costmap, CostMap):
        raise InvalidInputError(f"costmap must be a CostMap, got {type(costmap).__name__}")
    if not isinstance(route, Route):
        raise InvalidInputError(f"route must be a Route, got {type(route).__name__}")
    if not isinstance(machine, Machine):
        raise InvalidInputError(f"machine must be a Machine, got {type(machine).__name__}")
    if not isinstance(config, MissionConfig):
        raise InvalidInputError(f"config must be a MissionConfig, got {type(config).__name__}")
    if dock_xy_m is None:
        dock_xy_m = (float(route.points_m[0, 0]), float(route.points_m[0, 1]))
    check_on_map(costmap, [c.region for c in config.changes], "scheduled change")
    check_feasible(costmap, route, machine, config.battery, dock_xy_m, docking=config.docking)
    dock, targets = _cells_of(costmap, route, dock_xy_m)
    sim = _Sim(costmap, route, machine, config, dock, targets)
    try:
        sim.run(progress)
    except _Stranded:
        sim.log_late()
        sim.log(EventKind.MISSION_END, "stranded")
    m = MissionMetrics(
        distance_working_m=sim.dist[SegmentKind.WORK],
        distance_moving_m=sim.dist[SegmentKind.MOVE],
        distance_return_m=sim.dist[SegmentKind.RETURN],
        distance_resume_m=sim.dist[SegmentKind.RESUME],
        distance_home_m=sim.dist[SegmentKind.HOME],
        distance_total_m=float(sum(sim.dist.values())),
        energy_used_wh=sim.used,
        energy_charged_wh=sim.charged,
        energy_docking_wh=sim.dock_used,
        time_total_s=sim.t,
        time_driving_s=sim.t_drive,
        time_docking_s=sim.t_dock,
        time_charging_s=sim.t_charge,
        dock_trips=sim.trips,
        replans=sim.replans,
        changes_applied=sim.applied,
        changes_after_end=len(sim.pending),
        points_total=len(targets),
        points_visited=sim.visited,
        points_skipped=sim.skipped,
        planning_s_per_leg=tuple(sim.plan_legs),
        planning_s_returns=tuple(sim.plan_returns),
        min_battery_pct=100.0 * max(sim.min_e, 0.0) / sim.cap,
        docking_attempts=sim.dock_attempts,
        docking_max_error_m=sim.dock_err,
        completed=(not sim.stranded and not sim.aborted and sim.visited == len(targets)),
        stranded=sim.stranded,
    )
    return MissionResult(
        events=tuple(sim.events),
        metrics=m,
        t_s=np.asarray(sim.ts),
        xy_m=np.asarray(sim.xy),
        energy_wh=np.asarray(sim.es),
        segments=tuple(sim.segments),
        route=route,
        dock_xy_m=(float(dock_xy_m[0]), float(dock_xy_m[1])),
        capacity_wh=sim.cap,
    )
