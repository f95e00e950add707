"""DAgger on CarRacing: beta schedule, mixing, expert labels of foreign states, aggregation,
resuming an interrupted run."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from chauffeurnet.baselines import carracing_dagger
from chauffeurnet.baselines.actions import (
    CLASS_ACTIONS,
    LEFT,
    NUM_CLASSES,
    RIGHT,
    action_to_class,
    class_to_action,
)
from chauffeurnet.baselines.carracing_dagger import beta_schedule, mixed_driver
from chauffeurnet.baselines.demo_file import load_demonstrations, save_demonstrations
from chauffeurnet.baselines.network import BCNet
from chauffeurnet.baselines.trainer import load_checkpoint, save_checkpoint

CONF_DIR = Path(__file__).resolve().parents[1] / "conf"
INIT_FRAMES = 24
ROLLOUT_STEPS = 12


def test_beta_decays_geometrically_from_the_first_iteration():
    assert [beta_schedule(i, 0.5, 0.5) for i in (1, 2, 3)] == [0.5, 0.25, 0.125]
    assert beta_schedule(4, 0.0, 0.5) == 0.0  # pure DAgger: the clone always drives
    with pytest.raises(ValueError, match="count from 1"):
        beta_schedule(0, 0.5, 0.5)
    with pytest.raises(ValueError, match="beta"):
        beta_schedule(1, 1.5, 0.5)


def test_mixed_driver_plays_the_expert_with_chance_beta():
    def expert(env, frame):
        return LEFT

    def clone(env, frame):
        return RIGHT

    def play(beta: float, seed: int) -> np.ndarray:
        d = mixed_driver(expert, clone, beta, seed)
        return np.array([d(None, None) for _ in range(1000)])

    assert set(play(0.0, 0)) == {RIGHT} and set(play(1.0, 0)) == {LEFT}
    share = (play(0.3, 1) == LEFT).mean()
    assert 0.25 < share < 0.35
    np.testing.assert_array_equal(play(0.3, 1), play(0.3, 1))


def test_expert_labels_the_states_another_driver_reaches():
    """The recorded label is what the expert presses in the state the player drove into."""
    pytest.importorskip("Box2D")
    from chauffeurnet.baselines.carracing_expert import TrackExpert
    from chauffeurnet.baselines.carracing_play import expert_driver, make_env, run_episode

    keys = [LEFT] * 40 + [RIGHT] * 20  # drives off the centre line, which the expert never does
    step = {"i": 0}

    def player(env, frame):
        step["i"] += 1
        return keys[step["i"] - 1]

    env = make_env(max_steps=len(keys))
    r = run_episode(env, expert_driver(), seed=5, record=True, player=player)
    labels = action_to_class(r.actions)
    # Replay the player's keys and ask a fresh expert in each state.
    env.reset(seed=5)
    expert = TrackExpert()
    expert.reset(env.unwrapped.track)
    replayed = []
    for key in keys:
        replayed.append(expert.act_env(env))
        env.step(class_to_action(key))
    env.close()
    np.testing.assert_array_equal(labels, replayed)
    assert (labels != np.array(keys)).mean() > 0.3, "labels must be the expert's, not the keys"


def _compose(overrides: list[str]):
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        return compose("baseline_carracing", overrides=overrides)


def _tiny_run(tmp_path: Path, out: str, iterations: int) -> dict:
    from chauffeurnet.baselines.carracing import run

    cfg = _compose(
        [
            "command=dagger",
            "progress=false",
            f"dagger.iterations={iterations}",
            "dagger.episodes_per_iteration=1",
            f"dagger.max_steps={ROLLOUT_STEPS}",
            "dagger.epochs=1",
            "train.batch_size=8",
            f"dagger.init_data={tmp_path / 'init.pkl.gz'}",
            f"dagger.init_checkpoint={tmp_path / 'init.pt'}",
            f"dagger.out_dir={tmp_path / out}",
            f"dagger.checkpoint={tmp_path / out / 'latest.pt'}",
        ]
    )
    return run(cfg)


@pytest.fixture
def init_files(tmp_path: Path) -> Path:
    """Iteration 0: random frames with every class, and an untrained clone."""
    pytest.importorskip("Box2D")
    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    labels = np.r_[np.arange(NUM_CLASSES), rng.integers(0, NUM_CLASSES, INIT_FRAMES - 7)]
    frames = rng.integers(0, 256, (INIT_FRAMES, 96, 96, 3), dtype=np.uint8)
    save_demonstrations(tmp_path / "init.pkl.gz", frames, CLASS_ACTIONS[labels])
    torch.manual_seed(0)
    save_checkpoint(tmp_path / "init.pt", BCNet(), {})
    return tmp_path


def test_dagger_aggregates_labelled_rollouts_in_the_demonstration_format(init_files):
    state = _tiny_run(init_files, "run", iterations=1)
    out = init_files / "run"
    frames, actions = load_demonstrations(out / "aggregate_01.pkl.gz")
    init_frames, init_actions = load_demonstrations(init_files / "init.pkl.gz")
    assert len(frames) == INIT_FRAMES + ROLLOUT_STEPS and frames.shape[1:] == (96, 96, 3)
    np.testing.assert_array_equal(frames[:INIT_FRAMES], init_frames)
    np.testing.assert_array_equal(actions[:INIT_FRAMES], init_actions)
    # New labels are key combinations of the 7 classes (the expert's, at play brake power).
    assert np.all((actions[INIT_FRAMES:, None, :] == CLASS_ACTIONS[None]).all(-1).any(-1))
    assert not list(out.glob("*.tmp")), "atomic writes leave no temp files"
    saved = json.loads((out / "state.json").read_text())
    assert saved["iteration"] == state["iteration"] == 1
    assert saved["history"][0]["seeds"] == [1000, 1000]
    _, meta = load_checkpoint(out / "latest.pt")
    assert meta["init_checkpoint"] == str(init_files / "init.pt")  # warm start


def test_interrupted_dagger_resumes_from_the_last_finished_iteration(init_files, monkeypatch):
    real_train = carracing_dagger.train_from_file

    def killed(*args, **kwargs):
        raise KeyboardInterrupt

    _tiny_run(init_files, "run", iterations=1)
    monkeypatch.setattr(carracing_dagger, "train_from_file", killed)
    with pytest.raises(KeyboardInterrupt):
        _tiny_run(init_files, "run", iterations=2)  # dies in iteration 2's training
    assert json.loads((init_files / "run" / "state.json").read_text())["iteration"] == 1

    seen_seeds = []
    real_rollouts = carracing_dagger.labelled_rollouts

    def spy(clone, seeds, *args, **kwargs):
        seen_seeds.extend(seeds)
        return real_rollouts(clone, seeds, *args, **kwargs)

    monkeypatch.setattr(carracing_dagger, "train_from_file", real_train)
    monkeypatch.setattr(carracing_dagger, "labelled_rollouts", spy)
    state = _tiny_run(init_files, "run", iterations=2)
    assert seen_seeds == [1001], "only iteration 2 is run again"
    assert [h["iteration"] for h in state["history"]] == [1, 2]
    resumed = load_demonstrations(init_files / "run" / "aggregate_02.pkl.gz")
    assert len(resumed[0]) == INIT_FRAMES + 2 * ROLLOUT_STEPS
    # The same as an uninterrupted run: deterministic given the seeds.
    _tiny_run(init_files, "fresh", iterations=2)
    fresh = load_demonstrations(init_files / "fresh" / "aggregate_02.pkl.gz")
    np.testing.assert_array_equal(resumed[1], fresh[1])
    np.testing.assert_array_equal(resumed[0], fresh[0])


def test_dagger_refuses_held_out_seeds_and_changed_settings(init_files):
    from chauffeurnet.baselines.carracing import run

    cfg = _compose(
        ["command=dagger", "dagger.base_seed=9990", f"dagger.out_dir={init_files / 'x'}"]
    )
    with pytest.raises(ValueError, match="overlap the held-out"):
        run(cfg)
    _tiny_run(init_files, "run", iterations=1)
    cfg = _compose(
        [
            "command=dagger",
            "progress=false",
            "dagger.episodes_per_iteration=3",
            f"dagger.out_dir={init_files / 'run'}",
        ]
    )
    with pytest.raises(ValueError, match="other settings"):
        run(cfg)


def test_dagger_keeps_the_crop_of_the_clone_it_continues(init_files):
    torch.manual_seed(0)
    save_checkpoint(init_files / "init.pt", BCNet(), {"keep_status_bar": True})
    _tiny_run(init_files, "bar", iterations=1)
    _, meta = load_checkpoint(init_files / "bar" / "latest.pt")
    assert meta["keep_status_bar"] is True
