"""The repository's static checks as tests: ruff, ruff format, mypy, and import direction.

ruff and mypy run as subprocesses of this interpreter (``python -m ruff`` /
``python -m mypy``) with the settings in ``pyproject.toml``; a failure names the
files that fail and shows the tool's output. They come with the ``dev`` extra, so in
CI they run; where one is not installed its test is skipped and says so.

The import-direction test reads every module's imports with :mod:`ast` (imports
inside functions included) and holds the layering of DESIGN.md section 1:
``service -> benchmarks -> selector -> plugins``, no HTTP or SQL below the service
layer, and no planner module importing another planner's module.
"""

from __future__ import annotations

import ast
import importlib.util
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
#: What the static tools check: the source packages, the migrations and the tests.
SOURCE = [p for p in ("plugins", "selector", "benchmarks", "service", "migrations", "tests",
                        "src/gridpilot/__init__.py")
          if (REPO / p).exists()]  # fmt: skip


def _tool(module: str) -> None:
    if importlib.util.find_spec(module) is None:
        pytest.skip(f"{module} is not installed (it comes with the 'dev' extra)")


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", *args], cwd=REPO, capture_output=True, text=True, timeout=900
    )


def _check(tool: str, proc: subprocess.CompletedProcess[str], pattern: str) -> None:
    """Fail naming the files ``pattern`` (group 1) finds in the output, then the output."""
    if proc.returncode == 0:
        return
    files = sorted({m.group(1) for m in re.finditer(pattern, proc.stdout, flags=re.MULTILINE)})
    listed = "\n".join(f"  {f}" for f in files) or "  (none named: see the output)"
    pytest.fail(
        f"{tool} failed (exit {proc.returncode}) in:\n{listed}\n\n{proc.stdout}{proc.stderr}",
        pytrace=False,
    )


def test_ruff_check() -> None:
    _tool("ruff")
    proc = _run("ruff", "check", "--output-format=concise", "--no-cache", *SOURCE)
    _check("ruff check", proc, r"^([^\s:]+\.py):\d+:\d+:")


def test_ruff_format() -> None:
    _tool("ruff")
    proc = _run("ruff", "format", "--check", "--no-cache", *SOURCE)
    # Older ruff lists "Would reformat: path"; newer shows a diff headed "--> path:l:c".
    _check("ruff format --check", proc, r"^(?:Would reformat: |\s*-->\s*)([^\s:]+)")


#: mypy's extra paths beyond pyproject's ``files``: test code held to the same bar.
MYPY_EXTRA = ["tests/plugins"]


@pytest.mark.slow
def test_mypy_strict() -> None:
    _tool("mypy")
    # pyproject's ``files`` (the source packages) plus MYPY_EXTRA, with its strict
    # settings; paths on the command line replace ``files``, so both are passed.
    with (REPO / "pyproject.toml").open("rb") as f:
        files = list(tomllib.load(f)["tool"]["mypy"]["files"])
    proc = _run("mypy", "--no-error-summary", "--show-error-codes", *files, *MYPY_EXTRA)
    _check("mypy", proc, r"^([^\s:]+\.py):\d+: error")


# -- import direction -------------------------------------------------------------------


def imported_modules(source: str, module: str) -> set[str]:
    """Absolute names of everything ``source`` (the text of ``module``) imports."""
    package = module.rsplit(".", 1)[0] if "." in module else ""
    names: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against the importing module's package
                parts = package.split(".") if package else []
                base = parts[: len(parts) - (node.level - 1)]
                prefix = ".".join([*base, node.module] if node.module else base)
            else:
                prefix = node.module or ""
            names.add(prefix)
            # "from pkg import mod" may import a module: keep the dotted names too.
            names.update(f"{prefix}.{alias.name}" for alias in node.names)
    return names


def _modules(folder: str) -> list[tuple[str, set[str]]]:
    out = []
    for path in sorted((REPO / folder).rglob("*.py")):
        # "plugins/grid.py" installs as "gridpilot.plugins.grid"; "pkg/__init__.py" is
        # named "pkg.__init__" so that relative imports resolve against "pkg".
        name = ".".join(["gridpilot", *path.relative_to(REPO).with_suffix("").parts])
        out.append((name, imported_modules(path.read_text(encoding="utf-8"), name)))
    return out


def _hits(names: set[str], banned: tuple[str, ...]) -> list[str]:
    return sorted(n for n in names if any(n == b or n.startswith(b + ".") for b in banned))


def _ours(*packages: str) -> tuple[str, ...]:
    return tuple(f"gridpilot.{p}" for p in packages)


