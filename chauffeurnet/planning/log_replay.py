"""Replays a logged trajectory as plans: the next N logged poses after the one nearest to the
present, in the present agent frame. With the expert's log it isolates the controller: a
closed loop that follows it shows how well plans are tracked."""

from __future__ import annotations

import numpy as np

from chauffeurnet.data.episode import Episode
from chauffeurnet.planning.plan import Plan
from rasterizer.scene import Scene


class LogReplayPlanner:
    name = "log-replay"

    def __init__(self, episode: Episode, steps: int = 10) -> None:
        self.ego = episode.ego  # [F, 6] world
        self.dt_s = episode.dt_s
        self.steps = steps

    def reset(self, scenario: str, seed: int) -> None:
        pass

    def plan(self, scene: Scene) -> Plan:
        x, y, heading = scene.ego_pose
        nearest = int(np.argmin(np.linalg.norm(self.ego[:, :2] - [x, y], axis=1)))
        future = self.ego[nearest + 1 : nearest + 1 + self.steps]
        if len(future) < self.steps:  # the log ends: hold its last pose
            pad = np.repeat(self.ego[-1:], self.steps - len(future), 0)
            future = np.concatenate([future, pad]) if len(future) else pad
        c, s = np.cos(heading), np.sin(heading)
        d = future[:, :2] - [x, y]
        local = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], 1)
        relative = (future[:, 2] - heading + np.pi) % (2 * np.pi) - np.pi
        return Plan(local, relative, future[:, 3].copy(), self.dt_s)
