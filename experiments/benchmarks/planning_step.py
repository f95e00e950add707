"""One whole planning step, as the closed loop runs it: render the input raster of a recorded
highway-v0 scene (50 vehicles), FeatureNet + AgentRNN (N = 10) at batch 1, decode the waypoints.

    python experiments/benchmarks/planning_step.py [--rounds 7] [--threads 1 2] [--frames 20] \
        [--presets cpu cpu_far paper]

Per preset and thread count: the network alone on a fixed raster (the baseline, as in
model_speed.py), the render alone, and render + network on successive frames of the scene; the
ratio is baseline time / variant time. Goals (wall time of render + network): at most 160 ms at
the paper preset (what the paper took on a P100) and under 50 ms at the cpu and cpu_far presets.
Weights are freshly initialised: the time does not depend on their values. Medians over
interleaved rounds (model_speed.median_seconds); CPU time beside wall time, since the machine may
be shared.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # see model_speed.py

import argparse
import itertools
from collections.abc import Callable

import numpy as np
import torch

# this folder: a script sees its own directory
from model_speed import median_seconds
from raster_speed import record_scenes

from chauffeurnet.model import ChauffeurNet, model_preset
from rasterizer import RasterConfig, Rasterizer, Scene

# cpu_far (115 m ahead) has the cpu preset's budget: both are for closed loop on a CPU
GOALS_MS = {"cpu": 50.0, "cpu_far": 50.0, "paper": 160.0}


def variants(preset: str, scenes: list[Scene]) -> dict[str, Callable[[], None]]:
    """name -> one call; the rendering variants move on to the next frame of ``scenes`` at each
    call, cycling."""
    torch.manual_seed(0)
    model = ChauffeurNet(**model_preset(preset)).eval()
    rasterizer = Rasterizer(RasterConfig.preset(preset))
    out = np.zeros((rasterizer.num_channels, *model.image_size_px), np.uint8)
    fixed = torch.from_numpy(rasterizer.render(scenes[0]))[None]
    frames = itertools.cycle(scenes)

    @torch.inference_mode()
    def network() -> None:
        model(fixed).waypoints_px.numpy()

    def render() -> None:
        rasterizer.render(next(frames), out=out)

    @torch.inference_mode()
    def render_and_network() -> None:
        inputs = rasterizer.render(next(frames), out=out)
        model(torch.from_numpy(inputs)[None]).waypoints_px.numpy()

    return {"network alone (baseline)": network, "render alone": render,
            "render + network": render_and_network}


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
            seconds = median_seconds(runs, args.rounds, calls=args.frames)
            ms = {name: (1e3 * wall, 1e3 * cpu) for name, (wall, cpu) in seconds.items()}
            baseline = ms["network alone (baseline)"][0]
            print(f"\n{preset} preset, {threads} thread(s)")
            for name, (wall, cpu) in ms.items():
                print(f"  {name:<26} {wall:7.1f} ms ({cpu:7.1f} ms CPU)   x{baseline / wall:5.2f}")
            total = ms["render + network"][0]
            verdict = "met" if total <= GOALS_MS[preset] else "MISSED"
            print(f"  goal: render + network <= {GOALS_MS[preset]:.0f} ms: {verdict}")


if __name__ == "__main__":
    main()
