"""``python -m chauffeurnet.collect``: expert episodes for training (config: conf/collect.yaml).

``mix={nudge:2,recovery:1}`` replaces conf/collect.yaml's scenario mix; ``mix.nudge=4`` changes
one weight of it. Over a cluster: ``-m shard=0,1,2,3 shards=4 hydra/launcher=slurm``, then the
same command without shards merges the parts' manifests into manifest.json.
"""

from __future__ import annotations

from typing import Any

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.utils import to_absolute_path
from omegaconf import DictConfig, OmegaConf

from chauffeurnet.data.collection import collect, plan_jobs


def scenario_mix(cfg: DictConfig, overrides: list[str]) -> dict[str, Any]:
    """The mix to collect: ``cfg.mix``, narrowed to the scenarios of a command-line override of
    the whole mix (``mix={...}``) when there is one. Hydra merges such a dict into the default
    mix, so that it would collect the default's other scenarios too."""
    mix = OmegaConf.to_container(cfg.mix, resolve=True)
    given: set[str] | None = None
    for override in OverridesParser.create().parse_overrides(overrides):
        key = override.key_or_group
        if key == "mix" and not override.is_delete():
            given = set(override.value())
        elif key.startswith("mix.") and given is not None:
            given.add(key.removeprefix("mix."))
    return mix if given is None else {name: w for name, w in mix.items() if name in given}


@hydra.main(config_path="../conf", config_name="collect", version_base=None)
def main(cfg: DictConfig) -> None:
    jobs = plan_jobs(
        scenario_mix(cfg, list(HydraConfig.get().overrides.task)),
        cfg.episodes,
        cfg.base_seed,
        OmegaConf.to_container(cfg.env_config),
        cfg.max_steps,
    )
    out_dir = to_absolute_path(cfg.out_dir)
    manifest = collect(jobs, out_dir, workers=cfg.workers, progress=cfg.progress,
                       shard=cfg.shard, shards=cfg.shards)
    print(f"{manifest['episodes_total']} episodes, {manifest['frames_total']} frames in {out_dir}")
    for name, s in manifest["per_scenario"].items():
        print(f"  {name:24s} {s['episodes']:4d} episodes {s['frames']:6d} frames "
              f"collisions {s['collisions']} offroad frames {s['offroad_frames']} "
              f"red-light violations {s['red_light_violations']}")
    if manifest["unreadable"]:
        print(f"unreadable episode files outside this collection (training over the folder "
              f"stops at them): {', '.join(manifest['unreadable'])}")


if __name__ == "__main__":
    main()
