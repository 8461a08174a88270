"""One route over all cells: the order of the cells and each cell's entry and exit, together.

Every cell can be worked in a few ways (seed (B): the two external tracks times the two
directions, so four solutions per cell), each with its own entry point, exit point and cost.
Choosing one way per cell and the order of the cells is a *generalised travelling-salesman
problem*: one node per (cell, way), one cluster per cell, visit exactly one node of every
cluster, paying the transit from one exit to the next entry. The route starts from the I-area
and ends in the O-area when they are given.

:func:`order_cells` solves it exactly by dynamic programming over subsets of cells when there are
few cells, and with OR-Tools routing (one disjunction per cell, guided local search, a time
limit) otherwise.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from agriplan.coverage.ordering import search_limits
from agriplan.errors import InvalidInputError, UnreachableError

__all__ = [
    "DEFAULT_EXACT_MAX_CELLS",
    "CellOrder",
    "order_cells",
    "route_cost",
]

DEFAULT_EXACT_MAX_CELLS = 10
"""Largest number of cells solved exactly (2**n subsets)."""
_SCALE = 1000.0  # OR-Tools wants integer costs: millimetres


@dataclass(frozen=True)
class CellOrder:
    """The chosen route over the cells.

    Attributes
    ----------
    order : tuple of int
        Cell indices in the order they are worked.
    options : tuple of int
        For each entry of ``order``, the index of the way (option) chosen within that cell.
    nodes : tuple of int
        The same choice as indices into the flattened option list.
    cost : float
        Total cost: start transit + cell costs + transits between cells + end transit.
    strategy : str
        ``"exact"`` or ``"ortools"``.
    """

    order: tuple[int, ...]
    options: tuple[int, ...]
    nodes: tuple[int, ...]
    cost: float
    strategy: str


def _validate(
    cluster: npt.NDArray[np.int64],
    internal: npt.NDArray[np.float64],
    between: npt.NDArray[np.float64],
    from_start: npt.NDArray[np.float64],
    to_end: npt.NDArray[np.float64],
) -> None:
    n = len(cluster)
    if n == 0:
        raise InvalidInputError("order_cells needs at least one cell with one way to work it")
    if internal.shape != (n,) or from_start.shape != (n,) or to_end.shape != (n,):
        raise InvalidInputError(
            f"cost vectors must have one entry per option ({n}), got shapes {internal.shape}, "
            f"{from_start.shape}, {to_end.shape}"
        )
    if between.shape != (n, n):
        raise InvalidInputError(
            f"the transit matrix must be {n} x {n} (option exit -> option entry), got "
            f"{between.shape}"
        )
    for name, arr in (("internal", internal), ("between", between)):
        if np.isnan(arr).any() or (arr < 0).any():
            raise InvalidInputError(f"{name} costs must be >= 0 and not NaN")
    if (cluster < 0).any():
        raise InvalidInputError("cell indices must be >= 0")


def route_cost(
    nodes: Sequence[int],
    internal: npt.ArrayLike,
    between: npt.ArrayLike,
    from_start: npt.ArrayLike | None = None,
    to_end: npt.ArrayLike | None = None,
) -> float:
    """Cost of visiting option ``nodes`` in this order (same terms as :func:`order_cells`)."""
    internal = np.asarray(internal, dtype=float)
    between = np.asarray(between, dtype=float)
    n = len(internal)
    fs = np.zeros(n) if from_start is None else np.asarray(from_start, dtype=float)
    te = np.zeros(n) if to_end is None else np.asarray(to_end, dtype=float)
    total = fs[nodes[0]] + te[nodes[-1]] + internal[list(nodes)].sum()
    for a, b in itertools.pairwise(nodes):
        total += between[a, b]
    return float(total)


def order_cells(
    cluster: Sequence[int],
    internal: npt.ArrayLike,
    between: npt.ArrayLike,
    *,
    from_start: npt.ArrayLike | None = None,
    to_end: npt.ArrayLike | None = None,
    exact_max_cells: int = DEFAULT_EXACT_MAX_CELLS,
    time_limit_s: float = 0.2,
    solution_limit: int | None = None,
) -> CellOrder:
    """Order the cells and pick one way of working each, at the least total cost.

    Parameters
    ----------
    cluster : sequence of int, length N
        For every option (a way of working a cell), the index of its cell.
    internal : array, shape (N,)
        Cost of working the cell that way (path length, metres, or any additive cost).
    between : array, shape (N, N)
        ``between[a, b]``: cost of the transit from the exit of option ``a`` to the entry of
        option ``b`` (``inf`` where no connection exists).
    from_start, to_end : array, shape (N,), optional
        Transit from the I-area to each option's entry, and from each exit to the O-area.
    exact_max_cells : int
        Up to this many cells the dynamic programme gives the optimum; above, OR-Tools.
    time_limit_s : float
        Search time limit of OR-Tools, seconds.
    solution_limit : int, optional
        Stop OR-Tools after this many solutions instead of at the time limit (the same order
        on every run).

    Returns
    -------
    CellOrder

    Raises
    ------
    UnreachableError
        When no order connects all cells (some transit is infinite for every choice).

    Examples
    --------
    >>> import numpy as np
    >>> between = np.array([[0, 1, 9, 9], [1, 0, 9, 9], [9, 9, 0, 1], [9, 1, 1, 0]], float)
    >>> order_cells([0, 0, 1, 1], [5, 5, 5, 5], between).cost
    11.0
    """
    cl = np.asarray(cluster, dtype=np.int64)
    inner = np.asarray(internal, dtype=float)
    betw = np.asarray(between, dtype=float)
    n = len(cl)
    fs = np.zeros(n) if from_start is None else np.asarray(from_start, dtype=float)
    te = np.zeros(n) if to_end is None else np.asarray(to_end, dtype=float)
    _validate(cl, inner, betw, fs, te)
    if not (math.isfinite(time_limit_s) and time_limit_s > 0):
        raise InvalidInputError(f"time_limit_s must be > 0 seconds, got {time_limit_s!r}")
    cells = sorted(set(cl.tolist()))
    if len(cells) <= exact_max_cells:
        result = _exact(cl, inner, betw, fs, te, cells)
    else:
        result = _ortools(cl, inner, betw, fs, te, cells, time_limit_s, solution_limit)
    if not math.isfinite(result.cost):
        raise UnreachableError(
            "no route joins all the cells: some cells cannot be reached from the others inside "
            "the workable area (an obstacle or a narrow neck cuts the field in two); plan the "
            "parts as separate fields"
        )
    return result


def _result(nodes: list[int], cl: np.ndarray, cost: float, strategy: str) -> CellOrder:
    order = tuple(int(cl[k]) for k in nodes)
    # the option index within a cell counts that cell's options in the order they were given
    options = tuple(int(np.count_nonzero(cl[:k] == cl[k])) for k in nodes)
    return CellOrder(order, options, tuple(int(k) for k in nodes), float(cost), strategy)


def _exact(
    cl: np.ndarray,
    inner: np.ndarray,
    betw: np.ndarray,
    fs: np.ndarray,
    te: np.ndarray,
    cells: list[int],
) -> CellOrder:
    """Held-Karp over subsets of cells, the state being the last option worked."""
    pos = {c: i for i, c in enumerate(cells)}
    bit = np.array([1 << pos[int(c)] for c in cl], dtype=np.int64)
    n, m = len(cl), len(cells)
    full = (1 << m) - 1
    dp = np.full((1 << m, n), np.inf)
    parent = np.full((1 << m, n), -1, dtype=np.int64)
    dp[bit, np.arange(n)] = fs + inner
    step = betw + inner[None, :]  # exit of a -> entry of b, then work b
    for mask in range(1, full + 1):
        row = dp[mask]
        live = np.isfinite(row)
        if not live.any():
            continue
        cand = row[live][:, None] + step[live]  # (live, n)
        best = cand.min(axis=0)
        arg = np.nonzero(live)[0][cand.argmin(axis=0)]
        free = (bit & mask) == 0
        for b in np.nonzero(free & np.isfinite(best))[0]:
            nm = mask | int(bit[b])
            if best[b] < dp[nm, b]:
                dp[nm, b] = best[b]
                parent[nm, b] = arg[b]
    final = dp[full] + te
    last = int(np.argmin(final))
    cost = float(final[last])
    if not math.isfinite(cost):
        return CellOrder((), (), (), math.inf, "exact")
    nodes, mask = [last], full
    while parent[mask, nodes[-1]] >= 0:
        prev = int(parent[mask, nodes[-1]])
        mask ^= int(bit[nodes[-1]])
        nodes.append(prev)
    nodes.reverse()
    return _result(nodes, cl, cost, "exact")


def _ortools(
    cl: np.ndarray,
    inner: np.ndarray,
    betw: np.ndarray,
    fs: np.ndarray,
    te: np.ndarray,
    cells: list[int],
    time_limit_s: float,
    solution_limit: int | None,
) -> CellOrder:
    """OR-Tools routing: nodes 0 (start) and 1 (end), options 2.., one disjunction per cell."""
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    n = len(cl)
    finite = np.concatenate([betw[np.isfinite(betw)], fs, te, inner])
    big = float(np.max(finite[np.isfinite(finite)], initial=1.0)) * (n + 2) * 10.0
    cost = np.full((n + 2, n + 2), big)
    cost[0, 2:] = fs + inner
    cost[2:, 1] = te
    block = betw + inner[None, :]
    block[~np.isfinite(block)] = big
    cost[2:, 2:] = block
    cost[1, :] = 0.0  # the end depot does not leave
    np.fill_diagonal(cost, 0.0)
    icost = np.rint(np.minimum(cost, big) * _SCALE).astype(np.int64)

    manager = pywrapcp.RoutingIndexManager(n + 2, 1, [0], [1])
    routing = pywrapcp.RoutingModel(manager)

    def arc(i: int, j: int) -> int:
        return int(icost[manager.IndexToNode(i), manager.IndexToNode(j)])

    routing.SetArcCostEvaluatorOfAllVehicles(routing.RegisterTransitCallback(arc))
    penalty = int(big * _SCALE * (n + 2))
    for c in cells:
        members = [manager.NodeToIndex(int(k) + 2) for k in np.nonzero(cl == c)[0]]
        routing.AddDisjunction(members, penalty, 1)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = (
        routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    )
    search_limits(params, time_limit_s, solution_limit)
    solution = routing.SolveWithParameters(params)
    if solution is None:
        return CellOrder((), (), (), math.inf, "ortools")
    nodes = []
    index = routing.Start(0)
    while not routing.IsEnd(index):
        node = manager.IndexToNode(index)
        if node >= 2:
            nodes.append(node - 2)
        index = solution.Value(routing.NextVar(index))
    if sorted({int(cl[k]) for k in nodes}) != cells or len(nodes) != len(cells):
        return CellOrder((), (), (), math.inf, "ortools")
    total = route_cost(nodes, inner, betw, fs, te)
    return _result(nodes, cl, total, "ortools")
