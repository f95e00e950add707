"""The training loop, readable top to bottom: data, model, optimiser, then steps.

Each step's randomness (batch, augmentation, imitation dropout) is a function of (seed, step),
so a run resumed from ``last.pt`` continues exactly as the uninterrupted run would have.
"""

from __future__ import annotations

import csv
import math
import multiprocessing
import shutil
import time
import warnings
from collections.abc import Sequence
from contextlib import nullcontext
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from torch.nn.parallel import DistributedDataParallel
from torch.utils.data import DataLoader, Subset
from tqdm import tqdm

from chauffeurnet.atomic import atomic_path
from chauffeurnet.config_checks import ConfigError, require_int
from chauffeurnet.data.collection import list_episodes, training_episodes
from chauffeurnet.data.dataset import EpisodeDataset, SampleConfig, split_episodes
from chauffeurnet.data.perturb import PerturbationConfig
from chauffeurnet.locking import folder_lock
from chauffeurnet.losses import LossWeights, Targets, total_loss
from chauffeurnet.model.chauffeurnet import (
    TRAINING_HEAD_PREFIXES,
    ChauffeurNet,
    config_channels,
)
from chauffeurnet.model.presets import model_preset
from chauffeurnet.training.checkpoint import (
    load_checkpoint,
    rng_state,
    save_checkpoint,
    set_rng_state,
)
from chauffeurnet.training.distributed import Runtime, init_runtime, shutdown
from chauffeurnet.training.ema import WeightAverage
from chauffeurnet.training.metrics import constant_velocity_px, waypoint_l2_px
from chauffeurnet.training.precision import as_float, autocast, resolve_precision
from chauffeurnet.training.sampler import StepBatchSampler
from rasterizer.frame import RasterConfig


class NonFiniteLossError(FloatingPointError):
    """The loss became NaN or infinite; the state before the bad step is saved."""


def build_model(model_cfg: dict[str, Any], training_heads: bool = True) -> ChauffeurNet:
    """ChauffeurNet from a model config: a preset name, teacher forcing and keyword overrides.

    Without ``training_heads`` PerceptionRNN and Road Mask Net are not built at all.
    """
    kwargs = model_preset(model_cfg["preset"])
    kwargs.update(with_perception=training_heads, with_road_mask=training_heads)
    kwargs.update(model_cfg.get("overrides") or {})
    kwargs["teacher_forcing"] = bool(model_cfg.get("teacher_forcing", False))
    if "image_size_px" in kwargs:
        kwargs["image_size_px"] = tuple(kwargs["image_size_px"])
    return ChauffeurNet(**kwargs)


def load_inference_model(
    checkpoint: str | Path, device: str | torch.device = "cpu"
) -> tuple[ChauffeurNet, dict[str, Any]]:
    """A checkpoint's planning model (no training-only heads; the checkpoint may hold them) on
    ``device`` in eval mode, and the checkpoint's state; weights it lacks raise, naming it."""
    state = load_checkpoint(checkpoint, device)
    model = build_model(state["config"]["model"], training_heads=False)
    missing, _ = model.load_state_dict(state["model"], strict=False)
    if missing:
        raise ValueError(f"checkpoint {checkpoint} lacks model weights {missing[:5]}")
    check_channels(model, RasterConfig(**state["raster"]), f"checkpoint {checkpoint}")
    return model.to(device).eval(), state


def check_channels(model: ChauffeurNet, raster: RasterConfig, what: str) -> None:
    """Raise ValueError when the channels ``model`` reads by index are not those ``raster``
    renders under their names (another history length moves every later channel)."""
    expected = config_channels(raster)
    read = {name: getattr(model, name) for name in expected}
    if read != expected:
        raise ValueError(f"{what}: the model reads raster channels {read} but its raster "
                         f"config renders them at {expected}")


def raster_for(raster_cfg: dict[str, Any], model: ChauffeurNet) -> RasterConfig:
    """The raster preset with its ``overrides`` (any RasterConfig field but the target stride)
    and its target stride taken from the model (one source of truth)."""
    name = raster_cfg["preset"]
    overrides = dict(raster_cfg.get("overrides") or {})
    allowed = set(RasterConfig.__dataclass_fields__) - {"target_stride"}
    if set(overrides) - allowed:
        raise ValueError(f"raster.overrides: unknown fields {sorted(set(overrides) - allowed)}; "
                         f"known: {sorted(allowed)}")
    overrides = {k: tuple(v) if isinstance(v, (list, tuple)) else v for k, v in overrides.items()}
    raster = replace(RasterConfig.preset(name), **overrides, target_stride=model.stride)
    check_channels(model, raster, f"raster preset '{name}'")
    if (raster.height_px, raster.width_px) != tuple(model.image_size_px):
        raise ValueError(
            f"raster preset '{name}' is {raster.image_size_px} px but the model expects "
            f"{model.image_size_px}: choose matching raster= and model= presets"
        )
    return raster


