"""The package's architecture: layers, module size, docstrings and ``__all__``, no pointers outside.

Layers, lowest first (``docs/conventions.md``, "Layers"): a module may import
its own layer and the layers below it, never one above; nothing imports
``cli``. The curated top level ``twr_opt/__init__.py`` imports from several
layers and is exempt as an importer; as a target (``from .. import
__version__``) it counts as the highest layer it imports from.
Everything here reads the source (``ast``), so a violation is found even in
a module that no test imports.
"""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest

import twr_opt

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "twr_opt"

LAYERS = ("util", "drive", "model", "path", "paper", "ocp", "studies", "plots", "output", "sweep", "cli")
MAX_LINES = 400


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def rel(path: Path) -> str:
    return str(path.relative_to(ROOT))


@cache
def tree(name: str) -> ast.Module:
    return ast.parse(MODULES[name].read_text(), filename=str(MODULES[name]))


def layer_of(name: str) -> int | None:
    """Index in LAYERS of a module ``twr_opt.<layer>...``; None if in no layer.

    ``twr_opt`` itself: the highest layer it imports from (importing it imports those).
    """
    parts = name.split(".")
    if parts == ["twr_opt"]:
        return max(layer_of(i.target) or 0 for i in imports_of("twr_opt") if i.target != "twr_opt")
    return LAYERS.index(parts[1]) if parts[1] in LAYERS else None


def is_module(name: str) -> bool:
    return name in MODULES


@dataclass(frozen=True)
class Import:
    source: str   # importing module
    line: int
    target: str   # imported twr_opt module


def from_module(name: str, node: ast.ImportFrom, is_package: bool) -> str:
    """The module a ``from ... import`` in module ``name`` reads from, as an absolute name."""
    if not node.level:
        return node.module or ""
    base = (name if is_package else name.rpartition(".")[0]).split(".")
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imports_of(name: str, module: ast.Module | None = None, is_package: bool | None = None) -> list[Import]:
    """Every import of a ``twr_opt`` module in ``name``, relative or absolute, anywhere in the file.

    ``module`` and ``is_package`` default to the file's own (given: a probe's source).
    """
    module = tree(name) if module is None else module
    is_package = MODULES[name].name == "__init__.py" if is_package is None else is_package
    found = []
    for node in ast.walk(module):
        if isinstance(node, ast.Import):
            found += [Import(name, node.lineno, a.name) for a in node.names
                      if a.name == "twr_opt" or a.name.startswith("twr_opt.")]
        elif isinstance(node, ast.ImportFrom):
            target = from_module(name, node, is_package)
            if target != "twr_opt" and not target.startswith("twr_opt."):
                continue
            for alias in node.names:  # ``from pkg import submodule`` imports the submodule
                sub = f"{target}.{alias.name}"
                found.append(Import(name, node.lineno, sub if is_module(sub) else target))
    return sorted(found, key=lambda i: i.line)


def violations_in(name: str, imports: list[Import]) -> list[str]:
    """The imports of module ``name`` against the layer order, as ``file:line -> target (why)``."""
    path = "/".join(name.split(".")) + (".py" if name not in MODULES or MODULES[name].name != "__init__.py"
                                        else "/__init__.py")
    own = layer_of(name)
    if own is None:
        return [f"{path}: in no layer (one of {', '.join(LAYERS)})"]
    bad = []
    for imp in imports:
        target = layer_of(imp.target)
        if target is None or not is_module(imp.target):
            why = "something that is not a module of the package"
        elif target == LAYERS.index("cli") and own != target:
            why = "into cli"
        elif target > own:
            why = "upward" if imp.target != "twr_opt" else \
                f"the top level, which imports {LAYERS[target]} (import from the layer instead)"
        else:
            continue
        bad.append(f"{path}:{imp.line} -> {imp.target} ({LAYERS[own]} imports {why})")
    return bad


def import_violations() -> list[str]:
    return [v for name in MODULES if name != "twr_opt"  # the curated top level is exempt
            for v in violations_in(name, imports_of(name))]


def test_the_layers_cover_the_package():
    """The resolver sees the package: no module outside a layer, and cli imports its commands."""
    present = {name.split(".")[1] for name in MODULES if name != "twr_opt"}
    assert present <= set(LAYERS), sorted(present - set(LAYERS))
    assert {"util", "model", "path", "ocp", "cli"} <= present
    assert "twr_opt.cli.compare" in {i.target for i in imports_of("twr_opt.cli")}


def test_imports_run_downward():
    bad = import_violations()
    print("\n".join(bad))
    assert not bad, "imports against the layer order:\n" + "\n".join(bad)


