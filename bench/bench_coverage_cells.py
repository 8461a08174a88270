"""Benchmark: coverage of every real parcel of at least 0.5 ha (obstacles, non-convex, many cells).

Plans each LPIS parcel of ``../shared/data/fields/lpis/*_epsg*.geojson`` of at least 0.5 ha
(Dutch landscape elements, which are hedges and not fields, left out) with
:func:`agriplan.coverage.planner.plan_coverage`, width 3 m, turning radius 5 m, and prints per
group (single cell, non-convex, with holes) the medians and worst cases of coverage of the
workable area (beside the bound of :mod:`agriplan.coverage.bounds`: the most any plan can
work), overlap, non-working length, cells and planning time, the failures, and the work the routes
give up to stay drivable (``given_up_m``, as ground one width wide). A parcel
ending in an :class:`InfeasiblePlanError` that says no drivable plan exists is listed apart; any
other error (an unsafe plan refused included) is a failure, and so is a returned plan that fails
:func:`agriplan.coverage.check.check_plan` (``unsafe``: the single-cell path of
``plan_coverage`` does not run that check itself).

Groups: *with holes* (``n_holes > 0``), *non-convex* (area below 97 % of the convex hull's),
*single cell* (the rest). Two worker processes (the machine has two cores); planning time is
measured inside each worker (the median of ``--repeats`` runs per parcel, default 1).

By default a stratified sample of ``--sample`` parcels (default 30, within each group spread
evenly over the parcel areas, each group in proportion to its size, at least three) keeps the
run under about three minutes; ``--all`` plans every parcel.

Run: ``.venv/bin/python bench/bench_coverage_cells.py [--all | --sample N] [--limit N]
[--repeats K] [--workers W] [--planner coverage|multicell] [--reverse] [--reproducible |
--effort S] [--no-mop-up] [--rows PATH] [--against PATH]`` (``--reproducible`` plans without
deadlines: the same figures on every run; ``--effort`` sets the planning time aimed at;
``--no-mop-up`` plans without mop-up passes, to compare; ``--rows`` writes a CSV row per
parcel, and ``--against`` compares a run parcel by parcel with such a file written before a
change).
Skips (exit 0) when ``../shared/data`` is absent.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("AGRIPLAN_SHARED_DATA", REPO.parent / "shared" / "data"))
LPIS = SHARED / "fields" / "lpis"
WIDTH_M, RADIUS_M = 3.0, 5.0
MIN_AREA_M2 = 5000.0


def _parcels() -> list[tuple[str, int, str, object, object]]:
    import geopandas as gpd

    out = []
    for path in sorted(LPIS.glob("*_epsg*.geojson")):
        frame = gpd.read_file(path)
        for idx, row in frame.iterrows():
            geom = row.geometry
            if geom is None or geom.area < MIN_AREA_M2:
                continue
            if str(row.get("nl_category", "")) == "Landschapselement":
                continue
            holes = int(row.get("n_holes", 0) or 0)
            parts = list(getattr(geom, "geoms", [geom]))
            poly = max(parts, key=lambda p: p.area)
            if holes > 0 or len(poly.interiors) > 0:
                group = "with holes"
            elif poly.area < 0.97 * poly.convex_hull.area:
                group = "non-convex"
            else:
                group = "single cell"
            out.append((path.stem, int(idx), group, poly, frame.crs))
    return out


def _stratified(parcels: list, n: int) -> list:
    """About ``n`` parcels: each group in proportion to its size (at least three), spread
    evenly over the group's parcel areas, smallest and largest included."""
    groups: dict[str, list] = {}
    for p in parcels:
        groups.setdefault(p[2], []).append(p)
    out = []
    for members in groups.values():
        members = sorted(members, key=lambda p: p[3].area)
        k = min(len(members), max(3, round(n * len(members) / len(parcels))))
        if k == 1:
            picks = [0]
        else:
            picks = sorted({round(i * (len(members) - 1) / (k - 1)) for i in range(k)})
        out.extend(members[i] for i in picks)
    return sorted(out, key=lambda p: (p[0], p[1]))


