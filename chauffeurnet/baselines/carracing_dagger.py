"""DAgger (Ross, Gordon and Bagnell 2011) for the CarRacing clone.

Each iteration the current clone drives new training tracks (each step the expert's key is
played instead with probability beta_i), the scripted expert labels every frame reached (it acts
from the env's track geometry and hull state, so it can label states it never drove into), the
pairs are appended to the previous data, and the clone is retrained on the aggregate.

Files in `out_dir`, each written to a temp name and renamed: aggregate_<i>.pkl.gz (all pairs
after iteration i, the demonstration format the train command reads), iter_<i>.pt (the clone of
iteration i) and state.json (the last finished iteration). state.json is written last, so a run
killed mid-iteration resumes by redoing that iteration, which is deterministic given the seeds.
"""

from __future__ import annotations

import json
import shutil
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from chauffeurnet.atomic import atomic_path, write_json_atomic
from chauffeurnet.baselines.actions import NUM_CLASSES, action_to_class
from chauffeurnet.baselines.carracing_pipeline import train_from_file
from chauffeurnet.baselines.carracing_play import (
    Driver,
    EpisodeResult,
    clone_driver,
    expert_driver,
    load_clone,
    make_env,
    print_episode,
    run_episode,
    summarize,
)
from chauffeurnet.baselines.demo_file import load_demonstrations, save_demonstrations

STATE_FILE = "state.json"


@dataclass(frozen=True)
class DaggerSettings:
    iterations: int
    episodes_per_iteration: int
    base_seed: int  # rollout tracks: base_seed + (i - 1) * episodes_per_iteration + j
    beta_initial: float  # chance per step that the expert's key is played, iteration 1
    beta_decay: float  # beta_i = beta_initial * beta_decay ** (i - 1)
    epochs: int  # training epochs per iteration
    warm_start: bool  # start each iteration's training from the previous clone
    init_data: str  # iteration 0: the expert's demonstrations ...
    init_checkpoint: str  # ... and the clone trained on them
    out_dir: str
    checkpoint: str  # a copy of the latest iteration's clone
    max_steps: int | None = None  # per rollout; None is CarRacing's registered 1000

    def seeds(self, iteration: int) -> list[int]:
        """The rollout tracks of iteration >= 1."""
        first = self.base_seed + (iteration - 1) * self.episodes_per_iteration
        return list(range(first, first + self.episodes_per_iteration))

    def data_identity(self) -> dict:
        """The fields that decide the data and clones; a resumed run must keep them."""
        keys = (
            "episodes_per_iteration",
            "base_seed",
            "beta_initial",
            "beta_decay",
            "epochs",
            "warm_start",
            "init_data",
            "init_checkpoint",
            "max_steps",
        )
        return {k: getattr(self, k) for k in keys}


@dataclass(frozen=True)
class TrainOptions:
    """The train command's settings that DAgger reuses each iteration."""

    accelerate_drop: float
    braking_repeat: int
    train_fraction: float
    batch_size: int
    seed: int  # iteration i trains with seed + i


def beta_schedule(iteration: int, initial: float, decay: float) -> float:
    """Chance that the expert's key is played at a step of iteration >= 1."""
    if iteration < 1:
        raise ValueError(f"DAgger iterations count from 1, got {iteration}")
    if not (0.0 <= initial <= 1.0 and 0.0 <= decay <= 1.0):
        raise ValueError(f"beta_initial and beta_decay must be in [0, 1], got {initial}, {decay}")
    return initial * decay ** (iteration - 1)


def mixed_driver(expert: Driver, clone: Driver, beta: float, seed: int) -> Driver:
    """Plays the expert's key with probability beta per step, else the clone's (seeded)."""
    rng = np.random.default_rng(seed)

    def drive(env, frame: np.ndarray) -> int:
        if beta > 0.0 and rng.random() < beta:
            return expert(env, frame)
        return clone(env, frame)

    return drive


def labelled_rollouts(
    clone: Driver, seeds: list[int], beta: float, max_steps: int | None, progress: bool = True
) -> list[EpisodeResult]:
    """Episodes driven by the clone mixed with the expert; frames labelled by the expert."""
    env = make_env(max_steps=max_steps)
    labeller, player_expert = expert_driver(), expert_driver()
    results = []
    for seed in seeds:
        player = mixed_driver(player_expert, clone, beta, seed)
        r = run_episode(env, labeller, seed, record=True, player=player)
        results.append(r)
        if progress:
            print_episode(r)
    env.close()
    return results


