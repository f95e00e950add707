"""``python -m chauffeurnet.evaluate planner=... scenarios=[...] episodes=20``.

Config: conf/evaluate.yaml.
"""

from __future__ import annotations

import sys
from typing import Any

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.utils import to_absolute_path
from omegaconf import DictConfig, OmegaConf

from chauffeurnet.config_checks import ConfigError, require_int, require_number
from chauffeurnet.evaluation.planners import absolute_spec, make_planner, planner_rollout
from chauffeurnet.evaluation.rollout import RolloutConfig
from chauffeurnet.evaluation.suite import evaluate, summary_markdown
from chauffeurnet.planning.controller import ControllerConfig
from chauffeurnet.scenario_names import env_id, is_ours
from chauffeurnet.sim.stock import check_drivable


def rollout_config(rollout: DictConfig, planner: str | None = None) -> RolloutConfig:
    """The ``rollout`` block of conf/evaluate.yaml, its ``controller`` block included; a null
    field takes RolloutConfig's default (the block holds no defaults of its own). With
    ``planner``, the controller settings its checkpoint carries fill the fields the block does
    not set (conf/evaluate.yaml sets none: those it has came from the command line)."""
    given = OmegaConf.to_container(rollout, resolve=True)
    controller = given.pop("controller", None) or {}
    fields = {name: value for name, value in given.items() if value is not None}
    unknown = sorted(set(controller) - set(ControllerConfig.__dataclass_fields__))
    if unknown:
        raise ValueError(f"rollout.controller: unknown field(s) {unknown}; the fields are "
                         f"{', '.join(ControllerConfig.__dataclass_fields__)}")
    config = RolloutConfig(**fields, controller=ControllerConfig(**controller))
    return config if planner is None else planner_rollout(planner, config, given=controller)


def check_config(cfg: DictConfig, planner: str, rollout: RolloutConfig) -> None:
    """Refuse before any work what the evaluation cannot run with: ConfigError naming the
    option and its value, or the planner's own error when it does not load."""
    for option, minimum in (("episodes", 1), ("seed_offset", 0), ("workers", 1), ("videos", 0),
                            ("threads", 1)):
        require_int(option, cfg[option], minimum)
    if not cfg.scenarios:
        raise ConfigError("scenarios=[]: name at least one scenario")
    for name in cfg.scenarios:
        try:
            if not is_ours(name):  # a stock env that our ego cannot drive (parking) is refused
                check_drivable(env_id(name))
            env_id(name)
        except ValueError as e:
            raise ConfigError(f"scenarios: {e}") from e
    require_number("rollout.warmup_s", rollout.warmup_s, minimum=0.0)
    require_int("rollout.simulation_hz", rollout.simulation_hz, minimum=1)
    for option in ("plan_dt_s", "t_pose_s", "t_scene_s"):
        require_number(f"rollout.{option}", getattr(rollout, option), positive=True)
    ticks = rollout.simulation_hz * rollout.plan_dt_s  # simulation steps between two frames
    if abs(ticks - round(ticks)) > 1e-6:
        raise ConfigError(f"rollout.plan_dt_s={rollout.plan_dt_s!r}: expected a whole number of "
                          f"simulation steps at rollout.simulation_hz={rollout.simulation_hz}")
    make_planner(planner, "cpu")  # on the CPU: the check needs the file, not the device


def report_errors(rows: list[dict[str, Any]]) -> int:
    """Print each distinct error of the ``error`` rows to stderr, with the seeds it ended; return
    the exit status: 1 when an episode failed on its configuration (ConfigError) or every
    episode of a scenario failed, so that a script does not take the table for a result."""
    failed = [r for r in rows if r["outcome"] == "error"]
    if not failed:
        return 0
    seeds_of: dict[tuple[str, str], list[str]] = {}
    for row in failed:
        message = str(row["error"]).split(" | ")[0]  # without the traceback's tail
        seeds_of.setdefault((row["scenario"], message), []).append(str(row["seed"]))
    print(f"{len(failed)} of {len(rows)} episodes ended in error:", file=sys.stderr)
    for (scenario, message), seeds in seeds_of.items():
        print(f"  {scenario} seed(s) {', '.join(seeds)}: {message}", file=sys.stderr)
    every = any(all(r["outcome"] == "error" for r in rows if r["scenario"] == s)
                for s in {r["scenario"] for r in failed})
    configuration = any(str(r["error"]).startswith(f"{ConfigError.__name__}:") for r in failed)
    return 1 if every or configuration else 0


@hydra.main(config_path="../conf", config_name="evaluate", version_base=None)
def main(cfg: DictConfig) -> None:
    planner = absolute_spec(cfg.planner, to_absolute_path)
    check_config(cfg, planner, rollout_config(cfg.rollout))  # the planner's file loads first
    rollout = rollout_config(cfg.rollout, planner)
    # The run's folder: out_dir, or under -m the job's folder inside it (hydra.sweep).
    out_dir = HydraConfig.get().runtime.output_dir
    result = evaluate(planner, list(cfg.scenarios), cfg.episodes, out_dir, cfg.seed_offset,
                      cfg.workers, cfg.videos, cfg.compare_to_expert, rollout, cfg.device,
                      cfg.progress, cfg.threads, cfg.shard, cfg.shards,
                      to_absolute_path(cfg.expert_reference) if cfg.expert_reference else None)
    print(summary_markdown(result.summary, planner))
    print(f"episodes.csv, summary.md and videos in {result.out_dir}")
    status = report_errors(result.rows)
    if status:
        sys.exit(status)


if __name__ == "__main__":
    main()