def _plan_one(
    args: tuple[str, int, str, object, object, int, str, bool, float | None, bool],
) -> dict[str, object]:
    name, idx, group, poly, crs, repeats, planner, reverse, effort_s, mop_up = args
    from shapely.geometry import Polygon

    from agriplan.coverage.multicell import plan_multicell
    from agriplan.coverage.planner import plan_coverage
    from agriplan.coverage.types import CoverageOptions
    from agriplan.errors import InfeasiblePlanError
    from agriplan.geo.field import Field
    from agriplan.machine import Machine

    field = Field(
        boundary=Polygon(poly.exterior),
        obstacles=tuple(Polygon(r) for r in poly.interiors),
        crs=crs,
        name=f"{name}:{idx}",
    )
    machine = Machine(width_m=WIDTH_M, turn_radius_m=RADIUS_M, can_reverse=reverse)
    options = CoverageOptions(effort_s=effort_s, mop_up=None if mop_up else False)
    rec: dict[str, object] = {"name": f"{name}:{idx}", "group": group, "ha": field.area_ha}
    times = []
    try:
        for _ in range(repeats):
            t0 = time.perf_counter()
            plan = (plan_coverage if planner == "coverage" else plan_multicell)(
                field, machine, options
            )
            times.append(time.perf_counter() - t0)
    except InfeasiblePlanError as err:
        unsafe = type(err).__name__ == "UnsafePlanError"
        rec["status"] = "failed" if unsafe else "infeasible"
        rec["error"] = f"{type(err).__name__}: {err}"
        return rec
    except Exception as err:
        rec["status"] = "failed"
        rec["error"] = f"{type(err).__name__}: {err}"
        return rec
    from agriplan.coverage.bounds import coverage_bound, layout_share
    from agriplan.coverage.check import check_plan

    problems = check_plan(field, machine, plan.segments).problems(field)
    m = plan.metrics
    rec.update(
        status="unsafe" if problems else "ok",
        error="returned unchecked: " + "; ".join(problems) if problems else "",
        coverage=m.coverage_ratio,
        bound=coverage_bound(field, machine).ratio,
        layout=layout_share(plan),
        overlap=m.overlap_area_m2 / m.field_area_m2,
        nonworking=m.nonworking_length_m,
        outside=m.outside_area_m2,
        obstacle=getattr(m, "obstacle_path_m", 0.0),
        cells=getattr(m, "n_cells", len(plan.cells)),
        sharp=getattr(m, "sharp_corners", 0),
        skipped=getattr(m, "skipped_area_m2", 0.0),
        given_up=getattr(m, "given_up_m", 0.0) * machine.width_m,
        area=m.field_area_m2,
        time=statistics.median(times),
    )
    return rec


