"""Model speed on this machine: parameters, FLOPs, training throughput, planning-step latency.

    python experiments/benchmarks/model_speed.py [--rounds 5] [--threads 1 2] [--compile]
        [--compile-training] [--presets cpu paper] [--device cpu] [--batch 16]

    # on a GPU, at the batch of conf/hardware/gpu.yaml
    python experiments/benchmarks/model_speed.py --device cuda --batch 64 --threads 1

Per preset: parameter count and FLOPs of one sample (FeatureNet + AgentRNN at inference; plus
PerceptionRNN and Road Mask Net, the training graph), training samples/s (forward + backward +
Adam step with every loss term, batch 16 unless --batch) and the latency of one planning step
(FeatureNet + AgentRNN, N = 10, batch 1, ``torch.inference_mode``). The rasterizer's time is
not included: see the rasterizer's own benchmark.

Variants are timed in interleaved rounds (each round times every variant once) and reported as
the median over rounds, so load from other processes on the shared cores hits all of them alike.
The baseline of each table is the plain eager fp32 model in NCHW memory format; ratios are
baseline time / variant time (higher is faster).

OMP_WAIT_POLICY=PASSIVE (set before torch loads OpenMP, unless already set): on 2 cores shared
with other processes, OpenMP's default spin-waiting made a 2-thread planning step ~100x slower
(2.2 s against 36 ms passive, measured at load average 6), since every one of the ~1000 small ops
of the unrolled RNNs waits for a descheduled thread. Trainers on shared CPUs want the same.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import argparse
import statistics
import time
from collections.abc import Callable

import torch
from torch.utils.flop_counter import FlopCounterMode

from chauffeurnet.losses import LossWeights, Targets, total_loss
from chauffeurnet.model import TRAINING_HEADS, ChauffeurNet, model_preset

# The CPU goals, on this project's 2-core CPU: (training samples/s, latency ms)
GOALS = {"cpu": (50.0, 50.0), "paper": (None, 160.0)}


def build(preset: str, channels_last: bool = True, device: str = "cpu") -> ChauffeurNet:
    torch.manual_seed(0)
    return ChauffeurNet(**model_preset(preset), channels_last=channels_last).to(device)


def synchronized(step: Callable[[], None], device: str) -> Callable[[], None]:
    """``step``, returning only once a GPU has finished its work (timings count all of it)."""
    if not device.startswith("cuda"):
        return step

    def run() -> None:
        step()
        torch.cuda.synchronize(device)

    return run


def random_batch(model: ChauffeurNet, batch: int, device: str = "cpu"
                 ) -> tuple[torch.Tensor, Targets]:
    """A uint8 raster and targets with plausible densities (the values do not change speed)."""
    g = torch.Generator().manual_seed(0)
    (height_px, width_px), (h, w), n = model.image_size_px, model.grid_hw, model.num_steps
    raster = torch.randint(0, 256, (batch, 17, height_px, width_px), dtype=torch.uint8, generator=g)
    targets = Targets(
        ego_boxes=(torch.rand(batch, n, h, w, generator=g) > 0.99).float(),
        object_boxes=(torch.rand(batch, n, h, w, generator=g) > 0.98).float(),
        road_mask=(torch.rand(batch, h, w, generator=g) > 0.5).float(),
        geometry_mask=(torch.rand(batch, h, w, generator=g) > 0.8).float(),
        waypoints_px=torch.rand(batch, n, 2, generator=g) * width_px,
        headings_rad=torch.randn(batch, n, generator=g) * 0.1,
        speeds_mps=torch.rand(batch, n, generator=g) * 30.0,
        valid=torch.ones(batch, n, dtype=torch.bool),
    )
    return raster.to(device), Targets(**{k: v.to(device) for k, v in vars(targets).items()})


def flops_per_sample(model: ChauffeurNet, heads: tuple[str, ...]) -> float:
    raster, _ = random_batch(model, 1)
    counter = FlopCounterMode(display=False)
    with torch.inference_mode(), counter:
        model.eval()(raster, heads=heads)
    return float(counter.get_total_flops())


def train_step(
    preset: str, channels_last: bool, bf16: bool, heads: tuple[str, ...], compiled: bool,
    batch: int, device: str,
) -> Callable[[], None]:
    """One optimiser step on a fixed batch, as the trainer will run it."""
    model = build(preset, channels_last, device).train()
    raster, targets = random_batch(model, batch, device)
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-4)
    forward = torch.compile(model) if compiled else model
    weights = LossWeights() if heads else LossWeights(environment=0.0)
    generator = torch.Generator().manual_seed(0)  # a CPU one, as the trainer's: losses draw on it
    imitation_weight = torch.ones(batch, device=device)
    kind = torch.device(device).type

    def step() -> None:
        with torch.autocast(kind, dtype=torch.bfloat16, enabled=bf16):
            out = forward(raster, targets.waypoints_px, heads=heads)
        loss, _ = total_loss(out, targets, weights, imitation_weight, 0.5, generator)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()

    return synchronized(step, device)


def plan_step(preset: str, channels_last: bool, bf16: bool, compiled: bool, device: str
              ) -> Callable[[], None]:
    """One planning step at batch 1: FeatureNet + AgentRNN (N = 10), decoded waypoints."""
    model = build(preset, channels_last, device).eval()
    raster, _ = random_batch(model, 1, device)
    forward = torch.compile(model) if compiled else model
    kind = torch.device(device).type

    def step() -> None:
        with torch.inference_mode(), torch.autocast(kind, dtype=torch.bfloat16, enabled=bf16):
            forward(raster).waypoints_px.float()

    return synchronized(step, device)


def median_seconds(
    variants: dict[str, Callable[[], None]], rounds: int, calls: int
) -> dict[str, tuple[float, float]]:
    """Median over interleaved rounds of the mean wall time and the mean CPU time (all threads of
    this process) of ``calls`` calls; warm-up first (where torch.compile compiles).

    CPU time is the figure that survives other processes on the shared cores: wall time counts
    the time this process waited for a core, CPU time does not.
    """
    for name, fn in variants.items():
        start = time.perf_counter()
        fn()
        fn()
        print(f"  warm-up {name}: {time.perf_counter() - start:.1f} s", flush=True)
    samples: dict[str, list[tuple[float, float]]] = {name: [] for name in variants}
    for _ in range(rounds):
        for name, fn in variants.items():
            wall, cpu = time.perf_counter(), time.process_time()
            for _ in range(calls):
                fn()
            samples[name].append(
                ((time.perf_counter() - wall) / calls, (time.process_time() - cpu) / calls)
            )
    return {
        name: (statistics.median(v[0] for v in values), statistics.median(v[1] for v in values))
        for name, values in samples.items()
    }


def report(
    title: str, seconds: dict[str, tuple[float, float]], batch: int, goal: float | None
) -> None:
    """Training (batch > 1): samples/s; planning (batch 1): ms. Goals are judged on wall time."""
    baseline = next(iter(seconds.values()))[0]
    print(f"\n{title}")
    for name, (wall, cpu) in seconds.items():
        if batch > 1:
            figure = f"{batch / wall:6.1f} samples/s ({batch / cpu:6.1f} per CPU-second)"
            meets = goal is not None and batch / wall >= goal
        else:
            figure = f"{1000 * wall:6.1f} ms ({1000 * cpu:6.1f} ms CPU)"
            meets = goal is not None and 1000 * wall <= goal
        mark = f"  goal {'met' if meets else 'MISSED'}" if goal is not None else ""
        print(f"  {name:<34} {figure}   x{baseline / wall:4.2f}{mark}")


def benchmark_preset(preset: str, args: argparse.Namespace) -> None:
    on_cpu = args.device == "cpu"
    goal_train, goal_latency = GOALS.get(preset, (None, None)) if on_cpu else (None, None)
    where = f"{torch.get_num_threads()} threads" if on_cpu else args.device
    heads, batch, device = TRAINING_HEADS, args.batch, args.device

    def train(channels_last: bool, bf16: bool, heads: tuple[str, ...], compiled: bool = False
              ) -> Callable[[], None]:
        return train_step(preset, channels_last, bf16, heads, compiled, batch, device)

    def plan(channels_last: bool, bf16: bool, compiled: bool = False) -> Callable[[], None]:
        return plan_step(preset, channels_last, bf16, compiled, device)

    train_variants = {
        "eager fp32 NCHW (baseline)": train(False, False, heads),
        "eager fp32 channels_last": train(True, False, heads),
        "eager bf16 channels_last": train(True, True, heads),
        "eager bf16 channels_last, no aux": train(True, True, ()),
    }
    if args.compile_training:
        train_variants["compiled bf16 channels_last"] = train(True, True, heads, True)
    seconds = median_seconds(train_variants, args.rounds, calls=2)
    report(
        f"training, {preset}, batch {batch}, {where} (all heads; 'no aux' = M0/M1, no "
        "auxiliary head)",
        seconds,
        batch,
        goal_train,
    )
    plan_variants = {
        "eager fp32 NCHW (baseline)": plan(False, False),
        "eager fp32 channels_last": plan(True, False),
        "eager bf16 channels_last": plan(True, True),
    }
    if args.compile:
        plan_variants["compiled fp32 channels_last"] = plan(True, False, True)
    seconds = median_seconds(plan_variants, args.rounds, calls=10)
    report(f"planning step latency, batch 1, {preset}, {where}", seconds, 1, goal_latency)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--presets", nargs="+", default=["cpu", "paper"])
    # inference compile: ~50 s per preset and thread count (inductor bakes the thread count in)
    parser.add_argument("--compile", action="store_true", help="add torch.compile inference")
    # compiling the training graph (10 unrolled steps, forward and backward) took 256 s on the
    # 2-core CPU and was no faster afterwards, so it has its own flag
    parser.add_argument("--compile-training", action="store_true")
    parser.add_argument("--device", default="cpu", help="cpu, cuda, cuda:N or auto")
    parser.add_argument("--batch", type=int, default=16, help="training batch")
    args = parser.parse_args()
    if args.device == "auto":
        args.device = "cuda" if torch.cuda.is_available() else "cpu"
    if args.device != "cpu" and not torch.cuda.is_available():
        parser.error(f"--device {args.device}: no CUDA device is available")
    gpu = f", {torch.cuda.get_device_name(args.device)}" if args.device != "cpu" else ""
    print(
        f"torch {torch.__version__}, batch {args.batch}, device {args.device}{gpu}, "
        f"OMP_WAIT_POLICY={os.environ['OMP_WAIT_POLICY']}, {args.rounds} rounds"
    )
    for preset in args.presets:
        model = build(preset)
        params = sum(p.numel() for p in model.parameters())
        infer_gflop = flops_per_sample(model, ()) / 1e9
        train_gflop = flops_per_sample(model, TRAINING_HEADS) / 1e9
        size = model.image_size_px
        print(
            f"\n== preset {preset}: {size[0]}x{size[1]} px, stride {model.stride}, heatmap "
            f"{model.grid_hw[0]}x{model.grid_hw[1]}; {params / 1e3:.0f} k parameters; "
            f"forward {infer_gflop:.3f} GFLOP/sample (inference), {train_gflop:.3f} with the "
            "training heads"
        )
        for threads in args.threads:
            torch.set_num_threads(threads)
            benchmark_preset(preset, args)


if __name__ == "__main__":
    main()
