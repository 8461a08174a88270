"""Benchmark: the manoeuvre searches every route, transit and mop-up pass asks for.

Times, per call, the Dubins and Reeds-Shepp candidates between two random poses (their closed
forms and end checks run compiled), the candidate list a forward-only and a reversing machine
choose from, and :func:`agriplan.coverage.turns.connect` with the fit test the planners use
(:func:`agriplan.coverage.route.curve_inside` in a prepared 60 x 60 m field). Prints medians
over repeats. No baseline runs here: the plain-Python candidates these replaced took about
50 us (Dubins) and 200-250 us (Reeds-Shepp) a call on this machine.

Run: .venv/bin/python bench/bench_turns.py
"""

from __future__ import annotations

import math
import random
import statistics
import time
from collections.abc import Callable

REPEATS = 5
CALLS = 2000
RADIUS_M = 5.0


def _per_call_us(run: Callable, pairs: list) -> float:
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        for a, b in pairs:
            run(a, b)
        times.append((time.perf_counter() - start) / len(pairs) * 1e6)
    return statistics.median(times)


def main() -> int:
    import shapely

    from agriplan.coverage.route import curve_inside
    from agriplan.coverage.turns import (
        candidates,
        connect,
        dubins_candidates,
        reeds_shepp_candidates,
    )
    from agriplan.coverage.types import Pose

    rng = random.Random(1)

    def pose() -> Pose:
        return Pose(rng.uniform(-25, 25), rng.uniform(-25, 25), rng.uniform(-math.pi, math.pi))

    pairs = [(pose(), pose()) for _ in range(CALLS)]
    field = shapely.box(-30, -30, 30, 30)
    shapely.prepare(field)

    def fits(curve: object) -> bool:
        return curve_inside(curve, field, 0.5)  # type: ignore[arg-type]

    for a, b in pairs[:10]:  # compile (or load the compiled code) before timing
        candidates(a, b, RADIUS_M, True)
    rows: list[tuple[str, Callable[[Pose, Pose], object]]] = [
        ("Dubins candidates", lambda a, b: dubins_candidates(a, b, RADIUS_M)),
        ("Reeds-Shepp candidates", lambda a, b: reeds_shepp_candidates(a, b, RADIUS_M)),
        ("candidates, forward only", lambda a, b: candidates(a, b, RADIUS_M, False)),
        ("candidates, may reverse", lambda a, b: candidates(a, b, RADIUS_M, True)),
        ("connect, forward only", lambda a, b: connect(a, b, RADIUS_M, False, fits)),
        ("connect, may reverse", lambda a, b: connect(a, b, RADIUS_M, True, fits)),
    ]
    print(f"{CALLS} random pose pairs in 50 x 50 m, R {RADIUS_M:g} m; medians of {REPEATS} runs")
    for name, run in rows:
        print(f"  {name:<26} {_per_call_us(run, pairs):7.1f} us a call")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
