"""Benchmark: the single-cell coverage planner on real convex-ish parcels.

Plans every parcel of ../shared/data/fields/lpis/ (metric-CRS files) of at least 0.5 ha, without
holes, whose area is at least 97 % of its convex hull's, for two machines (width 3 m / R 5 m and
width 12 m / R 6 m), and prints the medians of coverage, overlap, non-working length and
planning time beside the same figures for a plain boustrophedon order along the longest edge
(same planner, ``edge`` = longest edge, ``ordering = boustrophedon``) computed in the same run.
A parcel the planner refuses (``InfeasiblePlanError``: somewhere no manoeuvre fits inside the
boundary) is counted apart and left out of the medians; the baseline may sweep outside
(``allow_outside``), and its area outside is one of the figures. Beside them, the coverage
bound of :mod:`agriplan.coverage.bounds` (the most any plan can work with that machine) and,
for a forward-only machine, the share the plan's own headland passes and W-area can work (at
a convex corner each pass turns on its own arc of radius R, and the arcs of nested passes
leave a crescent between them that neither pass works), and how much of the unworked ground
lies within 2 (R + w) of a convex corner of the boundary.

``--end-overlap S`` plans both with that share of an oblique track end over the headland;
``--mop-up`` adds mop-up passes to agriplan's plan (``mop_up=True``).

Run: .venv/bin/python bench/bench_coverage_single.py [--repeats N] [--limit N] [--end-overlap S]
[--mop-up]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
LPIS = REPO.parent / "shared" / "data" / "fields" / "lpis"


def parcels() -> list:
    from agriplan.geo import read_fields

    out = []
    for path in sorted(LPIS.glob("*_epsg*.geojson")):
        for f in read_fields(path):
            b = f.boundary
            if f.obstacles or len(b.interiors) or b.area < 5000:
                continue
            if f.properties.get("nl_category") == "Landschapselement":
                continue
            if b.area < 0.97 * b.convex_hull.area:
                continue
            out.append(f)
    return out


def longest_edge(f) -> int:
    xy = np.asarray(f.boundary.exterior.coords)
    d = np.hypot(*np.diff(xy, axis=0).T)
    return int(np.argmax(d))


CORNER_TURN_RAD = np.radians(20.0)
"""A boundary vertex turning by more than this (towards the inside) is a convex corner."""


def unworked_at_corners(plan) -> tuple[float, float]:
    """The plan's unworked ground (m²) and the part of it within 2 (R + w) of a convex corner
    of the field's boundary: where the tips and crescents of rounded passes lie."""
    import shapely
    from shapely.geometry import MultiPoint

    m = plan.machine
    ring = shapely.orient_polygons(plan.field.boundary).exterior
    xy = np.asarray(ring.coords)[:-1]
    u, v = xy - np.roll(xy, 1, axis=0), np.roll(xy, -1, axis=0) - xy
    turn = np.arctan2(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0], (u * v).sum(axis=1))
    corners = MultiPoint(xy[turn > CORNER_TURN_RAD])
    near = corners.buffer(2.0 * (m.turn_radius_m + m.width_m))
    unworked = shapely.union_all(list(plan.unworked))
    return float(unworked.area), float(unworked.intersection(near).area)


def run(
    fields, machine, repeats: int, end_overlap: float = 1.0, mop_up: bool | None = None
) -> dict[str, list[float]]:
    from agriplan.coverage import CoverageOptions, plan_coverage
    from agriplan.coverage.bounds import coverage_bound, layout_share
    from agriplan.errors import InfeasiblePlanError

    rows: dict[str, list[float]] = {"refused": []}
    rows |= {
        k: []
        for k in (
            "cov",
            "cov_b",
            "bound",
            "layout",
            "ovl",
            "ovl_b",
            "nw",
            "nw_b",
            "t",
            "t_b",
            "out",
            "out_b",
            "cells",
            "unworked",
            "at_corners",
        )
    }
    for f in fields:
        times = []
        plan = None
        try:
            for _ in range(repeats):
                t0 = time.perf_counter()
                options = CoverageOptions(end_overlap=end_overlap, mop_up=mop_up)
                plan = plan_coverage(f, machine, options)
                times.append(time.perf_counter() - t0)
        except InfeasiblePlanError:
            # refused (no manoeuvre fits everywhere inside): counted apart, not in the medians
            rows["refused"].append(f.area_ha)
            continue
        # the baseline is a reference: it may sweep outside (its area is one of the figures)
        base_opts = CoverageOptions(
            edge=longest_edge(f),
            ordering="boustrophedon",
            allow_outside=True,
            end_overlap=end_overlap,
        )
        t0 = time.perf_counter()
        base = plan_coverage(f, machine, base_opts)
        tb = time.perf_counter() - t0
        m, b = plan.metrics, base.metrics
        area = m.field_area_m2
        rows["cov"].append(m.coverage_ratio)
        rows["cov_b"].append(b.coverage_ratio)
        rows["bound"].append(coverage_bound(f, machine).ratio)
        rows["layout"].append(layout_share(plan))
        rows["ovl"].append(m.overlap_area_m2 / area)
        rows["ovl_b"].append(b.overlap_area_m2 / area)
        rows["nw"].append(m.nonworking_length_m)
        rows["nw_b"].append(b.nonworking_length_m)
        rows["out"].append(m.outside_area_m2)
        rows["out_b"].append(b.outside_area_m2)
        rows["t"].append(statistics.median(times))
        rows["t_b"].append(tb)
        rows["cells"].append(len(plan.cells))
        unworked, at_corners = unworked_at_corners(plan)
        rows["unworked"].append(unworked)
        rows["at_corners"].append(at_corners)
    return rows


