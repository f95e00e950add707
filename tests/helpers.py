"""Small hand-built maps and episodes shared by tests."""

from __future__ import annotations

import numpy as np

from chauffeurnet.data.episode import Episode, Frame
from chauffeurnet.evaluation.rollout import RolloutConfig
from rasterizer.scene import Lane, LightState, LineKind, MapData, StopLine, TrafficLight

# Short closed-loop episodes: 4 s after the 8 s warm-up.
SHORT_ROLLOUT = RolloutConfig(env_config={"duration_s": 12.0})


def straight_map(lanes: int = 2, length_m: float = 200.0, width_m: float = 4.0) -> MapData:
    """Parallel lanes heading east; lane 0 is the leftmost (largest y in the world frame)."""
    out = []
    xs = np.linspace(0.0, length_m, 21)
    for k in range(lanes):
        y = -k * width_m
        centre = np.stack([xs, np.full_like(xs, y)], 1)
        half = np.array([0.0, width_m / 2])
        out.append(Lane(f"a->b:{k}", centre, centre + half, centre - half,
                        LineKind.SOLID if k == 0 else LineKind.DASHED,
                        LineKind.SOLID if k == lanes - 1 else LineKind.DASHED,
                        width_m, 20.0 + 5.0 * k))
    stop = StopLine("a->b:0", np.array([[150.0, 2.0], [150.0, -2.0]]))
    light = TrafficLight("L0", np.array([150.0, 3.0]), ("a->b:0",))
    return MapData("straight-test", tuple(out), (stop,), (light,))


def driving_episode(frames: int = 80, seed: int = 0) -> Episode:
    """The ego drives east at 10 m/s in lane 0; two cars move beside it; one appears later."""
    rng = np.random.default_rng(seed)
    episode = Episode(straight_map(), np.array([[0.0, 0.0], [200.0, 0.0]]), 0.2, "test", seed)
    for i in range(frames):
        t = 0.2 * i
        ids = np.array([7, 9] if i < frames // 2 else [7, 9, 11])
        agents = np.array([[20 + 8 * t, -4.0, 0.0, 8.0, 5.0, 2.0],
                           [40 + 9 * t, -4.0, 0.0, 9.0, 5.0, 2.0],
                           [60.0, 0.0, 0.0, 0.0, 5.0, 2.0]])[: len(ids)]
        state = LightState.RED if i % 20 < 10 else LightState.GREEN
        episode.append(Frame(t, np.array([10 * t, 0.0, 0.0, 10.0, 5.0, 2.0]),
                             rng.normal(size=2), ids, ["car"] * len(ids), agents,
                             np.array([state], np.uint8), crashed=i == frames - 1))
    return episode