def main() -> int:
    from agriplan.coverage.types import DEFAULT_EFFORT_S

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=int, default=0, help="plan only the first N parcels")
    parser.add_argument(
        "--sample", type=int, default=30, help="stratified sample of about N parcels (default)"
    )
    parser.add_argument("--all", action="store_true", help="plan every parcel (several minutes)")
    parser.add_argument("--repeats", type=int, default=1, help="timed runs per parcel")
    parser.add_argument("--workers", type=int, default=2, help="worker processes")
    parser.add_argument(
        "--planner",
        choices=["coverage", "multicell"],
        default="coverage",
        help="plan_coverage (single-cell fields to plan_cell) or plan_multicell for every parcel",
    )
    parser.add_argument(
        "--reverse",
        action="store_true",
        help="a machine that may reverse (headland corners worked square); default forward only",
    )
    parser.add_argument(
        "--reproducible",
        action="store_true",
        help="plan without deadlines (effort_s=None): the same figures on every run, slower",
    )
    parser.add_argument(
        "--effort",
        type=float,
        default=DEFAULT_EFFORT_S,
        help=f"planning time aimed at per parcel, s (effort_s; default {DEFAULT_EFFORT_S:g})",
    )
    parser.add_argument(
        "--no-mop-up",
        dest="mop_up",
        action="store_false",
        help="plan without mop-up passes over the gaps the route leaves (mop_up=False)",
    )
    parser.add_argument(
        "--rows", type=Path, help="write one CSV row per parcel here (to compare runs later)"
    )
    parser.add_argument(
        "--against", type=Path, help="compare parcel by parcel with the --rows CSV of a past run"
    )
    args = parser.parse_args()
    if not LPIS.is_dir():
        print(f"skipped: {LPIS} is absent (the shared data is not beside this clone)")
        return 0
    parcels = _parcels()
    total = len(parcels)
    if not args.all and 0 < args.sample < total:
        parcels = _stratified(parcels, args.sample)
    if args.limit:
        parcels = parcels[: args.limit]
    print(
        f"{len(parcels)} of {total} parcels >= {MIN_AREA_M2 / 1e4:g} ha, width {WIDTH_M:g} m, "
        f"R {RADIUS_M:g} m, {args.workers} workers, {args.repeats} timed run(s) each, "
        f"planner {args.planner}, {'may reverse' if args.reverse else 'forward only'}"
        + (", no deadlines (reproducible)" if args.reproducible else f", effort {args.effort:g} s")
        + ("" if args.mop_up else ", no mop-up passes")
    )
    effort_s = None if args.reproducible else args.effort
    t0 = time.perf_counter()
    jobs = [
        (*p, max(1, args.repeats), args.planner, args.reverse, effort_s, args.mop_up)
        for p in parcels
    ]
    with ProcessPoolExecutor(max_workers=max(1, args.workers)) as pool:
        records = list(pool.map(_plan_one, jobs))
    wall = time.perf_counter() - t0
    groups = ["single cell", "non-convex", "with holes"]
    print(
        f"\n{'group':<12} {'n':>3} {'fail':>4} {'infeas':>6} | {'coverage med/min':>17} | "
        f"{'bound med/min':>13} | "
        f"{'overlap % med/max':>17} | {'non-work m med/max':>19} | {'cells med/max':>13} | "
        f"{'time s med/max':>14} | {'outside m2 max':>14} | {'in obstacle m max':>17}"
    )
    for group in [*groups, "all"]:
        recs = [r for r in records if group == "all" or r["group"] == group]
        ok = [r for r in recs if r["status"] in ("ok", "unsafe")]
        failed = [r for r in recs if r["status"] in ("failed", "unsafe")]
        infeasible = [r for r in recs if r["status"] == "infeasible"]

        def col(key: str, worst: str, scale: float = 1.0, fmt: str = ".3f", ok: list = ok) -> str:
            vals = [float(r[key]) * scale for r in ok]  # type: ignore[arg-type]
            if not vals:
                return "-"
            w = min(vals) if worst == "min" else max(vals)
            return f"{statistics.median(vals):{fmt}}/{w:{fmt}}"

        print(
            f"{group:<12} {len(recs):>3} {len(failed):>4} {len(infeasible):>6} | "
            f"{col('coverage', 'min', 100, '.2f'):>17} | {col('bound', 'min', 100, '.2f'):>13} | "
            f"{col('overlap', 'max', 100, '.2f'):>17} | "
            f"{col('nonworking', 'max', 1, '.0f'):>19} | {col('cells', 'max', 1, '.0f'):>13} | "
            f"{col('time', 'max', 1, '.2f'):>14} | "
            f"{max([float(r['outside']) for r in ok], default=0):>14.2f} | "  # type: ignore[arg-type]
            f"{max([float(r['obstacle']) for r in ok], default=0):>17.3f}"  # type: ignore[arg-type]
        )
    ok = [r for r in records if r["status"] in ("ok", "unsafe")]
    sharp = [int(r["sharp"]) for r in ok if int(r["sharp"])]  # type: ignore[call-overload]
    print(
        f"\nparcels whose route keeps sharp corners (no arc of radius R fits there): "
        f"{len(sharp)} of {len(ok)}, at most {max(sharp, default=0)} corners"
    )
    left = [float(r["skipped"]) for r in ok if float(r["skipped"]) >= 1.0]  # type: ignore[arg-type]
    print(
        f"parcels with a part left unplanned (no room for a track, or behind a neck narrower "
        f"than the implement): {len(left)}, at most {max(left, default=0):.0f} m2"
    )
    given = sorted(
        (float(r["given_up"]) / float(r["area"]), r["name"])  # type: ignore[arg-type]
        for r in ok
        if float(r["given_up"]) > 0.0  # type: ignore[arg-type]
    )
    total = sum(float(r["given_up"]) for r in ok) / sum(float(r["area"]) for r in ok)  # type: ignore[arg-type]
    most = ", ".join(f"{100 * g:.1f} % ({n})" for g, n in given[-3:][::-1])
    print(
        f"work given up to keep the route drivable (tracks into dead ends too narrow to turn "
        f"in), as ground a width wide: {100 * total:.2f} % of the area planned, on "
        f"{len(given)} parcels, most {most}"
    )
    below = [r for r in ok if float(r["coverage"]) < 0.99]  # type: ignore[arg-type]
    capped = [r for r in ok if float(r["bound"]) < 0.99]  # type: ignore[arg-type]
    print(
        f"\nparcels below 99 % coverage: {len(below)} of {len(ok)} planned; on {len(capped)} of "
        f"them no plan can reach 99 % (bound: what the implement's width reaches inside the "
        f"field, less the corner tips a forward-only machine cannot reach; layout: what the "
        f"plan's own headlands and working areas cover; given up: the work the route gives up "
        f"to stay drivable). The ten lowest:"
    )
    for r in sorted(below, key=lambda r: float(r["coverage"]))[:10]:  # type: ignore[arg-type]
        print(
            f"  {r['name']:<28} {r['group']:<12} {100 * float(r['coverage']):6.2f} %  "  # type: ignore[arg-type]
            f"(bound {100 * float(r['bound']):6.2f} %, "  # type: ignore[arg-type]
            f"layout {100 * float(r['layout']):6.2f} %, "  # type: ignore[arg-type]
            f"given up {100 * float(r['given_up']) / float(r['area']):4.1f} %)  "  # type: ignore[arg-type]
            f"{r['cells']} cells  {float(r['time']):.2f} s"  # type: ignore[arg-type]
        )
    print("the five slowest:")
    for r in sorted(ok, key=lambda r: -float(r["time"]))[:5]:  # type: ignore[arg-type]
        print(
            f"  {r['name']:<28} {r['group']:<12} {float(r['ha']):6.2f} ha  "  # type: ignore[arg-type]
            f"{r['cells']} cells  {float(r['time']):.2f} s  "  # type: ignore[arg-type]
            f"{100 * float(r['coverage']):.2f} %"  # type: ignore[arg-type]
        )
    for r in records:
        if r["status"] != "ok":
            print(f"  {r['status']:<10} {r['name']:<28} {r['group']:<12} {str(r['error'])[:150]}")
    print(
        "\nFor scale (published, not measured here): Fields2Cover 2.1 on non-convex parcels and "
        "parcels with holes covers a median 65 % and takes a median 0.8 s (up to 3.2 s)."
    )
    print(f"wall time {wall:.1f} s")
    if args.rows:
        _write_rows(args.rows, records)
        print(f"wrote {args.rows}")
    if args.against:
        _compare(_read_rows(args.against), records)
    return 0


