"""A scenario added as the README's "Add a scenario" says (tests/example_scenario.py) is
collected, rasterized with its speed limits and driven in closed loop by the suite."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.envs.registration import registry

from chauffeurnet import scenario_names
from chauffeurnet.data.collection import collect, list_episodes, plan_jobs
from chauffeurnet.data.episode import Episode
from chauffeurnet.evaluation.suite import evaluate
from chauffeurnet.sim import register_scenarios
from rasterizer.frame import RasterConfig
from rasterizer.map_layers import speed_level
from rasterizer.rasterizer import Rasterizer

NAME = "speed-drop"


@pytest.fixture
def speed_drop(monkeypatch):
    """The README's one line in scenario_names.ENTRY_POINTS, for this test only."""
    monkeypatch.setitem(scenario_names.ENTRY_POINTS, NAME, "tests.example_scenario:SpeedDropEnv")
    register_scenarios()
    yield NAME
    del registry[scenario_names.env_id(NAME)]


def test_an_unlisted_scenario_is_refused_with_the_known_names():
    with pytest.raises(ValueError, match=r"unknown scenario 'speed-drop'; known: highway, merge"):
        scenario_names.env_id(NAME)


def test_an_added_scenario_is_collected_rasterized_and_evaluated(speed_drop, tmp_path):
    manifest = collect(plan_jobs({speed_drop: 1}, 1, base_seed=1000), tmp_path / "data",
                       workers=1, progress=False)
    assert manifest["per_scenario"][speed_drop]["collisions"] == 0
    episode = Episode.load(list_episodes(tmp_path / "data")[0])
    config = RasterConfig.paper()
    rasterizer = Rasterizer(config)
    # both limits are on the speed-limit channel once the drop is in view
    levels = {int(v) for k in range(len(episode))
              for v in np.unique(rasterizer.render(episode.scene(k))[
                  rasterizer.channel_index("speed_limit")])}
    assert speed_level(20.0) in levels and len(levels - {0}) == 2, levels

    result = evaluate("expert", [speed_drop], 2, tmp_path / "eval", videos=0, progress=False)
    assert [r["outcome"] for r in result.rows] == ["pass", "pass"]
