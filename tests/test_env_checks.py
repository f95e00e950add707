"""Every chauffeurnet scenario is a well-formed Gymnasium env, and rendering one is quiet."""

from __future__ import annotations

import os
import subprocess
import sys
import warnings

import gymnasium as gym
import pytest
from gymnasium.utils.env_checker import check_env

import chauffeurnet.sim  # noqa: F401  (registers the envs)
from chauffeurnet.scenario_names import ENTRY_POINTS, env_id

# highway-env's Kinematics observation is unbounded by design (positions, speeds)
UNBOUNDED = r".*Box observation space (minimum|maximum) value is (-)?infinity.*"


@pytest.mark.parametrize("name", list(ENTRY_POINTS))
def test_check_env(name: str) -> None:
    # Under external control the action space is the one the env steps with; in expert mode
    # the env takes only ``step(None)`` (chauffeurnet.sim.base_env).
    env = gym.make(env_id(name), config={"ego": "external"})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=UNBOUNDED)
        check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_rendering_a_rollout_prints_no_sdl_error() -> None:
    script = (
        "from chauffeurnet.evaluation.rollout import RolloutConfig, run_rollout\n"
        "config = RolloutConfig(warmup_s=0.4, env_config={'duration_s': 0.6})\n"
        "rollout = run_rollout('nudge', 0, None, config, render=True)\n"
        "assert rollout.frames_rgb and rollout.frames_rgb[-1].mean() > 10, 'black frames'\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("XDG_RUNTIME_DIR", "SDL_VIDEODRIVER")}
    done = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "XDG_RUNTIME_DIR" not in done.stderr + done.stdout
