"""Map patches over HTTP, and ``gridpilot scen`` on version-2 files: both give the
same answers to the same scenario."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from service_helpers import InProcess, assert_problem
from testkit.scen2 import random_scenario

from gridpilot.plugins.grid import Grid
from gridpilot.plugins.scen2 import Paste, Query, write_scen2
from gridpilot.service.cli import main

pytest_plugins = ["service_fixtures"]


def _store(client: InProcess, rows: list[str]) -> str:
    response = client.post("/v1/maps", json={"rows": rows})
    assert response.status_code in (200, 201), response.text
    map_id: str = response.json()["id"]
    return map_id


def test_patch_yields_a_new_map_and_lists_changes(client: InProcess) -> None:
    parent = _store(client, ["....", "....", "...."])
    response = client.post(
        f"/v1/maps/{parent}/patches", json={"x": 1, "y": 1, "rows": ["@.", "T#"]}
    )
    assert response.status_code == 201, response.text
    body = response.json()
    assert body["parent"] == parent and body["map"]["id"] != parent
    assert body["changed"] == [[1, 1, True], [1, 2, True], [2, 2, True]]
    assert body["changed_count"] == 3
    assert response.headers["location"] == f"/v1/maps/{body['map']['id']}"
    cells = client.get(f"/v1/maps/{body['map']['id']}?grid=rows").json()["grid"]["rows"]
    assert cells == ["....", ".#..", ".##."]
    untouched = client.get(f"/v1/maps/{parent}?grid=rows").json()["grid"]["rows"]
    assert untouched == ["....", "....", "...."]  # ids are content hashes: never rewritten
    child = body["map"]["id"]
    both = client.post(
        f"/v1/maps/{child}/patches",
        json=[{"x": 1, "y": 1, "rows": [".."]}, {"x": 1, "y": 2, "rows": ["S"]}],
    )
    assert both.status_code == 201, both.text
    assert both.json()["changed"] == [[1, 1, False], [1, 2, False]]
    undo = client.post(f"/v1/maps/{child}/patches", json={"x": 1, "y": 1, "rows": ["...", "..."]})
    assert undo.status_code == 200  # back to the parent's content: the parent's id
    assert undo.json()["map"]["id"] == parent


def test_patch_errors(client: InProcess) -> None:
    parent = _store(client, ["...", "..."])
    url = f"/v1/maps/{parent}/patches"
    outside = client.post(url, json={"x": 2, "y": 0, "rows": [".."]})
    assert_problem(outside, 422, "patch_out_of_bounds")
    bad = assert_problem(client.post(url, json={"x": 0, "y": 0, "rows": ["..", ".x"]}), 422,
                         "malformed_grid")  # fmt: skip
    assert (bad["line"], bad["column"]) == (2, 2)
    assert_problem(client.post(url, json=[]), 422, "malformed_grid")
    stringly = client.post(url, json={"x": "0", "y": 0, "rows": ["."]})  # strict, as Point
    assert_problem(stringly, 422, "validation_error")
    assert_problem(client.post("/v1/maps/nope/patches", json={"x": 0, "y": 0, "rows": ["."]}),
                   404, "map_not_found")  # fmt: skip


def _cli_json(path: Path, planner: str, capsys: pytest.CaptureFixture[str]) -> tuple[int, Any]:
    code = main(["scen", str(path), "--planner", planner, "--json"])
    return code, json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("seed", [0, 4])
def test_http_patches_answer_as_the_cli(
    client: InProcess, tmp_path: Path, capsys: pytest.CaptureFixture[str], seed: int
) -> None:
    scenario = random_scenario(seed)
    write_scen2(tmp_path / "dyn.scen", scenario)
    code, cli = _cli_json(tmp_path / "dyn.scen", "astar", capsys)
    assert code == 0 and cli["summary"]["disagree"] == 0
    assert cli["summary"]["run"] == cli["summary"]["agree"] > 0
    map_id = _store(client, Grid.empty(scenario.width, scenario.height).to_rows())
    answers = iter(cli["queries"])
    for command in scenario.commands:
        if isinstance(command, Paste):
            rows = ["".join("@" if b else "." for b in r) for r in scenario.patches[command.patch]]
            response = client.post(
                f"/v1/maps/{map_id}/patches", json={"x": command.x, "y": command.y, "rows": rows}
            )
            assert response.status_code in (200, 201), response.text
            map_id = response.json()["map"]["id"]
            continue
        assert isinstance(command, Query)
        expected = next(answers)
        response = client.post(
            "/v1/plan",
            json={"map_id": map_id, "planner": "astar", "measure_memory": False,
                  "start": {"x": command.start[0], "y": command.start[1]},
                  "goal": {"x": command.goal[0], "y": command.goal[1]}},
        )  # fmt: skip
        if response.status_code == 422:  # a pasted-over endpoint: the CLI says no path
            assert response.json()["code"] == "blocked_endpoint"
            assert expected["status"] == "no_path" and expected["cost"] is None
            continue
        body = response.json()
        assert body["status"] == expected["status"]
        assert body["metrics"]["path_cost"] == pytest.approx(expected["cost"])


def test_cli_reports_figures_and_disagreements(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = random_scenario(5)
    write_scen2(tmp_path / "dyn.scen", scenario)
    code, out = _cli_json(tmp_path / "dyn.scen", "dstar_lite", capsys)
    assert code == 0
    summary = out["summary"]
    for key in ("run", "agree", "disagree", "median_query_ms", "median_absorb_ms",
                "median_first20_ms", "max_step_ms", "reused_state", "told_session"):  # fmt: skip
        assert key in summary
    assert all("absorb_ms" in p and "changed" in p for p in out["pastes"])
    text = (tmp_path / "dyn.scen").read_text().splitlines()
    i = next(n for n, line in enumerate(text) if line.startswith("Q ") and " -1" not in line)
    fields = text[i].split()
    fields[6] = str(float(fields[6]) + 1.0)
    text[i] = " ".join(fields)
    (tmp_path / "dyn.scen").write_text("\n".join(text) + "\n")
    assert main(["scen", str(tmp_path / "dyn.scen"), "--planner", "astar", "--quiet"]) == 1
    printed = capsys.readouterr().out
    assert "DISAGREE" in printed and "1 disagree" in printed


def test_cli_errors_name_file_and_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "bad.scen").write_text("version 2\nheight 2\nwidth 2\ncost 1 octile\n")
    assert main(["scen", str(tmp_path / "bad.scen")]) == 2
    err = capsys.readouterr().err
    assert "line 5" in err and "bad.scen" in err
    (tmp_path / "p").write_text("type patch\npatches 0\n")
    write_scen2(tmp_path / "ok.scen", random_scenario(1, patch_file="q.patch"))
    assert main(["scen", str(tmp_path / "ok.scen"), str(tmp_path / "p")]) == 2
    assert "give only the .scen file" in capsys.readouterr().err
