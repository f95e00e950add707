"""Training with closed-loop data aggregation rounds (``aggregation.rounds`` > 0; experiment=m5).

The run's steps are cut into ``rounds + 1`` equal phases. After each phase but the last, the
model as it stands (its planning weights, ``aggregated/round_N/planner.pt``) drives the round's
training seeds and the expert labels the states it visits (chauffeurnet.data.aggregation); the
episodes of every round so far join the training set of the next phase. It is one run: the
learning-rate schedule, the step count and ``last.pt`` go on across the rounds, so a run stopped
anywhere (in a phase or in a round) continues with ``resume=true`` where it stopped.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from chauffeurnet.atomic import read_json_dict
from chauffeurnet.config_checks import ConfigError, require_int, require_number
from chauffeurnet.data.aggregation import ROUND_MANIFEST, AggregationConfig, run_round
from chauffeurnet.data.dataset import check_share
from chauffeurnet.evaluation.planners import planner_rollout
from chauffeurnet.training.checkpoint import load_checkpoint
from chauffeurnet.training.distributed import Runtime
from chauffeurnet.training.export import export_for_planning
from rasterizer.frame import RasterConfig

AGGREGATED_DIR = "aggregated"
PLANNER_FILE = "planner.pt"


def round_dir(out_dir: str | Path, round_index: int) -> Path:
    return Path(out_dir) / AGGREGATED_DIR / f"round_{round_index}"


def phase_ends(steps: int, rounds: int) -> list[int]:
    """The step after which each round runs: ``rounds`` equal cuts of ``steps``."""
    return [steps * (k + 1) // (rounds + 1) for k in range(rounds)]


def aggregation_config(cfg: DictConfig, raster: RasterConfig) -> AggregationConfig:
    """The rounds' settings from ``cfg.aggregation``; the label horizon and the history kept
    are the raster's (its future waypoints, its past)."""
    block = OmegaConf.to_container(cfg.aggregation, resolve=True)
    return AggregationConfig(
        mix=block["mix"], rollouts=block["rollouts"], base_seed=block["base_seed"],
        fork_every_s=block["fork_every_s"], samples_per_fork=block["samples_per_fork"],
        future_steps=raster.future_steps, history_s=raster.t_pose_s,
        workers=block["workers"], device=block["device"])


def included_rounds(cfg: DictConfig) -> list[Path]:
    """``aggregation.include``: complete rounds of earlier runs (the run this one is fine-tuned
    from, say), whose episodes join the training set from the first step on."""
    folders = [Path(folder) for folder in OmegaConf.select(cfg, "aggregation.include",
                                                           default=None) or []]
    for folder in folders:
        if not read_json_dict(folder / ROUND_MANIFEST).get("complete"):
            raise ConfigError(f"aggregation.include: {folder} holds no complete round "
                              f"({ROUND_MANIFEST}); name a run's aggregated/round_N folder")
    return folders


def train_with_rounds(cfg: DictConfig, runtime: Runtime,
                      train: Callable[[DictConfig, Runtime, list[Path]], dict[str, Any]]
                      ) -> dict[str, Any]:
    """``train(phase_cfg, runtime, aggregated_folders)`` phase by phase, a round between; the
    folders are ``aggregation.include`` and the rounds of this run so far."""
    include = included_rounds(cfg)
    rounds = int(cfg.aggregation.rounds)
    require_int("aggregation.rounds", rounds, minimum=0)
    if cfg.aggregation.share is not None:  # checked before the first phase, not after it
        check_share(require_number("aggregation.share", cfg.aggregation.share))
    ends = phase_ends(int(cfg.steps), rounds)
    if len(set(ends)) < rounds or (ends and ends[0] < 1):
        raise ValueError(f"steps={cfg.steps} is too few for aggregation.rounds={rounds}: each "
                         "phase needs at least one step")
    user_stop = int(cfg.steps) if cfg.stop_at_step is None else int(cfg.stop_at_step)
    final: dict[str, Any] = {}
    for phase in range(rounds + 1):
        end = ends[phase] if phase < rounds else int(cfg.steps)
        phase_cfg = cfg.copy()
        OmegaConf.update(phase_cfg, "stop_at_step", min(end, user_stop))
        if phase > 0:  # the same run, continued
            OmegaConf.update(phase_cfg, "resume", True)
            OmegaConf.update(phase_cfg, "overwrite", False)
        final = train(phase_cfg, runtime,
                      include + [round_dir(cfg.out_dir, k) for k in range(phase)])
        if phase == rounds or user_stop <= end:
            break
        if runtime.is_main:
            aggregate_round(cfg, phase)
        else:  # a round outlasts any collective's timeout: the others wait for its files
            _wait_for_round(round_dir(cfg.out_dir, phase))
    return final


def _wait_for_round(folder: Path, poll_s: float = 10.0) -> None:
    while not read_json_dict(folder / ROUND_MANIFEST).get("complete"):
        time.sleep(poll_s)


def aggregate_round(cfg: DictConfig, round_index: int, shard: int = 0, shards: int = 1
                    ) -> dict[str, Any]:
    """Round ``round_index`` of the run ``cfg`` (its config, ``out_dir`` its folder), or a
    shard of it: the round's planner is the run's ``last.pt`` at the round's step."""
    out = round_dir(cfg.out_dir, round_index)
    planner = out / PLANNER_FILE
    if not planner.exists():  # the model at the end of the phase, fixed for the whole round
        last = Path(cfg.out_dir) / "last.pt"
        step = int(load_checkpoint(last)["step"])
        expected = phase_ends(int(cfg.steps), int(cfg.aggregation.rounds))[round_index]
        if step != expected:
            raise RuntimeError(f"{last} is at step {step}, round {round_index} starts at step "
                               f"{expected}: its planner cannot be made again")
        export_for_planning(last, planner)
    raster = RasterConfig(**load_checkpoint(planner)["raster"])
    config = aggregation_config(cfg, raster)
    manifest = run_round(str(planner), out, round_index, config,
                         planner_rollout(str(planner)), progress=bool(cfg.progress),
                         shard=shard, shards=shards)
    part = f" (shard {shard} of {shards})" if shards > 1 else ""
    print(f"round {round_index}{part}: {manifest['rollouts_done']} rollouts "
          f"(planner outcomes {manifest['outcomes']}), {manifest['episodes']} labelled "
          f"episodes, forks unsaved: {manifest['cut_short']} cut short, "
          f"{manifest['ends_offroad']} ending off the road; in {out}", flush=True)
    return manifest