def loader_context(workers: int) -> multiprocessing.context.BaseContext | None:
    """The start method of the DataLoader's workers, named rather than left to the default:
    inside a joblib (loky) worker, which is what the local Hydra launcher runs jobs in, the
    default Process class is loky's and the workers fail to start (pytorch/pytorch#44687).
    Fork where the platform has it (what Linux uses by default anyway), else spawn."""
    if workers == 0:
        return None
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("fork" if "fork" in methods else "spawn")


def sample_config(data_cfg: dict[str, Any], **changes: Any) -> SampleConfig:
    fields = {k: data_cfg[k] for k in ("perturb_prob", "perturbed_imitation_weight",
                                       "past_dropout_prob", "rotation_max_deg",
                                       "stationary_speed_mps", "stationary_keep_fraction",
                                       "drop_light_releases")}
    fields.update(changes)
    return SampleConfig(**fields, perturbation=PerturbationConfig(**data_cfg["perturbation"]))


def _lr_lambda(optim_cfg: dict[str, Any], total_steps: int):
    warmup = max(1, int(optim_cfg["warmup_steps"]))
    floor = float(optim_cfg["min_lr_ratio"])

    def factor(step: int) -> float:
        if step < warmup:
            return (step + 1) / warmup
        progress = min(1.0, (step - warmup) / max(1, total_steps - warmup))
        return floor + (1 - floor) * 0.5 * (1 + math.cos(math.pi * progress))

    return factor


class MetricsLog:
    """metrics.csv (one row per logged step, columns fixed by the first row) and TensorBoard."""

    def __init__(self, out_dir: Path, start_step: int, enabled: bool) -> None:
        self.path = out_dir / "metrics.csv"
        self.enabled = enabled
        self.rows: list[dict[str, Any]] = []
        self.writer = None
        if not enabled:
            return
        # Resumed: ``start_step`` steps are done and were logged (the checkpoint is saved after
        # its step's validation); what a killed run logged after it is dropped, as it reruns.
        if self.path.exists():
            with self.path.open() as f:
                self.rows = [r for r in csv.DictReader(f) if int(r["step"]) <= start_step]
        from torch.utils.tensorboard import SummaryWriter

        self.writer = SummaryWriter(str(out_dir / "tensorboard"), purge_step=start_step + 1)

    def log(self, step: int, values: dict[str, float]) -> None:
        if not self.enabled:
            return
        self.rows.append({"step": step, **values})
        for key, value in values.items():
            self.writer.add_scalar(key, value, step)
        columns = sorted({k for r in self.rows for k in r} - {"step"})
        with atomic_path(self.path) as tmp, tmp.open("w", newline="") as f:
            writer = csv.DictWriter(f, ["step", *columns])
            writer.writeheader()
            writer.writerows(self.rows)

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()


def _to_device(batch: dict[str, torch.Tensor], device: torch.device) -> dict[str, torch.Tensor]:
    return {k: v.to(device, non_blocking=True) for k, v in batch.items()}


@torch.no_grad()
def validate(
    model: ChauffeurNet, loader: DataLoader, raster: RasterConfig, device: torch.device,
    max_batches: int,
) -> dict[str, float]:
    """Mean L2 per waypoint (px and m) of the model and of constant velocity."""
    was_training = model.training
    model.eval()
    n = raster.future_steps
    sums = {"model": torch.zeros(n), "cv": torch.zeros(n)}
    counts = torch.zeros(n)
    for b, batch in enumerate(loader):
        if b >= max_batches:
            break
        batch = _to_device(batch, device)
        out = model(batch["inputs"])  # fp32: validation measures the model as it plans
        target, valid = batch["waypoints_px"], batch["valid"]
        s, c = waypoint_l2_px(out.waypoints_px.float(), target, valid)
        sums["model"] += s.cpu()
        counts += c.cpu()
        cv = constant_velocity_px(batch["speed_now_mps"].cpu(), raster)
        sums["cv"] += waypoint_l2_px(cv, target.cpu(), valid.cpu())[0]
    model.train(was_training)
    metrics: dict[str, float] = {}
    for name, total in sums.items():
        per_k = (total / counts.clamp(min=1)).numpy()
        metrics[f"{name}_l2_px_mean"] = float(per_k.mean())
        metrics[f"{name}_l2_m_mean"] = float(per_k.mean() * raster.pixel_size_m)
        for k, value in enumerate(per_k):
            metrics[f"{name}_l2_px_w{k}"] = float(value)
    return metrics


