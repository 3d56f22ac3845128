"""The page in a real browser (Debian's Chromium through Playwright) against a real
``gridpilot serve``: what the page shows must be what the API answers."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from browser_helpers import Tab, api
from service_helpers import scenarios_for

from gridpilot.plugins.formats import read_movingai_map
from gridpilot.plugins.grid import Grid

pytest_plugins = ["service_fixtures", "browser_fixtures"]

PLANNERS = ["astar", "jps", "dijkstra"]


def cell_point(tab: Tab, canvas: str, x: int, y: int) -> tuple[float, float]:
    """Where cell (x, y) is on the screen, from the view the canvas reports."""
    box = tab.page.locator(canvas).bounding_box()
    scale, ox, oy = map(float, tab.page.get_attribute(canvas, "data-view").split(","))
    return box["x"] + ox + (x + 0.5) * scale, box["y"] + oy + (y + 0.5) * scale


def click_cell(tab: Tab, x: int, y: int) -> None:
    tab.page.mouse.click(*cell_point(tab, "#plan-canvas", x, y))


def table(tab: Tab) -> dict[str, dict[str, str]]:
    rows = tab.page.locator("#results tbody tr")
    out = {}
    for i in range(rows.count()):
        row = rows.nth(i)
        out[row.get_attribute("data-planner")] = {
            "cost": row.get_attribute("data-path-cost"),
            "status": row.get_attribute("data-status"),
            "bold": row.locator("td").nth(2).locator("b").count() == 1,
        }
    return out


def plan_api(base: str, body: dict[str, Any]) -> dict[str, Any]:
    with api(base) as http:
        reply = http.post("/v1/plan", json=body)
    assert reply.status_code == 200, reply.text
    out: dict[str, Any] = reply.json()
    return out


def canvas_colour(tab: Tab, x: int, y: int) -> tuple[int, int, int]:
    px, py = cell_point(tab, "#plan-canvas", x, y)
    box = tab.page.locator("#plan-canvas").bounding_box()
    rgb = tab.page.evaluate(
        """([x, y]) => { const c = document.getElementById('plan-canvas');
            const d = window.devicePixelRatio || 1;
            return Array.from(c.getContext('2d').getImageData(x * d, y * d, 1, 1).data); }""",
        [px - box["x"], py - box["y"]],
    )
    return rgb[0], rgb[1], rgb[2]


def hex_rgb(colour: str) -> tuple[int, int, int]:
    return int(colour[1:3], 16), int(colour[3:5], 16), int(colour[5:7], 16)


COLOURS = ["#4e79a7", "#f28e2b", "#e15759"]


def test_page_loads_without_console_errors(tab: Tab, shots: Path) -> None:
    tab.open("/")
    assert tab.page.title() == "gridpilot"
    assert tab.status().startswith("Ready: ")
    names = tab.page.locator("#planner-list input").evaluate_all("els => els.map(e => e.value)")
    assert set(PLANNERS) <= set(names)
    # Keyboard: the tabs move with the arrow keys.
    tab.page.focus("#tab-plan")
    tab.page.keyboard.press("ArrowRight")
    assert tab.page.get_attribute("#tab-navigate", "aria-selected") == "true"
    tab.page.keyboard.press("ArrowLeft")
    assert tab.page.is_visible("#view-plan")
    tab.shot(shots, "page-1280")
    tab.page.set_viewport_size({"width": 390, "height": 844})
    for view in ("bench", "navigate", "plan"):
        tab.page.click(f"#tab-{view}")
        tab.idle()
        tab.page.wait_for_timeout(200)
        overflow = tab.page.evaluate("document.documentElement.scrollWidth - window.innerWidth")
        assert overflow <= 0, f"the {view} view is {overflow}px wider than a phone"
    tab.shot(shots, "page-phone")


@pytest.mark.movingai
def test_upload_place_and_run_three_planners(tab: Tab, shots: Path, movingai: Path) -> None:
    map_path = next(movingai.rglob("arena.map"))
    sc = scenarios_for(map_path, 4)[-1]
    tab.open("/")
    tab.page.set_input_files("#map-file", str(map_path))
    tab.idle()
    assert tab.status().startswith("Stored arena.map as map")
    map_id = tab.page.input_value("#map-select")
    assert map_id == read_movingai_map(map_path).content_hash
    click_cell(tab, *sc.start)  # the start tool is the default
    tab.page.click("[data-tool=goal]")
    click_cell(tab, *sc.goal)
    assert tab.page.input_value("#start") == "{},{}".format(*sc.start)
    assert tab.page.input_value("#goal") == "{},{}".format(*sc.goal)
    for box in tab.page.locator("#planner-list input").all():
        box.set_checked(box.get_attribute("value") in PLANNERS)
    tab.page.click("#plan-run")
    tab.idle()
    assert tab.status() == "3 plans done"
    shown = table(tab)
    drawn = tab.page.evaluate("JSON.parse(document.getElementById('plan-canvas').dataset.paths)")
    assert sorted(shown) == sorted(PLANNERS) == sorted(drawn)
    start, goal = {"x": sc.start[0], "y": sc.start[1]}, {"x": sc.goal[0], "y": sc.goal[1]}
    for name in PLANNERS:
        reply = plan_api(tab.base, {"map_id": map_id, "start": start, "goal": goal,
                                    "planner": name})  # fmt: skip
        assert float(shown[name]["cost"]) == reply["metrics"]["path_cost"]
        assert sc.agrees(reply["metrics"]["path_cost"]) and shown[name]["bold"]
        assert drawn[name] == reply["path"]
    # The path is painted: mid-path the canvas shows one of the planners' colours.
    mid = drawn[PLANNERS[-1]][len(drawn[PLANNERS[-1]]) // 2]
    colour = canvas_colour(tab, *mid)
    assert any(sum(abs(a - b) for a, b in zip(colour, hex_rgb(c), strict=True)) < 40
               for c in COLOURS), colour  # fmt: skip
    tab.shot(shots, "plan-three-planners")


def test_draw_a_wall_and_replan(tab: Tab, shots: Path) -> None:
    tab.open("/")
    tab.page.click("#gen > summary")
    tab.page.select_option("#gen-kind", "random")
    tab.page.fill("#gen-size", "40")
    tab.page.fill("#gen-density", "0")
    tab.page.click("#gen-run")
    tab.page.fill("#start", "2,20")
    tab.page.dispatch_event("#start", "change")
    tab.page.fill("#goal", "37,20")
    tab.page.dispatch_event("#goal", "change")
    for box in tab.page.locator("#planner-list input").all():
        box.set_checked(box.get_attribute("value") == "astar")
    tab.page.click("#plan-run")
    tab.idle()
    assert float(table(tab)["astar"]["cost"]) == 35.0  # straight along the row
    # A wall across the row, drawn with the mouse from (20, 5) down to (20, 34).
    tab.page.click("[data-tool=wall]")
    tab.page.mouse.move(*cell_point(tab, "#plan-canvas", 20, 5))
    tab.page.mouse.down()
    tab.page.mouse.move(*cell_point(tab, "#plan-canvas", 20, 34), steps=60)
    tab.page.mouse.up()
    tab.page.click("#plan-run")
    tab.idle()
    replanned = table(tab)["astar"]
    path = tab.page.evaluate("JSON.parse(document.getElementById('plan-canvas').dataset.paths)")
    assert all(not (x == 20 and 5 <= y <= 34) for x, y in path["astar"])
    # The page sent the edited grid; store it and check the API's answer on it.
    tab.page.fill("#map-name", "walled")
    tab.page.click("#map-save")
    tab.idle()
    map_id = tab.page.input_value("#map-select")
    with api(tab.base) as http:
        stored = http.get(f"/v1/maps/{map_id}", params={"grid": "bits"}).json()
    grid = Grid.from_bits(stored["width"], stored["height"], stored["grid"]["bits"])
    walled = {(int(x), int(y)) for y, x in zip(*grid.blocked.nonzero(), strict=True)}
    assert walled == {(20, y) for y in range(5, 35)}
    reply = plan_api(tab.base, {"map_id": map_id, "start": {"x": 2, "y": 20},
                                "goal": {"x": 37, "y": 20}, "planner": "astar"})  # fmt: skip
    assert float(replanned["cost"]) == reply["metrics"]["path_cost"] > 35.0
    tab.shot(shots, "plan-drawn-wall")


@pytest.mark.movingai
def test_url_contract_matches_the_api_on_stored_maps(tab: Tab, movingai: Path) -> None:
    # Beside whatever the other tests stored: a MovingAI map and a random grid.
    rng = np.random.default_rng(15)
    rows = ["".join(".#"[int(b)] for b in row) for row in rng.random((30, 45)) < 0.3]
    with api(tab.base) as http, next(movingai.rglob("arena.map")).open("rb") as fh:
        assert http.post("/v1/maps", files={"file": ("arena.map", fh, "text/plain")}).is_success
        assert http.post("/v1/maps", json={"rows": rows, "name": "random"}).is_success
        maps = http.get("/v1/maps", params={"limit": 1000}).json()["items"]
    for m in maps:
        with api(tab.base) as http:
            cells = http.get(f"/v1/maps/{m['id']}", params={"grid": "bits"}).json()["grid"]
        grid = Grid.from_bits(m["width"], m["height"], cells["bits"])
        free = list(zip(*(~grid.blocked).nonzero(), strict=True))
        (y0, x0), (y1, x1) = free[0], free[-1]
        tab.open(f"/?map_id={m['id']}&start={x0},{y0}&goal={x1},{y1}&planners=astar,dijkstra")
        tab.idle()
        shown = table(tab)
        for name in ("astar", "dijkstra"):
            body = {"map_id": m["id"], "start": {"x": int(x0), "y": int(y0)},
                    "goal": {"x": int(x1), "y": int(y1)}, "planner": name}  # fmt: skip
            reply = plan_api(tab.base, body)
            want = reply["metrics"]["path_cost"]
            assert shown[name]["status"] == reply["status"]
            assert (
                (shown[name]["cost"] == "") if want is None else float(shown[name]["cost"]) == want
            )


def test_sweep_chart_table_and_claims(tab: Tab, shots: Path) -> None:
    tab.open("/?view=bench")
    tab.idle()
    chart = tab.page.locator("#bench-chart")
    chart.locator("canvas").wait_for()
    with api(tab.base) as http:
        sweeps = http.get("/v1/benchmarks/sweeps").json()
    newest = sweeps[-1]
    assert chart.get_attribute("data-sweep") == str(newest["id"])
    assert sorted(chart.get_attribute("data-planners").split(",")) == sorted(newest["planners"])
    assert int(chart.get_attribute("data-points")) > 0
    legend = chart.locator(".u-legend").inner_text()
    assert all(p in legend for p in newest["planners"])
    assert tab.page.locator("#bench-table tbody tr").count() > 0
    assert tab.page.locator("#bench-claims tbody tr").count() > 0
    tab.page.select_option("#bench-metric", "memory_kb")
    tab.idle()
    assert "memory (KB)" in chart.locator(".u-title").inner_text()
    tab.shot(shots, "benchmarks")


@pytest.mark.parametrize(
    ("path", "ready"),
    [("/docs", "#operations-plan-plan_v1_plan_post"), ("/redoc", "h1 >> text=gridpilot")],
    ids=["swagger-ui", "redoc"],
)
def test_docs_render_offline(tab: Tab, shots: Path, path: str, ready: str) -> None:
    tab.open(path, ready=False)
    tab.page.wait_for_selector(ready, timeout=60_000)
    tab.shot(shots, path.strip("/"))


@pytest.mark.movingai
@pytest.mark.parametrize("kind", ["unknown", "changes"])
def test_replay_an_episode_to_its_end(tab: Tab, shots: Path, movingai: Path, kind: str) -> None:
    map_path = next(movingai.rglob("arena.map"))
    with api(tab.base) as http, map_path.open("rb") as fh:
        map_id = http.post("/v1/maps", files={"file": (map_path.name, fh, "text/plain")}).json()[
            "id"
        ]
    sc = scenarios_for(map_path, 4)[-1]
    start, goal = "{},{}".format(*sc.start), "{},{}".format(*sc.goal)
    tab.open(f"/?map_id={map_id}&start={start}&goal={goal}&planners=astar")
    # The link's plan first: the page is idle for a moment between loading the
    # planners and opening the link, and a plan still running when the episode is
    # started would write its own status line last.
    tab.page.wait_for_function(
        "() => document.body.dataset.busy === 'false'"
        " && /plans? done/.test(document.getElementById('status').textContent)",
        timeout=120_000,
    )
    tab.page.click("#tab-navigate")
    tab.page.select_option("#nav-planner", "dstar_lite")
    tab.page.select_option("#nav-kind", kind)
    tab.page.click("#nav-run")
    tab.idle()
    assert tab.status().startswith("Episode "), tab.status()
    body = {"map_id": map_id, "start": {"x": sc.start[0], "y": sc.start[1]},
            "goal": {"x": sc.goal[0], "y": sc.goal[1]}, "planner": "dstar_lite",
            "episode": {"kind": kind, "sensor_radius": 3, "sensor": "chebyshev", "seed": 0,
                        **({"changes": {"cells": 5, "every": 5}} if kind == "changes" else {})},
            "movement": "8-connected", "heuristic": "octile"}  # fmt: skip
    with api(tab.base) as http:
        reply = http.post("/v1/navigate", json=body).json()
    moves = len(reply["moves"])
    assert tab.page.get_attribute("#nav-slider", "max") == str(moves - 1)
    assert f"Episode {reply['status']} after {reply['metrics']['moves']} moves" in tab.status()
    assert reply["trajectory"] == [m["cell"] for m in reply["moves"]]
    # Step from the keyboard, then play at the fastest speed to the end.
    tab.page.focus("#nav-canvas")
    tab.page.keyboard.press(".")
    assert tab.page.get_attribute("#nav-canvas", "data-move") == "1"
    tab.page.select_option("#nav-speed", "250")
    tab.page.click("#nav-play")
    tab.page.wait_for_selector("#nav-canvas[data-replay=ended]", timeout=60_000)
    assert tab.page.get_attribute("#nav-canvas", "data-move") == str(moves - 1)
    assert (
        tab.page.inner_text("#nav-move") == f"move {moves - 1} of {moves - 1} ({reply['status']})"
    )
    assert tab.page.inner_text("#nav-play") == "Play"  # stopped by itself
    assert tab.page.locator("#nav-chart canvas").count() > 0
    tab.page.fill("#nav-slider", str(moves // 2))
    tab.shot(shots, f"navigate-replay-{kind}")


@pytest.mark.movingai
def test_priority_shows_the_selectors_pick_and_reasons(tab: Tab, movingai: Path) -> None:
    map_path = next(movingai.rglob("arena.map"))
    with api(tab.base) as http, map_path.open("rb") as fh:
        map_id = http.post("/v1/maps", files={"file": (map_path.name, fh, "text/plain")}).json()[
            "id"
        ]
        body = {"map_id": map_id, "start": {"x": 1, "y": 7}, "goal": {"x": 47, "y": 46},
                "priority": "solving_time"}  # fmt: skip
        chosen = http.post("/v1/select", json=body).json()
    tab.open(f"/?map_id={map_id}&start=1,7&goal=47,46&priority=solving_time")
    tab.idle()
    assert list(table(tab)) == [chosen["planner"]]
    text = tab.page.inner_text("#selection")
    assert chosen["selection"]["rule"] in text
    assert all(alt in text for alt in chosen["selection"]["alternatives"])
    assert all(feature in text for feature in chosen["selection"]["features"])


def test_a_1024_map_zooms_and_pans_as_one_bitmap(tab: Tab) -> None:
    tab.open("/")
    tab.page.click("#gen > summary")
    tab.page.fill("#gen-size", "1024")
    tab.page.fill("#gen-density", "0.3")
    tab.page.click("#gen-run")
    assert "1024 x 1024, density 0.300" in tab.page.inner_text("#map-info")
    # One canvas, no element per cell.
    assert tab.page.locator("#view-plan canvas").count() == 1
    before = [float(v) for v in tab.page.get_attribute("#plan-canvas", "data-view").split(",")]
    box = tab.page.locator("#plan-canvas").bounding_box()
    tab.page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    for _ in range(10):
        tab.page.mouse.wheel(0, -200)
    tab.page.wait_for_timeout(100)
    zoomed = [float(v) for v in tab.page.get_attribute("#plan-canvas", "data-view").split(",")]
    assert zoomed[0] > 5 * before[0]
    tab.page.focus("#plan-canvas")
    tab.page.keyboard.press("ArrowLeft")
    tab.page.keyboard.press("0")  # fit again
    tab.page.wait_for_timeout(100)
    fitted = [float(v) for v in tab.page.get_attribute("#plan-canvas", "data-view").split(",")]
    assert fitted == before
