"""The paper's ablation end to end, at the CPU preset by default, in one resumable command:

    python -m experiments.paper_ablation.run study_dir=outputs/paper_ablation

composed by Hydra from conf/study/default.yaml, the study's recipe (mix, steps, weights, EMA,
pick and evaluation settings), and overrides of it: ``models=[m4] stages=[pick,report]
study.steps=3000``. Stages, in order (``stages`` picks some); each skips the work whose outputs
are already there, so the same command continues a study that was interrupted:

  collect      expert episodes from base seed 1000 in study.mix (conf/collect.yaml's mix with
               4x the nudge and recovery): 448 by default, 44,775 frames at 5 Hz (7.5 min on
               2 cores). Done: data/manifest.json lists at least that many, none missing.
  train        M0..M4 in a Hydra multirun (`python -m chauffeurnet.train -m experiment=...
               resume=true`; one per set of study.model_train_overrides): only the models
               whose last.pt has not reached study.steps; each continues from its last.pt.
               Done: last.pt at study.steps and a best.pt.
  pick         per model, its last study.pick_last snapshots (steps 9,000, 10,500, 12,000 at
               the defaults) in closed loop on nudge and recovery seeds 100..119
               (chauffeurnet.pick; the evaluation seeds are never used), and the best one
               stands for the model from then on. Without two snapshots (or with
               study.pick_last=0) the model is best.pt, the lowest validation loss. Done:
               pick/MODEL/pick.csv ranks the run's current candidates, and its
               pick_inputs.json (where there is one) has the current rollout.* evaluation
               overrides.
  open_loop    per model, chauffeurnet.training.open_loop.open_loop_metrics of its checkpoint on
               the whole validation split, clean and perturbed (Figure 8). Done:
               open_loop/MODEL.json of the checkpoint at its current step.
  closed_loop  per model, `python -m chauffeurnet.evaluate` of its checkpoint on nudge, recovery
               and slow car (seeds 0..19, Figure 7) and on the rest of the suite; with
               study.evaluate_references=true also the expert and constant velocity. Done: a
               summary.csv with every scenario at the episodes asked for, and a
               study_source.json (where there is one) with the checkpoint's current step and
               the model's current evaluation overrides.
  report       report/report.md with Figure 7 (table, CSV, chart), Figure 8, the whole suite
               beside the expert, constant velocity and behavioural cloning, training curves
               and the study record. Always rebuilt (it only reads).

A checkpoint carries the evaluation settings it was trained with (M4: its 0.6 s look-ahead,
study.model_train_overrides), which its pick and evaluations use. Everything a study ran is
recorded in STUDY/study.json (the composed config, commit, machine, exact commands, wall time
per stage, seeds), rewritten atomically after every stage. Runs, open-loop JSON and evaluation
folders made by hand stand in for the study's own (``given``); the study never trains,
evaluates or overwrites them.

Cost at the defaults (12,000 steps per model, two training jobs of one thread each), from rates
measured on 2-core CPUs: on one with AMX (bf16) a job makes 65-75 steps/min beside another, so
about 3 h per pair of models and 7 h for the five; on an AVX2-only one (fp32) 37-45 steps/min,
about 13 h. The pick evaluates 3 checkpoints x 40 episodes per model (about 5 min with AMX),
open loop 2-3 min per model, closed loop about 2 min per model on the paper's scenarios and
10 min on the rest (2 workers).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import hydra
from omegaconf import DictConfig, OmegaConf

from chauffeurnet.atomic import write_json_atomic
from experiments.paper_ablation import stages as st
from experiments.paper_ablation.fingerprint import FINGERPRINT_NAME, check_data
from experiments.paper_ablation.layout import (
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


def given_results(given: DictConfig) -> Given:
    """The ``given`` block of the study's config, its paths made absolute."""
    def paths(values: Any) -> list[Path]:
        return [Path(v).resolve() for v in ([values] if isinstance(values, str) else values)]

    return Given(runs={m: Path(p).resolve() for m, p in given.runs.items()},
                 open_loop={m: Path(p).resolve() for m, p in given.open_loop.items()},
                 closed_loop={m: paths(v) for m, v in given.closed_loop.items()},
                 references={name: paths(v) for name, v in given.references.items()})


