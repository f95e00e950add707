"""Data-loader throughput (samples/s) against the training throughput it must exceed.

    python experiments/benchmarks/loader_speed.py [--data data/episodes] [--preset cpu]

Measures the training Dataset (perturbation 0.5, past dropout 0.5, rotation +-25 deg, inputs and
targets rendered online) through a DataLoader with 0 and with 1 worker process (median of
repeats), then one training step of the model preset at batch 16 (bf16, 1 thread, with the
training heads), and prints the ratio loader / training.
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import replace

import torch
from torch.utils.data import DataLoader

from chauffeurnet.data.collection import list_episodes
from chauffeurnet.data.dataset import EpisodeDataset, SampleConfig
from chauffeurnet.losses import LossWeights, Targets, total_loss
from chauffeurnet.model.chauffeurnet import ChauffeurNet
from chauffeurnet.model.presets import model_preset
from chauffeurnet.training.precision import as_float
from chauffeurnet.training.sampler import StepBatchSampler
from rasterizer.frame import RasterConfig


def loader_rate(dataset: EpisodeDataset, workers: int, batches: int, batch_size: int) -> float:
    sampler = StepBatchSampler(len(dataset), batch_size, seed=0)
    loader = DataLoader(dataset, batch_sampler=sampler, num_workers=workers)
    it = iter(loader)
    next(it)  # worker start-up and map caches are not throughput
    start = time.perf_counter()
    for _ in range(batches):
        next(it)
    return batches * batch_size / (time.perf_counter() - start)


def training_rate(model: ChauffeurNet, batch: dict, steps: int) -> float:
    optimizer = torch.optim.AdamW(model.parameters())
    weights = LossWeights()
    start = None
    for step in range(steps + 1):
        if step == 1:
            start = time.perf_counter()
        with torch.autocast("cpu", dtype=torch.bfloat16):
            out = model(batch["inputs"], batch["waypoints_px"], heads=("perception", "road_mask"))
        loss, _ = total_loss(as_float(out), Targets.from_batch(batch),
                             weights, batch["imitation_weight"])
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    return steps * batch["inputs"].shape[0] / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default="data/episodes")
    parser.add_argument("--preset", default="cpu", choices=["cpu", "paper"])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--batches", type=int, default=10)
    args = parser.parse_args()
    torch.set_num_threads(1)
    files = list_episodes(args.data)[:40]
    if not files:
        raise SystemExit(f"no episodes in {args.data}: run python -m chauffeurnet.collect first")
    model = ChauffeurNet(**model_preset(args.preset))
    raster = replace(RasterConfig.preset(args.preset), target_stride=model.stride)
    dataset = EpisodeDataset(files, raster, SampleConfig(perturb_prob=0.5), seed=0)
    rates = {w: statistics.median(loader_rate(dataset, w, args.batches, 16)
                                  for _ in range(args.repeats)) for w in (0, 1)}
    batch = next(iter(DataLoader(dataset, batch_size=16)))
    train = statistics.median(training_rate(model, batch, 3) for _ in range(args.repeats))
    print(f"preset {args.preset}: {len(dataset)} samples from {len(files)} episodes")
    print(f"loader, in process:  {rates[0]:8.1f} samples/s")
    print(f"loader, 1 worker:    {rates[1]:8.1f} samples/s ({rates[1] / rates[0]:.2f}x in-process)")
    print(f"training step (bf16, 1 thread, batch 16): {train:8.1f} samples/s")
    print(f"loader / training: {rates[1] / train:.2f}x (must exceed 1)")


if __name__ == "__main__":
    main()
