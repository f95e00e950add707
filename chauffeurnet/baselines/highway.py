"""``python -m chauffeurnet.baselines.highway train|evaluate [key=value ...]``.

Config: conf/baseline_highway.yaml. `train` calls highway_pipeline.train_from_episodes;
`evaluate` runs the clone (planner ``bc:CHECKPOINT``) through the closed-loop scenario suite,
exactly as ``python -m chauffeurnet.evaluate planner=bc:CHECKPOINT`` does.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import hydra
import torch
from hydra.utils import to_absolute_path
from omegaconf import DictConfig, OmegaConf

from chauffeurnet.baselines.highway_labels import LabelConfig
from chauffeurnet.baselines.highway_pipeline import train_from_episodes
from chauffeurnet.evaluation.planners import BC_PREFIX
from chauffeurnet.evaluation.suite import evaluate, summary_markdown

COMMANDS = ("train", "evaluate")


def run(cfg: DictConfig) -> dict:
    """Runs cfg.command and returns its summary."""
    torch.set_num_threads(int(cfg.threads))
    labels = LabelConfig(**OmegaConf.to_container(cfg.labels, resolve=True))
    if cfg.command == "train":
        t = cfg.train
        return train_from_episodes(
            Path(to_absolute_path(t.episodes)), Path(to_absolute_path(t.checkpoint)),
            labels=labels, accelerate_drop=t.accelerate_drop, braking_repeat=t.braking_repeat,
            train_fraction=t.train_fraction, epochs=t.epochs, batch_size=t.batch_size,
            seed=t.seed, frame_stride=t.frame_stride, progress=cfg.progress)
    if cfg.command == "evaluate":
        e = cfg.evaluate
        planner = BC_PREFIX + to_absolute_path(e.checkpoint)
        result = evaluate(planner, list(e.scenarios), e.episodes, to_absolute_path(e.out_dir),
                          e.seed_offset, workers=1, videos=e.videos, compare_to_expert=False,
                          progress=cfg.progress)
        print(summary_markdown(result.summary, planner))
        return {"summary": result.summary, "out_dir": str(result.out_dir)}
    raise ValueError(f"command must be one of {COMMANDS}, got {cfg.command!r}")


@hydra.main(config_path="../../conf", config_name="baseline_highway", version_base=None)
def _hydra_main(cfg: DictConfig) -> None:
    summary = run(cfg)
    print(json.dumps({k: v for k, v in summary.items() if k != "history"}, indent=1))


def main() -> None:
    """The first argument picks the command; the rest are Hydra overrides."""
    if len(sys.argv) < 2 or sys.argv[1] not in COMMANDS:
        sys.exit(f"usage: python -m chauffeurnet.baselines.highway {{{'|'.join(COMMANDS)}}} "
                 "[key=value ...]")
    sys.argv = [sys.argv[0], f"command={sys.argv[1]}", *sys.argv[2:]]
    _hydra_main()


if __name__ == "__main__":
    main()