#: What each layer must not import (DESIGN.md section 1). The migrations read the
#: models of gridpilot.benchmarks.db; nothing imports the migrations (they are found
#: as files, so there is no benchmarks <-> migrations cycle).
LAYERS = {
    "plugins": (*_ours("selector", "benchmarks", "service", "migrations"), "fastapi",
                "sqlalchemy", "alembic"),
    "selector": (*_ours("benchmarks", "service", "migrations"), "fastapi", "sqlalchemy"),
    "benchmarks": _ours("service", "migrations"),
    "migrations": _ours("service", "selector"),
    "service": _ours("migrations"),
}  # fmt: skip
#: The folders' names before they moved under gridpilot: importing one is a bug
#: (the same file would load twice, under two names, with two sets of classes).
BARE = ("plugins", "selector", "benchmarks", "service", "migrations")


def layer_violations(package: str, modules: list[tuple[str, set[str]]]) -> dict[str, list[str]]:
    """Module -> the names it imports that ``package``'s layer may not."""
    banned = (*LAYERS.get(package, ()), *BARE)
    return {module: hits for module, names in modules if (hits := _hits(names, banned))}


@pytest.mark.parametrize("package", sorted(LAYERS))
def test_imports_point_one_way(package: str) -> None:
    wrong = layer_violations(package, _modules(package))
    assert not wrong, f"{package}/ must not import {LAYERS[package] + BARE}: {wrong}"


def test_tests_import_only_installed_names() -> None:
    wrong = layer_violations("tests", _modules("tests"))
    assert not wrong, f"tests import the folders by their bare names: {wrong}"


@pytest.mark.parametrize(
    ("package", "planted"),
    [
        ("plugins", "from gridpilot.service.app import create_app"),
        ("plugins", "import gridpilot.selector"),
        ("selector", "from gridpilot.benchmarks import runner"),
        ("benchmarks", "import gridpilot.migrations"),
        ("plugins", "from plugins.grid import Grid"),
        ("service", "import service.app"),
    ],
)
def test_a_planted_import_fails_the_layering(package: str, planted: str) -> None:
    module = f"gridpilot.{package}.planted"
    assert layer_violations(package, [(module, imported_modules(planted, module))])


def test_no_planner_module_imports_another() -> None:
    planners = {
        f"gridpilot.plugins.builtin.{p.stem}"
        for p in (REPO / "plugins" / "builtin").glob("*.py")
        if p.stem != "__init__"
    }
    assert planners, "no planner modules found under plugins/builtin"
    wrong = {
        module: hits
        for module, names in _modules("plugins/builtin")
        if module in planners and (hits := _hits(names, tuple(planners - {module})))
    }
    assert not wrong, f"planner modules import other planner modules: {wrong}"


def test_every_package_folder_installs() -> None:
    # src/gridpilot links each top-level folder in; setuptools finds the packages there.
    linked = {p.name for p in (REPO / "src" / "gridpilot").iterdir() if p.is_symlink()}
    assert linked == set(BARE)
    for name in BARE:
        assert (REPO / "src" / "gridpilot" / name).resolve() == (REPO / name).resolve()


@pytest.mark.parametrize(
    ("source", "module", "expected"),
    [
        ("import fastapi.routing", "plugins.grid", {"fastapi.routing"}),
        ("from ..builtin import astar", "plugins.kernels.x", {"plugins.builtin.astar"}),
        ("from .astar import X", "plugins.builtin.dstar", {"plugins.builtin.astar.X"}),
        ("def f():\n    import sqlalchemy as sa\n", "selector.features", {"sqlalchemy"}),
    ],
    ids=["absolute", "relative-parent", "relative-sibling", "inside-a-function"],
)
def test_import_reader_sees_every_form(source: str, module: str, expected: set[str]) -> None:
    # The direction tests are only as good as this reader: each form must be caught.
    names = imported_modules(source, module)
    assert expected <= names
    assert _hits(names, tuple(n.split(".")[0] for n in expected))


@pytest.mark.parametrize("script", sorted((REPO / "scripts").glob("*.py")), ids=lambda p: p.name)
def test_script_imports(script: Path) -> None:
    # The scripts are not packaged, so nothing else imports them: one whose imports
    # broke (a function moved to another module) would fail only when someone runs it.
    spec = importlib.util.spec_from_file_location(f"_script_{script.stem}", script)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)  # the module level only: main() runs under __main__
    assert callable(getattr(module, "main", None)), f"{script.name} has no main()"
