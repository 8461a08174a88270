"""The paper's experiments: robot against person, canopy following, unit sprays."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from agriplan.errors import InvalidInputError
from agriplan.spray.course import UnitArea
from agriplan.spray.deposit import Nozzle
from agriplan.spray.experiment import (
    CardSettings,
    canopy_following,
    compare_operators,
    run_spray_experiment,
    spray_units,
)
from agriplan.spray.operator import DEFAULT_FLOW_L_PER_MIN


def _robot_wins(settings: CardSettings, seed: int) -> tuple[bool, bool, bool]:
    robot, person = compare_operators(settings, seed=seed)
    return (
        robot.report.asm > person.report.asm,
        robot.report.idm > person.report.idm,
        robot.report.con < person.report.con,
    )


def test_robot_beats_person_on_asm_idm_con_over_many_seeds():
    results = [_robot_wins(CardSettings(), seed) for seed in range(10)]
    assert all(all(r) for r in results), results


def test_the_finding_holds_for_a_flat_fan_too():
    settings = CardSettings(nozzle=Nozzle(kind="flat-fan", spray_angle_rad=math.radians(80)))
    results = [_robot_wins(settings, seed) for seed in range(4)]
    assert all(all(r) for r in results), results


def test_card_shape_profile_and_setting():
    robot, person = compare_operators(seed=1)
    assert robot.image.shape == (256, 256, 3)
    assert robot.profile.shape == (256,)
    assert robot.profile.std() < person.profile.std()
    # The camera sees the middle of the unit; the deposit there is near the nominal rate.
    settings = CardSettings()
    assert robot.deposit.density_l_per_m2.mean() == pytest.approx(
        settings.nominal_rate_l_per_m2, rel=0.05
    )
    assert settings.nominal_rate_l_per_m2 == pytest.approx(
        DEFAULT_FLOW_L_PER_MIN / 60 / (0.2 * 0.1)
    )


def test_unit_sprays_carry_what_a_record_needs():
    units = spray_units(3, seed=4, gap_m=0.5)
    assert [u.index for u in units] == [0, 1, 2]
    for u in units:
        assert u.polygon.area == pytest.approx(1.5)
        # 10 lines of 1.5 m at 0.2 m/s, valve open 75 s at the flow.
        assert u.volume_l == pytest.approx(DEFAULT_FLOW_L_PER_MIN / 60 * 75, rel=0.02)
        assert u.water_rate_l_per_ha == pytest.approx(u.volume_l / 1.5e-4)
        assert u.end_s > u.start_s
    for a, b in itertools.pairwise(units):
        assert b.start_s > a.end_s
        assert b.polygon.bounds[0] == pytest.approx(a.polygon.bounds[2] + 0.5)


def test_canopy_following_at_the_papers_speeds():
    result = canopy_following(seed=5)
    assert [r.samples_per_step for r in result.runs] == [20, 10, 5]
    assert all(r.y_m == result.y_m for r in result.runs)
    # The followed line passes the bunches: the canopy under it dips well below its median.
    _, height, _ = result.canopy.profile(result.y_m)
    assert np.median(height) - height.min() > 0.06


def test_same_seed_same_experiment():
    a = run_spray_experiment(seed=8, units=1)
    b = run_spray_experiment(seed=8, units=1)
    assert a.robot.report == b.robot.report
    assert a.person.report == b.person.report
    assert [r.error for r in a.following.runs] == [r.error for r in b.following.runs]
    _, other = compare_operators(seed=9)
    assert other.report != a.person.report


def test_bad_settings():
    with pytest.raises(InvalidInputError, match="camera view"):
        CardSettings(view_m=2.0, unit=UnitArea(0, 0, 1.0, 1.0))
    with pytest.raises(InvalidInputError, match="seed must be at least 0"):
        compare_operators(seed=-1)


def test_the_seeds_findings_hold_and_fail_when_the_operators_swap():
    import dataclasses

    from agriplan.spray.experiment import seed_findings

    exp = run_spray_experiment(seed=1, units=1)
    findings = seed_findings(exp)
    assert len(findings) == 5 and all(f.holds for f in findings), findings
    # the same cards with robot and person swapped: each uniformity finding fails
    swapped = dataclasses.replace(exp, robot=exp.person, person=exp.robot)
    assert [f.holds for f in seed_findings(swapped)[:3]] == [False, False, False]
    # with the follower run at one speed only there is no speed finding to check
    slow_only = dataclasses.replace(
        exp, following=dataclasses.replace(exp.following, runs=exp.following.runs[:1])
    )
    assert [f.finding for f in seed_findings(slow_only)][3:] == ["readings per S/2 at 50 mm/s"]
