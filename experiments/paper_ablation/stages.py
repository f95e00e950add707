"""Each stage of a study: whether its outputs are already there, and the command that makes
them. Pure functions of the file system and the study's config (conf/study/default.yaml,
composed), so a resumed study (and the tests) can tell what is left without running anything.
"""

from __future__ import annotations

import csv
import json
import shlex
import sys
from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from chauffeurnet.scenario_names import SCENARIOS
from chauffeurnet.training.checkpoint import load_checkpoint
from experiments.paper_ablation.layout import StudyLayout, pick_rows
from experiments.paper_ablation.paper import PAPER_SCENARIOS

REST_SCENARIOS = tuple(s for s in SCENARIOS if s not in PAPER_SCENARIOS)
# Where models differ: every model passes slow car (README, Results).
PICK_SCENARIOS = ("nudge", "recovery")
# The fastest training setting on the 2-core CPU (README, Train): threads that spin while
# waiting would steal the data-loader worker's core.
TRAIN_ENV = {"OMP_WAIT_POLICY": "PASSIVE"}


def study_layout(cfg: DictConfig) -> StudyLayout:
    """The folders of the study that ``cfg`` (conf/study/default.yaml, composed) names."""
    return StudyLayout(Path(cfg.study_dir).resolve())


def data_dir(cfg: DictConfig) -> Path:
    """The study's episodes: ``data_dir``, else its own data/ folder."""
    return Path(cfg.data_dir).resolve() if cfg.data_dir else study_layout(cfg).data


def shell_line(command: list[str], env: dict[str, str] | None = None) -> str:
    """The command as one copy-pastable shell line, with its environment variables first."""
    prefix = [f"{k}={shlex.quote(v)}" for k, v in (env or {}).items()]
    return " ".join([*prefix, shlex.join(command)])


# --- collect ---------------------------------------------------------------------------------

def collect_done(data_dir: Path, episodes: int) -> bool:
    """A manifest with nothing missing and at least ``episodes`` episodes (a bigger collection
    made by hand is accepted as it is)."""
    path = data_dir / "manifest.json"
    if not path.exists():
        return False
    try:
        manifest = json.loads(path.read_text())
    except json.JSONDecodeError:
        return False
    return not manifest.get("missing") and manifest.get("episodes_total", 0) >= episodes


def collect_command(cfg: DictConfig) -> list[str]:
    s = cfg.study
    mix = ",".join(f"{name}:{weight}" for name, weight in s.mix.items())
    return [sys.executable, "-m", "chauffeurnet.collect", "~mix", f"+mix={{{mix}}}",
            f"episodes={s.episodes}", f"workers={s.collect_workers}", f"out_dir={data_dir(cfg)}",
            f"hydra.run.dir={study_layout(cfg).logs('collect')}"]


# --- train -----------------------------------------------------------------------------------

def trained_step(run_dir: Path) -> int | None:
    """The step of the run's last.pt; None without one (a damaged one raises, naming it)."""
    last = run_dir / "last.pt"
    return int(load_checkpoint(last)["step"]) if last.exists() else None


def training_done(run_dir: Path, steps: int) -> bool:
    """best.pt exists and last.pt has reached ``steps`` (a shorter run is resumed, not redone)."""
    if not (run_dir / "best.pt").exists():
        return False
    try:
        step = trained_step(run_dir)
    except ValueError:  # damaged: training with resume=true will say so
        return False
    return step is not None and step >= steps


def model_train_overrides(cfg: DictConfig, model: str) -> list[str]:
    """``model``'s own training overrides (study.model_train_overrides)."""
    return list(cfg.study.model_train_overrides.get(model) or [])


