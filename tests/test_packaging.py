"""gridpilot installs as one import package, ``gridpilot``, and survives beside other
distributions that ship generic top-level packages; its Python facade works."""

from __future__ import annotations

import json
import shutil
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from testkit.venvs import run, venv_beside_this_one

import gridpilot
from gridpilot.plugins.errors import BlockedEndpointError, UnknownPlannerError
from gridpilot.plugins.grid import Grid

REPO = Path(__file__).resolve().parent.parent
FOLDERS = ("plugins", "selector", "benchmarks", "service", "migrations")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    # A copy, so that the build leaves nothing (build/, egg-info) in the repository.
    source = out / "src-copy"
    shutil.copytree(
        REPO,
        source,
        symlinks=True,
        ignore=shutil.ignore_patterns(".git", ".venv", "build", "*.egg-info", "__pycache__"),
    )
    args = ["-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w", out]
    run([sys.executable, *args, source], out)
    (built,) = out.glob("gridpilot-*.whl")
    return built


@pytest.mark.slow
def test_the_wheel_has_one_top_level_package(wheel: Path) -> None:
    names = zipfile.ZipFile(wheel).namelist()
    top = {n.split("/")[0] for n in names}
    assert {t for t in top if not t.endswith(".dist-info")} == {"gridpilot"}
    for folder in FOLDERS:
        assert f"gridpilot/{folder}/__init__.py" in names
    assert "gridpilot/py.typed" in names
    assert "gridpilot/migrations/script.py.mako" in names
    web = "gridpilot/service/web/static/"  # the page and the offline docs' assets
    for asset in ("index.html", "js/main.js", "vendor/redoc/redoc.standalone.js",
                  "vendor/swagger-ui/swagger-ui-bundle.js", "vendor/uplot/LICENSE"):  # fmt: skip
        assert web + asset in names, asset
    entry_points = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
    text = zipfile.ZipFile(wheel).read(entry_points).decode()
    assert "astar = gridpilot.plugins.builtin.astar:AStarPlanner" in text
    assert "gridpilot = gridpilot.service.cli:main" in text


CLASH_PACKAGES = ("benchmarks", "service", "plugins")
PLAN_SCRIPT = """
import json, sys
import gridpilot
from gridpilot.plugins.formats import grid_from_rows
grid = grid_from_rows(["....", ".##.", "...."])
reply = gridpilot.plan(grid, (0, 0), (3, 2), planner="astar").to_json()
import benchmarks, service, plugins
json.dump({"reply": reply, "clash": [benchmarks.WHO, service.WHO, plugins.WHO]}, sys.stdout)
"""


def _clashing_distribution(root: Path) -> Path:
    # Another distribution with the generic top-level names gridpilot's folders have.
    root.mkdir()
    (root / "pyproject.toml").write_text(
        '[build-system]\nrequires = ["setuptools>=64"]\nbuild-backend = "setuptools.build_meta"\n'
        '[project]\nname = "clashing-generic-names"\nversion = "1.0"\n'
        "[tool.setuptools]\npackages = [" + ", ".join(f'"{p}"' for p in CLASH_PACKAGES) + "]\n",
        encoding="utf-8",
    )
    for name in CLASH_PACKAGES:
        (root / name).mkdir()
        (root / name / "__init__.py").write_text(f"WHO = 'clash-{name}'\n", encoding="utf-8")
    return root


@pytest.mark.slow
def test_installed_wheel_beside_generic_top_level_packages(wheel: Path, tmp_path: Path) -> None:
    python = venv_beside_this_one(tmp_path / "venv")
    pip = [python, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation"]
    clash = _clashing_distribution(tmp_path / "clash")
    run([*pip, clash], tmp_path)
    run([*pip, wheel], tmp_path)
    # The installed wheel, not the repository, is what runs (cwd is not the repo).
    where = run([python, "-c", "import gridpilot; print(gridpilot.__file__)"], tmp_path)
    assert Path(where.stdout.strip()).is_relative_to(tmp_path / "venv")
    gridpilot_cli = tmp_path / "venv" / "bin" / "gridpilot"
    listed = json.loads(run([gridpilot_cli, "planners", "--json"], tmp_path).stdout)
    assert {"astar", "dijkstra", "jps"} <= {p["name"] for p in listed["planners"]}
    assert listed["broken"] == []
    out = json.loads(run([python, "-c", PLAN_SCRIPT], tmp_path).stdout)
    assert out["reply"]["status"] == "found" and out["reply"]["planner"] == "astar"
    assert out["clash"] == [f"clash-{p}" for p in CLASH_PACKAGES]


def test_no_folder_is_importable_by_its_bare_name_when_installed(tmp_path: Path) -> None:
    # From a folder other than the repository (which would be on sys.path as cwd).
    for folder in FOLDERS:
        proc = run([sys.executable, "-c", f"import {folder}"], tmp_path, check=False)
        assert proc.returncode != 0 and "ModuleNotFoundError" in proc.stderr, folder


def test_this_session_loaded_no_folder_under_its_bare_name() -> None:
    # Two names for one file would mean two Planner classes: isinstance and except
    # could silently disagree.
    loaded = {name for name in sys.modules if name.split(".")[0] in FOLDERS}
    assert not loaded, f"loaded under bare names: {sorted(loaded)[:10]}"


# --- the facade ---------------------------------------------------------------------


def test_facade_loads_a_map_and_plans_by_priority(tmp_path: Path) -> None:
    path = tmp_path / "arena.map"
    path.write_text("type octile\nheight 3\nwidth 5\nmap\n.....\n.@@@.\n.....\n", encoding="ascii")
    grid = gridpilot.load_map(path)
    assert (grid.width, grid.height) == (5, 3)
    result = gridpilot.plan(grid, (0, 0), (4, 2), priority="solving_time")
    assert result.decision is not None and result.planner == result.decision.planner
    assert str(result.status) == "found"
    assert tuple(result.path[0]) == (0, 0) and tuple(result.path[-1]) == (4, 2)
    reply = result.to_json()
    assert set(reply) == {"status", "planner", "path", "metrics", "measured", "selection"}
    assert reply["selection"]["method"] == "selector" and reply["selection"]["rule"]


def test_facade_named_planner_matches_the_optimum() -> None:
    blocked = np.zeros((20, 30), dtype=bool)
    blocked[5:15, 10] = True
    grid = Grid(blocked)
    jps = gridpilot.plan(grid, (1, 1), (28, 18), planner="jps")
    dijkstra = gridpilot.plan(grid, (1, 1), (28, 18), planner="dijkstra")
    assert jps.decision is None and jps.to_json()["selection"]["method"] == "explicit"
    assert jps.metrics["path_cost"] == pytest.approx(dijkstra.metrics["path_cost"])


def test_facade_raises_the_typed_errors() -> None:
    blocked = np.zeros((4, 4), dtype=bool)
    blocked[0, 0] = True
    grid = Grid(blocked)
    with pytest.raises(BlockedEndpointError):
        gridpilot.plan(grid, (0, 0), (3, 3), planner="astar")
    with pytest.raises(UnknownPlannerError, match="astar"):
        gridpilot.plan(grid, (1, 1), (3, 3), planner="a_star")


def test_facade_reply_has_the_service_reply_fields() -> None:
    from gridpilot.service.schemas import PlanResponse

    grid = Grid(np.zeros((3, 3), dtype=bool))
    reply = gridpilot.plan(grid, (0, 0), (2, 2), planner="astar").to_json()
    PlanResponse.model_validate({**reply, "map": None})
