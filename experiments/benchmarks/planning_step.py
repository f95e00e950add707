"""One whole planning step, as the closed loop runs it: render the input raster of a recorded
highway-v0 scene (50 vehicles), FeatureNet + AgentRNN (N = 10) at batch 1, decode the waypoints.

    python experiments/benchmarks/planning_step.py [--rounds 7] [--threads 1 2] [--frames 20]

Per preset and thread count: the network alone on a fixed raster (the baseline, as in
model_speed.py), the render alone, and render + network on successive frames of the scene; the
ratio is baseline time / variant time. Goals (wall time of render + network): at most 160 ms at
the paper preset (what the paper took on a P100) and under 50 ms at the cpu preset. Weights are
freshly initialised: the time does not depend on their values. Medians over interleaved rounds;
CPU time beside wall time, since the machine may be shared.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # see model_speed.py

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
import torch
from raster_speed import record_scenes  # this folder: a script sees its own directory

from chauffeurnet.model import ChauffeurNet, model_preset
from rasterizer import RasterConfig, Rasterizer, Scene

GOALS_MS = {"cpu": 50.0, "paper": 160.0}
RASTERS = {"cpu": RasterConfig.cpu, "paper": RasterConfig.paper}


def variants(preset: str, scenes: list[Scene]) -> dict[str, Callable[[int], None]]:
    """name -> run(k): one call on frame k of ``scenes``."""
    torch.manual_seed(0)
    model = ChauffeurNet(**model_preset(preset)).eval()
    rasterizer = Rasterizer(RASTERS[preset]())
    out = np.zeros((rasterizer.num_channels, *model.image_size_px), np.uint8)
    fixed = torch.from_numpy(rasterizer.render(scenes[0]))[None]

    @torch.inference_mode()
    def network(k: int) -> None:
        model(fixed).waypoints_px.numpy()

    def render(k: int) -> None:
        rasterizer.render(scenes[k % len(scenes)], out=out)

    @torch.inference_mode()
    def render_and_network(k: int) -> None:
        inputs = rasterizer.render(scenes[k % len(scenes)], out=out)
        model(torch.from_numpy(inputs)[None]).waypoints_px.numpy()

    return {"network alone (baseline)": network, "render alone": render,
            "render + network": render_and_network}


def median_ms(runs: dict[str, Callable[[int], None]], calls: int, rounds: int
              ) -> dict[str, tuple[float, float]]:
    """Median over interleaved rounds of the mean wall and CPU milliseconds of ``calls`` calls."""
    for run in runs.values():  # warm-up: first-use allocations, the map's tiles
        run(0)
        run(1)
    samples: dict[str, list[tuple[float, float]]] = {name: [] for name in runs}
    for _ in range(rounds):
        for name, run in runs.items():
            wall, cpu = time.perf_counter(), time.process_time()
            for k in range(calls):
                run(k)
            samples[name].append(((time.perf_counter() - wall) / calls * 1e3,
                                  (time.process_time() - cpu) / calls * 1e3))
    return {name: (statistics.median(s[0] for s in v), statistics.median(s[1] for s in v))
            for name, v in samples.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--frames", type=int, default=20, help="recorded frames cycled through")
    parser.add_argument("--presets", nargs="+", default=["cpu", "paper"])
    args = parser.parse_args()
    env, scenes = record_scenes(args.frames)
    env.close()
    print(f"torch {torch.__version__}, OMP_WAIT_POLICY={os.environ['OMP_WAIT_POLICY']}, "
          f"{args.rounds} rounds of {args.frames} calls")
    for preset in args.presets:
        runs = variants(preset, scenes)
        for threads in args.threads:
            torch.set_num_threads(threads)
            ms = median_ms(runs, args.frames, args.rounds)
            baseline = ms["network alone (baseline)"][0]
            print(f"\n{preset} preset, {threads} thread(s)")
            for name, (wall, cpu) in ms.items():
                print(f"  {name:<26} {wall:7.1f} ms ({cpu:7.1f} ms CPU)   x{baseline / wall:5.2f}")
            total = ms["render + network"][0]
            verdict = "met" if total <= GOALS_MS[preset] else "MISSED"
            print(f"  goal: render + network <= {GOALS_MS[preset]:.0f} ms: {verdict}")


if __name__ == "__main__":
    main()
