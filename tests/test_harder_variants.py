"""The generalization suite's harder variants of our scenarios."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hydra import compose, initialize_config_dir

import chauffeurnet  # noqa: F401  (registers the envs)
from chauffeurnet.evaluation.outcomes import outcome, success_of
from chauffeurnet.evaluation.rollout import run_rollout
from chauffeurnet.scenario_names import HARDER_VARIANTS, env_id
from chauffeurnet.sim.snapshot import read_frame

CONF_DIR = Path(__file__).resolve().parents[1] / "conf"
FAST_VARIANTS = ["nudge-two-oncoming", "hard-recovery"]


@pytest.mark.parametrize("name", list(HARDER_VARIANTS))
def test_variant_registers_and_is_deterministic_by_seed(name: str) -> None:
    frames = []
    for _ in range(2):
        env = gym.make(env_id(name), config={"ego": "expert"})
        env.reset(seed=3)
        for _ in range(3):
            env.step(None)
        frames.append(read_frame(env))
    np.testing.assert_array_equal(frames[0].ego, frames[1].ego)
    np.testing.assert_array_equal(frames[0].agents, frames[1].agents)


@pytest.mark.parametrize("name", FAST_VARIANTS)
def test_expert_passes_seed_0_of_fast_variants(name: str) -> None:
    trace = run_rollout(name, 0, None).trace
    assert outcome(trace) == success_of(name)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(set(HARDER_VARIANTS) - set(FAST_VARIANTS)))
def test_expert_passes_seed_0_of_traffic_variants(name: str) -> None:
    trace = run_rollout(name, 0, None).trace
    assert outcome(trace) == success_of(name)


def test_variants_are_harder_than_their_parents() -> None:
    dense = gym.make(env_id("dense-highway"))
    dense.reset(seed=0)
    plain = gym.make(env_id("highway"))
    plain.reset(seed=0)
    vehicles = dense.unwrapped.road.vehicles
    assert len(vehicles) > 1.5 * len(plain.unwrapped.road.vehicles)
    span_km = np.ptp([v.position[0] for v in vehicles]) / 1000.0
    assert len(vehicles) / span_km / dense.unwrapped.config["lanes"] >= 12.0  # highway-v0's
    # with the closed loop's warm-up, as the suite runs it
    nudge = gym.make(env_id("nudge-two-oncoming"), config={"event_delay_s": 8.0})
    for seed in (0, 1, 2, 3, 10000, 10001):
        nudge.reset(seed=seed)
        oncoming = [v for v in nudge.unwrapped.road.vehicles if v.lane_index[0] == "o0"]
        assert len(oncoming) == 2
    recovery = gym.make(env_id("hard-recovery"))
    for seed in (0, 10001):
        recovery.reset(seed=seed)
        drawn = recovery.unwrapped._perturbation()
        assert 1.5 <= abs(drawn["lateral_m"]) <= 2.5 and abs(drawn["heading_rad"]) <= 0.35


def test_variants_are_judged_by_their_parents_rules() -> None:
    assert success_of("hard-recovery") == "recover"
    assert success_of("nudge-two-oncoming") == "pass"


def test_generalization_suite_composes_with_held_out_seeds() -> None:
    with initialize_config_dir(str(CONF_DIR), version_base=None):
        cfg = compose("evaluate", overrides=["suite=generalization"])
        default = compose("evaluate")
    assert cfg.episodes == 50 and cfg.seed_offset >= 10000
    assert {"stock/highway-v0", "stock/merge-v0", "stock/roundabout-v0",
            "stock/intersection-v1", *HARDER_VARIANTS} == set(cfg.scenarios)
    assert default.episodes == 20 and default.seed_offset == 0 and "nudge" in default.scenarios
