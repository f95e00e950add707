"""How fast the rasterizer is, on a recorded highway-v0 scene with 50 vehicles.

Prints the median milliseconds per frame (one OpenCV thread) of: the input stack at the paper
and cpu presets (tile cache warm; the first, cold frame is reported apart), the targets, the
reference renderer that redraws every lane polyline per frame, and highway-env's own pygame
render of one 400 x 400 RGB frame of the same scene; then the ratios.

    python experiments/benchmarks/raster_speed.py [--repeats 7] [--frames 20]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import cv2
import gymnasium as gym
import highway_env  # noqa: F401  (registers highway-v0)
import numpy as np

from chauffeurnet.data.recorder import Recorder
from rasterizer import RasterConfig, Rasterizer, Scene
from rasterizer.reference import ReferenceRasterizer


def record_scenes(frames: int, seed: int = 0) -> tuple[gym.Env, list[Scene]]:
    """Drive highway-v0 (50 vehicles, 5 Hz) for 8 s of history plus ``frames`` + 2 s more."""
    env = gym.make("highway-v0", render_mode="rgb_array", config={
        "vehicles_count": 50, "policy_frequency": 5, "duration": 1000,
        "screen_width": 400, "screen_height": 400,
    })
    env.reset(seed=seed)
    recorder = Recorder(env)
    recorder.record()
    history, future = 40, 10
    for _ in range(history + frames + future):
        env.step(1)  # IDLE: the ego keeps its lane
        recorder.record()
    episode = recorder.episode
    scenes = [episode.scene(i) for i in range(history, history + frames)]
    return env, scenes


def median_ms(run: Callable[[int], object], count: int, repeats: int) -> tuple[float, float]:
    """Medians over ``repeats`` of the mean wall-clock and process CPU milliseconds of
    ``count`` calls run(0..count-1). On a shared machine the CPU time is the steadier one."""
    run(0)
    wall, cpu = [], []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        for k in range(count):
            run(k)
        wall.append((time.perf_counter() - start) / count * 1e3)
        cpu.append((time.process_time() - start_cpu) / count * 1e3)
    return statistics.median(wall), statistics.median(cpu)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--frames", type=int, default=20)
    args = parser.parse_args()
    cv2.setNumThreads(1)
    env, scenes = record_scenes(args.frames)
    n_agents = int(scenes[0].agents_valid[-1].sum())
    n_points = sum(len(lane.centre_m) for lane in scenes[0].map.lanes)
    print(f"scene: highway-v0, {n_agents} other vehicles, {len(scenes[0].map.lanes)} lanes "
          f"({n_points} centre-line points), {len(scenes)} frames, {args.repeats} repeats")

    results: dict[str, tuple[float, float]] = {}
    for name in ("paper", "cpu"):
        config = RasterConfig.preset(name)
        rasterizer = Rasterizer(config)
        out = np.zeros((rasterizer.num_channels, config.height_px, config.width_px), np.uint8)
        start = time.perf_counter()
        rasterizer.render(scenes[0], out=out)
        cold_ms = (time.perf_counter() - start) * 1e3
        results[f"inputs {name}"] = median_ms(
            lambda k, r=rasterizer, o=out: r.render(scenes[k % len(scenes)], out=o),
            len(scenes), args.repeats)
        results[f"inputs {name} (new array)"] = median_ms(
            lambda k, r=rasterizer: r.render(scenes[k % len(scenes)]), len(scenes), args.repeats)
        results[f"targets {name}"] = median_ms(
            lambda k, r=rasterizer: r.render_targets(scenes[k % len(scenes)]),
            len(scenes), args.repeats)
        reference = ReferenceRasterizer(config)
        results[f"reference {name}"] = median_ms(
            lambda k, r=reference, o=out: r.render(scenes[k % len(scenes)], out=o),
            len(scenes), args.repeats)
        print(f"  {name}: first (cold tile cache) frame {cold_ms:.1f} ms")
    results["highway-env render 400x400"] = median_ms(lambda k: env.render(), 10, args.repeats)
    frame = env.render()
    print(f"  highway-env render returns {frame.shape} {frame.dtype}")

    print(f"{'median ms per frame':34s} {'wall':>8s} {'cpu':>8s}")
    for key, (wall, cpu) in results.items():
        print(f"{key:34s} {wall:8.3f} {cpu:8.3f}")
    for label, slow, fast in (("reference / inputs (paper)", "reference paper", "inputs paper"),
                              ("reference / inputs (cpu)", "reference cpu", "inputs cpu"),
                              ("highway-env / inputs (paper)", "highway-env render 400x400",
                               "inputs paper")):
        ratios = [results[slow][k] / results[fast][k] for k in (0, 1)]
        print(f"{label:34s} {ratios[0]:7.1f}x {ratios[1]:7.1f}x")
    env.close()


if __name__ == "__main__":
    main()
