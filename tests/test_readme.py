"""The README's Quick start: exactly two commands, the main job and the test suite.

The commands themselves are exercised elsewhere: `twr-opt compare` by
test_compare.py, the test command by .ci/run (which runs it verbatim, less its
install step). Here: the block has the agreed shape, every command the README
names exists in the CLI, and .ci/run runs the same test command.
"""

import re
from pathlib import Path

import pytest

from twr_opt.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def quick_start_commands() -> list[str]:
    section = README.split("## Quick start", 1)[1]
    block = re.search(r"```bash\n(.*?)```", section, re.S)
    assert block, "no bash block under Quick start"
    return [line for line in block.group(1).splitlines() if line.strip()]


def test_quick_start_has_two_commands():
    commands = quick_start_commands()
    assert len(commands) == 2
    assert "pip install ." in commands[0] and commands[0].endswith("twr-opt compare")
    assert "pip install '.[test]'" in commands[1] and commands[1].endswith("-m pytest")


def test_ci_runs_the_readme_test_command():
    ci = (ROOT / ".ci" / "run").read_text()
    assert 'pip install --quiet ".[test]"' in ci
    assert re.search(r"^python -m pytest$", ci, re.M)


@pytest.mark.parametrize("command", sorted(set(re.findall(r"`twr-opt (\w+)", README))))
def test_every_command_named_in_the_readme_exists(command):
    parser = build_parser()
    with pytest.raises(SystemExit) as exit_info:
        parser.parse_args([command, "--help"])
    assert exit_info.value.code == 0