def test_the_import_check_can_fail():
    """A model module importing ocp (relative) and cli (absolute, inside a function), and its own layer;
    util importing the top level (which imports the model at least); sweep may (``__version__``)."""
    source = ast.parse("from ..ocp import problem\nfrom . import layout\n"
                       "def f():\n    import twr_opt.cli\n    from ..util import checks\n")
    found = violations_in("twr_opt.model._probe", imports_of("twr_opt.model._probe", source, False))
    assert found == ["twr_opt/model/_probe.py:1 -> twr_opt.ocp.problem (model imports upward)",
                     "twr_opt/model/_probe.py:4 -> twr_opt.cli (model imports into cli)"]
    found = violations_in("twr_opt.util._probe", imports_of(
        "twr_opt.util._probe", ast.parse("from twr_opt import Robot"), False))
    assert len(found) == 1
    assert found[0].startswith("twr_opt/util/_probe.py:1 -> twr_opt (util imports the top level")
    assert violations_in("twr_opt.sweep._probe", imports_of(
        "twr_opt.sweep._probe", ast.parse("from .. import __version__"), False)) == []
    within = ast.parse("from .. import problem\nfrom .gauss import Gauss\nfrom ...path import Path\n")
    targets = [i.target for i in imports_of("twr_opt.ocp.collocation", within, True)]
    assert targets == ["twr_opt.ocp.problem", "twr_opt.ocp.collocation.gauss", "twr_opt.path"]


def test_no_module_is_too_long():
    long = {rel(p): n for p in MODULES.values() if (n := len(p.read_text().splitlines())) > MAX_LINES}
    print("\n".join(f"{k}: {n} lines" for k, n in sorted(long.items())))
    assert not long, f"modules over {MAX_LINES} lines: {long}"


