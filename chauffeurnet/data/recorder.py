"""Record a running highway-env env into an Episode, one frame per call.

The same class serves data collection and live closed-loop rollouts: call ``record()`` after
``reset`` and after every ``step``; ``recorder.episode`` is the log so far. The static map and
the route are read once, at the first ``record()`` (so a Recorder made before ``reset`` sees
the episode's own road).
"""

from __future__ import annotations

import json
from typing import Any

from chauffeurnet.data.episode import Episode, Frame
from chauffeurnet.sim.snapshot import read_frame, read_map, read_route


def _json_safe(config: dict[str, Any]) -> dict[str, Any]:
    """The config entries that survive JSON (the Episode header is JSON)."""
    safe = {}
    for key, value in config.items():
        try:
            json.dumps(value)
        except (TypeError, ValueError):
            continue
        safe[key] = value
    return safe


class Recorder:
    """Appends the env's current state to ``episode`` on each ``record()``."""

    def __init__(self, env) -> None:
        self.env = env
        self._episode: Episode | None = None

    @property
    def episode(self) -> Episode:
        if self._episode is None:
            self._episode = self._new_episode()
        return self._episode

    def _new_episode(self) -> Episode:
        u = self.env.unwrapped
        spec = getattr(u, "spec", None)
        scenario = spec.id if spec is not None else type(u).__name__
        seed = getattr(u, "scenario_seed", None)
        if seed is None:
            seed = getattr(u, "np_random_seed", 0) or 0
        return Episode(
            map=read_map(self.env),
            route_m=read_route(self.env),
            dt_s=1.0 / u.config["policy_frequency"],
            scenario=scenario,
            seed=int(seed),
            config=_json_safe(u.config),
        )

    def record(self) -> Frame:
        """Append the current state as a frame and return it."""
        frame = read_frame(self.env)
        self.episode.append(frame)
        return frame
