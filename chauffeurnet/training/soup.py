"""A uniform model soup: the element-wise mean of the weights of planners fine-tuned from one
model (Wortsman et al. 2022, "Model soups").

    python -m chauffeurnet.training.soup runs/a/planner.pt runs/b/planner.pt ... --out soup.pt

Fine-tunes that start from the same weights tend to stay in one basin of the loss, where their
mean plans at least as well as each and often better, at no training cost. The ingredients must
be exported planners (``chauffeurnet.training.export``) with the same weights' names and shapes,
the same model and raster config and the same evaluation settings; the soup keeps the first
one's config and raster. Floating-point tensors (BatchNorm's running statistics included) are
averaged in float64 and cast back; integer ones (BatchNorm's step counters) take the largest.
Written atomically.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import torch

from chauffeurnet.training.checkpoint import evaluation_settings, load_checkpoint, save_checkpoint

_MATCHING_CONFIG = ("model", "raster")


def _check_same(first: dict, other: dict, first_path: Path, other_path: Path) -> None:
    keys, other_keys = set(first["model"]), set(other["model"])
    if keys != other_keys:
        missing = sorted(keys ^ other_keys)[:3]
        raise ValueError(f"{other_path} and {first_path} hold different weights (e.g. {missing})")
    for key, tensor in first["model"].items():
        if other["model"][key].shape != tensor.shape:
            raise ValueError(f"{other_path}: weight '{key}' has shape "
                             f"{tuple(other['model'][key].shape)}, {first_path} "
                             f"{tuple(tensor.shape)}")
    for field in _MATCHING_CONFIG:
        if other["config"].get(field) != first["config"].get(field):
            raise ValueError(f"{other_path}: config field '{field}' differs from {first_path}'s")
    if other.get("raster") != first.get("raster"):
        raise ValueError(f"{other_path}: its raster differs from {first_path}'s")
    if evaluation_settings(other) != evaluation_settings(first):
        raise ValueError(f"{other_path}: evaluation settings {evaluation_settings(other)} differ "
                         f"from {first_path}'s {evaluation_settings(first)}")


def make_soup(sources: list[str | os.PathLike], target: str | os.PathLike) -> Path:
    """The mean of ``sources``' weights, with the first one's config, written to ``target``."""
    if len(sources) < 2:
        raise ValueError(f"a soup needs at least two planners, got {len(sources)}")
    paths = [Path(p) for p in sources]
    states = [load_checkpoint(p) for p in paths]
    first = states[0]
    for path, state in zip(paths[1:], states[1:], strict=True):
        _check_same(first, state, paths[0], path)
    model = {}
    for key, tensor in first["model"].items():
        stacked = torch.stack([s["model"][key] for s in states])
        if tensor.is_floating_point():
            model[key] = stacked.double().mean(0).to(tensor.dtype)
        else:
            model[key] = stacked.max(0).values
    soup = {"model": model, "config": first["config"], "step": max(s["step"] for s in states),
            **({"raster": first["raster"]} if "raster" in first else {}),
            "soup_of": [os.fspath(p) for p in paths]}
    return save_checkpoint(target, soup)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sources", type=Path, nargs="+", help="exported planners (planner.pt)")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    out = make_soup(args.sources, args.out)
    print(f"{out}: the mean of {len(args.sources)} planners")


if __name__ == "__main__":
    main()
