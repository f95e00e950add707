from __future__ import annotations

import csv
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

from chauffeurnet.evaluation import suite
from chauffeurnet.evaluation.merge import MergeError, merge
from chauffeurnet.evaluation.rollout import RolloutConfig
from chauffeurnet.evaluation.suite import evaluate
from tests.helpers import SHORT_ROLLOUT

REPO = Path(__file__).resolve().parents[1]
CONF = REPO / "conf"
TINY = ["planner=constant-velocity", "videos=0", "compare_to_expert=false", "workers=1",
        "progress=false", "+rollout.env_config.duration_s=12.0"]


def sweep(root: Path, *overrides: str) -> None:
    subprocess.run([sys.executable, "-m", "chauffeurnet.evaluate", "-m", *TINY, *overrides,
                    f"out_dir={root}"], check=True, capture_output=True, cwd=REPO, timeout=300)


def read_csv(path: Path, drop_wall_clock: bool = False) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    if drop_wall_clock:  # seconds spent differ from run to run; nothing else may
        rows = [{k: v for k, v in r.items() if not k.startswith("wall_")} for r in rows]
    return rows


def assert_same_evaluation(merged: Path, single: Path) -> None:
    assert (read_csv(merged / "episodes.csv", drop_wall_clock=True)
            == read_csv(single / "episodes.csv", drop_wall_clock=True))
    assert (merged / "summary.csv").read_text() == (single / "summary.csv").read_text()
    assert (merged / "summary.md").read_text() == (single / "summary.md").read_text()


def test_sharded_sweep_on_the_local_launcher_merges_into_the_single_run(short_evaluation,
                                                                        tmp_path):
    root = tmp_path / "sweep"
    sweep(root, "scenarios=[nudge,slow-car]", "episodes=2", "shards=3", "shard=0,1,2",
          "hydra/launcher=local")
    assert sorted(p.name for p in root.iterdir() if p.is_dir()) == ["0", "1", "2"]
    result = merge(root)
    assert [(r["scenario"], r["seed"]) for r in result.rows] == [
        ("nudge", 0), ("nudge", 1), ("slow-car", 0), ("slow-car", 1)]
    assert_same_evaluation(root, short_evaluation)

    shutil.rmtree(root / "1")
    with pytest.raises(MergeError, match=r"shard\(s\) \[1\] of 3"):
        merge(root, tmp_path / "elsewhere")


def test_scenarios_and_seed_ranges_swept_by_hand_merge_into_the_single_run(short_evaluation,
                                                                            tmp_path):
    root = tmp_path / "sweep"
    sweep(root, "scenarios=[nudge],[slow-car]", "seed_offset=0,1", "episodes=1")
    merge(root, tmp_path / "merged")
    assert_same_evaluation(tmp_path / "merged", short_evaluation)

    shutil.rmtree(root / "3")  # the last job: slow car, seed 1
    with pytest.raises(MergeError, match=r"slow-car lacks seed\(s\) 1 of 0\.\.1"):
        merge(root, tmp_path / "merged")


def test_the_slurm_launcher_runs_the_evaluation_sweep_under_out_dir():
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        cfg = compose("evaluate", overrides=["hydra/launcher=slurm", "suite=generalization",
                                             "shards=8", "shard=3", "out_dir=/results/m4"],
                      return_hydra_config=True)
    assert cfg.hydra.launcher._target_.endswith("SlurmLauncher")
    assert cfg.hydra.sweep.dir == "/results/m4"
    assert (cfg.shard, cfg.shards, cfg.episodes) == (3, 8, 50)


def fake_row(job: suite.SuiteJob) -> dict:
    return {"scenario": job.scenario, "seed": job.seed, "planner": job.planner,
            "outcome": "pass", "score": 1.0, "route_completion": 1.0, "error": ""}


@pytest.fixture
def fake_rollouts(monkeypatch):
    monkeypatch.setattr(suite, "run_job", fake_row)


def part(out: Path, planner: str = "constant-velocity", seed_offset: int = 0, shard: int = 0,
         shards: int = 1, rollout: RolloutConfig = SHORT_ROLLOUT) -> None:
    evaluate(planner, ["nudge"], 4, out, seed_offset, videos=0, compare_to_expert=False,
             rollout=rollout, progress=False, shard=shard, shards=shards)


def test_parts_of_other_planners_or_rollout_settings_are_refused(fake_rollouts, tmp_path):
    part(tmp_path / "planner" / "0", shard=0, shards=2)
    part(tmp_path / "planner" / "1", "expert", shard=1, shards=2)
    with pytest.raises(MergeError, match=r"planner/1: evaluated with planner='expert'"):
        merge(tmp_path / "planner")
    part(tmp_path / "rollout" / "0", shard=0, shards=2)
    part(tmp_path / "rollout" / "1", shard=1, shards=2, rollout=RolloutConfig(warmup_s=6.0))
    with pytest.raises(MergeError, match=r"rollout/1: evaluated with rollout="):
        merge(tmp_path / "rollout")


def test_an_episode_in_two_parts_is_refused(fake_rollouts, tmp_path):
    part(tmp_path / "a", seed_offset=0)
    part(tmp_path / "b", seed_offset=3)
    with pytest.raises(MergeError, match=r"b: scenario nudge seed 3 is also in .*a"):
        merge(tmp_path)


def test_unfinished_and_failed_parts_are_named(fake_rollouts, tmp_path):
    part(tmp_path / "0", shard=0, shards=2)
    part(tmp_path / "1", shard=1, shards=2)
    (tmp_path / "1" / "summary.csv").unlink()  # killed before its end
    with pytest.raises(MergeError, match=r"1: the part did not finish"):
        merge(tmp_path)
    part(tmp_path / "1", shard=1, shards=2)
    (tmp_path / "2" / ".hydra").mkdir(parents=True)  # a job that failed before evaluating
    with pytest.raises(MergeError, match=r"2: a job without evaluation.json"):
        merge(tmp_path)


def test_a_shard_outside_the_shards_is_refused_before_it_leaves_a_part(fake_rollouts, tmp_path):
    with pytest.raises(ValueError, match="shard=2 shards=2"):
        part(tmp_path, shard=2, shards=2)
    assert not list(tmp_path.iterdir())


def test_more_shards_than_episodes_merge_into_every_episode(fake_rollouts, tmp_path):
    for shard in range(6):  # four episodes: shards 4 and 5 run none
        part(tmp_path / str(shard), shard=shard, shards=6)
    assert [r["seed"] for r in merge(tmp_path).rows] == [0, 1, 2, 3]
