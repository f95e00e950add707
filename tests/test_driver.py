"""One protocol for everything that drives in closed loop (chauffeurnet.planning.driver)."""

from __future__ import annotations

import numpy as np
import pytest

from chauffeurnet.evaluation.planners import make_planner
from chauffeurnet.evaluation.rollout import RolloutConfig, run_rollout
from chauffeurnet.planning.driver import Command, Expert
from chauffeurnet.planning.plan import Plan
from tests.helpers import driving_episode

SHORT = RolloutConfig(warmup_s=2.0, env_config={"duration_s": 3.0})


def test_every_spec_makes_a_driver_the_expert_included():
    scene = driving_episode().scene(40, 8.0, 1.0, 0)
    expert, constant = make_planner("expert"), make_planner("constant-velocity")
    assert isinstance(expert, Expert) and expert.name == "expert"
    expert.reset("nudge", 0)
    assert expert.plan(scene) is None  # the simulator's expert keeps the wheel
    assert isinstance(constant.plan(scene), Plan)


def test_the_expert_object_drives_as_the_simulators_expert():
    by_default = run_rollout("nudge", 0, None, SHORT)
    expert = run_rollout("nudge", 0, make_planner("expert"), SHORT)
    assert np.array_equal(expert.episode.ego, by_default.episode.ego)
    assert expert.takeover_frame == by_default.takeover_frame == 10
    assert expert.plans == []


class Hesitant:
    """Leaves the wheel to the expert for two frames, brakes for two, then gives it back."""

    name = "hesitant"

    def reset(self, scenario: str, seed: int) -> None:
        self.frames = 0

    def plan(self, scene) -> Command | None:
        self.frames += 1
        return Command(0.0, -2.0) if self.frames in (3, 4) else None


class Late:
    """Leaves the wheel to the expert for two frames, then brakes hard."""

    name = "late"

    def reset(self, scenario: str, seed: int) -> None:
        self.frames = 0

    def plan(self, scene) -> Command | None:
        self.frames += 1
        return None if self.frames <= 2 else Command(0.0, -5.0)


def test_the_car_is_handed_over_at_the_first_decision_and_never_back():
    expert = run_rollout("nudge", 0, Expert(), SHORT).episode.ego  # [F, 6] world
    driver = Late()
    driver.reset("nudge", 0)
    late = run_rollout("nudge", 0, driver, SHORT)
    handover = late.takeover_frame + 2  # the frame of its first Command
    assert np.array_equal(late.episode.ego[: handover + 1], expert[: handover + 1])
    assert late.episode.ego[handover + 1, 3] < expert[handover + 1, 3]  # [3]: speed
    driver = Hesitant()
    driver.reset("nudge", 0)
    with pytest.raises(ValueError, match="hesitant: no decision after taking the car over"):
        run_rollout("nudge", 0, driver, SHORT)
