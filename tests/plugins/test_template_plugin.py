"""The template plugin package installs into a fresh environment, is listed by the
registry there and passes its own conformance test; the plugin docs quote it exactly."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
TEMPLATE = REPO / "plugin-template"
DOCS = [REPO / "docs" / "plugins.md", TEMPLATE / "README.md"]

LIST_PLANNERS = """
import json, sys
from plugins.conformance import check_names
from plugins.registry import load_registry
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


def _run(args: list[str | Path], cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))}
    proc = subprocess.run(
        [str(a) for a in args], cwd=cwd, env=env, capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, f"{args} failed:\n{proc.stdout}\n{proc.stderr}"
    return proc


@pytest.mark.slow
def test_template_installs_lists_and_passes_conformance(tmp_path: Path) -> None:
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--system-site-packages", venv], tmp_path)
    python = venv / "bin" / "python"
    # Install from a copy so no build/ or egg-info lands in the repository's template.
    template = tmp_path / "plugin-template"
    shutil.copytree(
        TEMPLATE,
        template,
        ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__", ".*_cache"),
    )
    pip: list[str | Path] = [python, "-m", "pip", "install", "-q", "--no-deps"]
    _run([*pip, "-e", REPO], tmp_path)
    _run([*pip, template], tmp_path)

    listed = json.loads(_run([python, "-c", LIST_PLANNERS], tmp_path).stdout)
    assert {"astar", "dijkstra", "template_wastar"} <= set(listed["names"])
    assert listed["broken"] == []
    described = listed["template"]
    assert described["distribution"] == "gridpilot-plugin-template"
    assert described["family"] == "bounded-suboptimal"
    assert described["params_defaults"] == {"weight": 2.0}
    # The planner came from the installed wheel, not from the source folder.
    assert Path(listed["module_file"]).is_relative_to(venv)

    tests = _run([python, "-m", "pytest", "-q", "-p", "no:cacheprovider", "tests"], template)
    passed = re.search(r"(\d+) passed", tests.stdout)
    assert passed is not None, tests.stdout
    assert int(passed.group(1)) == len(listed["checks"]), tests.stdout
    assert "failed" not in tests.stdout and "error" not in tests.stdout.lower()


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
