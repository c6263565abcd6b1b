"""The README's table of floating-base robots is what ``adaptive-rfpt robots --floating
--markdown`` prints: every floating-base robot of example-robot-data, once."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from adaptive_rfpt.cli.app import main
from adaptive_rfpt.robots import fixed_base_robots, floating_base_robots, load_robot

README = Path(__file__).resolve().parents[2] / "README.md"
HEADER = "| robot | DoF | usable | joints / reason / load |"


def readme_rows() -> list[str]:
    """The rows of the README's floating-base table (after its header and rule)."""
    lines = README.read_text(encoding="utf-8").splitlines()
    start = lines.index(HEADER) + 2
    rows = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        rows.append(line)
    return rows


def _cells(row: str) -> list[str]:
    return [c.strip() for c in row.strip("|").split("|")]


def test_the_readme_lists_every_floating_base_robot_once():
    names = [_cells(row)[0] for row in readme_rows()]
    assert names == floating_base_robots()
    assert len(names) == 41  # example-robot-data 5.0
    assert not set(names) & set(fixed_base_robots())


def test_the_readme_gives_the_dof_with_a_fixed_base():
    rows = {_cells(row)[0]: _cells(row) for row in readme_rows()}
    for name in ("so101", "b1_z1"):
        assert rows[name][1] == str(load_robot(name, fix_base=True).n)
        assert rows[name][2] == "--fix-base"


@pytest.mark.slow
def test_the_readme_table_is_the_commands_output(capsys):
    assert main(["robots", "--floating", "--markdown"]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert printed[0] == HEADER
    assert printed[2:] == readme_rows()
    assert all(re.match(r"\| \S+ \| (\d+|-) \| ", row) for row in printed[2:])
