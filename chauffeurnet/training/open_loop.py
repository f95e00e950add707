"""Open-loop evaluation of a checkpoint on the whole validation split of its run (the paper's
Figure 8: L2 error of each waypoint, clean and perturbed), beside constant velocity.

    python -m chauffeurnet.training.open_loop CHECKPOINT [--data DIR] [--out PREFIX]

Writes PREFIX.json (per-waypoint figures) and PREFIX.png.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # after use("Agg"): no display here
import torch
from torch.utils.data import DataLoader

from chauffeurnet.atomic import write_json_atomic
from chauffeurnet.data.collection import list_episodes, training_episodes
from chauffeurnet.data.dataset import EpisodeDataset, split_episodes
from chauffeurnet.training.loop import load_inference_model, sample_config, validate
from chauffeurnet.training.plots import save_figure
from rasterizer.frame import RasterConfig


def open_loop_metrics(checkpoint: str | Path, data_dir: str | Path | None = None,
                      batch_size: int = 32) -> dict[str, dict[str, float]]:
    model, state = load_inference_model(checkpoint)
    config = state["config"]
    raster = RasterConfig(**state["raster"])
    files = list_episodes(data_dir) if data_dir else training_episodes(config["data"])
    _, val_files = split_episodes(files, config["data"]["val_fraction"], config["seed"])
    clean = sample_config(config["data"], perturb_prob=0.0, past_dropout_prob=0.0,
                          rotation_max_deg=0.0)
    clean_set = EpisodeDataset(val_files, raster, clean, config["seed"] + 1)
    out = {}
    for name, sample in (("clean", clean), ("perturbed", replace(clean, perturb_prob=1.0))):
        dataset = clean_set.with_sample(sample)
        loader = DataLoader(dataset, batch_size=batch_size, num_workers=1)
        out[name] = validate(model, loader, raster, torch.device("cpu"), max_batches=10**9)
        out[name]["samples"] = len(dataset)
    return out


def plot_per_waypoint(metrics: dict[str, dict[str, float]], out_png: Path, title: str) -> None:
    fig, ax = plt.subplots(figsize=(6.5, 4))
    steps = list(range(10))
    for split, style in (("clean", "-"), ("perturbed", "--")):
        for who, colour, label in (("model", "tab:blue", "model"),
                                   ("cv", "tab:gray", "constant velocity")):
            ax.plot(steps, [metrics[split][f"{who}_l2_px_w{k}"] for k in steps], style,
                    color=colour, marker="o", ms=3, label=f"{label}, {split}")
    ax.set_xticks(steps, [f"w{k}" for k in steps])
    ax.set_ylabel("mean L2 error [input pixels]")
    ax.set_title(title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, out_png, dpi=110)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("--data", type=Path, default=None)
    parser.add_argument("--out", type=Path, default=None, help="prefix of .json and .png")
    args = parser.parse_args()
    torch.set_num_threads(1)
    metrics = open_loop_metrics(args.checkpoint, args.data)
    prefix = args.out or args.checkpoint.with_suffix("")
    write_json_atomic(f"{prefix}.json", metrics)
    plot_per_waypoint(metrics, Path(f"{prefix}.png"), f"open loop: {args.checkpoint}")
    for split, m in metrics.items():
        print(f"{split:9s} ({m['samples']} samples): model {m['model_l2_m_mean']:.2f} m, "
              f"constant velocity {m['cv_l2_m_mean']:.2f} m (mean over w0..w9)")


if __name__ == "__main__":
    main()
