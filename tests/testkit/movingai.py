"""Where the MovingAI sample maps are: ``GRIDPILOT_MOVINGAI_DIR``, by default
``../shared/data/movingai`` beside the repository."""

from __future__ import annotations

import os
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def movingai_dir() -> Path:
    return Path(
        os.environ.get("GRIDPILOT_MOVINGAI_DIR", REPO.parent / "shared" / "data" / "movingai")
    )


def movingai_maps() -> list[Path]:
    """Every ``.map`` that has a ``.map.scen`` beside it, sorted."""
    root = movingai_dir()
    if not root.is_dir():
        return []
    return sorted(p for p in root.rglob("*.map") if p.with_name(p.name + ".scen").exists())
