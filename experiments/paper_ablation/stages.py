"""Each stage of a study: the options it takes, whether its outputs are already there, and the
command that makes them. Pure functions of the file system and the options, so a resumed
study (and the tests) can tell what is left without running anything.
"""

from __future__ import annotations

import csv
import json
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from chauffeurnet.scenario_names import SCENARIOS
from chauffeurnet.training.checkpoint import load_checkpoint
from experiments.paper_ablation.layout import StudyLayout, pick_rows
from experiments.paper_ablation.paper import EPISODES_PER_SCENARIO, MODELS, PAPER_SCENARIOS
from experiments.paper_ablation.record import REPO

REST_SCENARIOS = tuple(s for s in SCENARIOS if s not in PAPER_SCENARIOS)
# Where models differ: every model passes slow car (README, Results).
PICK_SCENARIOS = ("nudge", "recovery")
# The fastest training setting on the 2-core CPU (README, Train): threads that spin while
# waiting would steal the data-loader worker's core.
TRAIN_ENV = {"OMP_WAIT_POLICY": "PASSIVE"}
# The study's scenario mix (ours: the paper trains on 30 million real-world examples). Against
# conf/collect.yaml's it has 4x the nudge and 4x the recovery episodes, the proportions of
# data/ablation_v5, on which the qualifying M4s were trained (README, Results): the nudge's
# waits behind the parked car and the curved recovery road are where models fail.
STUDY_MIX = {"highway": 1, "merge": 1, "roundabout": 1, "signalized-intersection": 2,
             "curvy-road": 2, "nudge": 8, "slow-car": 2, "recovery": 4}


@dataclass(frozen=True)
class StudyOptions:
    """Everything a study's commands depend on; the defaults are the CPU preset study."""

    root: Path
    models: tuple[str, ...] = MODELS
    data_dir: Path | None = None  # None: the study's own data/ folder
    episodes: int = 448  # expert episodes in STUDY_MIX (about 45 k frames)
    collect_workers: int = 2
    steps: int = 12000
    val_every: int = 500
    val_batches: int = 20
    batch_size: int = 16
    threads: int = 1  # torch threads per training job
    precision: str = "auto"  # bf16 where native (training/precision.py), else fp32
    train_jobs: int = 2  # training runs in parallel (Hydra's joblib launcher when > 1): on 2
    # cores two one-thread jobs make more steps than one job on two threads
    data_workers: int = 1  # DataLoader workers per training job
    device: str = "cpu"  # of training: cpu | cuda | cuda:N | auto
    seed: int = 0
    # The paper weights perturbed examples' imitation losses 1/10; at our compute 1.0 recovers
    # more (experiments/results/m4_perturbed_weight/). M0 has no perturbed examples.
    perturbed_imitation_weight: float = 1.0
    ema_decay: float | None = 0.998  # plan and validate with the weights' moving average
    snapshot_every: int = 1500  # kept snapshots/step_N.pt, the candidates of a closed-loop pick
    train_args: tuple[str, ...] = ()  # further Hydra overrides of every training run
    eval_episodes: int = EPISODES_PER_SCENARIO  # seeds 0.. of each of the paper's scenarios
    rest_episodes: int = EPISODES_PER_SCENARIO  # seeds 0.. of each other scenario
    # further Hydra overrides of the models' closed-loop runs (not the references'), and their
    # rollout.* ones of the models' picks:
    # "KEY=VALUE" for every model, "MODEL:KEY=VALUE" for one, e.g.
    # "m4:+rollout.controller.min_lookahead_m=2.0"
    eval_args: tuple[str, ...] = ()
    # per model: the tracking controller's look-ahead, each model's own tuned on seeds 100..119
    # (README, Results); a model not named keeps the controller's default 0.4 s
    lookahead_s: tuple[tuple[str, float], ...] = (("m4", 0.6),)
    eval_workers: int = 2
    eval_device: str = "cpu"  # of the closed-loop planner: cpu | cuda | cuda:N
    videos: int = 1  # GIFs of the first seeds of each scenario
    # the pick: the last pick_last snapshots of each run, in closed loop on nudge and recovery
    # seeds pick_seed_offset.. (pick_episodes each), disjoint from the evaluation seeds
    pick_last: int = 3  # 0: evaluate best.pt (the lowest validation loss) instead
    pick_episodes: int = 20
    pick_seed_offset: int = 100
    evaluate_references: bool = False  # also roll out the expert and constant velocity

    @property
    def layout(self) -> StudyLayout:
        return StudyLayout(self.root)

    @property
    def data(self) -> Path:
        return self.data_dir or self.layout.data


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


def collect_command(opts: StudyOptions) -> list[str]:
    mix = ",".join(f"{name}:{weight}" for name, weight in STUDY_MIX.items())
    return [sys.executable, "-m", "chauffeurnet.collect", "~mix", f"+mix={{{mix}}}",
            f"episodes={opts.episodes}", f"workers={opts.collect_workers}", f"out_dir={opts.data}",
            f"hydra.run.dir={opts.layout.logs('collect')}"]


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


