"""A training checkpoint slimmed to what planning needs, e.g. to commit a model to the repository.

    python -m chauffeurnet.training.export runs/m4/best.pt experiments/results/training/m4.pt

Keeps the inference weights (FeatureNet and AgentRNN: PerceptionRNN and Road Mask Net are
training-only), the config, the raster, the step and the best metric; drops the optimiser, the
scheduler and the RNG state, so the result plans exactly like the source but cannot resume a
run. Written atomically.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from chauffeurnet.model.chauffeurnet import TRAINING_HEADS
from chauffeurnet.training.checkpoint import load_checkpoint, save_checkpoint

# state-dict prefixes of the training-only heads named in TRAINING_HEADS
_HEAD_MODULES = {"perception": "perception_rnn.", "road_mask": "road_mask_net."}
_KEPT_FIELDS = ("config", "raster", "step", "best_metric")


def export_for_planning(source: str | os.PathLike, target: str | os.PathLike) -> Path:
    state = load_checkpoint(source)
    dropped = tuple(_HEAD_MODULES[head] for head in TRAINING_HEADS)
    model = {k: v for k, v in state["model"].items() if not k.startswith(dropped)}
    slim = {"model": model, **{k: state[k] for k in _KEPT_FIELDS if k in state},
            "exported_from": os.fspath(source)}
    return save_checkpoint(target, slim)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path, help="a training checkpoint (best.pt, last.pt)")
    parser.add_argument("target", type=Path)
    args = parser.parse_args()
    out = export_for_planning(args.source, args.target)
    print(f"{out}: {out.stat().st_size / 1e6:.1f} MB")


if __name__ == "__main__":
    main()