def check_config(cfg: DictConfig) -> None:
    """Stop, naming it, at a stage or model the study does not know."""
    if unknown := [s for s in cfg.stages if s not in STAGES]:
        raise ValueError(f"unknown stage(s) {unknown}; stages: {', '.join(STAGES)}")
    named = {"models": list(cfg.models), "given.runs": list(cfg.given.runs),
             "given.open_loop": list(cfg.given.open_loop),
             "given.closed_loop": list(cfg.given.closed_loop),
             "study.model_train_overrides": list(cfg.study.model_train_overrides),
             "study.model_eval_overrides": list(cfg.study.model_eval_overrides)}
    for key, models in named.items():
        if unknown := [m for m in models if m not in MODELS]:
            raise ValueError(f"{key}: unknown model(s) {unknown}; models: {', '.join(MODELS)}")


class Study:
    """One study folder, as its config (conf/study/default.yaml, composed) describes it; each
    stage is a method of that name, which records the command lines it runs in ``commands``
    (also when one of them fails)."""

    def __init__(self, cfg: DictConfig, run_command: Runner = run_subprocess,
                 open_loop: Callable[[Path, Path | None], dict[str, Any]] = compute_open_loop
                 ) -> None:
        check_config(cfg)
        self.cfg, self.recipe, self.layout = cfg, cfg.study, st.study_layout(cfg)
        self.data, self.models = st.data_dir(cfg), tuple(cfg.models)
        self.run_command, self.open_loop_fn = run_command, open_loop
        self.record = StudyRecord(self.layout.record)
        # Every model is reported; the stages work on cfg.models only.
        self.given = given = given_results(cfg.given)
        self._find_sources()
        self.references = self._references(given.references)
        self.commands: list[str] = []

    def _find_sources(self) -> None:
        """Every model's files (the checkpoint: its pick's, once the pick ranks the run's
        current last study.pick_last snapshots under the current config; an older pick is not
        used)."""
        g = self.given
        self.sources: dict[str, ModelSources] = {
            m: model_sources(self.layout, m, g.runs.get(m), g.open_loop.get(m),
                             g.closed_loop.get(m), use_pick=self._pick_current(m))
            for m in MODELS}
        self.working = {m: self.sources[m] for m in self.models}

    def _pick_current(self, model: str) -> bool:
        candidates = st.pick_candidates(self.layout.run_dir(model), self.recipe.pick_last)
        return bool(candidates) and st.pick_done(
            self.layout.pick(model), candidates, st.pick_inputs(self.cfg, model, candidates))

    def _references(self, given: dict[str, list[Path]]) -> dict[str, list[Path]]:
        # the study's own: evaluated by this invocation, or by an earlier one
        references = {name: [self.layout.closed_loop(name, p) for p in SUITE_PARTS]
                      for name in REFERENCE_PLANNERS
                      if self.recipe.evaluate_references
                      or self.layout.closed_loop(name).exists()}
        return {**references, **given}

    def run(self, names: tuple[str, ...], argv: list[str]) -> None:
        # the composed config, as it ran: its paths resolved as the stages use them
        config = {**OmegaConf.to_container(self.cfg, resolve=True),
                  "study_dir": str(self.layout.root), "data_dir": str(self.data)}
        self.record.start_invocation(argv, config, seeds(self.recipe))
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
        if st.collect_done(self.data, self.recipe.episodes):
            return Stage("skipped", f"{self.data} is complete")
        self._execute(st.collect_command(self.cfg))
        return Stage("ran")

    def train(self) -> Stage:
        todo = [m for m, src in self.working.items() if "run" not in src.given
                and not st.training_done(self.layout.run_dir(m), self.recipe.steps)]
        if not todo:
            return Stage("skipped", "every model trained or given")
        # The first training records the data, every later one checks that it resumes on
        # the same.
        started = any((self.layout.run_dir(m) / "last.pt").exists() for m in MODELS)
        print(f"[paper_ablation] data: {check_data(self.layout, self.data, not started)}",
              flush=True)
        for command in st.train_commands(self.cfg, todo):
            self._execute(command, st.TRAIN_ENV)
        unfinished = [m for m in todo
                      if not st.training_done(self.layout.run_dir(m), self.recipe.steps)]
        if unfinished:
            raise RuntimeError(f"{', '.join(unfinished)} did not reach step {self.recipe.steps}; "
                               f"their logs are under {self.layout.multirun}")
        return Stage("ran", f"trained {', '.join(todo)}")

    def pick(self) -> Stage:
        picked = []
        for model, src in self.working.items():
            candidates = st.pick_candidates(self.layout.run_dir(model), self.recipe.pick_last)
            if "run" in src.given or len(candidates) < 2 or self._pick_current(model):
                continue
            self._require_trained(model)
            self._execute(st.pick_command(self.cfg, model, candidates))
            picked.append(model)
        self._find_sources()
        if not picked:
            return Stage("skipped", "every run picked, given, or without two snapshots")
        return Stage("ran", f"picked {', '.join(picked)}")

    def _require_trained(self, model: str) -> None:
        """The study's own run has reached study.steps: a run still training (in another
        invocation, or interrupted) is not picked from, measured or evaluated."""
        if "run" in self.sources[model].given:
            return
        run_dir = self.layout.run_dir(model)
        step = st.trained_step(run_dir)  # one read of last.pt
        if step is not None and step < self.recipe.steps:
            raise RuntimeError(f"{model}: {run_dir / 'last.pt'} is at step {step} of "
                               f"{self.recipe.steps}; finish its training first (the train "
                               f"stage resumes it)")

    def _checkpoint(self, model: str) -> Path:
        checkpoint = self.sources[model].checkpoint
        if not checkpoint.exists():
            raise FileNotFoundError(f"{model}: no checkpoint {checkpoint}; run the train stage "
                                    f"or give one with +given.runs.{model}=PATH")
        self._require_trained(model)
        return checkpoint

    def open_loop(self) -> Stage:
        # One validation split for every model: the study's data when it has been collected,
        # else each checkpoint's own training data.
        data = self.data if (self.data / "manifest.json").exists() else None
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
        parts = {"paper": (PAPER_SCENARIOS, self.recipe.eval_episodes),
                 "rest": (st.REST_SCENARIOS, self.recipe.rest_episodes)}
        planners: dict[str, str | None] = {  # None: a model, whose checkpoint is looked up
            m: None for m, src in self.working.items() if "closed_loop" not in src.given}
        if self.recipe.evaluate_references:
            planners.update(REFERENCE_PLANNERS)
        for name, spec in planners.items():
            planner = spec or str(self.sources[name].checkpoint)
            source = None if spec else st.evaluation_source(  # one read of the checkpoint
                self.cfg, name, self.sources[name].checkpoint)
            for part, (scenarios, episodes) in parts.items():
                out_dir = self.layout.closed_loop(name, part)
                if episodes > 0 and not st.evaluation_done(out_dir, scenarios, episodes,
                                                           planner, source):
                    if spec is None:
                        self._checkpoint(name)  # one that is missing is named, with the remedy
                    self._execute(st.evaluate_command(self.cfg, planner, scenarios, episodes,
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


def seeds(recipe: DictConfig) -> dict[str, Any]:
    collect_cfg = OmegaConf.load(REPO / "conf/collect.yaml")
    return {
        "collect_base_seed": int(collect_cfg.base_seed),
        "train_seed": recipe.seed,  # also splits episodes into training and validation
        "pick_seeds": (f"{recipe.pick_seed_offset}.."
                       f"{recipe.pick_seed_offset + recipe.pick_episodes - 1}"
                       f" of {', '.join(st.PICK_SCENARIOS)}" if recipe.pick_last else "none"),
        "paper_scenario_seeds": f"0..{recipe.eval_episodes - 1}",
        "rest_scenario_seeds": (f"0..{recipe.rest_episodes - 1}" if recipe.rest_episodes
                                else "none"),
    }


def interrupt_on_sigterm() -> None:
    """SIGTERM (``kill``, a scheduler's preemption) as Ctrl-C: the stage it stops is then
    recorded as interrupted, with its commands, instead of vanishing from study.json."""
    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt(f"signal {signum}")

    signal.signal(signal.SIGTERM, interrupt)


@hydra.main(config_path="../../conf/study", config_name="default", version_base=None)
def main(cfg: DictConfig) -> None:
    interrupt_on_sigterm()
    study = Study(cfg)
    study.run(tuple(cfg.stages), ["python", "-m", "experiments.paper_ablation.run",
                                  *sys.argv[1:]])
    if "report" in cfg.stages:
        print(f"report: {study.layout.report / 'report.md'}")


if __name__ == "__main__":
    main()
