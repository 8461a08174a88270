"""Tests of agriplan.coverage.route: the route builder and its shared manoeuvre searches."""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import LineString, box

from agriplan.coverage.direction import Direction
from agriplan.coverage.layout import make_layout
from agriplan.coverage.route import RouteBuilder, RouteMemo, build_route
from agriplan.coverage.turns import Curve
from agriplan.coverage.types import CoverageOptions, Pose
from agriplan.machine import Machine

MACHINE = Machine(width_m=12.0, turn_radius_m=6.0)


def _signature(segments) -> list[tuple]:
    return [
        (s.kind, s.label, round(s.length_m, 9), *np.round(s.geometry.coords[-1], 9))
        for s in segments
    ]


def test_a_shared_memo_gives_the_same_routes_as_fresh_searches() -> None:
    # no headland, 40 m wide, a 12 m implement turning on 6 m: via poses are searched
    cell = box(0, 0, 200, 40)
    opts = CoverageOptions()
    lay = make_layout(cell, cell, MACHINE, opts, Direction(0.0), 0, False)
    fresh = build_route(lay, MACHINE, opts, None, None, set())
    memo = RouteMemo()
    first = build_route(lay, MACHINE, opts, None, None, set(), memo)
    assert memo.connect and memo.via  # the searches were recorded, via poses included
    again = build_route(lay, MACHINE, opts, None, None, set(), memo)
    assert _signature(fresh[0]) == _signature(first[0]) == _signature(again[0])
    assert fresh[4:] == first[4:] == again[4:]


def test_fits_agrees_with_a_dense_sampling_of_the_curve() -> None:
    region = box(-50, -50, 50, 50)
    builder = RouteBuilder(Machine(width_m=3.0, turn_radius_m=5.0), region)
    clear = region.buffer(-1.5 + 0.01, join_style="mitre")
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(60):
        x, y = rng.uniform(-45, 45, 2)
        prims = tuple((int(rng.integers(-1, 2)), float(rng.uniform(1, 40))) for _ in range(3))
        curve = Curve(Pose(float(x), float(y), float(rng.uniform(0, 2 * math.pi))), 5.0, prims)
        pts = curve.sample(0.05)
        dense = bool(shapely.contains_xy(clear, pts[:, 0], pts[:, 1]).all())
        # the builder samples more coarsely (1 m): it may only miss a sliver beyond its chords
        checked += dense
        if builder.fits(curve):
            assert dense or clear.buffer(0.2).contains(_line(pts))
        elif dense:
            raise AssertionError("a curve inside the clear area was rejected")
    assert checked > 10


def _line(pts: np.ndarray) -> LineString:
    return LineString(pts[:, :2])


def test_a_boxed_in_pose_has_no_manoeuvre_that_fits() -> None:
    # the via search skips poses no path can leave (or reach): check that against every
    # candidate manoeuvre to many goals
    from agriplan.coverage.turns import candidates

    region = box(0, 0, 60, 40)
    rng = np.random.default_rng(11)
    for reverse in (False, True):
        machine = Machine(width_m=3.0, turn_radius_m=5.0, can_reverse=reverse)
        builder = RouteBuilder(machine, region)
        assert not builder._boxed_in(Pose(30.0, 20.0, 0.3), 1.0)
        boxed = 0
        for _ in range(80):
            # near a side, facing anywhere
            pose = Pose(
                float(rng.uniform(1.5, 4.0)),
                float(rng.uniform(5, 35)),
                float(rng.uniform(0, 2 * math.pi)),
            )
            if not builder._boxed_in(pose, 1.0):
                continue
            boxed += 1
            for _ in range(15):
                goal = Pose(
                    float(rng.uniform(10, 50)),
                    float(rng.uniform(10, 30)),
                    float(rng.uniform(0, 2 * math.pi)),
                )
                assert not any(builder.fits(c) for c in candidates(pose, goal, 5.0, reverse))
        assert boxed > 0 if not reverse else boxed == 0  # a reversing machine backs out


def test_small_posts_ahead_do_not_make_a_pose_boxed_in_when_a_bend_gets_past() -> None:
    # two posts just ahead, one each side: an S-bend between them must keep the via search on
    from shapely.geometry import Point

    machine = Machine(width_m=3.0, turn_radius_m=4.0)
    start = Pose(0.0, 0.0, 0.0)
    paths = [
        Curve(start, 4.0, ((st, float(s1)), (-st, float(s2)), (0, 15.0)), "S")
        for st in (-1, 1)
        for s1 in np.arange(0.2, 1.8, 0.1)
        for s2 in np.arange(0.0, 1.8, 0.1)
    ]
    samples = [p.sample(0.05) for p in paths]
    rng = np.random.default_rng(1)
    for _ in range(300):
        posts = [
            (rng.uniform(2.0, 3.6), rng.uniform(0.6, 2.0)),
            (rng.uniform(2.0, 3.6), rng.uniform(-2.0, -0.6)),
        ]
        region = box(-30, -30, 30, 30)
        for c in posts:
            region = region.difference(Point(*c).buffer(0.05))
        builder = RouteBuilder(machine, region)
        if builder._boxed_in(start, 1.0):
            assert not any(
                shapely.contains_xy(builder.clear, pts[:, 0], pts[:, 1]).all() for pts in samples
            )
