"""Frame times of the page's map view on a 1024 x 1024 grid, in headless Chromium.

Usage: ``python scripts/measure_web.py [URL]`` against a running ``gridpilot serve``
(default http://127.0.0.1:8000). Generates a 1024 x 1024 random grid in the page,
then zooms in 40 wheel steps, pans 360 px in 60 moves and zooms out again, while a
requestAnimationFrame loop records the interval between frames; prints a table.
"""

from __future__ import annotations

import os
import statistics
import sys

from playwright.sync_api import sync_playwright

CHROMIUM = os.environ.get("GRIDPILOT_CHROMIUM", "/usr/bin/chromium")
RECORD = """() => { window.frameTimes = []; let last = performance.now();
  const tick = (t) => { window.frameTimes.push(t - last); last = t;
    if (window.frameTimes.length < 5000) requestAnimationFrame(tick); };
  requestAnimationFrame(tick); }"""


def main(url: str) -> None:
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM)
        page = browser.new_page(viewport={"width": 1280, "height": 800})
        page.goto(url)
        page.wait_for_selector("body[data-ready=true]")
        page.click("#gen > summary")
        page.fill("#gen-size", "1024")
        page.fill("#gen-density", "0.3")
        page.click("#gen-run")
        page.wait_for_timeout(200)
        page.evaluate(RECORD)
        box = page.locator("#plan-canvas").bounding_box()
        cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        page.mouse.move(cx, cy)
        for _ in range(40):
            page.mouse.wheel(0, -120)
        page.click("[data-tool=pan]")
        page.mouse.move(cx, cy)
        page.mouse.down()
        page.mouse.move(cx - 300, cy - 200, steps=60)
        page.mouse.up()
        for _ in range(40):
            page.mouse.wheel(0, 120)
        frames = sorted(page.evaluate("window.frameTimes")[5:])
        browser.close()
    p95 = frames[int(0.95 * (len(frames) - 1))]
    print("map 1024x1024, zoom x40 in, pan 360 px, zoom x40 out")
    print(f"{'frames':>8} {'median ms':>10} {'p95 ms':>8} {'max ms':>8}")
    print(f"{len(frames):>8} {statistics.median(frames):>10.1f} {p95:>8.1f} {frames[-1]:>8.1f}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "http://127.0.0.1:8000")
