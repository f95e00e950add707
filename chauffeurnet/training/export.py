"""A training checkpoint slimmed to what planning needs, e.g. to commit a model to the repository.

    python -m chauffeurnet.training.export runs/m4/best.pt models/m4.pt \
        [--evaluation '{"controller": {"lookahead_time_s": 0.6}}' | conf/evaluation/headline.yaml]

Keeps the inference weights (FeatureNet and AgentRNN: PerceptionRNN and Road Mask Net are
training-only), the config, the raster, the step and the best metric; drops the optimiser, the
scheduler and the RNG state, so the result plans exactly like the source but cannot resume a
run. Written atomically. ``--evaluation`` records the settings the model is evaluated under
(``chauffeurnet.training.checkpoint.evaluation_settings``) in its config, in place of the
training run's ``evaluation`` option: JSON, or a YAML file such as the ones training takes as
``+evaluation=NAME`` (conf/evaluation/), so that a setting is spelled in one place.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from chauffeurnet.model.chauffeurnet import TRAINING_HEAD_PREFIXES
from chauffeurnet.training.checkpoint import load_checkpoint, save_checkpoint

_KEPT_FIELDS = ("config", "raster", "step", "best_metric")


def export_for_planning(source: str | os.PathLike, target: str | os.PathLike,
                        evaluation: dict[str, Any] | None = None) -> Path:
    """``evaluation``: the model's evaluation settings (None: the training run's)."""
    state = load_checkpoint(source)
    if evaluation is not None:
        state["config"] = {**state["config"], "evaluation": evaluation}
    dropped = tuple(TRAINING_HEAD_PREFIXES.values())
    model = {k: v for k, v in state["model"].items() if not k.startswith(dropped)}
    slim = {"model": model, **{k: state[k] for k in _KEPT_FIELDS if k in state},
            "exported_from": os.fspath(source)}
    return save_checkpoint(target, slim)


def evaluation_argument(value: str) -> dict[str, Any]:
    """``--evaluation``: a YAML file's settings, or JSON text; anything else is refused."""
    path = Path(value)
    if path.suffix in (".yaml", ".yml"):
        if not path.is_file():
            raise argparse.ArgumentTypeError(f"no settings file {path}")
        settings = OmegaConf.to_container(OmegaConf.load(path))
    else:
        try:
            settings = json.loads(value)
        except json.JSONDecodeError as e:
            raise argparse.ArgumentTypeError(
                f"neither a .yaml file nor JSON ({e}): {value!r}") from e
    if not isinstance(settings, dict):
        raise argparse.ArgumentTypeError(f"{value!r} holds no mapping of settings")
    return settings


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path, help="a training checkpoint (best.pt, last.pt)")
    parser.add_argument("target", type=Path)
    parser.add_argument("--evaluation", type=evaluation_argument, default=None,
                        help="the model's evaluation settings, JSON or a .yaml file "
                             "(default: the run's)")
    args = parser.parse_args()
    out = export_for_planning(args.source, args.target, args.evaluation)
    print(f"{out}: {out.stat().st_size / 1e6:.1f} MB")


if __name__ == "__main__":
    main()
