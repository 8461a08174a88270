"""Tests of agriplan.coverage.turns: Dubins, Reeds-Shepp, U and fishtail turns."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agriplan.coverage.turns import (
    GEAR_CHANGE_COST_M,
    REVERSE_COST,
    candidates,
    connect,
    turn_label,
)
from agriplan.coverage.turns.classic import u_or_fishtail
from agriplan.coverage.turns.curve import Curve, advance
from agriplan.coverage.turns.dubins import dubins_candidates, dubins_path
from agriplan.coverage.turns.reeds_shepp import reeds_shepp_candidates, reeds_shepp_path
from agriplan.coverage.types import Pose

R = 5.0
poses = st.builds(
    Pose,
    st.floats(-40, 40),
    st.floats(-40, 40),
    st.floats(-math.pi, math.pi),
)


def _csc_brute_force(start: Pose, goal: Pose, r: float) -> float:
    """Shortest CSC path by scanning the first arc and solving the rest numerically."""
    best = math.inf
    for s1 in (1, -1):
        for s2 in (1, -1):
            t = np.linspace(0, 2 * math.pi, 20001)
            h1 = start.heading + s1 * t
            p1x = start.x + s1 * r * (np.sin(h1) - math.sin(start.heading))
            p1y = start.y - s1 * r * (np.cos(h1) - math.cos(start.heading))
            q = np.mod(s2 * (goal.heading - h1), 2 * math.pi)
            # pose before the final arc: drive the final arc backwards from the goal
            p2x = goal.x - s2 * r * (math.sin(goal.heading) - np.sin(goal.heading - s2 * q))
            p2y = goal.y + s2 * r * (math.cos(goal.heading) - np.cos(goal.heading - s2 * q))
            dx, dy = p2x - p1x, p2y - p1y
            cross = np.cos(h1) * dy - np.sin(h1) * dx
            along = np.cos(h1) * dx + np.sin(h1) * dy
            sign = np.sign(cross)
            for k in np.nonzero(sign[:-1] * sign[1:] <= 0)[0]:
                if along[k] >= -1e-6:
                    best = min(best, r * (t[k] + q[k]) + max(along[k], 0.0))
    return best


def test_u_turn_length_is_half_circle_plus_straight() -> None:
    c = dubins_path(Pose(0, 0, 0), Pose(0, 12, math.pi), R)
    assert c.length_m == pytest.approx(math.pi * R + 2.0)
    assert c.label == "dubins:LSL"


def test_straight_and_quarter_circle_known_lengths() -> None:
    assert dubins_path(Pose(0, 0, 0), Pose(20, 0, 0), R).length_m == pytest.approx(20.0)
    assert dubins_path(Pose(0, 0, 0), Pose(R, R, math.pi / 2), R).length_m == pytest.approx(
        math.pi * R / 2
    )


def test_bulb_turn_matches_circle_construction() -> None:
    d = 3.0  # spacing below 2R: the omega turn
    big = d + 2 * R
    h = math.sqrt(4 * R * R - big * big / 4)
    beta = math.atan2(h, big / 2)
    expected = R * (math.pi + 4 * beta)
    shortest = dubins_path(Pose(0, 0, 0), Pose(0, d, math.pi), R)
    assert shortest.length_m == pytest.approx(expected, rel=1e-9)
    assert turn_label(shortest) == "omega"


@settings(max_examples=25, deadline=None)
@given(poses, poses)
def test_dubins_ends_on_goal_and_is_no_longer_than_brute_force(a: Pose, b: Pose) -> None:
    cands = dubins_candidates(a, b, R)
    assert cands
    for c in cands:
        e = c.end
        assert math.hypot(e.x - b.x, e.y - b.y) < 1e-6
        assert abs(math.remainder(e.heading - b.heading, 2 * math.pi)) < 1e-6
    brute = _csc_brute_force(a, b, R)
    assert cands[0].length_m <= brute + 1e-2
    assert cands[0].length_m >= math.hypot(b.x - a.x, b.y - a.y) - 1e-9


@settings(max_examples=40, deadline=None)
@given(poses, poses)
def test_reeds_shepp_no_longer_than_dubins_and_time_symmetric(a: Pose, b: Pose) -> None:
    rs = reeds_shepp_path(a, b, R)
    e = rs.end
    assert math.hypot(e.x - b.x, e.y - b.y) < 1e-6
    assert rs.length_m <= dubins_path(a, b, R).length_m + 1e-9
    back = reeds_shepp_path(b, a, R)  # the same path driven backwards is a valid one
    assert back.length_m == pytest.approx(rs.length_m, rel=1e-9, abs=1e-9)


@settings(max_examples=80, deadline=None)
@given(
    poses,
    st.sampled_from([(1, 0, 1), (1, 0, -1), (-1, 0, 1), (-1, 0, -1)]),
    st.sampled_from([1.0, -1.0]),
    st.floats(0.02, 0.98),
    st.floats(0.5, 30.0),
    st.floats(0.02, 0.98),
)
def test_every_driven_csc_word_is_a_reeds_shepp_candidate(start, steers, gear, t, u, v) -> None:
    # oracle: the word itself, driven from the start (forwards or backwards all along, with a
    # straight of some length); the closed forms must find exactly it again, whichever
    # transform of the base formulas it needs. Their domain: arcs under half a turn where both
    # turn one way (LSL), under a full turn where they turn opposite ways (LSR)
    turn = math.pi if steers[0] == steers[2] else 2 * math.pi
    lengths = (R * turn * t, u, R * turn * v)
    prims = tuple((s, gear * length) for s, length in zip(steers, lengths, strict=True))
    goal = Curve(start, R, prims).end
    found = [c.primitives for c in reeds_shepp_candidates(start, goal, R)]
    assert any(
        all(a[0] == b[0] and abs(a[1] - b[1]) < 1e-6 for a, b in zip(c, prims, strict=True))
        for c in found
        if len(c) == 3
    )


def test_reeds_shepp_known_values() -> None:
    assert reeds_shepp_path(Pose(0, 0, 0), Pose(-7, 0, 0), R).length_m == pytest.approx(7.0)
    # a quarter circle driven backwards
    q = reeds_shepp_path(Pose(0, 0, 0), Pose(-R, R, -math.pi / 2), R)
    assert q.length_m == pytest.approx(math.pi * R / 2)
    assert q.reverse_length_m == pytest.approx(q.length_m)


def test_a_long_way_backwards_costs_more_than_a_loop_forwards() -> None:
    start = Pose(0, 0, 0)
    # 10 m straight behind: reversing is the cheapest way
    near = candidates(start, Pose(-10, 0, 0), R, True)[0]
    assert near.length_m == pytest.approx(10.0) and near.reverse_length_m == pytest.approx(10.0)
    # 60 m behind: still the shortest way, but a forward loop costs less than 60 m backwards
    far = candidates(start, Pose(-60, 0, 0), R, True)
    shortest = min(far, key=lambda c: c.length_m)
    assert shortest.reverse_length_m == pytest.approx(60.0)
    assert far[0].reverse_length_m < 1e-9
    assert 60.0 < far[0].length_m < REVERSE_COST * 60.0


def test_fishtail_when_reversing_and_narrow_spacing() -> None:
    c = u_or_fishtail(Pose(0, 0, 0), Pose(0, 3, math.pi), R)
    assert c is not None and c.label == "fishtail"
    assert c.gear_changes == 2
    assert c.length_m == pytest.approx(math.pi * R + (2 * R - 3))
    assert c.end.y == pytest.approx(3) and c.end.x == pytest.approx(0, abs=1e-9)
    forward = [k.label for k in candidates(Pose(0, 0, 0), Pose(0, 3, math.pi), R, False)]
    assert "fishtail" not in forward and forward[0] == "omega"


def test_connect_prefers_the_turn_that_fits() -> None:
    def inside(curve: Curve) -> bool:  # a box of 2R + 2 by 9 metres around the turn
        pts = curve.sample(0.2)
        return bool(((np.abs(pts[:, 0]) <= R + 1.0) & (pts[:, 1] >= -3) & (pts[:, 1] <= 6)).all())

    curve, ok = connect(Pose(0, 0, 0), Pose(0, 3, math.pi), R, True, inside)
    assert ok and inside(curve)
    curve, ok = connect(Pose(0, 0, 0), Pose(0, 3, math.pi), R, False, inside)
    assert not ok  # a forward-only bulb needs more room


def test_advance_closed_form_matches_sampling() -> None:
    c = Curve(Pose(1, 2, 0.3), R, ((1, 7.0), (0, 3.0), (-1, -4.0)))
    pts = c.sample(0.01)
    end = c.end
    assert pts[-1, 0] == pytest.approx(end.x) and pts[-1, 1] == pytest.approx(end.y)
    assert advance(Pose(0, 0, 0), 0, 5.0, R).x == pytest.approx(5.0)


primitives = st.lists(
    st.tuples(st.sampled_from([-1, 0, 1]), st.floats(-20.0, 20.0)), min_size=1, max_size=5
)


@settings(max_examples=60, deadline=None)
@given(poses, primitives, st.floats(0.5, 12.0), st.floats(0.05, 2.0))
def test_samples_and_marks_lie_on_the_curve(start, prims, radius, step) -> None:
    # oracle: the closed form (advance) at every primitive's middle and end, and arc geometry
    c = Curve(start, radius, tuple(prims))
    pose, ends, mids = start, [], []
    for steer, length in prims:
        mids.append(advance(pose, steer, 0.5 * length, radius))
        pose = advance(pose, steer, length, radius)
        ends.append(pose)
    marks = c.marks()
    want = [(p.x, p.y, p.heading) for pair in zip(mids, ends, strict=True) for p in pair]
    assert np.allclose(marks, want, atol=1e-9)
    pts = c.sample(step)
    assert np.allclose(pts[0], (start.x, start.y, start.heading))
    assert np.allclose(pts[-1, :2], (pose.x, pose.y), atol=1e-9)
    gaps = np.hypot(*np.diff(pts[:, :2], axis=0).T)
    assert (gaps <= step + 1e-9).all()  # no piece longer than the step (chords of arcs shorter)
    n = sum(max(1, math.ceil(abs(length) / step)) for _, length in prims if abs(length) > 1e-12)
    assert len(pts) == n + 1


@settings(max_examples=40, deadline=None)
@given(poses, poses)
def test_reversing_candidates_are_distinct_and_include_every_dubins_and_reeds_shepp_path(a, b):
    got = candidates(a, b, R, True)
    shapes = [tuple((s, round(v, 6)) for s, v in c.primitives) for c in got]
    assert len(shapes) == len(set(shapes))  # each manoeuvre checked once
    have = set(shapes)
    for c in [*dubins_candidates(a, b, R), *reeds_shepp_candidates(a, b, R)]:
        assert tuple((s, round(v, 6)) for s, v in c.primitives) in have
    costs = [
        c.length_m + (REVERSE_COST - 1) * c.reverse_length_m + GEAR_CHANGE_COST_M * c.gear_changes
        for c in got
    ]
    assert costs == sorted(costs)


@pytest.mark.parametrize("step", [0.0, -1.0, float("nan"), float("inf")])
def test_a_sampling_step_that_is_no_length_is_refused(step: float) -> None:
    from agriplan.errors import InvalidInputError

    with pytest.raises(InvalidInputError, match="sampling step"):
        Curve(Pose(0, 0, 0), R, ((1, 3.0),)).sample(step)
