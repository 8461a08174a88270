"""The coverage seed's convex field (Taïx et al., §3.1 and Fig. 5): its claims beside our plans.

The seed gives no numbers for its convex field, only what the planner does: it covers the W-area
and the T-areas; the S-edge decides how many T-areas there are (one, or two separate, Fig. 5);
harvest works the T-areas first and ploughing last; of the Hamiltonian search and the geometric
strategy (four solutions) the cheaper is kept. :func:`run_paper_cases` plans a convex field (a
right trapezoid 200 m × 120 m, one side slanting) in the seed's way (T-areas at the track ends,
no headland all around) for each case and checks each claim on the plan.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from shapely.geometry import Polygon

from agriplan.coverage.bounds import coverage_bound
from agriplan.coverage.planner import plan_coverage
from agriplan.coverage.types import CoverageOptions, CoveragePlan, TrackRole, WorkKind
from agriplan.geo.field import Field
from agriplan.machine import Machine

__all__ = ["PAPER_CASES", "PAPER_FIELD", "PaperCase", "PaperResult", "run_paper_cases"]

PAPER_FIELD = Polygon([(0, 0), (200, 0), (160, 120), (0, 120)])
"""A convex field like the seed's: edges 0 (bottom, 200 m), 1 (slanting), 2 (top), 3 (left)."""


@dataclass(frozen=True)
class PaperCase:
    """One plan of the seed's convex field: its S-edge (edge index), the farm work, and the
    number of T-areas the seed's Fig. 5 reasoning gives for that S-edge."""

    name: str
    edge: int
    work: WorkKind
    t_areas: int


PAPER_CASES = (
    PaperCase("S-edge along the long side, harvest", 0, WorkKind.HARVEST, 2),
    PaperCase("S-edge along the long side, plough", 0, WorkKind.PLOUGH, 2),
    PaperCase("S-edge along the slanting side, harvest", 1, WorkKind.HARVEST, 1),
)
"""Fig. 5: tracks along the long side end on two opposite sides (two T-areas); along the
slanting side they end on the bottom and the left side, which meet (one T-area)."""


@dataclass(frozen=True)
class PaperResult:
    """A case planned, and what of the seed's claims its plan shows.

    ``coverage`` is the share of the field worked and ``bound`` the most any plan can work
    with the machine (:func:`agriplan.coverage.bounds.coverage_bound`); ``t_areas_first`` /
    ``t_areas_last`` whether the route works every T-area track before / after every W-area
    track; ``costs`` the route cost of each ordering strategy and ``strategy`` the one kept.
    """

    case: PaperCase
    plan: CoveragePlan
    coverage: float
    bound: float
    overlap_share: float
    t_areas: int
    t_areas_first: bool
    t_areas_last: bool
    costs: dict[str, float]
    strategy: str
    seconds: float

    @property
    def claims(self) -> dict[str, bool]:
        """Each claim of the seed for this case, and whether the plan bears it out."""
        order = self.t_areas_first if self.case.work.headlands_first else self.t_areas_last
        kept = min((v for k, v in self.costs.items() if k != "boustrophedon"), default=float("inf"))
        return {
            "covers W-area and T-areas (to within 0.5 % of what any plan can)": self.coverage
            >= self.bound - 0.005,
            f"{self.case.t_areas} T-area(s) for this S-edge": self.t_areas == self.case.t_areas,
            f"T-areas worked {'first' if self.case.work.headlands_first else 'last'}": order,
            "the cheaper of the Hamiltonian and geometric orders kept": self.costs.get(
                self.strategy, float("inf")
            )
            <= kept + 1e-9,
        }


def _t_area_order(plan: CoveragePlan) -> tuple[bool, bool]:
    """Whether every T-area track is worked before (first) / after (last) every W-area track."""
    roles = [plan.tracks[s.track].role for s in plan.segments if s.tool_on and s.track is not None]
    head = [k for k, r in enumerate(roles) if r is TrackRole.HEADLAND]
    work = [k for k, r in enumerate(roles) if r is TrackRole.WORKING]
    if not head or not work:
        return False, False
    return max(head) < min(work), min(head) > max(work)


def run_paper_cases(
    machine: Machine | None = None, cases: tuple[PaperCase, ...] = PAPER_CASES
) -> list[PaperResult]:
    """Plan :data:`PAPER_FIELD` for each case (default machine: 3 m implement, R 5 m)."""
    machine = machine if machine is not None else Machine(width_m=3.0, turn_radius_m=5.0)
    field = Field(PAPER_FIELD, name="convex field (seed B, Fig. 5)")
    bound = coverage_bound(field, machine).ratio
    out = []
    for case in cases:
        options = CoverageOptions(edge=case.edge, work=case.work, headland_all_around=False)
        t0 = time.perf_counter()
        plan = plan_coverage(field, machine, options)
        seconds = time.perf_counter() - t0
        m = plan.metrics
        first, last = _t_area_order(plan)
        costs = dict(plan.cell_plans[0].strategy_costs) if plan.cell_plans else {}
        out.append(
            PaperResult(
                case=case,
                plan=plan,
                coverage=m.coverage_ratio,
                bound=bound,
                overlap_share=m.overlap_area_m2 / m.field_area_m2,
                t_areas=len(plan.headlands),
                t_areas_first=first,
                t_areas_last=last,
                costs=costs,
                strategy=plan.strategy,
                seconds=seconds,
            )
        )
    return out
