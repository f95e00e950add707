"""Checks that a Scene can be drawn; errors name the offending object."""

from __future__ import annotations

import numpy as np

from rasterizer.scene import Scene


def _first_bad_row(values: np.ndarray) -> int | None:
    """values [R, K]: the first row holding a NaN or infinity."""
    bad = ~np.isfinite(values).all(1)
    return int(np.flatnonzero(bad)[0]) if bad.any() else None


def _check_slots(agents: np.ndarray, valid: np.ndarray, what: str, first_step: int) -> None:
    """agents [T, A, 5] where valid [T, A]; invalid slots may hold anything."""
    bad = valid & ~np.isfinite(agents).all(-1)
    if bad.any():
        step, slot = (int(v) for v in np.argwhere(bad)[0])
        raise ValueError(
            f"agent slot {slot} at {what} step {step + first_step} has NaN or infinite values"
        )


def check_scene(scene: Scene, n_lights: int, need_future: bool = False) -> None:
    """Raise ValueError if anything the rasterizer draws is NaN, infinite or misshapen."""
    if not np.isfinite(np.asarray(scene.ego_pose, np.float64)).all():
        raise ValueError(f"ego pose {scene.ego_pose} has NaN or infinite values")
    if not (np.isfinite(scene.ego_length_m) and np.isfinite(scene.ego_width_m)):
        raise ValueError("ego length or width is NaN or infinite")
    row = _first_bad_row(np.asarray(scene.past_poses, np.float64).reshape(-1, 3))
    if row is not None:
        raise ValueError(f"past pose {row} has NaN or infinite values")
    row = _first_bad_row(np.asarray(scene.route_m, np.float64).reshape(-1, 2))
    if row is not None:
        raise ValueError(f"route point {row} has NaN or infinite values")
    if scene.agents.ndim != 3 or scene.agents.shape[2] != 5 or \
            scene.agents_valid.shape != scene.agents.shape[:2]:
        raise ValueError(f"agents {scene.agents.shape} / agents_valid {scene.agents_valid.shape} "
                         "are not [T, A, 5] / [T, A]")
    _check_slots(scene.agents, scene.agents_valid, "history", 0)
    if scene.light_states.ndim != 2 or scene.light_states.shape[1] != n_lights:
        raise ValueError(f"light_states {scene.light_states.shape} is not [T, {n_lights}] "
                         "(one column per map light)")
    if not need_future or scene.future_poses is None:
        return
    row = _first_bad_row(np.asarray(scene.future_poses, np.float64).reshape(-1, 4))
    if row is not None:
        raise ValueError(f"future pose at step {row + 1} has NaN or infinite values")
    if scene.future_agents is not None and scene.future_agents_valid is not None:
        _check_slots(scene.future_agents, scene.future_agents_valid, "future", 1)
