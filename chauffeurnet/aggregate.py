"""``python -m chauffeurnet.aggregate run_dir=RUN round=N``: one round of a training run's
closed-loop data aggregation, by hand or split over machines (config: conf/aggregate.yaml)."""

from __future__ import annotations

from pathlib import Path

import hydra
from hydra.utils import to_absolute_path
from omegaconf import DictConfig, OmegaConf

from chauffeurnet.config_checks import ConfigError, require_int
from chauffeurnet.training.aggregation_rounds import aggregate_round
from chauffeurnet.training.checkpoint import load_checkpoint


def run_config(run_dir: str | Path) -> DictConfig:
    """The training config of the run in ``run_dir`` (from its last.pt), rooted there."""
    last = Path(run_dir) / "last.pt"
    if not last.exists():
        raise ConfigError(f"run_dir={str(run_dir)!r} holds no last.pt: train the run first "
                          "(python -m chauffeurnet.train ... stop_at_step=<the round's step>)")
    cfg = OmegaConf.create(load_checkpoint(last)["config"])
    if int(OmegaConf.select(cfg, "aggregation.rounds", default=0) or 0) < 1:
        raise ConfigError(f"{last} was trained without aggregation rounds "
                          "(aggregation.rounds=0): nothing to aggregate")
    cfg.out_dir = str(run_dir)
    return cfg


@hydra.main(config_path="../conf", config_name="aggregate", version_base=None)
def main(cfg: DictConfig) -> None:
    run = run_config(to_absolute_path(cfg.run_dir))
    round_index = require_int("round", cfg.round, minimum=0)
    if round_index >= int(run.aggregation.rounds):
        raise ConfigError(f"round={round_index}: the run has rounds 0 .. "
                          f"{int(run.aggregation.rounds) - 1}")
    if cfg.workers is not None:
        run.aggregation.workers = require_int("workers", cfg.workers, minimum=1)
    run.progress = bool(cfg.progress)
    aggregate_round(run, round_index, int(cfg.shard), int(cfg.shards))


if __name__ == "__main__":
    main()
