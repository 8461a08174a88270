"""Best Hamiltonian path over the driven tracks of a :class:`~agriplan.coverage.graph.TrackGraph`.

Four solvers over one problem (``cost`` between driven tracks, ``start`` and ``end`` costs):

* :func:`solve_exact`: Held-Karp dynamic programme, exact, for up to ~16 tracks;
* :func:`solve_ortools`: OR-Tools routing (guided local search) with a time limit;
* :func:`solve_geometric`: the paper's geometric strategy, four solutions starting on either
  external track in either direction, each completed by the cheapest next track;
* :func:`solve_boustrophedon`: tracks in order across the field (the baseline).

Every track sequence then gets its best driving directions by :func:`best_orientations`
(a Viterbi pass). :func:`brute_force` enumerates all paths, for tests.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
import numpy.typing as npt

from agriplan.coverage.types import Strategy

__all__ = [
    "Order",
    "OrderProblem",
    "best_orientations",
    "brute_force",
    "path_cost",
    "solve_best",
    "solve_boustrophedon",
    "solve_exact",
    "solve_geometric",
    "solve_ortools",
]


@dataclass(frozen=True)
class OrderProblem:
    """Driven-track ordering problem; node ``2 * i + o`` is track ``i`` in direction ``o``.

    Attributes
    ----------
    cost : ndarray (2n, 2n)
        Cost from the exit of node k to the entry of node l (inf between a track's nodes).
    start : ndarray (2n,)
        Cost from the start to the entry of each node (zeros for a free start).
    end : ndarray (2n,)
        Cost from the exit of each node to the end (zeros for a free end).
    """

    cost: npt.NDArray[np.float64]
    start: npt.NDArray[np.float64]
    end: npt.NDArray[np.float64]

    @property
    def n_tracks(self) -> int:
        return self.cost.shape[0] // 2


@dataclass(frozen=True)
class Order:
    """A route over all tracks: the sequence of driven-track nodes and its cost."""

    nodes: tuple[int, ...]
    cost: float
    strategy: Strategy


def path_cost(problem: OrderProblem, nodes: Sequence[int]) -> float:
    """Cost of a node sequence, start and end included."""
    if not nodes:
        return 0.0
    total = float(problem.start[nodes[0]] + problem.end[nodes[-1]])
    for a, b in itertools.pairwise(nodes):
        total += float(problem.cost[a, b])
    return total


def best_orientations(problem: OrderProblem, tracks: Sequence[int]) -> tuple[int, ...]:
    """The cheapest driving directions for a fixed track sequence (Viterbi over 2 states)."""
    if not tracks:
        return ()
    c = problem.cost
    acc = np.array([problem.start[2 * tracks[0]], problem.start[2 * tracks[0] + 1]])
    back: list[npt.NDArray[np.int64]] = []
    for prev, cur in itertools.pairwise(tracks):
        trans = acc[:, None] + c[2 * prev : 2 * prev + 2, 2 * cur : 2 * cur + 2]
        back.append(np.argmin(trans, axis=0))
        acc = trans.min(axis=0)
    acc = acc + problem.end[2 * tracks[-1] : 2 * tracks[-1] + 2]
    o = int(np.argmin(acc))
    orient = [o]
    for b in reversed(back):
        o = int(b[o])
        orient.append(o)
    orient.reverse()
    return tuple(2 * t + o for t, o in zip(tracks, orient, strict=True))


def _finish(problem: OrderProblem, tracks: Sequence[int], strategy: Strategy) -> Order:
    nodes = best_orientations(problem, list(tracks))
    return Order(nodes, path_cost(problem, nodes), strategy)


@numba.njit(cache=True)
def _held_karp(cost, start, end):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    m = cost.shape[0]
    n = m // 2
    full = (1 << n) - 1
    dp = np.full((1 << n, m), np.inf)
    parent = np.full((1 << n, m), -1, dtype=np.int64)
    for k in range(m):
        dp[1 << (k // 2), k] = start[k]
    for mask in range(1, full + 1):
        for k in range(m):
            base = dp[mask, k]
            if base == np.inf:
                continue
            for t in range(n):
                bit = 1 << t
                if mask & bit:
                    continue
                nm = mask | bit
                for o in range(2):
                    node = 2 * t + o
                    val = base + cost[k, node]
                    if val < dp[nm, node]:
                        dp[nm, node] = val
                        parent[nm, node] = k
    best = np.inf
    last = -1
    for k in range(m):
        val = dp[full, k] + end[k]
        if val < best:
            best = val
            last = k
    order = np.empty(n, dtype=np.int64)
    mask = full
    node = last
    for pos in range(n - 1, -1, -1):
        order[pos] = node
        prev = parent[mask, node]
        mask = mask & ~(1 << (node // 2))
        node = prev
    return order, best


def solve_exact(problem: OrderProblem) -> Order:
    """Exact best path by dynamic programming over subsets (O(2^n n^2); n <= 16)."""
    n = problem.n_tracks
    if n == 0:
        return Order((), 0.0, Strategy.EXACT)
    if n > 16:
        raise ValueError(f"the exact search handles at most 16 tracks, got {n}")
    order, _ = _held_karp(
        np.ascontiguousarray(problem.cost, dtype=np.float64),
        np.ascontiguousarray(problem.start, dtype=np.float64),
        np.ascontiguousarray(problem.end, dtype=np.float64),
    )
    nodes = tuple(int(k) for k in order)
    return Order(nodes, path_cost(problem, nodes), Strategy.EXACT)


def brute_force(problem: OrderProblem) -> Order:
    """Enumerate every track permutation and direction (tests; n <= 7)."""
    n = problem.n_tracks
    best: tuple[int, ...] = ()
    best_cost = math.inf
    for perm in itertools.permutations(range(n)):
        for dirs in itertools.product((0, 1), repeat=n):
            nodes = tuple(2 * t + o for t, o in zip(perm, dirs, strict=True))
            c = path_cost(problem, nodes)
            if c < best_cost:
                best, best_cost = nodes, c
    return Order(best, best_cost, Strategy.EXACT)


def solve_boustrophedon(problem: OrderProblem) -> Order:
    """Tracks in order across the field, alternating direction (start direction the cheaper)."""
    n = problem.n_tracks
    cands = []
    for first in (0, 1):
        nodes = tuple(2 * t + ((t + first) % 2) for t in range(n))
        cands.append(Order(nodes, path_cost(problem, nodes), Strategy.BOUSTROPHEDON))
    return min(cands, key=lambda o: o.cost)


def solve_geometric(problem: OrderProblem) -> Order:
    """The four solutions from the two external tracks in both directions, completed greedily."""
    n = problem.n_tracks
    if n == 0:
        return Order((), 0.0, Strategy.GEOMETRIC)
    c = problem.cost
    best: Order | None = None
    for first in (0, n - 1):
        for o in (0, 1):
            node = 2 * first + o
            seq = [node]
            used = np.zeros(n, dtype=bool)
            used[first] = True
            for _ in range(n - 1):
                row = c[node].copy()
                row[np.repeat(used, 2)] = np.inf
                node = int(np.argmin(row))
                seq.append(node)
                used[node // 2] = True
            tracks = [k // 2 for k in seq]
            cand = _finish(problem, tracks, Strategy.GEOMETRIC)
            if best is None or cand.cost < best.cost:
                best = cand
    assert best is not None
    return best


def search_limits(params: Any, time_limit_s: float, solution_limit: int | None) -> None:
    """Stop an OR-Tools routing search after ``time_limit_s`` seconds or, when
    ``solution_limit`` is given, after that many solutions (a time limit depends on the
    machine's speed and load; a solution count does not)."""
    if solution_limit is None:
        params.time_limit.FromMilliseconds(max(1, int(time_limit_s * 1000)))
    else:
        params.solution_limit = solution_limit


def solve_ortools(
    problem: OrderProblem,
    time_limit_s: float,
    initial: Sequence[int] | None = None,
    solution_limit: int | None = None,
) -> Order:
    """OR-Tools routing over track end points with a time limit (seconds), or with a limit
    on the number of solutions instead (the same order on every run).

    Each track is a pair of nodes joined at no cost while every other move costs a large
    constant more, so that a best route drives each track in one go; the track sequence found
    then gets its best directions.
    """
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    n = problem.n_tracks
    if n <= 1:
        return _finish(problem, list(range(n)), Strategy.ORTOOLS)
    c = problem.cost
    finite = np.isfinite(c)
    scale = 100.0  # centimetres (or 1/100 manoeuvre)
    cap = float(np.max(np.where(finite, c, 0.0))) + 1.0
    big = int(min(cap * scale * 2 + 1000, 2**40))
    # node 0: start depot; 1 + 2t + e: end e (0 = low x, 1 = high x) of track t; 2n+1: end depot.
    # Arriving at end e of track t and leaving from the other end means driving t towards
    # the other end: the driven node whose exit is end e' is 2t + (0 if e' == 1 else 1).
    size = 2 * n + 2
    ends = np.arange(2 * n)
    t_of, e_of = ends // 2, ends % 2
    exit_node = 2 * t_of + np.where(e_of == 1, 0, 1)  # leave track t at end e
    entry_node = 2 * t_of + np.where(e_of == 0, 0, 1)  # enter track t at end e
    inner = np.minimum(c[exit_node][:, entry_node], cap)
    inner = big + np.rint(inner * scale).astype(np.int64)
    same = t_of[:, None] == t_of[None, :]
    inner[same] = 0
    mat = np.zeros((size, size), dtype=np.int64)
    mat[1:-1, 1:-1] = inner
    mat[0, 1:-1] = np.rint(np.minimum(problem.start[entry_node], cap) * scale).astype(np.int64)
    mat[1:-1, -1] = np.rint(np.minimum(problem.end[exit_node], cap) * scale).astype(np.int64)
    mat[0, -1] = big * 4
    manager = pywrapcp.RoutingIndexManager(size, 1, [0], [size - 1])
    routing = pywrapcp.RoutingModel(manager)
    transit = routing.RegisterTransitMatrix(mat.tolist())
    routing.SetArcCostEvaluatorOfAllVehicles(transit)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = (
        routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    )
    search_limits(params, time_limit_s, solution_limit)
    solution = None
    if initial:
        route: list[int] = []
        for node in initial:
            t, o = divmod(node, 2)
            route += [2 * t + 1 + (0 if o == 0 else 1), 2 * t + 1 + (1 if o == 0 else 0)]
        routing.CloseModelWithParameters(params)
        init = routing.ReadAssignmentFromRoutes([route], True)
        if init is not None:
            solution = routing.SolveFromAssignmentWithParameters(init, params)
    if solution is None:
        solution = routing.SolveWithParameters(params)
    if solution is None:
        return _finish(problem, list(range(n)), Strategy.ORTOOLS)
    seq: list[int] = []
    index = routing.Start(0)
    while not routing.IsEnd(index):
        node = manager.IndexToNode(index)
        if 1 <= node <= 2 * n:
            t = (node - 1) // 2
            if t not in seq:
                seq.append(t)
        index = solution.Value(routing.NextVar(index))
    return _finish(problem, seq, Strategy.ORTOOLS)


def solve_best(
    problem: OrderProblem,
    *,
    exact_max_tracks: int,
    time_limit_s: float,
    solution_limit: int | None = None,
) -> tuple[Order, dict[str, float]]:
    """Run the exact (small) or OR-Tools (large) search and the geometric strategy.

    Returns the cheapest order (the geometric one on ties; the plain boustrophedon is kept as
    a floor, so the result is never worse than it) and the cost of every strategy.
    """
    geo = solve_geometric(problem)
    costs = {Strategy.GEOMETRIC.value: geo.cost}
    n = problem.n_tracks
    if n <= exact_max_tracks:
        other = solve_exact(problem)
    else:
        other = solve_ortools(
            problem, time_limit_s, initial=geo.nodes, solution_limit=solution_limit
        )
    costs[other.strategy.value] = other.cost
    best = other if other.cost < geo.cost - 1e-9 else geo
    plain = solve_boustrophedon(problem)
    costs[plain.strategy.value] = plain.cost
    if plain.cost < best.cost - 1e-9:
        best = plain
    return best, costs
