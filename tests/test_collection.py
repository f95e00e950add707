from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir

from chauffeurnet.collect import scenario_mix
from chauffeurnet.config_checks import ConfigError
from chauffeurnet.data import collection
from chauffeurnet.data.collection import collect, list_episodes, plan_jobs
from chauffeurnet.data.episode import Episode
from chauffeurnet.locking import FolderBusyError, folder_lock
from tests.helpers import driving_episode
from tests.test_bad_input_episode import member_offsets

CONF = Path(__file__).resolve().parents[1] / "conf"


def test_plan_splits_episodes_by_weight_with_own_seeds():
    jobs = plan_jobs({"nudge": 2, "slow-car": 1, "recovery": 0}, episodes=7, base_seed=1000)
    names = [j.scenario for j in jobs]
    assert names.count("nudge") == 5 and names.count("slow-car") == 2
    assert [j.seed for j in jobs if j.scenario == "slow-car"] == [1000, 1001]
    assert plan_jobs({"nudge": 2, "slow-car": 1}, 7, 1000) == jobs  # deterministic


def test_plan_rejects_unknown_scenario():
    with pytest.raises(ValueError, match="nudgee"):
        plan_jobs({"nudgee": 1}, 3, 0)


@pytest.fixture
def fake_expert(monkeypatch):
    calls = []

    def run(job):
        calls.append((job.scenario, job.seed))
        episode = driving_episode(frames=12, seed=job.seed)
        episode.scenario, episode.seed = job.scenario, job.seed
        return episode

    monkeypatch.setattr(collection, "run_expert_episode", run)
    return calls


def test_collection_resumes_and_never_overwrites_good_files(tmp_path, fake_expert):
    jobs = plan_jobs({"nudge": 1, "slow-car": 1}, 4, 1000)
    collect(jobs[:3], tmp_path, workers=1, progress=False)
    assert len(fake_expert) == 3
    first = tmp_path / "nudge_001000.npz"
    stamp = first.stat().st_mtime_ns
    manifest = collect(jobs, tmp_path, workers=1, progress=False)
    assert len(fake_expert) == 4  # only the missing episode ran
    assert first.stat().st_mtime_ns == stamp
    assert manifest["episodes_total"] == 4 and manifest["missing"] == []
    on_disk = json.loads((tmp_path / "manifest.json").read_text())
    assert on_disk["per_scenario"]["nudge"]["episodes"] == 2
    assert on_disk["per_scenario"]["slow-car"]["collisions"] == 2  # the fake crashes at its end
    assert on_disk["frames_total"] == 48


def test_corrupt_episode_is_collected_again(tmp_path, fake_expert):
    jobs = plan_jobs({"nudge": 1}, 2, 1000)
    collect(jobs, tmp_path, workers=1, progress=False)
    (tmp_path / "nudge_001001.npz").write_bytes(b"garbage")
    collect(jobs, tmp_path, workers=1, progress=False)
    assert fake_expert[-1] == ("nudge", 1001) and len(fake_expert) == 3


def test_scenario_names_and_ids_are_told_apart_from_stock_envs():
    from chauffeurnet.scenario_names import env_id, is_ours

    assert env_id("nudge") == "chauffeurnet/nudge-v0"
    assert env_id("stock/highway-v0") == "highway-v0"
    assert is_ours("nudge") and is_ours("chauffeurnet/nudge-v0")
    assert not is_ours("stock/highway-v0") and not is_ours("highway-v0")


def test_an_episode_damaged_inside_its_compressed_data_is_collected_again(tmp_path, fake_expert):
    jobs = plan_jobs({"nudge": 1}, 2, 1000)
    collect(jobs, tmp_path, workers=1, progress=False)
    path = tmp_path / "nudge_001001.npz"
    _, start = member_offsets(path)["agents.npy"]
    data = bytearray(path.read_bytes())
    data[start] = 0xFF  # zlib: "invalid block type"
    path.write_bytes(bytes(data))
    manifest = collect(jobs, tmp_path, workers=1, progress=False)
    assert fake_expert[-1] == ("nudge", 1001) and len(fake_expert) == 3
    assert manifest["episodes_total"] == 2 and manifest["unreadable"] == []
    Episode.load(path)


def test_the_manifest_counts_only_readable_episodes(tmp_path, fake_expert):
    collect(plan_jobs({"nudge": 2, "slow-car": 1}, 3, 1000), tmp_path, workers=1, progress=False)
    (tmp_path / "slow-car_001000.npz").write_bytes(b"damaged")
    manifest = collect(plan_jobs({"nudge": 1}, 2, 1000), tmp_path, workers=1, progress=False)
    assert manifest["episodes_total"] == 2 and set(manifest["per_scenario"]) == {"nudge"}
    assert manifest["unreadable"] == ["slow-car_001000.npz"]  # not in this job list: kept


def test_a_second_collection_into_a_busy_folder_is_refused(tmp_path, fake_expert):
    with folder_lock(tmp_path), \
            pytest.raises(FolderBusyError, match=f"{tmp_path}.*collects episodes"):
        collect(plan_jobs({"nudge": 1}, 2, 1000), tmp_path, workers=1, progress=False)
    assert fake_expert == [] and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("base_seed,episodes,named", [
    (0, 3, "evaluation"), (100, 3, "tuning"), (10000, 3, "held-out"), (9999, 4, "held-out")])