def train_commands(cfg: DictConfig, models: list[str]) -> list[list[str]]:
    """Hydra multiruns over ``models``, one per set of per-model overrides (a sweep gives every
    job the same overrides); resume=true continues any run from its last.pt."""
    s, layout = cfg.study, study_layout(cfg)
    groups: dict[tuple[str, ...], list[str]] = {}
    for model in models:
        groups.setdefault(tuple(model_train_overrides(cfg, model)), []).append(model)
    common = [f"out_dir={layout.runs}/${{experiment_name}}",  # Hydra fills in each job's
              "resume=true", f"data.dir={data_dir(cfg)}", f"steps={s.steps}",
              f"val_every={s.val_every}", f"val_batches={s.val_batches}",
              f"batch_size={s.batch_size}", f"threads={s.threads}", f"precision={s.precision}",
              f"data.workers={s.data_workers}", f"device={s.device}", f"seed={s.seed}",
              f"data.perturbed_imitation_weight={s.perturbed_imitation_weight}",
              f"ema_decay={'null' if s.ema_decay is None else s.ema_decay}",
              f"snapshot_every={s.snapshot_every}", "progress=false",
              f"hydra.sweep.dir={layout.multirun}"]
    launcher = (["hydra/launcher=local", f"hydra.launcher.n_jobs={s.train_jobs}"]
                if s.train_jobs > 1 else [])
    return [[sys.executable, "-m", "chauffeurnet.train", "-m", f"experiment={','.join(group)}",
             *common, *launcher, *s.train_overrides, *own]
            for own, group in groups.items()]


# --- pick ------------------------------------------------------------------------------------

def snapshot_step(path: Path) -> int:
    """``snapshots/step_009000.pt`` -> 9000."""
    return int(path.stem.removeprefix("step_"))


def pick_candidates(run_dir: Path, last: int) -> list[Path]:
    """The run's last ``last`` snapshots, earliest first."""
    snapshots = sorted((run_dir / "snapshots").glob("step_*.pt"), key=snapshot_step)
    return snapshots[-last:] if last > 0 else []


def pick_done(pick_dir: Path, candidates: list[Path], inputs: dict[str, Any] | None = None
              ) -> bool:
    """pick.csv ranks exactly these candidates (a run trained further has new ones), and with
    ``inputs`` the pick's recorded inputs equal them where it has a record (picks made before
    the record existed have none): a pick under another rollout override is made again."""
    listed = sorted(Path(r["checkpoint"]).resolve() for r in pick_rows(pick_dir))
    if not candidates or listed != sorted(c.resolve() for c in candidates):
        return False
    if inputs is None:
        return True
    from chauffeurnet.pick import INPUTS_NAME  # loaded already by pick_inputs

    recorded = pick_dir / INPUTS_NAME
    try:
        return not recorded.exists() or json.loads(recorded.read_text()) == inputs
    except (OSError, json.JSONDecodeError):
        return False


def pick_rollout_overrides(cfg: DictConfig, model: str) -> list[str]:
    """``model``'s rollout.* evaluation overrides, so it is picked as it will be evaluated
    (the others, such as threads or device, do not change how it drives)."""
    return [arg for arg in model_args(cfg, model) if arg.lstrip("+~").startswith("rollout.")]


def pick_inputs(cfg: DictConfig, model: str, candidates: list[Path]) -> dict[str, Any]:
    """What pick_command asks, as chauffeurnet.pick records it (each candidate's look-ahead
    is its own: the checkpoint carries it)."""
    from chauffeurnet import pick  # the suite: only when a pick is checked

    s = cfg.study
    return pick.pick_inputs(candidates, list(PICK_SCENARIOS), s.pick_episodes,
                            s.pick_seed_offset, None, pick_rollout_overrides(cfg, model))


def pick_command(cfg: DictConfig, model: str, candidates: list[Path]) -> list[str]:
    s, overrides = cfg.study, pick_rollout_overrides(cfg, model)
    return [sys.executable, "-m", "chauffeurnet.pick",
            *map(str, candidates), "--scenarios", *PICK_SCENARIOS,
            "--episodes", str(s.pick_episodes), "--seed-offset", str(s.pick_seed_offset),
            "--evaluation-episodes", str(s.eval_episodes), "--workers", str(s.eval_workers),
            "--out", str(study_layout(cfg).pick(model)), "--redo-stale",
            *(["--rollout-override", *overrides] if overrides else [])]


# --- open loop -------------------------------------------------------------------------------