def aggregate(previous: Path, frames: np.ndarray, actions: np.ndarray, out: Path) -> int:
    """Writes previous's pairs followed by the new ones to out; returns the total count."""
    old_frames, old_actions = load_demonstrations(previous)
    save_demonstrations(
        out, np.concatenate([old_frames, frames]), np.concatenate([old_actions, actions])
    )
    return len(old_frames) + len(frames)


def _copy_atomic(src: Path, dst: Path) -> None:
    with atomic_path(dst) as tmp:
        shutil.copyfile(src, tmp)


def _start_state(s: DaggerSettings, train: TrainOptions, out_dir: Path) -> dict:
    """The state of the last finished iteration (0: the expert data and its clone)."""
    identity = {**s.data_identity(), **asdict(train)}
    path = out_dir / STATE_FILE
    if not path.is_file():
        for p in (s.init_data, s.init_checkpoint):
            if not Path(p).is_file():
                raise FileNotFoundError(
                    f"{p} not found: run the collect and train commands "
                    "first (DAgger's iteration 0)"
                )
        return {
            "iteration": 0,
            "aggregate": str(s.init_data),
            "checkpoint": str(s.init_checkpoint),
            "settings": identity,
            "history": [],
        }
    state = json.loads(path.read_text())
    if state["settings"] != identity:
        raise ValueError(
            f"{path} was written with other settings {state['settings']}; resume "
            f"with those or use another dagger.out_dir"
        )
    return state


def run_dagger(
    s: DaggerSettings, train: TrainOptions, held_out_seeds: range, progress: bool = True
) -> dict:
    """Runs iterations (last finished + 1) .. s.iterations; returns the state with history."""
    if s.iterations < 1 or s.episodes_per_iteration < 1 or s.epochs < 1:
        raise ValueError("dagger.iterations, episodes_per_iteration and epochs must be >= 1")
    all_seeds = {seed for i in range(1, s.iterations + 1) for seed in s.seeds(i)}
    if all_seeds & set(held_out_seeds):
        raise ValueError(
            f"DAgger rollout seeds {min(all_seeds)}..{max(all_seeds)} overlap the "
            f"held-out evaluation seeds {held_out_seeds}"
        )
    out_dir = Path(s.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    state = _start_state(s, train, out_dir)
    for i in range(state["iteration"] + 1, s.iterations + 1):
        beta = beta_schedule(i, s.beta_initial, s.beta_decay)
        if progress:
            print(f"DAgger iteration {i}/{s.iterations}: beta {beta:.3f}", flush=True)
        t0 = time.perf_counter()
        # Each iteration keeps the crop of the clone it continues (preprocess.py's status bar).
        model, keep_status_bar = load_clone(state["checkpoint"])
        clone = clone_driver(model, keep_status_bar)
        results = labelled_rollouts(clone, s.seeds(i), beta, s.max_steps, progress)
        frames = np.concatenate([r.frames for r in results])
        actions = np.concatenate([r.actions for r in results])
        t1 = time.perf_counter()
        data = out_dir / f"aggregate_{i:02d}.pkl.gz"
        total = aggregate(Path(state["aggregate"]), frames, actions, data)
        ckpt = out_dir / f"iter_{i:02d}.pt"
        trained = train_from_file(
            data,
            ckpt,
            accelerate_drop=train.accelerate_drop,
            braking_repeat=train.braking_repeat,
            train_fraction=train.train_fraction,
            epochs=s.epochs,
            batch_size=train.batch_size,
            seed=train.seed + i,
            init_checkpoint=state["checkpoint"] if s.warm_start else None,
            keep_status_bar=keep_status_bar,
            progress=progress,
        )
        _copy_atomic(ckpt, Path(s.checkpoint))
        rollouts = summarize(results)
        del rollouts["per_seed"]
        state["history"].append(
            {
                "iteration": i,
                "beta": beta,
                "seeds": [s.seeds(i)[0], s.seeds(i)[-1]],
                "rollouts": rollouts,
                "new_frames": len(frames),
                "total_frames": total,
                "new_class_counts": np.bincount(
                    action_to_class(actions), minlength=NUM_CLASSES
                ).tolist(),
                "final_epoch": trained["history"][-1],
                "train_samples": trained["train_samples"],
                "rollout_s": round(t1 - t0, 1),
                "aggregate_train_s": round(time.perf_counter() - t1, 1),
            }
        )
        state.update(iteration=i, aggregate=str(data), checkpoint=str(ckpt))
        write_json_atomic(out_dir / STATE_FILE, state)  # last: this iteration is finished
    return state
