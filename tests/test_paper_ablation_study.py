"""The ablation study command (experiments/paper_ablation/run.py): what each stage counts as
done, that a resumed study runs only what is left, its commands compose, study.json."""

from __future__ import annotations

import csv
import json
import os
import signal
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import DictConfig

from chauffeurnet.atomic import write_json_atomic
from chauffeurnet.pick import INPUTS_NAME
from experiments.paper_ablation import record, stages
from experiments.paper_ablation.paper import MODELS, PAPER_SCENARIOS
from experiments.paper_ablation.record import StudyRecord
from experiments.paper_ablation.run import Study, check_config, given_results, interrupt_on_sigterm
from experiments.paper_ablation.stages import data_dir, study_layout

CONF = Path(__file__).resolve().parents[1] / "conf"
STEPS = 4


def fake_run(run_dir: Path, step: int) -> None:
    run_dir.mkdir(parents=True, exist_ok=True)
    for name in ("last.pt", "best.pt"):
        torch.save({"model": {}, "config": {}, "step": step}, run_dir / name)


def fake_evaluation(out_dir: Path, scenarios: tuple[str, ...], episodes: int,
                    planner: str = "expert") -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    with (out_dir / "episodes.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, ["scenario", "seed", "planner"])
        writer.writeheader()
        writer.writerows({"scenario": s, "seed": k, "planner": planner}
                         for s in scenarios for k in range(episodes))
    with (out_dir / "summary.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, ["scenario", "episodes"])
        writer.writeheader()
        writer.writerows({"scenario": s, "episodes": episodes} for s in scenarios)


def manifest(data_dir: Path, episodes: int, missing: list[str] | None = None) -> None:
    data_dir.mkdir(parents=True, exist_ok=True)
    (data_dir / "manifest.json").write_text(json.dumps(
        {"episodes_total": episodes, "missing": missing or []}))
    # one episode file stands for them all: the train stage fingerprints the files
    np.savez_compressed(data_dir / "nudge_001000.npz", ego=np.zeros((2, 6)))


def study_config(*overrides: str) -> DictConfig:
    """conf/study/default.yaml under ``overrides``, as the study command composes it."""
    with initialize_config_dir(config_dir=str(CONF / "study"), version_base=None):
        return compose("default", overrides=list(overrides))


def options(root: Path, *overrides: str) -> DictConfig:
    return study_config(f"study_dir={root}", f"study.steps={STEPS}", "study.eval_episodes=2",
                        "study.rest_episodes=1", *overrides)


def finished_study(opts: DictConfig) -> None:
    """Every output of every stage but the report, as a finished study leaves them."""
    layout = study_layout(opts)
    manifest(data_dir(opts), opts.study.episodes)
    for model in MODELS:
        fake_run(layout.run_dir(model), STEPS)
        best = layout.run_dir(model) / "best.pt"
        write_json_atomic(layout.open_loop(model),
                          {"clean": {}, "perturbed": {}, "checkpoint": str(best)})
        fake_evaluation(layout.closed_loop(model, "paper"), PAPER_SCENARIOS, 2, str(best))
        fake_evaluation(layout.closed_loop(model, "rest"), stages.REST_SCENARIOS, 1, str(best))


def never(*args):
    raise AssertionError(f"nothing should run, got {args}")


WORK = ("collect", "train", "pick", "open_loop", "closed_loop")


def test_collect_is_done_by_a_complete_manifest(tmp_path):
    assert not stages.collect_done(tmp_path, 160)
    manifest(tmp_path, 160, missing=["nudge_001000.npz"])
    assert not stages.collect_done(tmp_path, 160)
    manifest(tmp_path, 100)
    assert not stages.collect_done(tmp_path, 160)
    manifest(tmp_path, 200)  # a bigger collection made by hand is accepted
    assert stages.collect_done(tmp_path, 160)


def test_training_is_done_at_the_last_step_with_a_best_checkpoint(tmp_path):
    assert not stages.training_done(tmp_path, STEPS)
    fake_run(tmp_path, STEPS - 1)
    assert not stages.training_done(tmp_path, STEPS)
    fake_run(tmp_path, STEPS)
    assert stages.training_done(tmp_path, STEPS)
    (tmp_path / "best.pt").unlink()
    assert not stages.training_done(tmp_path, STEPS)
    fake_run(tmp_path, STEPS)
    (tmp_path / "last.pt").write_bytes(b"torn")  # damaged: resume=true reports it
    assert not stages.training_done(tmp_path, STEPS)


def test_an_evaluation_is_done_when_its_summary_has_every_scenario_at_full_count(tmp_path):
    assert not stages.evaluation_done(tmp_path, PAPER_SCENARIOS, 20)
    fake_evaluation(tmp_path, PAPER_SCENARIOS[:2], 20)
    assert not stages.evaluation_done(tmp_path, PAPER_SCENARIOS, 20)
    fake_evaluation(tmp_path, PAPER_SCENARIOS, 5)
    assert not stages.evaluation_done(tmp_path, PAPER_SCENARIOS, 20)
    fake_evaluation(tmp_path, PAPER_SCENARIOS, 20)
    assert stages.evaluation_done(tmp_path, PAPER_SCENARIOS, 20)


def test_a_finished_study_runs_nothing_again(tmp_path):
    opts = options(tmp_path)
    finished_study(opts)
    Study(opts, run_command=never, open_loop=never).run(WORK, ["test"])
    attempts = json.loads(study_layout(opts).record.read_text())["stages"]
    assert all([a["status"] for a in attempts[name]] == ["skipped"] for name in WORK)


def test_a_resumed_study_trains_only_the_unfinished_models_in_one_sweep(tmp_path):
    opts = options(tmp_path)
    finished_study(opts)
    fake_run(study_layout(opts).run_dir("m2"), STEPS - 2)  # interrupted
    for name in ("last.pt", "best.pt"):
        (study_layout(opts).run_dir("m3") / name).unlink()  # never started
    calls = []

    def train(command, env):
        calls.append((command, env))
        for model in ("m2", "m3"):
            fake_run(study_layout(opts).run_dir(model), STEPS)

    Study(opts, run_command=train, open_loop=never).run(("train",), ["test"])
    [(command, env)] = calls
    assert command[command.index("-m") + 1:][:2] == ["chauffeurnet.train", "-m"]
    assert "experiment=m2,m3" in command and "resume=true" in command
    assert env == {"OMP_WAIT_POLICY": "PASSIVE"}
    [attempt] = json.loads(study_layout(opts).record.read_text())["stages"]["train"]
    assert attempt["status"] == "ran" and "experiment=m2,m3" in attempt["commands"][0]
    assert attempt["commands"][0].startswith("OMP_WAIT_POLICY=PASSIVE ")


def test_a_model_with_its_own_training_overrides_trains_in_a_sweep_of_its_own(tmp_path):
    """A sweep gives every job the same overrides: M4's look-ahead needs one of its own."""
    cfg = options(tmp_path)
    [others, m4] = stages.train_commands(cfg, ["m0", "m4", "m3"])
    assert "experiment=m0,m3" in others and "experiment=m4" in m4
    assert m4[-1] == "+evaluation.controller.lookahead_time_s=0.6"
    assert others[:4] + others[5:] == m4[:4] + m4[5:-1]  # the same otherwise


def test_a_sweep_that_leaves_a_model_short_fails_and_says_so(tmp_path):
    opts = options(tmp_path)
    finished_study(opts)
    fake_run(study_layout(opts).run_dir("m1"), 1)
    study = Study(opts, run_command=lambda command, env: None, open_loop=never)
    with pytest.raises(RuntimeError, match=f"m1 did not reach step {STEPS}"):
        study.run(("train",), ["test"])
    [attempt] = json.loads(study_layout(opts).record.read_text())["stages"]["train"]
    assert attempt["status"] == "failed" and "m1 did not reach" in attempt["note"]
    assert "experiment=m1" in attempt["commands"][0]  # what failed is on record


def test_given_runs_are_used_as_they_are_and_missing_parts_are_computed(tmp_path):
    given = tmp_path / "by_hand"
    opts = options(tmp_path / "study", f"+given.runs.m2={given}")
    finished_study(opts)
    fake_run(given, 1)  # shorter than the study's steps: still never trained further
    study_layout(opts).open_loop("m2").unlink()
    measured = []

    def open_loop(checkpoint, data_dir):
        measured.append((checkpoint, data_dir))
        return {"clean": {"x": 1.0}, "perturbed": {"x": 2.0}}

    Study(opts, run_command=never, open_loop=open_loop).run(("train", "open_loop"), ["test"])
    assert measured == [(given / "best.pt", data_dir(opts))]
    assert json.loads(study_layout(opts).open_loop("m2").read_text())["perturbed"] == {"x": 2.0}
    attempts = json.loads(study_layout(opts).record.read_text())["stages"]
    assert attempts["train"][0]["status"] == "skipped"
    assert "chauffeurnet.training.open_loop" in attempts["open_loop"][0]["commands"][0]


def test_closed_loop_runs_only_the_missing_evaluations(tmp_path):
    opts = options(tmp_path, f"+given.closed_loop.m1=[{tmp_path / 'elsewhere'}]")
    finished_study(opts)
    layout = study_layout(opts)
    (layout.closed_loop("m0", "rest") / "summary.csv").unlink()
    calls = []
    Study(opts, run_command=lambda command, env: calls.append(command), open_loop=never
          ).run(("closed_loop",), ["test"])
    [command] = calls
    assert f"planner={layout.run_dir('m0') / 'best.pt'}" in command
    assert f"scenarios=[{','.join(stages.REST_SCENARIOS)}]" in command
    assert "episodes=1" in command and f"out_dir={layout.closed_loop('m0', 'rest')}" in command


def test_results_of_a_rewritten_checkpoint_or_under_other_options_are_made_again(tmp_path):
    opts = options(tmp_path, "models=[m4]")
    finished_study(opts)  # made before results recorded their source: they stand
    best = study_layout(opts).run_dir("m4") / "best.pt"
    evaluated, measured = [], []

    def run(command, env):
        out_dir = Path(next(c for c in command if c.startswith("out_dir="))[len("out_dir="):])
        evaluated.append((out_dir.name, command))
        scenarios, episodes = ((PAPER_SCENARIOS, 2) if out_dir.name == "paper"
                               else (stages.REST_SCENARIOS, 1))
        fake_evaluation(out_dir, scenarios, episodes, str(best))

    def study(opts: DictConfig) -> None:
        evaluated.clear()
        measured.clear()
        Study(opts, run_command=run,
              open_loop=lambda c, d: measured.append(c) or {"clean": {}, "perturbed": {}}
              ).run(("open_loop", "closed_loop"), ["t"])

    study(opts)
    assert evaluated == [] and measured == []
    study_layout(opts).open_loop("m4").unlink()
    for part in ("paper", "rest"):
        (study_layout(opts).closed_loop("m4", part) / "summary.csv").unlink()
    study(opts)  # made again, now with their sources
    assert [part for part, _ in evaluated] == ["paper", "rest"] and measured == [best]
    study(opts)
    assert evaluated == [] and measured == []
    slower = options(tmp_path, "models=[m4]", '+study.model_eval_overrides.m4='
                     '["++rollout.controller.lookahead_time_s=0.8"]')
    study(slower)  # other evaluation options: evaluated again, not measured
    assert len(evaluated) == 2 and measured == []
    assert all("++rollout.controller.lookahead_time_s=0.8" in c for _, c in evaluated)
    fake_run(study_layout(opts).run_dir("m4"), STEPS + 2)  # trained further: best.pt rewritten
    study(slower)
    assert len(evaluated) == 2 and measured == [best]
    measured_m4 = json.loads(study_layout(opts).open_loop("m4").read_text())
    assert measured_m4["checkpoint_step"] == STEPS + 2


def test_a_stage_that_needs_a_checkpoint_names_the_way_to_get_one(tmp_path):
    opts = options(tmp_path)
    with pytest.raises(FileNotFoundError, match=r"m0: no checkpoint .*\+given.runs.m0=PATH"):
        Study(opts, run_command=never, open_loop=never).run(("open_loop",), ["t"])


def test_the_commands_compose_with_the_project_configs(tmp_path):
    rollout = ['study.eval_overrides=["+rollout.controller.min_lookahead_m=2.0"]',
               '+study.model_eval_overrides.m4=["+rollout.controller.min_speed_mps=1.0"]']
    opts = study_config(f"study_dir={tmp_path}", "study.train_jobs=2",
                        'study.train_overrides=["batch_size=8"]', *rollout)
    # the pick runs under the same rollout settings; other overrides are not its business
    with_threads = study_config(f"study_dir={tmp_path}", *rollout[:1],
                                '+study.model_eval_overrides.m4='
                                '["+rollout.controller.min_speed_mps=1.0","threads=2"]')
    threads_only = study_config(f"study_dir={tmp_path}", 'study.eval_overrides=["threads=2"]')
    [train] = stages.train_commands(opts, ["m0", "m3"])
    [m4_train] = stages.train_commands(opts, ["m4"])
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        for command, lookahead in ((train, None), (m4_train, 0.6)):
            overrides = command[command.index("-m", 3) + 1:]
            overrides[0] = f"experiment={overrides[0].split('=')[1].split(',')[-1]}"  # one job
            cfg = compose("train", overrides=overrides, return_hydra_config=True)
            # M4's look-ahead goes into its checkpoints, which its pick and evaluations use
            assert cfg.evaluation.get("controller", {}).get("lookahead_time_s") == lookahead
        assert cfg.out_dir == str(tmp_path / "runs" / "m4") and cfg.resume is True
        assert cfg.data.dir == str(tmp_path / "data") and cfg.precision == "auto"
        assert cfg.batch_size == 8 and cfg.hydra.launcher.n_jobs == 2
        assert cfg.data.perturbed_imitation_weight == 1.0 and cfg.ema_decay == 0.998
        assert cfg.snapshot_every == 1500 and cfg.steps == 12000
        evaluate = stages.evaluate_command(opts, "expert", PAPER_SCENARIOS, 20, tmp_path / "e")
        cfg = compose("evaluate", overrides=evaluate[3:])
        assert list(cfg.scenarios) == list(PAPER_SCENARIOS) and cfg.compare_to_expert is False
        assert not cfg.rollout.get("controller")  # a reference runs as it is
        for model, min_speed in (("m4", 1.0), ("m0", None)):
            evaluate = stages.evaluate_command(opts, f"runs/{model}/best.pt", PAPER_SCENARIOS,
                                               20, tmp_path / "e", model=model)
            cfg = compose("evaluate", overrides=evaluate[3:])
            assert cfg.rollout.controller.min_lookahead_m == 2.0 and cfg.compare_to_expert
            assert cfg.rollout.controller.get("lookahead_time_s") is None  # the checkpoint's
            assert cfg.rollout.controller.get("min_speed_mps") == min_speed  # M4's own one
        pick = stages.pick_command(with_threads, "m4", [tmp_path / "a.pt"])
        assert pick[pick.index("--rollout-override") + 1:] == [
            "+rollout.controller.min_lookahead_m=2.0", "+rollout.controller.min_speed_mps=1.0"]
        assert "--rollout-override" not in stages.pick_command(threads_only, "m0",
                                                                [tmp_path / "a.pt"])
        cfg = compose("collect", overrides=stages.collect_command(opts)[3:],
                      return_hydra_config=True)
        assert cfg.episodes == 448 and cfg.out_dir == str(tmp_path / "data")
        assert dict(cfg.mix) == dict(opts.study.mix)
        assert cfg.mix.nudge == 8 and cfg.mix.recovery == 4  # the study's 4x of each


def test_study_json_is_replaced_atomically(tmp_path, monkeypatch):
    path = tmp_path / "study.json"
    write_json_atomic(path, {"a": 1})
    with pytest.raises(TypeError):
        write_json_atomic(path, {"a": object()})  # fails half-way through writing
    assert json.loads(path.read_text()) == {"a": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["study.json"]  # no temporary left

    replaced = []
    real_replace = record.os.replace
    monkeypatch.setattr(record.os, "replace",
                        lambda src, dst: (replaced.append((Path(src), Path(dst))),
                                          real_replace(src, dst)))
    write_json_atomic(path, {"a": 2})
    [(src, dst)] = replaced
    assert dst == path and src.parent == tmp_path and src != path
    assert json.loads(path.read_text()) == {"a": 2}


def test_record_keeps_every_invocation_and_attempt(tmp_path):
    rec = StudyRecord(tmp_path / "study.json")
    rec.start_invocation(["first"], {"steps": 4}, {"train_seed": 0})
    rec.add_attempt("train", "failed", 1.0, ["cmd"], "boom")
    again = StudyRecord(tmp_path / "study.json")  # a resumed study reads what was there
    again.start_invocation(["second"], {"steps": 4}, {"train_seed": 0})
    again.add_attempt("train", "ran", 2.5, ["cmd"])
    data = json.loads((tmp_path / "study.json").read_text())
    assert [i["argv"] for i in data["invocations"]] == [["first"], ["second"]]
    assert [a["status"] for a in data["stages"]["train"]] == ["failed", "ran"]
    assert data["machine"]["cpu_count"] and "commit" in data["git"]


def test_record_of_two_invocations_at_once_keeps_both(tmp_path):
    """One model evaluated while another trains: neither invocation erases the other's."""
    training = StudyRecord(tmp_path / "study.json")
    training.start_invocation(["train m4"], {"models": ["m4"]}, {})
    evaluating = StudyRecord(tmp_path / "study.json")
    evaluating.start_invocation(["evaluate m0"], {"models": ["m0"]}, {})
    evaluating.add_attempt("pick", "ran", 3.0, ["pick m0"])
    training.add_attempt("train", "ran", 9.0, ["train m4"])  # its data predates the pick
    evaluating.add_attempt("closed_loop", "ran", 4.0, ["evaluate m0"])
    data = json.loads((tmp_path / "study.json").read_text())
    assert [i["argv"] for i in data["invocations"]] == [["train m4"], ["evaluate m0"]]
    assert [i["options"]["models"] for i in data["invocations"]] == [["m4"], ["m0"]]
    assert {stage: [a["commands"] for a in attempts]
            for stage, attempts in data["stages"].items()} == {
        "pick": [["pick m0"]], "train": [["train m4"]], "closed_loop": [["evaluate m0"]]}
    assert data["options"] == {"models": ["m0"]}  # the latest invocation started
    assert evaluating.data == data  # the last to write holds the whole file


def test_the_config_names_given_results_and_refuses_unknown_names(tmp_path):
    opts = study_config(f"study_dir={tmp_path}", "stages=[report]", "+given.runs.m0=a",
                        "+given.runs.m2=b/best.pt", "+given.closed_loop.m2=[x,y]",
                        "study.steps=10")
    check_config(opts)
    given = given_results(opts.given)
    assert list(opts.stages) == ["report"] and opts.study.steps == 10
    assert study_layout(opts).root == tmp_path
    assert given.runs == {"m0": Path("a").resolve(), "m2": Path("b/best.pt").resolve()}
    assert given.closed_loop == {"m2": [Path("x").resolve(), Path("y").resolve()]}
    for wrong in ("+given.runs.m9=a", "stages=[train,evaluate]",
                  '+study.model_eval_overrides.m9=["a=1"]'):
        with pytest.raises(ValueError, match="unknown"):
            check_config(study_config(f"study_dir={tmp_path}", wrong))
    opts = study_config(f"study_dir={tmp_path}", 'study.eval_overrides=["b=x:y"]',
                        '+study.model_eval_overrides.m4=["a=1"]')
    assert stages.model_args(opts, "m4") == ["b=x:y", "a=1"]
    assert stages.model_args(opts, "m0") == ["b=x:y"] and stages.model_args(opts, None) == []


def fake_snapshots(run_dir: Path, steps: list[int]) -> list[Path]:
    (run_dir / "snapshots").mkdir(parents=True, exist_ok=True)
    paths = [run_dir / "snapshots" / f"step_{s:06d}.pt" for s in steps]
    for path, step in zip(paths, steps, strict=True):
        torch.save({"model": {}, "config": {}, "step": step}, path)
    return paths


def fake_pick(pick_dir: Path, candidates: list[Path], picked: Path) -> None:
    """pick.csv as chauffeurnet.pick writes it."""
    pick_dir.mkdir(parents=True, exist_ok=True)
    with (pick_dir / "pick.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, ["checkpoint", "step", "nudge", "recovery", "picked"])
        writer.writeheader()
        writer.writerows({"checkpoint": str(c), "step": 0, "nudge": 50.0, "recovery": 50.0,
                          "picked": c == picked} for c in candidates)


def test_the_pick_compares_the_last_snapshots_and_later_stages_use_its_choice(tmp_path):
    opts = options(tmp_path)
    finished_study(opts)  # best.pt measured and evaluated: M4's must run again on its pick
    # numeric order, not the file names': step 10,500 is the last but one
    snapshots = fake_snapshots(study_layout(opts).run_dir("m4"), [3000, 10500, 12000, 9000, 1500])
    assert stages.pick_candidates(study_layout(opts).run_dir("m4"), 3) == [
        snapshots[3], snapshots[1], snapshots[2]]
    calls = []

    def run(command, env):
        calls.append(command)
        if command[1:3] == ["-m", "chauffeurnet.pick"]:
            candidates = [Path(c) for c in command[3:command.index("--scenarios")]]
            fake_pick(study_layout(opts).pick("m4"), candidates, picked=candidates[1])

    measured = []

    def open_loop(checkpoint, data_dir):
        measured.append(checkpoint)
        return {"clean": {}, "perturbed": {}}

    Study(opts, run_command=run, open_loop=open_loop).run(
        ("pick", "open_loop", "closed_loop"), ["t"])
    pick, *evaluations = calls
    assert pick[3:6] == [str(p) for p in (snapshots[3], snapshots[1], snapshots[2])]
    # no look-ahead argument: each candidate carries M4's; the seeds clear of 0..19
    assert not [a for a in pick if a.startswith("--lookahead")]
    assert "--redo-stale" in pick  # evaluations under other options are made again
    assert pick[pick.index("--seed-offset") + 1] == "100"
    assert measured == [snapshots[1]]  # only M4, now of its pick
    measured_m4 = json.loads(study_layout(opts).open_loop("m4").read_text())
    assert measured_m4["checkpoint"] == str(snapshots[1])
    # only M4 again, both parts, playing its pick; M0..M3 (no snapshots) keep best.pt's
    assert [c for c in evaluations if f"planner={snapshots[1]}" in c] == evaluations
    assert len(evaluations) == 2
    assert stages.pick_done(study_layout(opts).pick("m4"), stages.pick_candidates(
        study_layout(opts).run_dir("m4"), 3))
    fake_snapshots(study_layout(opts).run_dir("m4"), [13500])  # trained further: pick again
    assert not stages.pick_done(study_layout(opts).pick("m4"), stages.pick_candidates(
        study_layout(opts).run_dir("m4"), 3))


@pytest.mark.parametrize("stage", ["pick", "open_loop", "closed_loop"])
def test_a_run_still_training_is_neither_picked_nor_measured(tmp_path, stage):
    """Another invocation trains M4 while this one works on the finished models."""
    opts = options(tmp_path)
    finished_study(opts)
    for path in (study_layout(opts).open_loop("m4"), study_layout(opts).closed_loop("m4", "paper") /
                 "summary.csv"):
        path.unlink()  # M4's results are still to come
    fake_run(study_layout(opts).run_dir("m4"), STEPS - 1)
    fake_snapshots(study_layout(opts).run_dir("m4"), [1, 2])
    with pytest.raises(RuntimeError, match=f"m4: .*last.pt is at step {STEPS - 1} of {STEPS}"):
        Study(opts, run_command=never, open_loop=never).run((stage,), ["t"])


@pytest.mark.parametrize("change", ["trained further", "study.pick_last=0", "another look-ahead",
                                    "a rollout evaluation override"])
def test_an_out_of_date_pick_is_not_used(tmp_path, change):
    opts = options(tmp_path)
    finished_study(opts)
    run_dir = study_layout(opts).run_dir("m4")
    candidates = fake_snapshots(run_dir, [1, 2, 3])
    fake_pick(study_layout(opts).pick("m4"), candidates, picked=candidates[0])
    # as the pick records its inputs
    write_json_atomic(study_layout(opts).pick("m4") / INPUTS_NAME,
                      stages.pick_inputs(opts, "m4", candidates))
    assert Study(opts).sources["m4"].checkpoint == candidates[0]
    # a change to an override that is not a rollout setting keeps the pick
    assert Study(options(tmp_path, '+study.model_eval_overrides.m4=["threads=2"]')
                 ).sources["m4"].checkpoint == candidates[0]
    if change == "trained further":
        fake_snapshots(run_dir, [4])
    elif change == "study.pick_last=0":
        opts = options(tmp_path, "study.pick_last=0")
    elif change == "another look-ahead":
        opts = options(tmp_path, '+study.model_eval_overrides.m4='
                                 '["++rollout.controller.lookahead_time_s=0.8"]')
    else:
        opts = options(tmp_path, '+study.model_eval_overrides.m4='
                                 '["+rollout.controller.min_lookahead_m=2.0"]')
    assert Study(opts).sources["m4"].checkpoint == run_dir / "best.pt"


def test_a_given_run_is_not_picked_from(tmp_path):
    opts = options(tmp_path / "study", f"+given.runs.m2={tmp_path / 'by_hand'}")
    finished_study(opts)
    fake_snapshots(tmp_path / "by_hand", [1000, 2000])
    own = fake_snapshots(study_layout(opts).run_dir("m2"), [1000, 2000])
    fake_pick(study_layout(opts).pick("m2"), own, picked=own[0])  # of the study's own run, earlier
    study = Study(opts, run_command=never, open_loop=never)
    study.run(("pick",), ["t"])
    assert study.sources["m2"].checkpoint == tmp_path / "by_hand" / "best.pt"


def test_a_terminated_stage_is_recorded_as_interrupted(tmp_path):
    opts = options(tmp_path)
    finished_study(opts)
    fake_run(study_layout(opts).run_dir("m1"), 1)  # left to train

    def killed(command, env):
        os.kill(os.getpid(), signal.SIGTERM)  # as `kill PID` or a scheduler would

    previous = signal.getsignal(signal.SIGTERM)
    try:
        interrupt_on_sigterm()
        with pytest.raises(KeyboardInterrupt):
            Study(opts, run_command=killed, open_loop=never).run(("train",), ["t"])
    finally:
        signal.signal(signal.SIGTERM, previous)
    [attempt] = json.loads(study_layout(opts).record.read_text())["stages"]["train"]
    assert attempt["status"] == "interrupted" and "experiment=m1" in attempt["commands"][0]
