"""Recorder: episodes that grow frame by frame and survive a save / load."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import chauffeurnet  # noqa: F401
from chauffeurnet.data.episode import Episode
from chauffeurnet.data.recorder import Recorder


def test_recorder_logs_the_episode(tmp_path) -> None:
    env = gym.make("chauffeurnet/nudge-v0", config={"duration_s": 4.0})
    recorder = Recorder(env)
    env.reset(seed=5)
    recorder.record()
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(None)
        recorder.record()
        done = terminated or truncated
    episode = recorder.episode
    assert len(episode) == 21 and episode.dt_s == 0.2
    assert episode.scenario == "chauffeurnet/nudge-v0" and episode.seed == 5
    np.testing.assert_allclose(np.diff(episode.times_s), 0.2)
    assert "parked" in episode.agent_kinds
    assert np.isfinite(episode.controls[1:]).all()
    assert len(episode.route_m) > 10
    loaded = Episode.load(episode.save(tmp_path / "nudge.npz"))
    np.testing.assert_array_equal(loaded.ego, episode.ego)
    assert loaded.config["duration_s"] == 4.0


def test_ego_motion_matches_logged_speed() -> None:
    env = gym.make("chauffeurnet/slow-car-v0")
    env.reset(seed=2)
    recorder = Recorder(env)
    recorder.record()
    for _ in range(10):
        env.step(None)
        recorder.record()
    ego = recorder.episode.ego
    travelled = np.linalg.norm(np.diff(ego[:, :2], axis=0), axis=1)
    mean_speed = (ego[1:, 3] + ego[:-1, 3]) / 2
    np.testing.assert_allclose(travelled, mean_speed * 0.2, rtol=0.05)
