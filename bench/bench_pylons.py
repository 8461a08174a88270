"""Benchmark: small obstacles (pylons) on real parcels, bypassed inside their cell.

Takes the near-convex parcels of ../shared/data/fields/lpis/ (metric-CRS files, at least 0.5 ha,
no holes, area at least 97 % of the convex hull's: the parcels of ``bench_coverage_single``),
stands three round pylons 1-5 m across in each (seeded random places at least 2 m inside the
border, 20 m apart) and plans it with and without them (width 3 m, R 5 m, forward only, without
deadlines so both plans are reproducible). Prints the medians of coverage of the workable area,
overlap, non-working length and planning time with pylons beside the same parcel without them
(the baseline, computed in the same run), the unworked ground each pylon adds (beyond its
footprint), how many passes bend round a pylon and how many are cut round it with the tool
lifted, and the parcels whose plan drives into a pylon (target 0).

Run: .venv/bin/python bench/bench_pylons.py [--limit N] [--seed S]
Skips (exit 0) when ``../shared/data`` is absent.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_coverage_single import LPIS, parcels, print_medians

PYLONS = 3
BORDER_GAP_M = 2.0
APART_M = 20.0


def _pylons(field, rng: np.random.Generator) -> tuple:
    """Three round pylons 1-5 m across, well inside the field and apart from each other."""
    from shapely.geometry import Point

    inner = field.boundary.buffer(-(BORDER_GAP_M + 2.5))
    x0, y0, x1, y1 = inner.bounds
    out: list = []
    for _ in range(1000):
        if len(out) == PYLONS:
            break
        p = Point(rng.uniform(x0, x1), rng.uniform(y0, y1))
        if inner.contains(p) and all(p.distance(q.centroid) > APART_M for q in out):
            out.append(p.buffer(rng.uniform(0.5, 2.5), quad_segs=8))
    return tuple(out)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=int, default=0, help="only the first N parcels (0 = all)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the pylons' places")
    args = parser.parse_args()
    if not LPIS.is_dir():
        print(f"skipped: {LPIS} is absent (the shared data lives beside the clone)")
        return 0
    from dataclasses import replace

    from agriplan.coverage import CoverageOptions, plan_coverage
    from agriplan.coverage.check import check_plan
    from agriplan.coverage.types import SegmentKind
    from agriplan.machine import Machine

    machine = Machine(3.0, 5.0)
    options = CoverageOptions(effort_s=None)
    rng = np.random.default_rng(args.seed)
    fields = parcels()[: args.limit or None]
    rows: dict[str, list[float]] = {k: [] for k in ("cov", "cov_b", "ovl", "ovl_b", "nw", "nw_b")}
    rows |= {"t": [], "t_b": [], "added": []}
    bent = cut = crossing = 0
    for f in fields:
        obstacles = _pylons(f, rng)
        with_pylons = replace(f, obstacles=obstacles)
        t0 = time.perf_counter()
        plan = plan_coverage(with_pylons, machine, options)
        t1 = time.perf_counter()
        base = plan_coverage(f, machine, options)
        t2 = time.perf_counter()
        m, b = plan.metrics, base.metrics
        area, area_b = with_pylons.workable.area, f.workable.area
        rows["cov"].append(m.coverage_ratio)
        rows["cov_b"].append(b.coverage_ratio)
        rows["ovl"].append(m.overlap_area_m2 / area)
        rows["ovl_b"].append(b.overlap_area_m2 / area_b)
        rows["nw"].append(m.nonworking_length_m)
        rows["nw_b"].append(b.nonworking_length_m)
        rows["t"].append(t1 - t0)
        rows["t_b"].append(t2 - t1)
        # the footprints are neither workable with pylons nor unworked without them
        unworked = area - m.covered_area_m2
        unworked_b = area_b - b.covered_area_m2
        rows["added"].append((unworked - unworked_b) / len(obstacles))
        bent += sum(s.label == "detour" for s in plan.segments)
        near = [o.buffer(3.0) for o in obstacles]
        cut += sum(
            s.kind is SegmentKind.TRANSIT and any(s.geometry.intersects(z) for z in near)
            for s in plan.segments
        )
        crossing += check_plan(with_pylons, machine, plan.segments).obstacle_path_m > 0
    med = {k: statistics.median(v) for k, v in rows.items()}
    print(
        f"{len(fields)} parcels, {PYLONS} pylons 1-5 m across in each (seed {args.seed}), "
        "width 3 m, R 5 m, forward only, no deadlines"
    )
    print_medians(
        ("with pylons", "without"),
        (
            ("coverage % of workable", 100 * med["cov"], 100 * med["cov_b"], "{:.2f}"),
            ("overlap % of workable", 100 * med["ovl"], 100 * med["ovl_b"], "{:.2f}"),
            ("non-working m", med["nw"], med["nw_b"], "{:.0f}"),
            ("planning time s", med["t"], med["t_b"], "{:.3f}"),
        ),
    )
    added = np.array(rows["added"])
    print(
        f"  unworked ground each pylon adds beyond its footprint: median {np.median(added):.1f} m2,"
        f" max {added.max():.1f} m2"
    )
    print(
        f"  passes bent round a pylon: {bent}; transits round one (a pass cut, tool lifted): {cut};"
        f" parcels whose route drives into a pylon: {crossing}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