# ---------------------------------------------------------------- docstrings and __all__
def top_level_bindings(module: ast.Module) -> dict[str, ast.stmt]:
    """Names bound at module level (also under if/try), with the statement that binds them."""
    bound: dict[str, ast.stmt] = {}

    def visit(body):
        for stmt in body:
            if isinstance(stmt, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                bound[stmt.name] = stmt
            elif isinstance(stmt, ast.Assign | ast.AnnAssign | ast.AugAssign):
                targets = stmt.targets if isinstance(stmt, ast.Assign) else [stmt.target]
                for target in targets:
                    for node in ast.walk(target):
                        if isinstance(node, ast.Name):
                            bound[node.id] = stmt
            elif isinstance(stmt, ast.Import | ast.ImportFrom):
                for alias in stmt.names:
                    bound[alias.asname or alias.name.split(".")[0]] = stmt
            elif isinstance(stmt, ast.If | ast.Try):
                visit(stmt.body)
                visit(stmt.orelse)
                for handler in getattr(stmt, "handlers", []):
                    visit(handler.body)
                visit(getattr(stmt, "finalbody", []))
    visit(module.body)
    return bound


def static_all(module: ast.Module) -> list[str] | None:
    """The module's ``__all__`` as a literal list of strings; None if it has none (or not literal)."""
    for stmt in module.body:
        if isinstance(stmt, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "__all__"
                                                for t in stmt.targets):
            try:
                value = ast.literal_eval(stmt.value)
            except ValueError:
                return None
            return list(value) if all(isinstance(v, str) for v in value) else None
    return None


def test_every_module_has_a_docstring_and_all():
    bad = []
    for name, path in MODULES.items():
        module = tree(name)
        if not (ast.get_docstring(module) or "").strip():
            bad.append(f"{rel(path)}: no module docstring")
        names = static_all(module)
        if names is None:
            bad.append(f"{rel(path)}: no literal __all__")
            continue
        bound = top_level_bindings(module)
        if missing := [n for n in names if n not in bound]:
            bad.append(f"{rel(path)}: __all__ names what it does not bind: {missing}")
        if len(set(names)) != len(names):
            bad.append(f"{rel(path)}: __all__ repeats a name")
    print("\n".join(bad))
    assert not bad, "\n".join(bad)


def definition(module: str, name: str, depth: int = 0) -> tuple[str, ast.stmt]:
    """Follow ``from .x import name`` to the module that defines ``name``: (module, statement).

    A name that is a submodule resolves to that module (statement: its first).
    """
    assert depth < 10, f"import cycle looking for {name}"
    stmt = top_level_bindings(tree(module))[name]
    if isinstance(stmt, ast.ImportFrom):
        source = from_module(module, stmt, MODULES[module].name == "__init__.py")
        original = next(a.name for a in stmt.names if (a.asname or a.name) == name)
        if is_module(f"{source}.{original}"):
            return f"{source}.{original}", tree(f"{source}.{original}").body[0]
        if is_module(source):
            return definition(source, original, depth + 1)
    return module, stmt


def has_doc(stmt: ast.stmt, body: list[ast.stmt], lines: list[str]) -> bool:
    """A def or class with a docstring; a constant followed by a string (an attribute docstring)
    or right under a comment. ``body``, ``lines``: the module's statements and source lines."""
    if body and stmt is body[0] and ast.get_docstring(ast.Module(body=body, type_ignores=[])):
        return True  # a module
    if isinstance(stmt, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
        return bool((ast.get_docstring(stmt) or "").strip())
    if stmt not in body:
        return False
    after = body[body.index(stmt) + 1:body.index(stmt) + 2]
    if after and isinstance(after[0], ast.Expr) and isinstance(after[0].value, ast.Constant) \
            and isinstance(after[0].value.value, str) and after[0].value.value.strip():
        return True
    above = lines[stmt.lineno - 2].strip() if stmt.lineno >= 2 else ""
    return above.startswith("#") and len(above.lstrip("#: ")) > 0


def test_the_top_level_is_curated():
    expected = {"Robot", "RobotParams", "PARAM_NAMES", "Layout", "InverseDynamics", "ForwardDynamics",
                "paper_path", "Path", "Line", "SineArc", "CircularArc", "PathTracking",
                "VelocityProfileProblem", "PathDynamics", "OptimalProfile", "OBJECTIVES", "LIMITS",
                "DEFAULT_LIMITS"}
    assert expected <= set(twr_opt.__all__), sorted(expected - set(twr_opt.__all__))
    assert sorted(twr_opt.__all__) == sorted(static_all(tree("twr_opt")))
    for name in twr_opt.__all__:
        assert getattr(twr_opt, name) is not None


@pytest.mark.parametrize("name", twr_opt.__all__)
def test_every_public_name_has_a_docstring(name):
    module, stmt = definition("twr_opt", name)
    body, lines = tree(module).body, MODULES[module].read_text().splitlines()
    documented = has_doc(stmt, body, lines)
    assert documented, f"{name} ({rel(MODULES[module])}:{stmt.lineno}) has no docstring"


def test_the_docstring_check_can_fail():
    source = "X = (1, 2)\nY = 3\n'''Y: three.'''\ndef f():\n    pass\n# Z: four.\nZ = 4\n"
    module = ast.parse(source)
    bound = top_level_bindings(module)
    assert [has_doc(bound[n], module.body, source.splitlines()) for n in "XYfZ"] == [False, True, False, True]
    assert definition("twr_opt", "Robot")[0] == "twr_opt.model.robot"
    assert static_all(ast.parse("__all__ = ['a'] + ['b']")) is None


# ---------------------------------------------------------------- no pointers outside the repository
POINTERS = re.compile(
    r"MODEL\.md|STYLE\.md|\.\./shared|/work/shared"
    r"|\bissues?\s*(?:no\.?\s*)?#?\s*\d+"            # "issue 4", "Issue #4"
    r"|(?<![\w\"'#&/])#\d{1,4}\b(?![\"'])",           # "#5" (not a colour literal "#333")
    re.IGNORECASE)
SCANNED = ["twr_opt", "benchmarks", "problems", "notebooks", "docs", "README.md"]


def scanned_files() -> list[Path]:
    files = []
    for entry in SCANNED:
        path = ROOT / entry
        files += [path] if path.is_file() else sorted(
            p for p in path.rglob("*") if p.suffix in {".py", ".md", ".ipynb", ".toml", ".txt", ".rst"})
    return files


def pointers(text: str) -> list[tuple[int, str]]:
    return [(text.count("\n", 0, m.start()) + 1, m.group(0)) for m in POINTERS.finditer(text)]


def test_no_pointer_outside_the_repository():
    files = scanned_files()
    assert len(files) > 20 and ROOT / "README.md" in files
    bad = [f"{rel(p)}:{line}: {hit!r}" for p in files for line, hit in pointers(p.read_text())]
    print("\n".join(bad))
    assert not bad, "\n".join(bad)


# A markdown link, or a path in backticks with a folder and a file suffix: `docs/conventions.md`.
REFERENCES = re.compile(r"\]\(([^)#\s]+)\)|`([\w.-]+(?:/[\w.-]+)+\.(?:md|py|ipynb|toml|png|csv|json))`")


def references(text: str) -> list[str]:
    return [m.group(1) or m.group(2) for m in REFERENCES.finditer(text)]


def test_the_docs_point_inside_the_repository():
    """Every file README.md and docs/ link to or name by path is in the repository."""
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    bad = []
    for page in pages:
        for ref in references(page.read_text()):
            if ref.startswith(("http://", "https://")):
                continue
            if not ((page.parent / ref).exists() or (ROOT / ref).exists()):
                bad.append(f"{rel(page)}: {ref}")
    assert any(references(page.read_text()) for page in pages)
    assert not bad, f"not in the repository: {bad}"


def test_the_reference_check_can_fail():
    text = "see [x](docs/a.md), `paper/noga.md` and `x.md`, not `a / b`"
    assert references(text) == ["docs/a.md", "paper/noga.md"]


@pytest.mark.parametrize("text, hit", [
    ("see ../shared/MODEL.md", ["../shared", "MODEL.md"]), ("# fixes issue 4", "issue 4"),
    ("(Issue #12)", "Issue #12"),
    ("as in #5.", "#5"), ("STYLE.md", "STYLE.md"), ("color='#333'", None), ("x = 1  # 5 m", None),
    ("tissue 3", None)])
def test_the_pointer_check_can_fail(text, hit):
    assert [h for _, h in pointers(text)] == (hit if isinstance(hit, list) else [hit] if hit else [])
