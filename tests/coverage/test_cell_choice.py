"""Planning one cell with fall-backs (agriplan.coverage.cell_choice)."""

from __future__ import annotations

import math

import shapely
from shapely.geometry import box

from agriplan.coverage.cell_choice import plan_cell_robust
from agriplan.coverage.cells import crosses_in_one_piece
from agriplan.coverage.metrics import swept_area
from agriplan.coverage.types import CoverageOptions, SegmentKind, TrackRole
from agriplan.machine import Machine

MACHINE = Machine(width_m=3.0, turn_radius_m=5.0)


def test_a_cell_no_direction_crosses_in_one_piece_is_planned_in_pieces_not_dropped() -> None:
    # a square frame 30 m wide, open at the bottom: every direction crosses it twice somewhere
    cell = box(0, 0, 150, 150).difference(box(30, 30, 120, 120)).difference(box(65, 0, 85, 30))
    assert not any(crosses_in_one_piece(cell, a) for a in (0.0, 0.785, 1.571, 2.356))
    # at the last level of cutting, where it is not cut again
    plans = plan_cell_robust(cell, None, None, MACHINE, CoverageOptions(), cell, depth=2)
    assert plans
    work = [s for cp in plans for s in cp.segments if s.kind is SegmentKind.WORK]
    covered = shapely.union_all(swept_area(work, MACHINE.width_m)).intersection(cell).area
    assert covered > 0.9 * cell.area
    for cp in plans:  # each piece lies in the cell, and no two overlap
        assert cp.cell.difference(cell).area < 1e-6
    union = shapely.union_all([cp.cell for cp in plans])
    assert abs(union.area - sum(cp.cell.area for cp in plans)) < 1e-3


def test_the_pieces_of_that_last_resort_keep_a_fixed_direction() -> None:
    cell = box(0, 0, 150, 150).difference(box(30, 30, 120, 120)).difference(box(65, 0, 85, 30))
    options = CoverageOptions(angle_rad=0.3)
    plans = plan_cell_robust(cell, 0.3, 0.3, MACHINE, options, cell, depth=2)
    assert plans
    for cp in plans:
        for t in (t for t in cp.tracks if t.role is TrackRole.WORKING):
            (x0, y0), (x1, y1) = t.line.coords[0][:2], t.line.coords[-1][:2]
            assert abs(math.sin(math.atan2(y1 - y0, x1 - x0) - 0.3)) < 1e-6