def train_command(opts: StudyOptions, models: list[str]) -> list[str]:
    """One Hydra multirun over ``models``; resume=true continues any run from its last.pt."""
    command = [sys.executable, "-m", "chauffeurnet.train", "-m", f"experiment={','.join(models)}",
               # Hydra fills in each job's experiment_name: one run folder per model.
               f"out_dir={opts.layout.runs}/${{experiment_name}}", "resume=true",
               f"data.dir={opts.data}", f"steps={opts.steps}", f"val_every={opts.val_every}",
               f"val_batches={opts.val_batches}", f"batch_size={opts.batch_size}",
               f"threads={opts.threads}", f"precision={opts.precision}",
               f"data.workers={opts.data_workers}", f"device={opts.device}", f"seed={opts.seed}",
               f"data.perturbed_imitation_weight={opts.perturbed_imitation_weight}",
               f"ema_decay={'null' if opts.ema_decay is None else opts.ema_decay}",
               f"snapshot_every={opts.snapshot_every}", "progress=false",
               f"hydra.sweep.dir={opts.layout.multirun}"]
    if opts.train_jobs > 1:
        command += ["hydra/launcher=local", f"hydra.launcher.n_jobs={opts.train_jobs}"]
    return [*command, *opts.train_args]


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
    the record existed have none): a pick under another look-ahead or rollout override is
    made again."""
    listed = sorted(Path(r["checkpoint"]).resolve() for r in pick_rows(pick_dir))
    if not candidates or listed != sorted(c.resolve() for c in candidates):
        return False
    if inputs is None:
        return True
    from experiments.pick_checkpoint import INPUTS_NAME  # loaded already by pick_inputs

    recorded = pick_dir / INPUTS_NAME
    try:
        return not recorded.exists() or json.loads(recorded.read_text()) == inputs
    except (OSError, json.JSONDecodeError):
        return False


def lookahead_args(opts: StudyOptions, model: str | None, option: str) -> list[str]:
    """``option`` and ``model``'s own look-ahead, if it has one (else the controller's)."""
    lookahead = dict(opts.lookahead_s).get(model) if model else None
    return [] if lookahead is None else [f"{option}{lookahead}"]


def pick_rollout_overrides(opts: StudyOptions, model: str) -> list[str]:
    """``model``'s rollout.* evaluation overrides, so it is picked as it will be evaluated
    (the others, such as threads or device, do not change how it drives)."""
    return [arg for arg in model_eval_args(opts.eval_args, model)
            if arg.lstrip("+~").startswith("rollout.")]


def pick_inputs(opts: StudyOptions, model: str, candidates: list[Path]) -> dict[str, Any]:
    """What pick_command asks, as experiments/pick_checkpoint.py records it."""
    from experiments import pick_checkpoint  # the suite: only when a pick is checked

    return pick_checkpoint.pick_inputs(
        candidates, list(PICK_SCENARIOS), opts.pick_episodes, opts.pick_seed_offset,
        dict(opts.lookahead_s).get(model), pick_rollout_overrides(opts, model))


def pick_command(opts: StudyOptions, model: str, candidates: list[Path]) -> list[str]:
    overrides = pick_rollout_overrides(opts, model)
    return [sys.executable, str(REPO / "experiments/pick_checkpoint.py"),
            *map(str, candidates), "--scenarios", *PICK_SCENARIOS,
            "--episodes", str(opts.pick_episodes), "--seed-offset", str(opts.pick_seed_offset),
            "--evaluation-episodes", str(opts.eval_episodes), "--workers", str(opts.eval_workers),
            "--out", str(opts.layout.pick(model)), "--redo-stale",
            *lookahead_args(opts, model, "--lookahead-s="),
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


def evaluation_source(opts: StudyOptions, model: str, checkpoint: Path) -> dict[str, Any]:
    """The checkpoint, its step and the model's own evaluation overrides: a model's results
    stand while these stay the same."""
    return {"checkpoint": str(checkpoint), "step": checkpoint_step(checkpoint),
            "overrides": model_args(opts, model)}


def evaluation_done(out_dir: Path, scenarios: tuple[str, ...], episodes: int,
                    planner: str | None = None, source: dict[str, Any] | None = None) -> bool:
    """summary.csv (written last, so only by a finished evaluation) lists every scenario
    with ``episodes`` episodes, and episodes.csv has ``planner``'s episodes only when it is
    given (a checkpoint picked anew must be evaluated again). With ``source``, the results'
    SOURCE_NAME must equal it where they have one (results made before it existed have not):
    a checkpoint rewritten in place, or changed --eval-arg or --lookahead, is evaluated again."""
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


def model_eval_args(eval_args: tuple[str, ...], model: str | None) -> list[str]:
    """The overrides of ``eval_args`` that apply to ``model`` (None: a reference, none apply):
    the unprefixed ones and those prefixed with ``model:``."""
    if model is None:
        return []
    chosen = []
    for arg in eval_args:
        prefix, _, rest = arg.partition(":")
        if not rest or "=" in prefix:  # no model prefix: every model
            chosen.append(arg)
        elif prefix == model:
            chosen.append(rest)
    return chosen


def model_args(opts: StudyOptions, model: str | None) -> list[str]:
    """The overrides of ``model``'s closed-loop runs (none for a reference planner)."""
    # "++": set whether or not an --eval-arg set it too
    return [*model_eval_args(opts.eval_args, model),
            *lookahead_args(opts, model, "++rollout.controller.lookahead_time_s=")]


def evaluate_command(opts: StudyOptions, planner: str, scenarios: tuple[str, ...],
                     episodes: int, out_dir: Path, model: str | None = None) -> list[str]:
    """``model``: the study's model name when ``planner`` is its checkpoint (its ``eval_args``
    apply), None for a reference planner."""
    # Against the expert on the same seed: progress relative to it enters the score.
    compare = planner != "expert"
    return [sys.executable, "-m", "chauffeurnet.evaluate", f"planner={planner}",
            f"scenarios=[{','.join(scenarios)}]", f"episodes={episodes}", "seed_offset=0",
            f"workers={opts.eval_workers}", f"videos={opts.videos}",
            f"compare_to_expert={str(compare).lower()}", f"device={opts.eval_device}",
            f"out_dir={out_dir}", *model_args(opts, model)]
