"""The paper's ablation end to end, at the CPU preset by default, in one resumable command:

    python -m experiments.paper_ablation.run --study outputs/paper_ablation

Stages, in order (``--stages`` picks some); each skips the work whose outputs are already
there, so the same command continues a study that was interrupted:

  collect      expert episodes from base seed 1000 in stages.STUDY_MIX (conf/collect.yaml's
               mix with 4x the nudge and recovery): 448 by default, 44,775 frames at 5 Hz
               (7.5 min on 2 cores). Done: data/manifest.json lists at least that many, none
               missing.
  train        M0..M4 in one Hydra multirun (`python -m chauffeurnet.train -m experiment=...
               resume=true`): only the models whose last.pt has not reached --steps; each
               continues from its last.pt. Done: last.pt at --steps and a best.pt.
  pick         per model, its last --pick-last snapshots (steps 9,000, 10,500, 12,000 at the
               defaults) in closed loop on nudge and recovery seeds 100..119
               (experiments/pick_checkpoint.py; the evaluation seeds are never used), and the
               best one stands for the model from then on. Without two snapshots (or with
               --pick-last 0) the model is best.pt, the lowest validation loss. Done:
               pick/MODEL/pick.csv ranks the run's current candidates, and its
               pick_inputs.json (where there is one) has the current look-ahead and rollout.*
               --eval-arg overrides.
  open_loop    per model, chauffeurnet.training.open_loop.open_loop_metrics of its checkpoint on the
               whole validation split, clean and perturbed (Figure 8). Done: open_loop/MODEL.json
               of the checkpoint at its current step.
  closed_loop  per model, `python -m chauffeurnet.evaluate` of its checkpoint on nudge, recovery and
               slow car (seeds 0..19, Figure 7) and on the rest of the suite; with
               --evaluate-references also the expert and constant velocity; --eval-arg
               passes further overrides to the models' runs, all or one (e.g. M4's
               look-ahead). Done: a summary.csv with every scenario at the episodes asked for,
               and a study_source.json (where there is one) with the checkpoint's current step
               and the model's current overrides.
  report       report/report.md with Figure 7 (table, CSV, chart), Figure 8, the whole suite
               beside the expert, constant velocity and behavioural cloning, training curves
               and the study record. Always rebuilt (it only reads).

Everything a study ran is recorded in STUDY/study.json (commit, machine, exact commands, wall
time per stage, seeds), rewritten atomically after every stage. Runs, open-loop JSON and
evaluation folders made by hand stand in for the study's own with --runs, --open-loop and
--closed-loop; the study never trains, evaluates or overwrites what was given:

    python -m experiments.paper_ablation.run --study outputs/paper_ablation --stages report \\
        --runs m2=runs/m2_cpu_ft --closed-loop m2=experiments/results/suite/m2_cpu_ft_paper

Cost at the defaults (12,000 steps per model, two training jobs of one thread each with
--train-jobs 2), from rates measured on 2-core CPUs: on one with AMX (bf16) a job makes 65-75
steps/min beside another, so about 3 h per pair of models and 7 h for the five; on an
AVX2-only one (fp32) 37-45 steps/min, about 13 h. The study resumes across sessions. The pick
evaluates 3 checkpoints x 40 episodes per model (about 5 min with AMX), open loop 2-3 min per
model, closed loop about 2 min per model on the paper's scenarios and 10 min on the rest
(2 workers).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from chauffeurnet.atomic import write_json_atomic
from experiments.paper_ablation import stages as st
from experiments.paper_ablation.handover import FINGERPRINT_NAME, check_data
from experiments.paper_ablation.layout import (
    COMMITTED_REFERENCES,
    REFERENCE_PLANNERS,
    SUITE_PARTS,
    ModelSources,
    model_sources,
)
from experiments.paper_ablation.paper import MODELS, PAPER_SCENARIOS
from experiments.paper_ablation.record import REPO, StudyRecord

STAGES = ("collect", "train", "pick", "open_loop", "closed_loop", "report")
Runner = Callable[[list[str], dict[str, str]], None]


def run_subprocess(command: list[str], env: dict[str, str]) -> None:
    """Run one command from the repository root, its output on this terminal."""
    subprocess.run(command, env={**os.environ, **env}, cwd=REPO, check=True)


def compute_open_loop(checkpoint: Path, data_dir: Path | None) -> dict[str, Any]:
    from chauffeurnet.training.open_loop import open_loop_metrics  # torch: only when needed

    return open_loop_metrics(checkpoint, data_dir)


@dataclass
class Given:
    """What was made by hand: model -> run folder or checkpoint, open-loop JSON, evaluation
    folders; reference planner name -> evaluation folders."""

    runs: dict[str, Path] = field(default_factory=dict)
    open_loop: dict[str, Path] = field(default_factory=dict)
    closed_loop: dict[str, list[Path]] = field(default_factory=dict)
    references: dict[str, list[Path]] = field(default_factory=dict)


@dataclass
class Stage:
    """What a stage did: ``ran`` or ``skipped``, and why or what."""

    status: str
    note: str = ""


class Study:
    """One study folder and what is given by hand; each stage is a method of that name, which
    records the command lines it runs in ``commands`` (also when one of them fails)."""

    def __init__(self, opts: st.StudyOptions, given: Given, run_command: Runner = run_subprocess,
                 open_loop: Callable[[Path, Path | None], dict[str, Any]] = compute_open_loop
                 ) -> None:
        self.opts, self.layout = opts, opts.layout
        self.run_command, self.open_loop_fn = run_command, open_loop
        self.record = StudyRecord(self.layout.record)
        # Every model is reported; the stages work on opts.models only.
        self.given = given
        self._find_sources()
        self.references = self._references(given.references)
        self.commands: list[str] = []

    def _find_sources(self) -> None:
        """Every model's files (the checkpoint: its pick's, once the pick ranks the run's
        current last --pick-last snapshots under the current options; an older pick is not
        used)."""
        g = self.given
        self.sources: dict[str, ModelSources] = {
            m: model_sources(self.layout, m, g.runs.get(m), g.open_loop.get(m),
                             g.closed_loop.get(m), use_pick=self._pick_current(m))
            for m in MODELS}
        self.working = {m: self.sources[m] for m in self.opts.models}

    def _pick_current(self, model: str) -> bool:
        candidates = st.pick_candidates(self.layout.run_dir(model), self.opts.pick_last)
        return bool(candidates) and st.pick_done(
            self.layout.pick(model), candidates, st.pick_inputs(self.opts, model, candidates))

    def _references(self, given: dict[str, list[Path]]) -> dict[str, list[Path]]:
        references = {name: [path] for name, path in COMMITTED_REFERENCES.items()}
        if self.opts.evaluate_references:
            references.update({name: [self.layout.closed_loop(name, p) for p in SUITE_PARTS]
                               for name in REFERENCE_PLANNERS})
        return {**references, **given}

    def run(self, names: tuple[str, ...], argv: list[str]) -> None:
        self.record.start_invocation(argv, json.loads(json.dumps(asdict(self.opts), default=str)),
                                     seeds(self.opts))
        for name in names:
            start, self.commands = time.perf_counter(), []
            try:
                stage: Stage = getattr(self, name)()
            except BaseException as e:
                status = "interrupted" if isinstance(e, KeyboardInterrupt) else "failed"
                self.record.add_attempt(name, status, time.perf_counter() - start,
                                        self.commands, f"{type(e).__name__}: {e}")
                raise
            self.record.add_attempt(name, stage.status, time.perf_counter() - start,
                                    self.commands, stage.note)
            print(f"[paper_ablation] {name}: {stage.status}"
                  + (f" ({stage.note})" if stage.note else ""), flush=True)

    def _execute(self, command: list[str], env: dict[str, str] | None = None) -> None:
        line = st.shell_line(command, env)
        print(f"[paper_ablation] $ {line}", flush=True)
        self.commands.append(line)
        self.run_command(command, env or {})

    def collect(self) -> Stage:
        if st.collect_done(self.opts.data, self.opts.episodes):
            return Stage("skipped", f"{self.opts.data} is complete")
        self._execute(st.collect_command(self.opts))
        return Stage("ran")

    def train(self) -> Stage:
        todo = [m for m, src in self.working.items() if "run" not in src.given
                and not st.training_done(self.layout.run_dir(m), self.opts.steps)]
        if not todo:
            return Stage("skipped", "every model trained or given")
        # The first training records the data, every later one (here or after a handover)
        # checks that it resumes on the same.
        started = any((self.layout.run_dir(m) / "last.pt").exists() for m in MODELS)
        print(f"[paper_ablation] data: {check_data(self.layout, self.opts.data, not started)}",
              flush=True)
        self._execute(st.train_command(self.opts, todo), st.TRAIN_ENV)
        unfinished = [m for m in todo
                      if not st.training_done(self.layout.run_dir(m), self.opts.steps)]
        if unfinished:
            raise RuntimeError(f"{', '.join(unfinished)} did not reach step {self.opts.steps}; "
                               f"their logs are under {self.layout.multirun}")
        return Stage("ran", f"trained {', '.join(todo)}")

    def pick(self) -> Stage:
        picked = []
        for model, src in self.working.items():
            candidates = st.pick_candidates(self.layout.run_dir(model), self.opts.pick_last)
            if "run" in src.given or len(candidates) < 2 or self._pick_current(model):
                continue
            self._require_trained(model)
            self._execute(st.pick_command(self.opts, model, candidates))
            picked.append(model)
        self._find_sources()
        if not picked:
            return Stage("skipped", "every run picked, given, or without two snapshots")
        return Stage("ran", f"picked {', '.join(picked)}")

    def _require_trained(self, model: str) -> None:
        """The study's own run has reached --steps: a run still training (in another
        invocation, or interrupted) is not picked from, measured or evaluated."""
        if "run" in self.sources[model].given:
            return
        run_dir = self.layout.run_dir(model)
        step = st.trained_step(run_dir)  # one read of last.pt
        if step is not None and step < self.opts.steps:
            raise RuntimeError(f"{model}: {run_dir / 'last.pt'} is at step {step} of "
                               f"{self.opts.steps}; finish its training first (the train stage "
                               f"resumes it)")

    def _checkpoint(self, model: str) -> Path:
        checkpoint = self.sources[model].checkpoint
        if not checkpoint.exists():
            raise FileNotFoundError(f"{model}: no checkpoint {checkpoint}; run the train stage "
                                    f"or give one with --runs {model}=PATH")
        self._require_trained(model)
        return checkpoint

    def open_loop(self) -> Stage:
        # One validation split for every model: the study's data when it has been collected,
        # else each checkpoint's own training data.
        data = self.opts.data if (self.opts.data / "manifest.json").exists() else None
        for model, src in self.working.items():
            if "open_loop" in src.given or st.open_loop_done(src.open_loop_json,
                                                             src.checkpoint):
                continue
            checkpoint = self._checkpoint(model)
            if data and not self.commands and (self.layout.root / FINGERPRINT_NAME).exists():
                print(f"[paper_ablation] data: {check_data(self.layout, data, record=False)}",
                      flush=True)  # the validation split of the runs' own data
            line = st.shell_line(st.open_loop_equivalent_command(checkpoint, data,
                                                                 src.open_loop_json))
            print(f"[paper_ablation] open loop of {model} (as {line})", flush=True)
            self.commands.append(line)
            step = st.checkpoint_step(checkpoint)  # before: a rewrite meanwhile is noticed
            write_json_atomic(src.open_loop_json, {
                **self.open_loop_fn(checkpoint, data), "checkpoint": str(checkpoint),
                "checkpoint_step": step})
        if not self.commands:
            return Stage("skipped", "every model measured or given")
        return Stage("ran", "in process; each command computes the same")

    def closed_loop(self) -> Stage:
        parts = {"paper": (PAPER_SCENARIOS, self.opts.eval_episodes),
                 "rest": (st.REST_SCENARIOS, self.opts.rest_episodes)}
        planners: dict[str, str | None] = {  # None: a model, whose checkpoint is looked up
            m: None for m, src in self.working.items() if "closed_loop" not in src.given}
        if self.opts.evaluate_references:
            planners.update(REFERENCE_PLANNERS)
        for name, spec in planners.items():
            planner = spec or str(self.sources[name].checkpoint)
            source = None if spec else st.evaluation_source(  # one read of the checkpoint
                self.opts, name, self.sources[name].checkpoint)
            for part, (scenarios, episodes) in parts.items():
                out_dir = self.layout.closed_loop(name, part)
                if episodes > 0 and not st.evaluation_done(out_dir, scenarios, episodes,
                                                           planner, source):
                    if spec is None:
                        self._checkpoint(name)  # one that is missing is named, with the remedy
                    self._execute(st.evaluate_command(self.opts, planner, scenarios, episodes,
                                                      out_dir, model=None if spec else name))
                    if source is not None:
                        write_json_atomic(out_dir / st.SOURCE_NAME, source)
        if not self.commands:
            return Stage("skipped", "every evaluation done or given")
        return Stage("ran")

    def report(self) -> Stage:
        from experiments.paper_ablation.report import build_report  # matplotlib: only here

        return Stage("ran", str(build_report(self.layout.report, self.sources, self.references,
                                             self.record.data)))


def seeds(opts: st.StudyOptions) -> dict[str, Any]:
    collect_cfg = OmegaConf.load(REPO / "conf/collect.yaml")
    return {
        "collect_base_seed": int(collect_cfg.base_seed),
        "train_seed": opts.seed,  # also splits episodes into training and validation
        "pick_seeds": (f"{opts.pick_seed_offset}..{opts.pick_seed_offset + opts.pick_episodes - 1}"
                       f" of {', '.join(st.PICK_SCENARIOS)}" if opts.pick_last else "none"),
        "paper_scenario_seeds": f"0..{opts.eval_episodes - 1}",
        "rest_scenario_seeds": f"0..{opts.rest_episodes - 1}" if opts.rest_episodes else "none",
    }


def _pairs(values: list[str] | None, names: tuple[str, ...] | None = None
           ) -> dict[str, list[Path]]:
    """``["m2=a", "m2=b", "m3=c"]`` -> {m2: [a, b], m3: [c]} (paths made absolute)."""
    out: dict[str, list[Path]] = {}
    for value in values or []:
        name, sep, path = value.partition("=")
        if not sep or not path:
            raise SystemExit(f"expected NAME=PATH, got {value!r}")
        if names is not None and name not in names:
            raise SystemExit(f"unknown model {name!r} in {value!r}; models: {', '.join(names)}")
        out.setdefault(name, []).append(Path(path).resolve())
    return out


def _single(pairs: dict[str, list[Path]], option: str) -> dict[str, Path]:
    for name, paths in pairs.items():
        if len(paths) > 1:
            raise SystemExit(f"{option}: {name} given {len(paths)} times")
    return {name: paths[0] for name, paths in pairs.items()}


class _Help(argparse.RawDescriptionHelpFormatter, argparse.ArgumentDefaultsHelpFormatter):
    """The module docstring as it is, and every option's default."""