def test_collection_keeps_to_the_training_seeds(base_seed, episodes, named):
    with pytest.raises(ValueError, match=rf"expert collection: .*training seeds 1000\.\.9999.*"
                                         rf"lies in the {named} range"):
        plan_jobs({"nudge": 1, "slow-car": 1}, 2 * episodes, base_seed)


@pytest.mark.parametrize("option,value", [("episodes", 2.5), ("max_steps", 2.5),
                                          ("base_seed", "1000"), ("episodes", -1)])
def test_non_integer_counts_are_named_before_any_work(option, value):
    kwargs = {"mix": {"nudge": 1}, "episodes": 4, "base_seed": 1000, "max_steps": 10,
              option: value}
    with pytest.raises(ConfigError, match=rf"{option}={value!r}: expected an integer"):
        plan_jobs(**kwargs)


def compose_collect(*overrides: str):
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        return compose("collect", overrides=list(overrides))


def test_a_mix_on_the_command_line_replaces_the_default():
    given = ["mix={nudge:1,slow-car:1,recovery:1}"]
    assert scenario_mix(compose_collect(*given), given) == {
        "nudge": 1, "slow-car": 1, "recovery": 1}
    tweak = ["mix.nudge=4"]  # one weight of the default mix
    default = scenario_mix(compose_collect(), [])
    assert scenario_mix(compose_collect(*tweak), tweak) == {**default, "nudge": 4}
    both = ["mix={nudge:1,recovery:1}", "mix.recovery=3"]
    assert scenario_mix(compose_collect(*both), both) == {"nudge": 1, "recovery": 3}
    replaced = ["~mix", "+mix={nudge:2,recovery:1}"]
    assert scenario_mix(compose_collect(*replaced), replaced) == {"nudge": 2, "recovery": 1}


def test_the_collect_command_collects_only_the_given_mix(tmp_path):
    out = tmp_path / "episodes"
    subprocess.run([sys.executable, "-m", "chauffeurnet.collect", "mix={nudge:1,slow-car:1}",
                    "episodes=2", "max_steps=1", "workers=1", "progress=false",
                    f"out_dir={out}", f"hydra.run.dir={tmp_path / 'hydra'}"],
                   check=True, capture_output=True, cwd=CONF.parent, timeout=120)
    assert sorted(p.name for p in list_episodes(out)) == [
        "nudge_001000.npz", "slow-car_001000.npz"]


def test_the_interactive_mix_adds_stock_envs_and_harder_variants_to_the_default():
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        interactive = compose("collect_interactive")
    default = scenario_mix(compose_collect(), [])
    mix = scenario_mix(interactive, [])
    assert {k: mix[k] for k in default} == default
    assert {"stock/highway-v0", "stock/intersection-v1", "busy-intersection",
            "nudge-two-oncoming"} <= set(mix) - set(default)
    jobs = plan_jobs(mix, interactive.episodes, interactive.base_seed)
    assert len(jobs) == interactive.episodes


def test_a_stock_env_is_collected_as_the_evaluation_drives_it(tmp_path):
    job = collection.EpisodeJob("stock/merge-v0", 1000, {}, 200)
    episode = Episode.load(collection.run_expert_episode(job).save(tmp_path / "m.npz"))
    assert episode.scenario == "stock/merge-v0" and episode.dt_s == 0.2
    assert not episode.crashed.any() and not episode.offroad.any()
    assert 60 < len(episode) <= 201 and episode.agents_valid.any(axis=0).sum() >= 3
    short = collection.run_expert_episode(collection.EpisodeJob("stock/merge-v0", 1000, {}, 30))
    assert len(short) == 31
    np.testing.assert_array_equal(short.ego, episode.ego[:31])


def test_a_collection_sharded_on_the_local_launcher_merges_into_one_manifest(tmp_path):
    out = tmp_path / "episodes"
    common = ["mix={nudge:1,slow-car:1}", "episodes=4", "max_steps=1", "workers=1",
              "progress=false", f"out_dir={out}"]
    subprocess.run([sys.executable, "-m", "chauffeurnet.collect", "-m", *common, "shards=2",
                    "shard=0,1", "hydra/launcher=local", f"hydra.sweep.dir={tmp_path / 'h'}"],
                   check=True, capture_output=True, cwd=CONF.parent, timeout=240)
    names = ["nudge_001000.npz", "nudge_001001.npz", "slow-car_001000.npz",
             "slow-car_001001.npz"]
    assert sorted(p.name for p in list_episodes(out)) == names
    shard_0 = json.loads((out / "manifest.shard-0-of-2.json").read_text())
    assert shard_0["missing"] == [] and {e["file"] for e in shard_0["episodes"]} >= {
        "nudge_001000.npz", "slow-car_001000.npz"}
    written = {p.name: p.stat().st_mtime_ns for p in list_episodes(out)}
    subprocess.run([sys.executable, "-m", "chauffeurnet.collect", *common,
                    f"hydra.run.dir={tmp_path / 'h1'}"],
                   check=True, capture_output=True, cwd=CONF.parent, timeout=120)
    merged = json.loads((out / "manifest.json").read_text())
    assert merged["episodes_total"] == 4 and merged["missing"] == []
    assert all(e["wall_s"] is not None for e in merged["episodes"])  # kept from the shards'
    assert {p.name: p.stat().st_mtime_ns for p in list_episodes(out)} == written