# What a run writes into its out_dir; overwrite=true removes them before starting afresh.
RUN_FILES = ("last.pt", "best.pt", "nonfinite.pt", "metrics.csv", "snapshots", "tensorboard",
             "aggregated")


def check_config(cfg: DictConfig) -> None:
    """Raise ConfigError, naming the option and its value, for a value the run cannot use."""
    for option, minimum in (("steps", 1), ("batch_size", 1), ("val_every", 1),
                            ("val_batches", 1), ("log_every", 1), ("seed", 0), ("threads", 0),
                            ("data.workers", 0)):
        require_int(option, OmegaConf.select(cfg, option), minimum)
    for option, minimum in (("stop_at_step", 0), ("snapshot_every", 1)):  # null: unused
        if (value := OmegaConf.select(cfg, option)) is not None:
            require_int(option, value, minimum)
    if cfg.resume and cfg.overwrite:
        raise ConfigError("resume=true and overwrite=true: continue the run in out_dir or "
                          "replace it, not both")


def run_training(cfg: DictConfig) -> dict[str, Any]:
    """Train one model as ``cfg`` says (conf/train.yaml); returns the final metrics.

    An out_dir that holds a run (last.pt or best.pt) is continued with resume=true, replaced
    with overwrite=true, and otherwise refused (FileExistsError) before anything is written."""
    check_config(cfg)
    runtime = init_runtime(cfg.device)
    try:
        # Two processes training into one out_dir would interleave last.pt, best.pt and the
        # log; the second is refused. Only the main rank writes, so only it holds the lock.
        lock = (folder_lock(cfg.out_dir, wait=False, purpose="trains a model")
                if runtime.is_main else nullcontext())
        with lock:
            if int(OmegaConf.select(cfg, "aggregation.rounds", default=0) or 0) > 0:
                from chauffeurnet.training.aggregation_rounds import train_with_rounds

                return train_with_rounds(cfg, runtime, _train)
            if OmegaConf.select(cfg, "aggregation.include", default=None):
                from chauffeurnet.training.aggregation_rounds import included_rounds

                return _train(cfg, runtime, included_rounds(cfg))
            return _train(cfg, runtime)
    finally:
        shutdown(runtime)


def _train(cfg: DictConfig, runtime: Runtime, aggregated: Sequence[Path] = ()
           ) -> dict[str, Any]:
    """The phases of a run: its folder, data, state (fresh, fine-tuned or resumed), steps.
    ``aggregated``: folders of aggregated episodes that join the training set."""
    if cfg.threads:
        torch.set_num_threads(int(cfg.threads))
    if cfg.snapshot_every and int(cfg.snapshot_every) % int(cfg.val_every):
        raise ValueError(f"snapshot_every={cfg.snapshot_every} must be a multiple of "
                         f"val_every={cfg.val_every}: snapshots are written at validations")
    out_dir = _prepare_out_dir(cfg, runtime)
    config = OmegaConf.to_container(cfg, resolve=True)
    device = runtime.device
    precision = resolve_precision(cfg.precision, device)
    if runtime.is_main and precision != cfg.precision:
        print(f"precision={cfg.precision}: {precision} on {device}", flush=True)

    torch.manual_seed(cfg.seed)
    # Perception and road mask are environment losses: with w_env = 0 they are not trained
    # (nor built, which also keeps DDP free of unused parameters).
    heads = ("perception", "road_mask") if float(cfg.loss.w_env) > 0 else ()
    model = build_model(config["model"], training_heads=bool(heads)).to(device)
    raster = raster_for(config["raster"], model)
    train_set, val_sets = _datasets(cfg, config, raster, aggregated, announce=runtime.is_main)
    state = _RunState(cfg, config, raster, model, out_dir, runtime)
    return _run_steps(cfg, config, state, train_set, val_sets, heads, precision)


