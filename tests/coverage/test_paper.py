"""The coverage seed's convex field: each of its claims checked on our plans."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from agriplan.cli.main import app
from agriplan.coverage.paper import PAPER_CASES, PAPER_FIELD, run_paper_cases
from agriplan.coverage.types import TrackRole, WorkKind


@pytest.fixture(scope="module")
def results():
    return run_paper_cases()


def test_every_claim_of_the_seed_holds_on_its_convex_field(results) -> None:
    assert [r.case for r in results] == list(PAPER_CASES)
    for r in results:
        assert all(r.claims.values()), (r.case.name, r.claims)


def test_t_areas_are_worked_first_for_harvest_and_last_for_ploughing(results) -> None:
    for r in results:
        roles = [r.plan.tracks[s.track].role for s in r.plan.segments if s.tool_on]
        head = TrackRole.HEADLAND
        if r.case.work is WorkKind.PLOUGH:
            roles = roles[::-1]
        # the T-area tracks form one block at the start (harvest) or at the end (plough)
        first_w = roles.index(TrackRole.WORKING)
        assert first_w > 0 and set(roles[:first_w]) == {head} and head not in roles[first_w:]


def test_the_s_edge_decides_how_many_t_areas(results) -> None:
    import shapely

    for r in results:
        pieces = shapely.union_all(list(r.plan.headlands))
        assert len(getattr(pieces, "geoms", [pieces])) == r.case.t_areas
        assert pieces.within(PAPER_FIELD.buffer(1e-6))


def test_cli_prints_the_cases_and_writes_their_figures(tmp_path) -> None:
    res = CliRunner().invoke(app, ["cover-paper", "--out", str(tmp_path), "--json"])
    assert res.exit_code == 0, res.output
    rows = json.loads(res.stdout)
    assert [row["case"] for row in rows] == [c.name for c in PAPER_CASES]
    assert all(all(row["claims"].values()) for row in rows)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case0.png", "case1.png", "case2.png"]
