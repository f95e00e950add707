"""``python -m chauffeurnet.train [experiment=m4] [key=value ...]`` (config: conf/train.yaml).

Sweeps: ``python -m chauffeurnet.train -m experiment=m0,m1,m2,m3,m4 [hydra/launcher=local]``.
Several processes or GPUs: ``torchrun --nproc_per_node=K -m chauffeurnet.train ...``.
"""

from __future__ import annotations

import json

import hydra
from hydra.utils import to_absolute_path
from omegaconf import DictConfig

from chauffeurnet.training.loop import run_training


@hydra.main(config_path="../conf", config_name="train", version_base=None)
def main(cfg: DictConfig) -> None:
    cfg.out_dir = to_absolute_path(cfg.out_dir)
    cfg.data.dir = to_absolute_path(cfg.data.dir)
    cfg.data.extra_dirs = [to_absolute_path(folder) for folder in cfg.data.get("extra_dirs") or []]
    final = run_training(cfg)
    summary = {k: v for k, v in final.items() if k.endswith("_mean") or k == "step"}
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
