"""The scenario suite judged with known drivers: the expert must pass (else the scenario is
wrong, not the model) and constant velocity must fail where it should."""

from __future__ import annotations

import pytest

from chauffeurnet.evaluation.rollout import RolloutConfig
from chauffeurnet.evaluation.suite import evaluate


def outcomes(result, scenario):
    return [r["outcome"] for r in result.rows if r["scenario"] == scenario]


@pytest.mark.slow
def test_expert_passes_at_least_19_of_20_in_each_scenario(tmp_path):
    success = {"nudge": "pass", "recovery": "recover", "slow-car": "slow",
               "signalized-intersection": "pass", "roundabout": "pass"}
    result = evaluate("expert", list(success), 20, tmp_path, workers=2, videos=0,
                      compare_to_expert=False, progress=False)
    for scenario, label in success.items():
        got = outcomes(result, scenario)
        assert got.count(label) >= 19, (scenario, got)


@pytest.mark.slow
def test_constant_velocity_fails_where_it_should(tmp_path):
    result = evaluate("constant-velocity", ["slow-car", "nudge", "recovery"], 4, tmp_path,
                      workers=2, videos=0, compare_to_expert=False, progress=False)
    assert outcomes(result, "slow-car") == ["collide"] * 4
    assert outcomes(result, "nudge") == ["collide"] * 4
    assert "recover" not in outcomes(result, "recovery")
    straight = RolloutConfig(env_config={"maneuver": "straight"})
    lights = evaluate("constant-velocity", ["signalized-intersection"], 6, tmp_path / "lights",
                      workers=2, videos=0, compare_to_expert=False, progress=False,
                      rollout=straight)
    got = outcomes(lights, "signalized-intersection")
    assert "violation" in got, got
