"""RTAA* (`rtaastar`): the real-time family's guarantees (see realtime_cases)."""

from __future__ import annotations

from pathlib import Path

import pytest
from realtime_cases import realtime_checks
from testkit.movingai import movingai_maps

from gridpilot.plugins.builtin.rtaastar import RTAAStarPlanner
from gridpilot.plugins.kernels.realtime import LEARN_RTAA


class TestRTAAStarPlanner(realtime_checks(RTAAStarPlanner, LEARN_RTAA)):  # type: ignore[misc]
    @pytest.mark.movingai
    @pytest.mark.parametrize("map_path", movingai_maps(), ids=lambda p: p.stem)
    def test_movingai_scenarios(self, movingai: Path, map_path: Path) -> None:
        self.check_movingai_map(map_path)
