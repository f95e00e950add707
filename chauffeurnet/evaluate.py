"""``python -m chauffeurnet.evaluate planner=... scenarios=[...] episodes=20``.

Config: conf/evaluate.yaml.
"""

from __future__ import annotations

import hydra
from hydra.utils import to_absolute_path
from omegaconf import DictConfig, OmegaConf

from chauffeurnet.evaluation.planners import absolute_spec
from chauffeurnet.evaluation.rollout import RolloutConfig
from chauffeurnet.evaluation.suite import evaluate, summary_markdown


@hydra.main(config_path="../conf", config_name="evaluate", version_base=None)
def main(cfg: DictConfig) -> None:
    planner = absolute_spec(cfg.planner, to_absolute_path)
    rollout = RolloutConfig(**OmegaConf.to_container(cfg.rollout, resolve=True))
    result = evaluate(planner, list(cfg.scenarios), cfg.episodes, to_absolute_path(cfg.out_dir),
                      cfg.seed_offset, cfg.workers, cfg.videos, cfg.compare_to_expert, rollout,
                      cfg.device, cfg.progress, cfg.threads)
    print(summary_markdown(result.summary, planner))
    print(f"episodes.csv, summary.md and videos in {result.out_dir}")


if __name__ == "__main__":
    main()
