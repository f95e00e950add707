"""Headless CarRacing episodes: a driver maps each frame to a class, played as its key combination.

Used for collecting expert demonstrations and for evaluating the clone, so both are measured
the same way (same env, same time limit of 1000 steps, same brake power).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

from chauffeurnet.baselines.actions import ACCELERATE, CLASS_ACTIONS, LEFT, RIGHT, class_to_action
from chauffeurnet.baselines.carracing_expert import ExpertParams, TrackExpert
from chauffeurnet.baselines.network import BCNet
from chauffeurnet.baselines.preprocess import preprocess_frames
from chauffeurnet.baselines.trainer import load_checkpoint

ENV_ID = "CarRacing-v3"
ENV_FPS = 50  # CarRacing's simulation steps per second

# A driver sees the env (for the scripted expert's geometry) and the frame [96, 96, 3] uint8 it
# is to act on, and returns a class label.
Driver = Callable[[gym.Env, np.ndarray], int]


@dataclass
class EpisodeResult:
    seed: int
    reward: float
    steps: int
    tiles_visited: int
    tiles_total: int
    # frames [T, 96, 96, 3] uint8 seen and keys [T, 3] pressed; video [T, H, W, 3] if asked
    frames: np.ndarray | None = None
    actions: np.ndarray | None = None
    video: np.ndarray | None = None

    @property
    def full_lap(self) -> bool:
        return self.tiles_visited == self.tiles_total


def make_env(render_video: bool = False, max_steps: int | None = None) -> gym.Env:
    """CarRacing with its registered time limit (1000 steps) unless `max_steps` is given;
    rgb_array rendering only for videos."""
    return gym.make(
        ENV_ID, render_mode="rgb_array" if render_video else None, max_episode_steps=max_steps
    )


def expert_driver(params: ExpertParams | None = None) -> Driver:
    """The scripted expert as a Driver (it re-reads the track when a new episode starts);
    `params` None is the default expert."""
    expert = TrackExpert(params)

    def drive(env: gym.Env, frame: np.ndarray) -> int:
        expert.reset_if_new(env.unwrapped.track)
        return expert.act_env(env)

    return drive


def clone_driver(model: BCNet, keep_status_bar: bool = False) -> Driver:
    """The trained classifier as a Driver: preprocess, softmax, arg-max."""
    model.eval()

    @torch.no_grad()
    def drive(env: gym.Env, frame: np.ndarray) -> int:
        x = torch.from_numpy(preprocess_frames(frame[None], keep_status_bar))  # [1, 1, 84, 84]
        probs = torch.softmax(model(x), dim=1)  # [1, 7]
        return int(probs.argmax(1))

    return drive


def load_clone(path: str | Path) -> tuple[BCNet, bool]:
    """A checkpoint's clone and whether it was trained to see the status bar (checkpoints
    written before the experiment existed were not)."""
    model, meta = load_checkpoint(path)
    return model, bool(meta.get("keep_status_bar", False))


def checkpoint_driver(path: str | Path) -> Driver:
    """The clone in a checkpoint, preprocessing frames as it was trained to see them."""
    return clone_driver(*load_clone(path))


class KeyNoise:
    """Perturbs the played keys while recording, so that the data shows recoveries.

    A clone trained on a perfect centre-line driver never sees the car off the line, drifts
    there and cannot get back (measured: 20 unseen tracks, no full lap). So, at collection
    only, with probability `rate` per step a random key (left, right or accelerate) is held for
    1..max_steps steps instead of the expert's; the recorded label stays the expert's choice,
    which is the correction the clone should learn (as in DART, Laskey et al. 2017).
    """

    _KEYS = (LEFT, RIGHT, ACCELERATE)

    def __init__(self, rate: float, max_steps: int, seed: int) -> None:
        if not 0.0 <= rate < 1.0 or max_steps < 1:
            raise ValueError(
                f"noise rate must be in [0, 1) and steps >= 1, got {rate}, {max_steps}"
            )
        self.rate, self.max_steps = rate, max_steps
        self._rng = np.random.default_rng(seed)
        self._left, self._key = 0, 0

    def __call__(self, label: int) -> int:
        """The key to play instead of the expert's `label`."""
        if self._left == 0 and self._rng.random() < self.rate:
            self._left = int(self._rng.integers(1, self.max_steps + 1))
            self._key = int(self._rng.choice(self._KEYS))
        if self._left == 0:
            return label
        self._left -= 1
        return self._key


def run_episode(
    env: gym.Env,
    driver: Driver,
    seed: int,
    record: bool = False,
    video: bool = False,
    noise: KeyNoise | None = None,
    player: Driver | None = None,
) -> EpisodeResult:
    """One seeded track; `record` keeps (frame, driver's key combination) pairs, `video` keeps
    renders; `noise` changes the played keys, never the recorded ones. With a `player`, the
    player's keys are played and `driver` only labels the frames it reaches (DAgger)."""
    frame, _ = env.reset(seed=seed)
    frames, keys, renders = [], [], []
    total, steps = 0.0, 0
    while True:
        label = driver(env, frame)
        if record:
            frames.append(frame)
            keys.append(CLASS_ACTIONS[label])
        played = label if player is None else player(env, frame)
        if noise is not None:
            played = noise(played)
        frame, reward, terminated, truncated, _ = env.step(class_to_action(played))
        if video:
            renders.append(env.render())
        total += float(reward)
        steps += 1
        if terminated or truncated:
            break
    u = env.unwrapped
    return EpisodeResult(
        seed=seed,
        reward=total,
        steps=steps,
        tiles_visited=int(u.tile_visited_count),
        tiles_total=len(u.track),
        frames=np.stack(frames) if record else None,
        actions=np.stack(keys).astype(np.float32) if record else None,
        video=np.stack(renders) if video else None,
    )


def print_episode(r: EpisodeResult) -> None:
    """The one-line progress report of an episode."""
    print(
        f"seed {r.seed}: reward {r.reward:.1f} in {r.steps} steps, tiles "
        f"{r.tiles_visited}/{r.tiles_total}",
        flush=True,
    )


def summarize(results: list[EpisodeResult]) -> dict:
    """Mean and std of the reward, share of full laps, per-seed rows."""
    rewards = np.array([r.reward for r in results])
    return {
        "episodes": len(results),
        "reward_mean": float(rewards.mean()),
        "reward_std": float(rewards.std()),
        "full_lap_share": float(np.mean([r.full_lap for r in results])),
        "per_seed": [
            {
                "seed": r.seed,
                "reward": round(r.reward, 1),
                "steps": r.steps,
                "tiles": f"{r.tiles_visited}/{r.tiles_total}",
            }
            for r in results
        ],
    }


def write_video(path: str | Path, frames: np.ndarray, every: int = 4) -> None:
    """Real-time animated GIF of frames [T, H, W, 3] uint8 at 50 steps/s, keeping one frame
    in `every` (a 1000-step lap at every=4 is about 2.5 MB)."""
    import imageio.v2 as imageio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    imageio.mimsave(path, list(frames[::every]), duration=every / ENV_FPS, loop=0)
