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
from chauffeurnet.planning.controller import ControllerConfig


def rollout_config(rollout: DictConfig) -> RolloutConfig:
    """The ``rollout`` block of conf/evaluate.yaml, its ``controller`` block included."""
    fields = OmegaConf.to_container(rollout, resolve=True)
    controller = fields.pop("controller", None) or {}
    unknown = sorted(set(controller) - set(ControllerConfig.__dataclass_fields__))
    if unknown:
        raise ValueError(f"rollout.controller: unknown field(s) {unknown}; the fields are "
                         f"{', '.join(ControllerConfig.__dataclass_fields__)}")
    return RolloutConfig(**fields, controller=ControllerConfig(**controller))


@hydra.main(config_path="../conf", config_name="evaluate", version_base=None)
def main(cfg: DictConfig) -> None:
    planner = absolute_spec(cfg.planner, to_absolute_path)
    rollout = rollout_config(cfg.rollout)
    result = evaluate(planner, list(cfg.scenarios), cfg.episodes, to_absolute_path(cfg.out_dir),
                      cfg.seed_offset, cfg.workers, cfg.videos, cfg.compare_to_expert, rollout,
                      cfg.device, cfg.progress, cfg.threads)
    print(summary_markdown(result.summary, planner))
    print(f"episodes.csv, summary.md and videos in {result.out_dir}")


if __name__ == "__main__":
    main()
