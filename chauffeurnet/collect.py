"""``python -m chauffeurnet.collect``: expert episodes for training (config: conf/collect.yaml)."""

from __future__ import annotations

import hydra
from hydra.utils import to_absolute_path
from omegaconf import DictConfig, OmegaConf

from chauffeurnet.data.collection import collect, plan_jobs


@hydra.main(config_path="../conf", config_name="collect", version_base=None)
def main(cfg: DictConfig) -> None:
    jobs = plan_jobs(
        OmegaConf.to_container(cfg.mix),
        cfg.episodes,
        cfg.base_seed,
        OmegaConf.to_container(cfg.env_config),
        cfg.max_steps,
    )
    out_dir = to_absolute_path(cfg.out_dir)
    manifest = collect(jobs, out_dir, workers=cfg.workers, progress=cfg.progress)
    print(f"{manifest['episodes_total']} episodes, {manifest['frames_total']} frames in {out_dir}")
    for name, s in manifest["per_scenario"].items():
        print(f"  {name:24s} {s['episodes']:4d} episodes {s['frames']:6d} frames "
              f"collisions {s['collisions']} offroad frames {s['offroad_frames']} "
              f"red-light violations {s['red_light_violations']}")


if __name__ == "__main__":
    main()
