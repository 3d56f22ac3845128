"""The template plugin package installs into a fresh environment, is listed by the
registry there, passes its own conformance test and ``mypy --strict`` against the
installed gridpilot; the plugin docs quote it exactly.

The fresh environment sees exactly the packages of the environment running these
tests (gridpilot and its dependencies) and nothing of the base interpreter's
site-packages: a venv made with ``--system-site-packages`` would see the base
interpreter's packages instead, and pass only where those happen to be installed.
"""

from __future__ import annotations

import importlib.util
import json
import re
import shutil
from pathlib import Path

import pytest
from testkit.venvs import run, venv_beside_this_one

REPO = Path(__file__).resolve().parents[2]
TEMPLATE = REPO / "plugin-template"
DOCS = [REPO / "docs" / "plugins.md", TEMPLATE / "README.md"]

LIST_PLANNERS = """
import json, sys
from gridpilot.plugins.conformance import check_names
from gridpilot.plugins.registry import load_registry
registry = load_registry(strict=True)
info = registry.planners["template_wastar"]
json.dump({
    "names": registry.names(),
    "broken": [b.describe() for b in registry.broken],
    "template": info.describe(),
    "module_file": sys.modules[type(info.planner).__module__].__file__,
    "checks": check_names(info.planner),
}, sys.stdout)
"""


@pytest.fixture(scope="module")
def template_env(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(python, template copy): the template installed into a fresh venv."""
    tmp = tmp_path_factory.mktemp("template")
    python = venv_beside_this_one(tmp / "venv")
    # Install from a copy so no build/ or egg-info lands in the repository's template.
    template = tmp / "plugin-template"
    shutil.copytree(
        TEMPLATE,
        template,
        ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__", ".*_cache"),
    )
    run([python, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation", template], tmp)
    return python, template


@pytest.mark.slow
def test_template_installs_lists_and_passes_conformance(template_env: tuple[Path, Path]) -> None:
    python, template = template_env
    venv = python.parent.parent
    listed = json.loads(run([python, "-c", LIST_PLANNERS], template.parent).stdout)
    assert {"astar", "dijkstra", "template_wastar"} <= set(listed["names"])
    assert listed["broken"] == []
    described = listed["template"]
    assert described["distribution"] == "gridpilot-plugin-template"
    assert described["family"] == "bounded-suboptimal"
    assert described["params_defaults"] == {"weight": 2.0}
    # The planner came from the installed wheel, not from the source folder.
    assert Path(listed["module_file"]).is_relative_to(venv)

    tests = run([python, "-m", "pytest", "-q", "-p", "no:cacheprovider", "tests"], template)
    passed = re.search(r"(\d+) passed", tests.stdout)
    assert passed is not None, tests.stdout
    assert int(passed.group(1)) == len(listed["checks"]), tests.stdout
    assert "failed" not in tests.stdout and "error" not in tests.stdout.lower()


@pytest.mark.slow
def test_template_passes_mypy_strict_against_installed_gridpilot(
    template_env: tuple[Path, Path],
) -> None:
    if importlib.util.find_spec("mypy") is None:
        pytest.skip("mypy is not installed (it comes with the 'dev' extra)")
    python, template = template_env
    # gridpilot ships py.typed: without it mypy would not read its types at all and
    # report every gridpilot import as missing.
    run([python, "-m", "mypy", "--strict", "--no-incremental", "src", "tests"], template)


SNIPPET = re.compile(r"<!-- from: (?P<path>\S+) -->\n```(?P<lang>\w+)\n(?P<code>.*?)\n```", re.S)
FENCE = re.compile(r"^```(\w+)$", re.M)


def _snippets(doc: Path) -> list[tuple[Path, str]]:
    text = doc.read_text(encoding="utf-8")
    return [(doc.parent / m["path"], m["code"]) for m in SNIPPET.finditer(text)]


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.relative_to(REPO).as_posix())
def test_doc_snippets_are_quoted_from_the_template(doc: Path) -> None:
    snippets = _snippets(doc)
    assert len(snippets) >= 3, f"{doc} quotes too little of the template"
    for source, code in snippets:
        assert source.resolve().is_relative_to(TEMPLATE), f"{source} is not a template file"
        assert code in source.read_text(encoding="utf-8"), (
            f"this snippet of {doc.name} is not (any more) in {source}:\n{code}"
        )


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.relative_to(REPO).as_posix())
def test_every_code_block_is_a_checked_snippet(doc: Path) -> None:
    # Shell commands may stand alone; any python or toml block must come from a file.
    text = doc.read_text(encoding="utf-8")
    code_blocks = [m for m in FENCE.finditer(text) if m[1] in {"python", "toml"}]
    assert len(code_blocks) == len(_snippets(doc))