def _prepare_out_dir(cfg: DictConfig, runtime: Runtime) -> Path:
    """out_dir, made; a run already in it is refused unless resumed or overwritten."""
    out_dir = Path(cfg.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    earlier = [name for name in ("last.pt", "best.pt") if (out_dir / name).exists()]
    if earlier and not cfg.resume:
        if not cfg.overwrite:
            raise FileExistsError(
                f"out_dir={out_dir} holds a run ({', '.join(earlier)}): resume=true continues "
                "it, overwrite=true replaces it (its checkpoints, log and snapshots)")
        if runtime.is_main:
            for name in RUN_FILES:
                path = out_dir / name
                if path.is_dir():
                    shutil.rmtree(path)
                else:
                    path.unlink(missing_ok=True)
    return out_dir


def _datasets(cfg: DictConfig, config: dict[str, Any], raster: RasterConfig,
              aggregated: Sequence[Path] = (), announce: bool = False
              ) -> tuple[EpisodeDataset, dict[str, EpisodeDataset]]:
    """The training set and the clean and perturbed validation sets, split by episode. The
    episodes of ``aggregated`` folders join the training set only: validation stays the same
    expert episodes throughout, comparable across rounds. ``announce``: print the training
    set's size and its aggregated share."""
    files = training_episodes(cfg.data)
    if len(files) < 2:
        raise FileNotFoundError(
            f"data.dir={cfg.data.dir!r} and data.extra_dirs="
            f"{list(cfg.data.get('extra_dirs') or [])} hold {len(files)} episode files; "
            "collect some first "
            "(python -m chauffeurnet.collect out_dir=...)"
        )
    train_files, val_files = split_episodes(files, cfg.data.val_fraction, cfg.seed)
    extra = [path for folder in aggregated for path in list_episodes(folder)]
    train_set = EpisodeDataset(train_files + extra, raster, sample_config(config["data"]),
                               cfg.seed)
    share = OmegaConf.select(cfg, "aggregation.share", default=None)
    if extra and share is not None:
        train_set = train_set.mixed(len(train_files), float(share), cfg.seed)
    if announce:
        from_aggregated = int((train_set.index[:, 0] >= len(train_files)).sum())
        print(f"training set: {len(train_set.index)} samples from {len(train_set.files)} "
              f"episodes, {from_aggregated} of them from {len(extra)} aggregated episodes",
              flush=True)
    clean = sample_config(config["data"], perturb_prob=0.0, past_dropout_prob=0.0,
                          rotation_max_deg=0.0)
    val_clean = EpisodeDataset(val_files, raster, clean, cfg.seed + 1)
    return train_set, {"val_clean": val_clean,
                       "val_perturbed": val_clean.with_sample(replace(clean, perturb_prob=1.0))}


class _RunState:
    """What a checkpoint holds and a resume restores: model (and its weight average),
    optimiser, schedule, step and best validation score."""

    def __init__(self, cfg: DictConfig, config: dict[str, Any], raster: RasterConfig,
                 model: ChauffeurNet, out_dir: Path, runtime: Runtime) -> None:
        self.config, self.raster, self.model = config, raster, model
        self.runtime, self.device = runtime, runtime.device
        self.optimizer = torch.optim.AdamW(model.parameters(), lr=cfg.optim.lr,
                                           weight_decay=cfg.optim.weight_decay)
        self.scheduler = torch.optim.lr_scheduler.LambdaLR(
            self.optimizer, _lr_lambda(config["optim"], cfg.steps))
        self.start_step, self.best = 0, math.inf
        self.last_path, self.best_path = out_dir / "last.pt", out_dir / "best.pt"
        if cfg.init_from and not (cfg.resume and self.last_path.exists()):
            # Fine-tuning: weights only; optimiser, schedule and step start afresh. A planning
            # export (models/*.pt) lacks the training-only heads: they start afresh too.
            missing, _ = model.load_state_dict(
                load_checkpoint(cfg.init_from, self.device)["model"], strict=False)
            heads = tuple(TRAINING_HEAD_PREFIXES.values())
            lacking = [name for name in missing if not name.startswith(heads)]
            if lacking:
                raise ValueError(f"init_from={cfg.init_from!r} lacks weights {lacking[:5]}")
            if missing and runtime.is_main:
                print(f"init_from={cfg.init_from}: planning weights only; the training heads "
                      "(PerceptionRNN, Road Mask Net) start afresh", flush=True)
        resumed = self._resume(cfg, runtime) if cfg.resume and self.last_path.exists() else {}
        self.ema = (WeightAverage(model, float(cfg.ema_decay)) if cfg.ema_decay is not None
                    else None)
        if resumed and ("train_model" in resumed) != (self.ema is not None):
            # best_metric and best.pt belong to one kind of model: averaged or raw, not a mix
            kind = "with" if "train_model" in resumed else "without"
            raise ValueError(f"{self.last_path} was trained {kind} a weight average "
                             "(ema_decay); resume it with the same ema_decay setting")
        if self.ema is not None and "train_model" in resumed:
            self.ema.model.load_state_dict(resumed["model"])
        # validated and saved as "model"
        self.planning_model = model if self.ema is None else self.ema.model

    def _resume(self, cfg: DictConfig, runtime: Runtime) -> dict[str, Any]:
        # on the CPU: the RNG state must stay there; load_state_dict moves the rest over
        resumed = load_checkpoint(self.last_path)
        if "optimizer" not in resumed:
            raise ValueError(
                f"{self.last_path} holds planning weights only (exported from "
                f"{resumed.get('exported_from', 'a training checkpoint')}): it cannot be "
                f"resumed. Resume from the run's own last.pt, or start afresh")
        # with a weight average, "model" is the average and "train_model" the raw weights
        self.model.load_state_dict(resumed.get("train_model", resumed["model"]))
        self.optimizer.load_state_dict(resumed["optimizer"])
        self.scheduler.load_state_dict(resumed["scheduler"])
        set_rng_state(resumed["rng"])
        self.start_step, self.best = int(resumed["step"]), float(resumed["best_metric"])
        trained_toward = resumed["config"].get("steps", cfg.steps)
        if runtime.is_main and trained_toward != cfg.steps:
            warnings.warn(f"{self.last_path} was trained toward steps={trained_toward}; "
                          f"resumed with steps={cfg.steps}, its learning-rate schedule changes "
                          f"from step {self.start_step} on (the cosine ends at steps)",
                          stacklevel=1)
        return resumed

    def checkpoint(self, step: int) -> dict[str, Any]:
        raw = {} if self.ema is None else {"train_model": self.model.state_dict()}
        return {
            "model": self.planning_model.state_dict(),
            **raw,
            "optimizer": self.optimizer.state_dict(),
            "scheduler": self.scheduler.state_dict(),
            "step": step,
            "best_metric": self.best,
            "config": self.config,
            "raster": self.raster.__dict__,
            "rng": rng_state(),
        }

    def snapshot(self, step: int) -> dict[str, Any]:
        """Weights only, for picking a checkpoint in closed loop afterwards."""
        return {"model": self.planning_model.state_dict(), "step": step,
                "config": self.config, "raster": self.raster.__dict__}


def _run_steps(cfg: DictConfig, config: dict[str, Any], state: _RunState,
               train_set: EpisodeDataset, val_sets: dict[str, EpisodeDataset],
               heads: tuple[str, ...], precision: str) -> dict[str, Any]:
    """The steps from ``state.start_step`` on, logging, validating and saving as they go."""
    runtime, device, model = state.runtime, state.device, state.model
    out_dir = state.last_path.parent
    net = DistributedDataParallel(model) if runtime.distributed else model
    sampler = StepBatchSampler(len(train_set), cfg.batch_size, cfg.seed, state.start_step,
                               runtime.rank, runtime.world_size)
    workers = int(cfg.data.workers)
    loader = DataLoader(train_set, batch_sampler=sampler, num_workers=workers,
                        pin_memory=device.type == "cuda", persistent_workers=workers > 0,
                        multiprocessing_context=loader_context(workers))
    val_loaders = _validation_loaders(cfg, val_sets)
    log = MetricsLog(out_dir, state.start_step, runtime.is_main)
    weights = LossWeights(imitation=float(cfg.loss.w_imit), environment=float(cfg.loss.w_env),
                          **(config["loss"].get("terms") or {}))
    bar = tqdm(total=cfg.steps, initial=state.start_step, desc=f"train {cfg.experiment_name}",
               disable=not (cfg.progress and runtime.is_main), unit="step")
    final: dict[str, Any] = {}
    batches = iter(loader)
    tick, window_samples = time.perf_counter(), 0
    model.train()
    stop_at = cfg.steps if cfg.stop_at_step is None else min(int(cfg.stop_at_step), cfg.steps)
    for step in range(state.start_step, stop_at):
        batch = _to_device(next(batches), device)
        # one generator per step (read-out jitter, imitation dropout): a resumed run draws alike
        generator = torch.Generator().manual_seed(int(cfg.seed) * 1_000_003 + step)
        with autocast(device, precision):
            out = net(batch["inputs"], target_waypoints_px=batch["waypoints_px"], heads=heads,
                      generator=generator)
        loss, terms = total_loss(
            as_float(out), Targets.from_batch(batch), weights,
            imitation_weight=batch["imitation_weight"],
            imitation_dropout_p=float(cfg.loss.imitation_dropout_p), generator=generator,
        )
        if not torch.isfinite(loss):
            if runtime.is_main:
                save_checkpoint(out_dir / "nonfinite.pt", state.checkpoint(step))
            raise NonFiniteLossError(
                f"loss is {loss.item()} at step {step} (terms: "
                f"{ {k: round(float(v), 4) for k, v in terms.items()} }); the state before this "
                f"step is in {out_dir / 'nonfinite.pt'}"
            )
        state.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        grad_norm = torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.optim.grad_clip_norm)
        state.optimizer.step()
        state.scheduler.step()
        if state.ema is not None:
            state.ema.update(model)
        window_samples += batch["inputs"].shape[0] * runtime.world_size
        done = step + 1
        bar.update(1)
        if done % cfg.log_every == 0 or done == cfg.steps:
            now = time.perf_counter()
            values = {f"train/{k}": float(v) for k, v in terms.items()}
            values.update({"train/loss": float(loss.detach()),
                           "train/lr": state.scheduler.get_last_lr()[0],
                           "train/grad_norm": float(grad_norm),
                           "train/samples_per_s": window_samples / (now - tick),
                           "train/perturbed_share": float(batch["perturbed"].float().mean())})
            log.log(done, values)
            bar.set_postfix(loss=f"{float(loss.detach()):.3f}")
            tick, window_samples = now, 0
        # A stop between validations saves last.pt only: a resumed run then logs, validates
        # and keeps best.pt exactly as an uninterrupted one.
        validating = done % cfg.val_every == 0 or done == cfg.steps
        saving = validating or done == stop_at
        if saving and runtime.is_main:
            if validating:
                final = _validate_and_keep(cfg, state, val_loaders, log, done)
            # last: a run killed before it redoes this step, so nothing above is ever missed
            save_checkpoint(state.last_path, state.checkpoint(done))
        if saving:
            tick = time.perf_counter()
    bar.close()
    log.close()
    if runtime.is_main and not final and state.last_path.exists():
        final = {"step": int(load_checkpoint(state.last_path)["step"])}
    return final


