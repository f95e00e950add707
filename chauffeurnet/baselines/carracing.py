"""``python -m chauffeurnet.baselines.carracing collect|train|dagger|evaluate [key=value ...]``.

Config: conf/baseline_carracing.yaml. Each command calls one function of carracing_pipeline
(dagger: of carracing_dagger).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import hydra
import torch
from hydra.utils import to_absolute_path
from omegaconf import DictConfig

from chauffeurnet.atomic import write_json_atomic
from chauffeurnet.baselines import carracing_dagger as dagger
from chauffeurnet.baselines import carracing_pipeline as pipeline

COMMANDS = ("collect", "train", "dagger", "evaluate")


def _path(p: str | None) -> Path | None:
    return None if p is None else Path(to_absolute_path(p))


def run(cfg: DictConfig) -> dict:
    """Runs cfg.command and returns its summary."""
    torch.set_num_threads(int(cfg.threads))
    if cfg.command == "collect":
        c = cfg.collect
        return pipeline.collect_demonstrations(
            _path(c.out),
            c.episodes,
            c.base_seed,
            c.noise_rate,
            c.noise_max_steps,
            progress=cfg.progress,
        )
    if cfg.command == "train":
        t = cfg.train
        return pipeline.train_from_file(
            _path(t.data),
            _path(t.checkpoint),
            accelerate_drop=t.accelerate_drop,
            braking_repeat=t.braking_repeat,
            train_fraction=t.train_fraction,
            epochs=t.epochs,
            batch_size=t.batch_size,
            seed=t.seed,
            init_checkpoint=_path(t.init_checkpoint),
            keep_status_bar=t.keep_status_bar,
            progress=cfg.progress,
        )
    if cfg.command == "dagger":
        d, t, e = cfg.dagger, cfg.train, cfg.evaluate
        settings = dagger.DaggerSettings(
            iterations=d.iterations,
            episodes_per_iteration=d.episodes_per_iteration,
            base_seed=d.base_seed,
            beta_initial=d.beta_initial,
            beta_decay=d.beta_decay,
            epochs=d.epochs,
            warm_start=d.warm_start,
            init_data=str(_path(d.init_data)),
            init_checkpoint=str(_path(d.init_checkpoint)),
            out_dir=str(_path(d.out_dir)),
            checkpoint=str(_path(d.checkpoint)),
            max_steps=d.max_steps,
        )
        options = dagger.TrainOptions(
            d.accelerate_drop, d.braking_repeat, t.train_fraction, t.batch_size, t.seed
        )
        held_out = range(e.base_seed, e.base_seed + e.episodes)
        return dagger.run_dagger(settings, options, held_out, progress=cfg.progress)
    if cfg.command == "evaluate":
        e = cfg.evaluate
        seeds = list(range(e.base_seed, e.base_seed + e.episodes))
        summary = pipeline.evaluate(
            e.driver, seeds, _path(e.checkpoint), _path(e.video), progress=cfg.progress
        )
        if e.report is not None:
            write_json_atomic(_path(e.report), summary)  # a killed run leaves no half report
        return summary
    raise ValueError(f"command must be one of {COMMANDS}, got {cfg.command!r}")


@hydra.main(config_path="../../conf", config_name="baseline_carracing", version_base=None)
def _hydra_main(cfg: DictConfig) -> None:
    summary = run(cfg)
    brief = {k: v for k, v in summary.items() if k not in ("per_seed", "history")}
    print(json.dumps(brief, indent=1))


def main() -> None:
    """The first argument picks the command; the rest are Hydra overrides."""
    if len(sys.argv) < 2 or sys.argv[1] not in COMMANDS:
        sys.exit(
            f"usage: python -m chauffeurnet.baselines.carracing {{{'|'.join(COMMANDS)}}} "
            "[key=value ...]"
        )
    sys.argv = [sys.argv[0], f"command={sys.argv[1]}", *sys.argv[2:]]
    _hydra_main()


if __name__ == "__main__":
    main()