def print_medians(heads: tuple[str, str], rows: tuple[tuple[str, float, float, str], ...]) -> None:
    """A table of medians: name, the plan's figure, the baseline's (formatted by ``fmt``) and
    their ratio."""
    print(f"  {'median':<24}{heads[0]:>12}{heads[1]:>16}{'ratio':>9}")
    for name, a, b, fmt in rows:
        ratio = a / b if b else float("nan")
        print(f"  {name:<24}{fmt.format(a):>12}{fmt.format(b):>16}{ratio:>9.3f}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2, help="plans per field for the timing")
    parser.add_argument("--limit", type=int, default=0, help="only the first N parcels (0 = all)")
    parser.add_argument(
        "--end-overlap",
        type=float,
        default=1.0,
        help="share of an oblique track end reaching over the headland (both plans)",
    )
    parser.add_argument(
        "--mop-up",
        action="store_true",
        help="mop-up passes over the gaps the route leaves (agriplan's plan only)",
    )
    args = parser.parse_args()
    if not LPIS.is_dir():
        print(f"skipped: {LPIS} is absent (the shared data lives beside the clone)")
        return 0
    from shapely.geometry import box

    from agriplan.coverage import plan_coverage
    from agriplan.geo import Field
    from agriplan.machine import Machine

    fields = parcels()
    if args.limit:
        fields = fields[: args.limit]
    plan_coverage(Field(box(0, 0, 100, 60)), Machine(3.0, 5.0))  # warm the compiled kernels
    print(
        f"{len(fields)} parcels (>= 0.5 ha, no holes, area >= 97 % of hull), "
        f"median area {statistics.median(f.area_ha for f in fields):.2f} ha, {args.repeats} repeats"
        f", end overlap {args.end_overlap:g}" + (", mop-up passes" if args.mop_up else "")
    )
    machines = (Machine(3.0, 5.0), Machine(3.0, 5.0, can_reverse=True), Machine(12.0, 6.0))
    for machine in machines:
        rows = run(fields, machine, args.repeats, args.end_overlap, args.mop_up or None)
        refused = rows.pop("refused")
        med = {k: statistics.median(v) for k, v in rows.items()}
        nw = np.array(rows["nw"])
        nwb = np.array(rows["nw_b"])
        saving = 1.0 - nw / np.maximum(nwb, 1e-9)
        print(
            f"\nwidth {machine.width_m:g} m, R {machine.turn_radius_m:g} m, "
            f"{'may reverse (corners worked square)' if machine.can_reverse else 'forward only'}"
            f" ({sum(c > 1 for c in rows['cells'])} parcels planned as several cells)"
        )
        print(
            f"  {len(refused)} parcels refused (InfeasiblePlanError: no manoeuvre fits inside"
            f"{', areas ' + ', '.join(f'{a:.2f}' for a in refused) + ' ha' if refused else ''}); "
            f"medians over the {len(rows['cov'])} planned"
        )
        print_medians(
            ("agriplan", "boustrophedon"),
            (
                ("coverage %", 100 * med["cov"], 100 * med["cov_b"], "{:.2f}"),
                ("overlap % of field", 100 * med["ovl"], 100 * med["ovl_b"], "{:.2f}"),
                ("non-working m", med["nw"], med["nw_b"], "{:.0f}"),
                ("area outside m2", med["out"], med["out_b"], "{:.3f}"),
                ("planning time s", med["t"], med["t_b"], "{:.3f}"),
            ),
        )
        print(
            f"  non-working saving vs baseline: median {100 * np.median(saving):.1f} %, "
            f"min {100 * saving.min():.1f} %; above baseline on {(nw > nwb + 1e-6).sum()} parcels"
        )
        print(
            f"  coverage >= 99.5 % on {(np.array(rows['cov']) >= 0.995).sum()}/{len(rows['cov'])}; "
            f"max area outside {max(rows['out']):.3f} m2; max planning time {max(rows['t']):.3f} s"
        )
        bound = np.array(rows["bound"])
        print(
            f"  bound (what the implement's width reaches inside the field, less the corner tips "
            f"a forward-only machine cannot reach): median {100 * np.median(bound):.2f} %, "
            f">= 99.5 % on {(bound >= 0.995).sum()}/{len(bound)}; coverage / bound median "
            f"{np.median(np.array(rows['cov']) / bound):.4f}"
        )
        layout = np.array(rows["layout"])
        if machine.can_reverse:
            continue  # squared corners work beyond the passes' rounded strips
        print(
            f"  layout (what the plan's own headland passes and W-area can work, less the corners "
            f"that nested turns of radius R leave between passes): median "
            f"{100 * np.median(layout):.2f} %; coverage / layout median "
            f"{np.median(np.array(rows['cov']) / layout):.4f}"
        )
        share = sum(rows["at_corners"]) / max(sum(rows["unworked"]), 1e-9)
        print(
            f"  unworked ground: median {np.median(rows['unworked']):.0f} m2 a field, "
            f"{100 * share:.0f} % of all of it within 2 (R + w) of a convex corner"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
