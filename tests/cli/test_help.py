"""Every command of the field, grid, orchard and spray families explains itself."""

from __future__ import annotations

import pytest
import typer.main
from typer.testing import CliRunner

from agriplan.cli.main import app

runner = CliRunner()
FAMILIES = ("field", "grid", "orchard", "spray")


def _commands() -> list[tuple[str, ...]]:
    root = typer.main.get_command(app)
    found: list[tuple[str, ...]] = []
    for family in FAMILIES:
        group = root.commands[family]
        found.append((family,))
        if hasattr(group, "commands"):
            found += [(family, name) for name in group.commands]
    return found


@pytest.mark.parametrize("path", _commands(), ids=" ".join)
def test_help_says_what_and_gives_an_example(path):
    res = runner.invoke(app, [*path, "--help"], env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert "Example" in res.stdout and f"agriplan {path[0]}" in res.stdout


@pytest.mark.parametrize("path", [p for p in _commands() if len(p) == 2], ids=" ".join)
def test_every_option_has_help(path):
    root = typer.main.get_command(app)
    command = root.commands[path[0]].commands[path[1]]
    for param in command.params:
        if param.param_type_name == "option" and param.name != "help":
            assert param.help, f"{' '.join(path)} {param.opts[0]} has no help text"


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["cover", "--bogus"], "No such option: --bogus (see agriplan cover -h)"),
        (["spray", "experiment", "--out", "x", "--units", "0"], "Invalid value for '--units'"),
        (["grid", "path", "a.map", "--start", "1,1", "--goal", "2,2", "-a", "bfs"], "'bfs'"),
        (["nosuch"], "No such command 'nosuch'"),
    ],
)
def test_usage_errors_are_one_line_exit_2(args, says):
    res = runner.invoke(app, args)
    assert res.exit_code == 2
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and says in lines[0]


def test_a_command_that_succeeds_exits_0_and_help_still_shows():
    assert runner.invoke(app, ["version"]).exit_code == 0
    res = runner.invoke(app, ["cover", "--help"])
    assert res.exit_code == 0 and "Usage" in res.stdout


@pytest.mark.parametrize("args", [[], ["cover"], ["orchard"]])
def test_no_arguments_show_the_help_without_an_error_line(args):
    res = runner.invoke(app, args)
    assert "Usage" in res.output and "error:" not in res.output