def _validation_loaders(cfg: DictConfig, val_sets: dict[str, EpisodeDataset]
                        ) -> dict[str, DataLoader]:
    """The same samples every validation, spread evenly over all validation episodes."""
    val_count = min(len(val_sets["val_clean"]), cfg.val_batches * cfg.batch_size)
    val_keys = np.linspace(0, len(val_sets["val_clean"]) - 1, val_count).round().astype(int)
    return {name: DataLoader(Subset(ds, val_keys.tolist()), batch_size=cfg.batch_size,
                             shuffle=False, num_workers=0)
            for name, ds in val_sets.items()}


def _validate_and_keep(cfg: DictConfig, state: _RunState, val_loaders: dict[str, DataLoader],
                       log: MetricsLog, done: int) -> dict[str, Any]:
    """Validate, log, keep best.pt when the clean score improved, write the snapshot if due;
    returns the metrics with the step."""
    metrics = {f"{name}/{k}": v for name, vl in val_loaders.items()
               for k, v in validate(state.planning_model, vl, state.raster, state.device,
                                    cfg.val_batches).items()}
    log.log(done, metrics)
    score = metrics["val_clean/model_l2_px_mean"]
    if score < state.best:
        state.best = score
        save_checkpoint(state.best_path, state.checkpoint(done))
    if cfg.snapshot_every and done % int(cfg.snapshot_every) == 0:
        save_checkpoint(state.last_path.parent / "snapshots" / f"step_{done:06d}.pt",
                        state.snapshot(done))
    return {**metrics, "step": done}
