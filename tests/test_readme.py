"""The README: its Quick start has exactly two commands, its Python runs as written.

The commands themselves are exercised elsewhere: `twr-opt compare` by
test_compare.py, the test command by .ci/run (which runs it verbatim, less its
install step). Here: the block has the agreed shape, every command the README
names exists in the CLI, .ci/run runs the same test command, and every
```python block executes, each in a fresh namespace (a few seconds).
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


def python_blocks(text: str = README) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", text, re.S | re.M)


def test_the_readme_has_python():
    blocks = python_blocks()
    assert blocks and all(block.strip() for block in blocks)
    assert python_blocks("x\n```python\na = 1\n```\n```bash\nls\n```\n") == ["a = 1\n"]


@pytest.mark.parametrize("index", range(len(python_blocks())), ids=lambda k: f"block{k + 1}")
def test_python_block_runs_as_written(index, tmp_path, monkeypatch):
    """Executed as a user would paste it: fresh namespace, an empty working directory."""
    monkeypatch.chdir(tmp_path)
    code = compile(python_blocks()[index], f"README.md, python block {index + 1}", "exec")
    exec(code, {"__name__": "__main__"})


@pytest.mark.parametrize("command", sorted(set(re.findall(r"`twr-opt (\w+)", README))))
def test_every_command_named_in_the_readme_exists(command):
    parser = build_parser()
    with pytest.raises(SystemExit) as exit_info:
        parser.parse_args([command, "--help"])
    assert exit_info.value.code == 0