def checkpoint_step(checkpoint: Path) -> int | None:
    """The step ``checkpoint`` was saved at; None where it cannot be read (the stage that
    uses it then names the problem)."""
    try:
        return int(load_checkpoint(checkpoint)["step"])
    except (OSError, ValueError, KeyError):
        return None


def open_loop_done(path: Path, checkpoint: Path | None = None) -> bool:
    """Both splits measured, and of ``checkpoint`` where the JSON names one (the study's own
    do: a new pick must be measured again), at the step it has now where the JSON records
    one (a best.pt rewritten by further training must be measured again)."""
    try:
        metrics = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return False
    same = checkpoint is None or (
        metrics.get("checkpoint", str(checkpoint)) == str(checkpoint)
        and ("checkpoint_step" not in metrics
             or metrics["checkpoint_step"] == checkpoint_step(checkpoint)))
    return {"clean", "perturbed"} <= set(metrics) and same


def open_loop_equivalent_command(checkpoint: Path, data_dir: Path | None, out_json: Path
                                 ) -> list[str]:
    """The command line that computes what the study computes in process."""
    data = ["--data", str(data_dir)] if data_dir else []
    return [sys.executable, "-m", "chauffeurnet.training.open_loop", str(checkpoint), *data,
            "--out", str(out_json.with_suffix(""))]


# --- closed loop -----------------------------------------------------------------------------

# Beside a model's closed-loop results: what they were made of (evaluation_source).
SOURCE_NAME = "study_source.json"


def evaluation_source(cfg: DictConfig, model: str, checkpoint: Path) -> dict[str, Any]:
    """The checkpoint, its step and the model's own evaluation overrides: a model's results
    stand while these stay the same."""
    return {"checkpoint": str(checkpoint), "step": checkpoint_step(checkpoint),
            "overrides": model_args(cfg, model)}


def evaluation_done(out_dir: Path, scenarios: tuple[str, ...], episodes: int,
                    planner: str | None = None, source: dict[str, Any] | None = None) -> bool:
    """summary.csv (written last, so only by a finished evaluation) lists every scenario
    with ``episodes`` episodes, and episodes.csv has ``planner``'s episodes only when it is
    given (a checkpoint picked anew must be evaluated again). With ``source``, the results'
    SOURCE_NAME must equal it where they have one (results made before it existed have not):
    a checkpoint rewritten in place, or changed evaluation overrides, is evaluated again."""
    try:
        recorded = out_dir / SOURCE_NAME
        if (source is not None and recorded.exists()
                and json.loads(recorded.read_text()) != source):
            return False
        with (out_dir / "summary.csv").open() as f:
            counts = {r["scenario"]: int(r["episodes"]) for r in csv.DictReader(f)}
        if planner is not None:
            with (out_dir / "episodes.csv").open() as f:
                planners = {r["planner"] for r in csv.DictReader(f)}
            if planners != {planner}:
                return False
    except (OSError, KeyError, ValueError):  # json.JSONDecodeError is a ValueError
        return False
    return all(counts.get(s) == episodes for s in scenarios)


def model_args(cfg: DictConfig, model: str | None) -> list[str]:
    """The overrides of ``model``'s closed-loop runs: study.eval_overrides and its own
    study.model_eval_overrides (none for a reference planner, ``model`` None)."""
    if model is None:
        return []
    s = cfg.study
    return [*s.eval_overrides, *(s.model_eval_overrides.get(model) or [])]


def evaluate_command(cfg: DictConfig, planner: str, scenarios: tuple[str, ...],
                     episodes: int, out_dir: Path, model: str | None = None) -> list[str]:
    """``model``: the study's model name when ``planner`` is its checkpoint (its evaluation
    overrides apply), None for a reference planner."""
    # Against the expert on the same seed: progress relative to it enters the score.
    compare = planner != "expert"
    return [sys.executable, "-m", "chauffeurnet.evaluate", f"planner={planner}",
            f"scenarios=[{','.join(scenarios)}]", f"episodes={episodes}", "seed_offset=0",
            f"workers={cfg.study.eval_workers}", f"videos={cfg.study.videos}",
            f"compare_to_expert={str(compare).lower()}", f"device={cfg.study.eval_device}",
            f"out_dir={out_dir}", *model_args(cfg, model)]
