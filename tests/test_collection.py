from __future__ import annotations

import json

import pytest

from chauffeurnet.data import collection
from chauffeurnet.data.collection import collect, plan_jobs
from tests.helpers import driving_episode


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
