"""Closed-loop data aggregation: forks labelled by the expert, resumable rounds, m5 training."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir

from chauffeurnet.config_checks import ConfigError
from chauffeurnet.data.aggregation import (
    ROUND_MANIFEST,
    AggregationConfig,
    aggregate_rollout,
    run_round,
)
from chauffeurnet.data.dataset import EpisodeDataset
from chauffeurnet.data.episode import Episode
from chauffeurnet.evaluation.rollout import RolloutConfig, run_rollout
from chauffeurnet.planning.constant_velocity import ConstantVelocityPlanner
from chauffeurnet.planning.driver import Expert
from chauffeurnet.training.aggregation_rounds import aggregation_config
from chauffeurnet.training.checkpoint import load_checkpoint
from chauffeurnet.training.loop import run_training
from rasterizer.frame import RasterConfig
from tests.helpers import driving_episode

CONF = Path(__file__).resolve().parents[1] / "conf"
MODEL = Path(__file__).resolve().parents[1] / "models" / "chauffeurnet.pt"


@pytest.mark.parametrize("scenario", ["recovery", "stock/merge-v0"])
def test_forks_of_the_expert_label_its_own_logged_future(scenario):
    config = AggregationConfig(fork_every_s=2.0, samples_per_fork=2)
    forks = aggregate_rollout(scenario, 1000, Expert(), RolloutConfig(), config)
    logged = run_rollout(scenario, 1000, Expert(), RolloutConfig()).episode
    assert len(forks.episodes) >= 2
    for start, episode in forks.episodes:
        first = start - episode.sample_from_frame  # the logged frame of the episode's first
        assert episode.sample_from_frame == round(config.history_s / 0.2)
        assert len(episode) == episode.sample_from_frame + config.future_steps + 2
        frames = slice(first, first + len(episode))
        np.testing.assert_array_equal(episode.times_s, logged.times_s[frames])
        np.testing.assert_array_equal(episode.ego, logged.ego[frames])
        ids = [list(logged.agent_ids).index(a) for a in episode.agent_ids]
        np.testing.assert_array_equal(episode.agents, logged.agents[frames][:, ids])


def test_a_fork_hands_the_car_back_to_the_expert():
    # Constant velocity never steers back from recovery's offset; the expert does.
    config = AggregationConfig(fork_every_s=1.0)
    forks = aggregate_rollout("recovery", 1000, ConstantVelocityPlanner(), RolloutConfig(),
                              config)
    driven = run_rollout("recovery", 1000, ConstantVelocityPlanner(), RolloutConfig()).episode
    start, episode = forks.episodes[0]
    k = episode.sample_from_frame
    future = slice(k + 1, len(episode))
    planner_future = driven.ego[start + 1: start + len(episode) - k]
    np.testing.assert_array_equal(episode.ego[: k + 1, :2], driven.ego[start - k: start + 1, :2])
    heading_change = np.abs(np.diff(episode.ego[future, 2])).sum()
    assert heading_change > 5 * np.abs(np.diff(planner_future[:, 2])).sum() + 1e-3


def test_only_frames_from_the_fork_on_are_samples(tmp_path):
    config = AggregationConfig(fork_every_s=1.0, samples_per_fork=3, future_steps=4,
                               history_s=2.0)
    forks = aggregate_rollout("stock/merge-v0", 1000, Expert(), RolloutConfig(), config)
    files = []
    for start, episode in forks.episodes:
        files.append(episode.save(tmp_path / f"f{start}.npz"))
    loaded = Episode.load(files[0])
    assert loaded.sample_from_frame == 10 and len(loaded) == 10 + 3 + 4
    dataset = EpisodeDataset(files, replace(RasterConfig.tiny(), future_steps=4))
    assert len(dataset) == 3 * len(files)
    assert set(dataset.index[:, 1]) == {10, 11, 12}
    assert dataset[0]["inputs"].shape[0] > 0


def test_a_share_weights_the_aggregated_samples(tmp_path):
    own = driving_episode(frames=40, seed=0).save(tmp_path / "own.npz")
    extra = driving_episode(frames=20, seed=1).save(tmp_path / "extra.npz")
    dataset = EpisodeDataset([own, extra], replace(RasterConfig.tiny(), future_steps=4))
    n_own = int((dataset.index[:, 0] == 0).sum())
    mixed = dataset.mixed(1, 0.5, seed=0)
    assert (mixed.index[:, 0] == 0).sum() == n_own == (mixed.index[:, 0] == 1).sum()
    np.testing.assert_array_equal(mixed.index, dataset.mixed(1, 0.5, seed=0).index)
    assert (dataset.mixed(1, 0.2, seed=0).index[:, 0] == 1).sum() == round(n_own / 4)
    with pytest.raises(ValueError, match=r"aggregation\.share"):
        dataset.mixed(1, 1.0, seed=0)


def _round_files(folder: Path) -> dict[str, Episode]:
    return {p.name: Episode.load(p) for p in sorted(folder.glob("*.npz"))}


@pytest.mark.slow
def test_a_round_is_resumable_and_deterministic(tmp_path):
    config = AggregationConfig(mix={"recovery": 1}, rollouts=2, base_seed=5000,
                               fork_every_s=1.0)
    first = run_round(str(MODEL), tmp_path / "a", 0, config, progress=False)
    assert first["complete"] and first["episodes"] > 0
    assert sorted(r["seed"] for r in first["rollouts"]) == [5000, 5001]
    # interrupted: one rollout's file lost, as after a kill before its manifest entry
    run_round(str(MODEL), tmp_path / "b", 0, config, progress=False)
    lost = sorted((tmp_path / "b").glob("recovery_005001_*.npz"))[0]
    lost.unlink()
    before = json.loads((tmp_path / "b" / ROUND_MANIFEST).read_text())
    again = run_round(str(MODEL), tmp_path / "b", 0, config, progress=False)
    kept = {r["seed"]: r["wall_s"] for r in before["rollouts"]}
    redone = {r["seed"]: r["wall_s"] for r in again["rollouts"]}
    assert redone[5000] == kept[5000] and lost.exists()  # only the damaged rollout was redone
    a, b = _round_files(tmp_path / "a"), _round_files(tmp_path / "b")
    assert a.keys() == b.keys()
    for name in a:
        np.testing.assert_array_equal(a[name].ego, b[name].ego)
        np.testing.assert_array_equal(a[name].agents, b[name].agents)
    with pytest.raises(ConfigError, match="another planner or other settings"):
        run_round(str(MODEL), tmp_path / "b", 0, AggregationConfig(
            mix={"recovery": 1}, rollouts=2, base_seed=5000, fork_every_s=0.4), progress=False)


def test_m5_is_m4_with_aggregation_rounds():
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        m4 = compose("train", overrides=["experiment=m4"])
        m5 = compose("train", overrides=["experiment=m5"])
    assert m4.aggregation.rounds == 0 and m5.aggregation.rounds == 2
    assert m5.experiment_name == "m5"
    assert (m5.loss, m5.data) == (m4.loss, m4.data)


@pytest.mark.parametrize("experiment", sorted(p.stem for p in (CONF / "experiment").glob("*.yaml")))
def test_every_experiment_composes_and_plans_its_rounds(experiment):
    # `experiment=NAME` names the runs' folders and records: a file must call itself by its name,
    # and its rounds' rollouts must be valid jobs on training seeds before any training starts.
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        cfg = compose("train", overrides=[f"experiment={experiment}"])
    assert cfg.experiment_name == experiment
    config = aggregation_config(cfg, RasterConfig.tiny())
    for round_index in range(cfg.aggregation.rounds):
        jobs = config.jobs(round_index)
        assert len(jobs) == cfg.aggregation.rollouts
        assert {job.scenario for job in jobs} == {n for n, w in cfg.aggregation.mix.items() if w}


def test_m5_waits_is_m5_keeping_every_standing_frame():
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        m5 = compose("train", overrides=["experiment=m5"])
        waits = compose("train", overrides=["experiment=m5_waits"])
    assert m5.data.stationary_keep_fraction < 1.0 and waits.data.stationary_keep_fraction == 1.0
    assert waits.experiment_name == "m5_waits"
    assert (waits.loss, waits.aggregation) == (m5.loss, m5.aggregation)
    assert {**waits.data, "stationary_keep_fraction": None} == \
        {**m5.data, "stationary_keep_fraction": None}


def test_m5_lights_is_m5_waits_leaving_out_the_light_releases():
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        waits = compose("train", overrides=["experiment=m5_waits"])
        lights = compose("train", overrides=["experiment=m5_lights"])
    assert not waits.data.drop_light_releases and lights.data.drop_light_releases
    assert lights.experiment_name == "m5_lights"
    assert (lights.loss, lights.aggregation) == (waits.loss, waits.aggregation)
    assert {**lights.data, "drop_light_releases": None} == \
        {**waits.data, "drop_light_releases": None}


def _m5_cfg(episodes: Path, out_dir: Path, *overrides: str):
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        return compose("train", overrides=[
            "experiment=m5", "raster=tiny", "model=tiny", f"data.dir={episodes}",
            f"out_dir={out_dir}", "data.workers=0", "data.val_fraction=0.25", "batch_size=4",
            "steps=6", "val_every=2", "val_batches=1", "log_every=1", "progress=false",
            "threads=1", "optim.warmup_steps=2", "aggregation.rounds=1",
            "aggregation.rollouts=2", "aggregation.mix={recovery: 1}",
            "aggregation.fork_every_s=1.0", *overrides])


@pytest.mark.slow
def test_m5_trains_through_a_round_resumed_or_split_to_the_same_weights(tmp_path):
    episodes = tmp_path / "episodes"
    for seed in range(4):
        driving_episode(frames=60, seed=seed).save(episodes / f"test_{seed:06d}.npz")
    whole = run_training(_m5_cfg(episodes, tmp_path / "whole"))
    assert whole["step"] == 6
    round_0 = tmp_path / "whole" / "aggregated" / "round_0"
    manifest = json.loads((round_0 / ROUND_MANIFEST).read_text())
    assert manifest["complete"] and manifest["episodes"] > 0
    assert load_checkpoint(round_0 / "planner.pt")["step"] == 3
    # stopped before the round, then resumed: the same round and the same final weights
    run_training(_m5_cfg(episodes, tmp_path / "split", "stop_at_step=3"))
    assert not (tmp_path / "split" / "aggregated").exists()
    run_training(_m5_cfg(episodes, tmp_path / "split", "resume=true"))
    # the round by hand, split over two shards on the local launcher, then merged
    cluster = tmp_path / "cluster"
    run_training(_m5_cfg(episodes, cluster, "stop_at_step=3"))
    aggregate = [sys.executable, "-m", "chauffeurnet.aggregate", f"run_dir={cluster}", "round=0",
                 "progress=false"]
    subprocess.run([*aggregate[:3], "-m", *aggregate[3:], "shard=0,1", "shards=2",
                    "hydra/launcher=local", f"hydra.sweep.dir={tmp_path / 'h'}"],
                   check=True, capture_output=True, cwd=CONF.parent, timeout=300)
    shards = [json.loads((cluster / "aggregated" / "round_0" / f"round.shard-{k}-of-2.json")
                         .read_text()) for k in (0, 1)]
    assert [m["rollouts_done"] for m in shards] == [1, 1]
    subprocess.run([*aggregate, f"hydra.run.dir={tmp_path / 'h1'}"], check=True,
                   capture_output=True, cwd=CONF.parent, timeout=300)
    merged = json.loads((cluster / "aggregated" / "round_0" / ROUND_MANIFEST).read_text())
    assert merged["complete"] and merged["rollouts_done"] == 2
    assert merged["rollouts"] == sorted(shards[0]["rollouts"] + shards[1]["rollouts"],
                                        key=lambda r: r["seed"])
    run_training(_m5_cfg(episodes, cluster, "resume=true"))
    a = load_checkpoint(tmp_path / "whole" / "last.pt")["model"]
    for other in ("split", "cluster"):
        b = load_checkpoint(tmp_path / other / "last.pt")["model"]
        assert a.keys() == b.keys()
        for name in a:
            assert torch.equal(a[name], b[name]), (other, name)


def test_the_fork_picture_marks_the_expert_labels(tmp_path):
    from experiments.diagnostics.fork_pictures import TILE_PX, fork_tile
    from rasterizer.rasterizer import Rasterizer

    config = AggregationConfig(fork_every_s=4.0)
    _, episode = aggregate_rollout("stock/merge-v0", 1000, Expert(), RolloutConfig(),
                                   config).episodes[0]
    path = episode.save(tmp_path / "fork.npz")
    tile = fork_tile(Rasterizer(RasterConfig.tiny()), path)
    assert tile.shape[0] == TILE_PX
    magenta = (tile[..., 0] == 255) & (tile[..., 1] == 0) & (tile[..., 2] == 255)
    assert magenta.sum() > 10 * config.future_steps  # a dot per labelled waypoint


def test_a_share_outside_zero_to_one_is_refused_before_any_step(tmp_path):
    episodes = tmp_path / "episodes"
    for seed in range(2):
        driving_episode(frames=40, seed=seed).save(episodes / f"test_{seed:06d}.npz")
    with pytest.raises(ValueError, match=r"aggregation\.share must lie in \(0, 1\)"):
        run_training(_m5_cfg(episodes, tmp_path / "run", "aggregation.share=1.0"))
    assert not (tmp_path / "run" / "last.pt").exists()


def test_rounds_of_an_earlier_run_join_the_training_set_from_the_first_step(tmp_path, capsys):
    episodes, earlier = tmp_path / "episodes", tmp_path / "earlier" / "round_0"
    for seed in range(4):
        driving_episode(frames=40, seed=seed).save(episodes / f"test_{seed:06d}.npz")
    for seed in (10, 11):
        driving_episode(frames=40, seed=seed).save(earlier / f"fork_{seed:06d}.npz")
    include = f"aggregation.include=[{earlier}]"
    with pytest.raises(ConfigError, match=r"aggregation\.include: .* no complete round"):
        run_training(_m5_cfg(episodes, tmp_path / "refused", "aggregation.rounds=0", include))
    assert not (tmp_path / "refused" / "last.pt").exists()
    (earlier / ROUND_MANIFEST).write_text(json.dumps({"complete": True}))
    capsys.readouterr()
    result = run_training(_m5_cfg(episodes, tmp_path / "run", "aggregation.rounds=0", include,
                                  "aggregation.share=0.5", "steps=2"))
    assert result["step"] == 2
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("training set"))
    samples, episodes_used, from_aggregated, aggregated = map(int, re.findall(r"\d+", line))
    # share 0.5: the two earlier forks give as many samples as the three training episodes
    assert (episodes_used, aggregated) == (5, 2)
    assert from_aggregated == samples - from_aggregated > 0
