"""``gridpilot plan --render ascii|FILE.png`` on the MovingAI sample maps and on small
hand-made grids: the marks sit on the planned cells, large maps are cropped to the
path, the PNG is an image of the map with a legend."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from service_helpers import movingai_map_params, scenarios_for

from gridpilot.plugins.formats import grid_from_rows, read_movingai_map
from gridpilot.service.cli import main
from gridpilot.service.cli.render import CROP_HEIGHT, CROP_WIDTH, ascii_map


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_ascii_marks_every_path_cell_and_shared_cells() -> None:
    grid = grid_from_rows(["....", ".##.", "...."])
    one = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [3, 1], [3, 2]])
    two = np.array([[0, 0], [0, 1], [0, 2], [1, 2], [2, 2], [3, 2]])
    text = ascii_map(grid, {"a": one, "b": two}, (0, 0), (3, 2))
    lines = text.splitlines()
    assert lines[:3] == ["S***", "o##*", "oooG"]
    assert "* a (6 cells)" in lines[3] and "o b (6 cells)" in lines[3]
    shared = ascii_map(grid, {"a": one, "b": one}, (0, 0), (3, 2)).splitlines()
    assert shared[0] == "S+++"


@pytest.mark.movingai
@pytest.mark.parametrize("map_path", movingai_map_params())
def test_render_ascii_on_movingai_maps(
    capsys: pytest.CaptureFixture[str], map_path: Path, movingai: Path
) -> None:
    grid = read_movingai_map(map_path)
    sc = scenarios_for(map_path, 3)[-1]
    start, goal = ",".join(map(str, sc.start)), ",".join(map(str, sc.goal))
    code, out, err = run(
        capsys, "plan", "--map", str(map_path), "--start", start, "--goal", goal,
        "--no-memory", "--render", "ascii", "--json",
    )  # fmt: skip
    assert code == 2 and "--render FILE.png" in err  # ascii would break the JSON
    code, out, _ = run(
        capsys, "plan", "--map", str(map_path), "--start", start, "--goal", goal,
        "--no-memory", "--render", "ascii",
    )  # fmt: skip
    assert code == 0
    lines = out.splitlines()
    legend = lines[-1]
    assert legend.startswith(f"S start {sc.start}") and "* astar" in legend
    body = lines[lines.index(next(x for x in lines if x.startswith(("(x ", "#", ".")))) : -1]
    x0 = y0 = 0
    if grid.width > CROP_WIDTH or grid.height > CROP_HEIGHT:
        header = body.pop(0)
        assert header.startswith("(x ") and f"of the {grid.width}x{grid.height} map" in header
        x0, y0 = (int(part.split()[1].split("..")[0]) for part in header[1:-1].split(", ")[:2])
        assert len(body) < grid.height or len(body[0]) < grid.width
    canvas = np.array([list(row) for row in body])
    assert canvas[sc.start[1] - y0, sc.start[0] - x0] == "S"
    assert canvas[sc.goal[1] - y0, sc.goal[0] - x0] == "G"
    stars = {(int(x) + x0, int(y) + y0) for y, x in zip(*np.nonzero(canvas == "*"), strict=True)}
    assert stars and all(grid.is_free(c) for c in stars)
    assert len(stars) + 2 == int(legend.split("* astar (")[1].split()[0])  # path minus S and G
    blocked = {(int(x) + x0, int(y) + y0) for y, x in zip(*np.nonzero(canvas == "#"), strict=True)}
    assert all(not grid.is_free(c) for c in blocked)


@pytest.mark.movingai
def test_render_png_with_several_planners(
    capsys: pytest.CaptureFixture[str], movingai: Path, tmp_path: Path
) -> None:
    from matplotlib.image import imread

    map_path = next(p for p in movingai.rglob("den520d.map"))
    sc = scenarios_for(map_path, 3)[-1]
    out_png = tmp_path / "paths.png"
    code, out, _ = run(
        capsys, "plan", "--map", str(map_path), "--start", ",".join(map(str, sc.start)),
        "--goal", ",".join(map(str, sc.goal)), "--planner", "astar,jps,rtaastar",
        "--no-memory", "--render", str(out_png), "--json",
    )  # fmt: skip
    assert code == 0
    plans = json.loads(out[: out.rindex("}") + 1])["plans"]
    assert [p["planner"] for p in plans] == ["astar", "jps", "rtaastar"]
    assert all(sc.agrees(p["metrics"]["path_cost"]) for p in plans[:2])
    assert out.rstrip().endswith(f"wrote {out_png}")
    image = imread(out_png)
    assert image.shape[0] > 300 and image.shape[1] > 600
    # The paths' colours are in the picture (Tableau blue, orange and red).
    rgb = (image[..., :3] * 255).round().astype(int).reshape(-1, 3)
    for colour in ((0x4E, 0x79, 0xA7), (0xF2, 0x8E, 0x2B), (0xE1, 0x57, 0x59)):
        assert (np.abs(rgb - colour).sum(axis=1) < 30).sum() > 20, colour


def test_render_refuses_other_file_types(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    rows = tmp_path / "m.txt"
    rows.write_text("....\n.##.\n....\n")
    base = ["plan", "--map", str(rows), "--start", "0,0", "--goal", "3,2", "--no-memory"]
    code, _, err = run(capsys, *base, "--render", str(tmp_path / "out.jpg"))
    assert code == 2 and "ending in .png" in err
    code, _, err = run(capsys, *base, "--render", str(tmp_path / "nope" / "out.png"))
    assert code == 2 and "does not exist" in err


@pytest.mark.movingai
def test_navigate_renders_its_trajectory(
    capsys: pytest.CaptureFixture[str], movingai: Path, tmp_path: Path
) -> None:
    map_path = next(movingai.rglob("arena.map"))
    grid = read_movingai_map(map_path)
    base = ["navigate", "--map", str(map_path), "--start", "1,7", "--goal", "47,46",
            "--planner", "dstar_lite", "--unknown"]  # fmt: skip
    code, out, _ = run(capsys, *base, "--json", "--render", str(tmp_path / "walk.png"))
    assert code == 0 and (tmp_path / "walk.png").stat().st_size > 10_000
    trajectory = json.loads(out[: out.rindex("}") + 1])["trajectory"]
    code, out, _ = run(capsys, *base, "--render", "ascii")
    assert code == 0
    lines = out.splitlines()
    body = lines[-1 - grid.height : -1]  # 49 x 49: not cropped
    assert lines[-1].startswith("S start (1, 7)") and "dstar_lite trajectory" in lines[-1]
    marked = {(x, y) for y, row in enumerate(body) for x, ch in enumerate(row) if ch in "*SG"}
    assert marked == {tuple(c) for c in trajectory}