def parse_args(argv: list[str]) -> tuple[st.StudyOptions, Given, tuple[str, ...]]:
    d = st.StudyOptions(Path("."))
    p = argparse.ArgumentParser(prog="python -m experiments.paper_ablation.run",
                                description=__doc__, formatter_class=_Help)
    p.add_argument("--study", type=Path, required=True, help="the study's folder")
    p.add_argument("--stages", default=",".join(STAGES),
                   help=f"comma-separated, of {','.join(STAGES)} (default: all)")
    p.add_argument("--models", default=",".join(d.models), help="default: m0..m4")
    p.add_argument("--data", type=Path, help="episode folder (default: STUDY/data)")
    add = p.add_argument_group("given results").add_argument
    add("--runs", nargs="+", action="extend", metavar="MODEL=PATH",
        help="run folder or checkpoint of a model trained by hand")
    add("--open-loop", nargs="+", action="extend", metavar="MODEL=JSON",
        help="open-loop metrics of a model (open_loop.py's JSON)")
    add("--closed-loop", nargs="+", action="extend", metavar="MODEL=DIR",
        help="evaluation folder(s) of a model (repeat the model for several)")
    add("--reference", nargs="+", action="extend", metavar="NAME=DIR",
        help="evaluation folder(s) of a reference planner (default: "
             f"{', '.join(COMMITTED_REFERENCES)} from experiments/results)")
    add = p.add_argument_group("collect").add_argument
    add("--episodes", type=int, default=d.episodes, help="expert episodes")
    add("--collect-workers", type=int, default=d.collect_workers, help="processes")
    add = p.add_argument_group("train").add_argument
    add("--steps", type=int, default=d.steps, help="optimiser steps per model")
    add("--val-every", type=int, default=d.val_every, help="steps between validations")
    add("--val-batches", type=int, default=d.val_batches, help="batches per validation")
    add("--batch-size", type=int, default=d.batch_size, help="samples per step")
    add("--threads", type=int, default=d.threads, help="torch threads per training job")
    add("--precision", choices=("auto", "fp32", "bf16"), default=d.precision,
        help="autocast (auto: bf16 where the device has it natively)")
    add("--train-jobs", type=int, default=d.train_jobs,
        help="training runs at once (Hydra's joblib launcher, pip install -e .[sweep])")
    add("--data-workers", type=int, default=d.data_workers, help="loader processes per job")
    add("--device", default=d.device, help="training device: cpu | cuda | cuda:N | auto")
    add("--seed", type=int, default=d.seed, help="training seed (and split)")
    add("--perturbed-weight", type=float, default=d.perturbed_imitation_weight,
        help="imitation weight of the perturbed examples (the paper's: 0.1)")
    add("--ema-decay", type=float, default=d.ema_decay, help="weights' moving average (0: off)")
    add("--snapshot-every", type=int, default=d.snapshot_every,
        help="steps between kept snapshots (a multiple of --val-every)")
    add("--train-arg", nargs="+", action="extend", default=[], metavar="KEY=VALUE",
        help="any further Hydra override of every run, e.g. model=paper raster=paper")
    add = p.add_argument_group("closed loop").add_argument
    add("--eval-episodes", type=int, default=d.eval_episodes,
        help="seeds of each of the paper's scenarios")
    add("--rest-episodes", type=int, default=d.rest_episodes,
        help="seeds of each other scenario (0: skip them)")
    add("--eval-arg", nargs="+", action="extend", default=[], metavar="[MODEL:]KEY=VALUE",
        help="any further Hydra override of every model's closed-loop run, or of one model's "
             "with a MODEL: prefix, e.g. m4:+rollout.controller.min_lookahead_m=2.0 "
             "(look-ahead times: --lookahead); the rollout.* ones apply to the pick too")
    add("--lookahead", nargs="+", default=[f"{m}={s}" for m, s in d.lookahead_s],
        metavar="MODEL=SECONDS", help="the tracking controller's look-ahead of these models "
        "(the others: its default 0.4 s); replaces the default list")
    add("--eval-workers", type=int, default=d.eval_workers, help="processes")
    add("--pick-last", type=int, default=d.pick_last,
        help="snapshots of each run the pick compares (0: no pick, use best.pt)")
    add("--pick-episodes", type=int, default=d.pick_episodes,
        help="tuning seeds per scenario of the pick")
    add("--eval-device", default=d.eval_device, help="cpu | cuda | cuda:N")
    add("--videos", type=int, default=d.videos, help="GIFs per scenario")
    add("--evaluate-references", action="store_true",
        help="evaluate the expert and constant velocity in the study too")
    a = p.parse_args(argv)
    names = tuple(s for s in a.stages.split(",") if s)
    if unknown := [s for s in names if s not in STAGES]:
        p.error(f"unknown stage(s) {unknown}; stages: {', '.join(STAGES)}")
    for arg in a.eval_arg:
        prefix, _, rest = arg.partition(":")
        if rest and "=" not in prefix and prefix not in MODELS:
            p.error(f"--eval-arg {arg!r}: unknown model {prefix!r}; models: {', '.join(MODELS)}")
    lookahead = []
    for value in a.lookahead:
        model, _, seconds = value.partition("=")
        if model not in MODELS:
            p.error(f"--lookahead {value!r}: unknown model {model!r}; models: {', '.join(MODELS)}")
        try:
            lookahead.append((model, float(seconds)))
        except ValueError:
            p.error(f"--lookahead {value!r}: expected MODEL=SECONDS, e.g. m4=0.6")
    models = tuple(m for m in a.models.split(",") if m)
    if unknown := [m for m in models if m not in MODELS]:
        p.error(f"unknown model(s) {unknown}; models: {', '.join(MODELS)}")
    opts = st.StudyOptions(
        root=a.study.resolve(), models=models, data_dir=a.data.resolve() if a.data else None,
        episodes=a.episodes, collect_workers=a.collect_workers, steps=a.steps,
        val_every=a.val_every, val_batches=a.val_batches, batch_size=a.batch_size,
        threads=a.threads, precision=a.precision, train_jobs=a.train_jobs,
        data_workers=a.data_workers, device=a.device, seed=a.seed,
        perturbed_imitation_weight=a.perturbed_weight, ema_decay=a.ema_decay or None,
        snapshot_every=a.snapshot_every, lookahead_s=tuple(lookahead),
        train_args=tuple(a.train_arg), eval_args=tuple(a.eval_arg),
        eval_episodes=a.eval_episodes, rest_episodes=a.rest_episodes,
        eval_workers=a.eval_workers, eval_device=a.eval_device, videos=a.videos,
        pick_last=a.pick_last, pick_episodes=a.pick_episodes,
        evaluate_references=a.evaluate_references)
    given = Given(runs=_single(_pairs(a.runs, MODELS), "--runs"),
                  open_loop=_single(_pairs(a.open_loop, MODELS), "--open-loop"),
                  closed_loop=_pairs(a.closed_loop, MODELS), references=_pairs(a.reference))
    return opts, given, names


def interrupt_on_sigterm() -> None:
    """SIGTERM (``kill``, a scheduler's preemption) as Ctrl-C: the stage it stops is then
    recorded as interrupted, with its commands, instead of vanishing from study.json."""
    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt(f"signal {signum}")

    signal.signal(signal.SIGTERM, interrupt)


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    opts, given, names = parse_args(argv)
    interrupt_on_sigterm()
    study = Study(opts, given)
    study.run(names, ["python", "-m", "experiments.paper_ablation.run", *argv])
    if "report" in names:
        print(f"report: {study.layout.report / 'report.md'}")


if __name__ == "__main__":
    main()