_ROW_KEYS = (
    "name",
    "group",
    "status",
    "coverage",
    "bound",
    "layout",
    "overlap",
    "nonworking",
    "sharp",
    "time",
)


def _write_rows(path: Path, records: list[dict[str, object]]) -> None:
    """One CSV row per parcel: its name, group, status and figures."""
    import csv

    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=_ROW_KEYS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows({k: r.get(k, "") for k in _ROW_KEYS} for r in records)


def _read_rows(path: Path) -> dict[str, dict[str, str]]:
    import csv

    with path.open(newline="") as f:
        return {row["name"]: row for row in csv.DictReader(f)}


def _compare(before: dict[str, dict[str, str]], records: list[dict[str, object]]) -> None:
    """Coverage parcel by parcel against a past run: mean change, better and worse counts,
    the largest changes, and the medians of overlap and non-working length per group."""
    pairs = [
        (r, before[str(r["name"])])
        for r in records
        if r["status"] in ("ok", "unsafe") and before.get(str(r["name"]), {}).get("coverage")
    ]
    if not pairs:
        print("\nno parcel planned in both runs")
        return
    now = {str(r["name"]): float(r["coverage"]) for r, _ in pairs}  # type: ignore[arg-type]
    delta = {name: cov - float(before[name]["coverage"]) for name, cov in now.items()}
    better = sum(d > 1e-4 for d in delta.values())
    worse = sum(d < -1e-4 for d in delta.values())
    mean = 100 * statistics.mean(delta.values())
    print(
        f"\nagainst the past run, {len(pairs)} parcels: coverage {mean:+.3f} % mean, "
        f"{better} better, {worse} worse"
    )
    ranked = sorted(delta, key=lambda n: delta[n])
    for name in [*ranked[:3], *ranked[-3:][::-1]]:
        was = float(before[name]["coverage"])
        print(f"  {name:<28} {100 * was:6.2f} -> {100 * now[name]:6.2f} %")
    for group in ["single cell", "non-convex", "with holes"]:
        g = [(r, b) for r, b in pairs if r["group"] == group]
        if not g:
            continue
        med = statistics.median
        print(
            f"  {group:<12} overlap % {100 * med(float(b['overlap']) for _, b in g):.2f} -> "
            f"{100 * med(float(r['overlap']) for r, _ in g):.2f}, non-working m "  # type: ignore[arg-type]
            f"{med(float(b['nonworking']) for _, b in g):.0f} -> "
            f"{med(float(r['nonworking']) for r, _ in g):.0f}"  # type: ignore[arg-type]
        )


if __name__ == "__main__":
    sys.exit(main())
