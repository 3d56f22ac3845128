"""Helpers of the browser tests: a recorded page and an API client."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx


@dataclass
class Tab:
    """A page with every console error, page error and off-machine request recorded."""

    page: Any
    base: str
    errors: list[str] = field(default_factory=list)
    external: list[str] = field(default_factory=list)

    def open(self, path: str, ready: bool = True) -> None:
        self.page.goto(self.base + path)
        if ready:
            self.page.wait_for_selector("body[data-ready=true]", timeout=120_000)

    def idle(self) -> None:
        """Wait until the status line has settled (no request of the page running)."""
        self.page.wait_for_selector("body[data-busy=false]", timeout=120_000)

    def status(self) -> str:
        return str(self.page.inner_text("#status"))

    def shot(self, folder: Path, name: str) -> Path:
        out = folder / f"{name}.png"
        self.page.screenshot(path=str(out))
        print(f"screenshot: {out}")
        return out


def api(base: str) -> httpx.Client:
    return httpx.Client(base_url=base, timeout=120)
