"""Dataset-agnostic training of the classifier on (preprocessed frames, class labels) arrays.

CarRacing and highway-env both call `train_classifier` with their own arrays.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import nn

from chauffeurnet.atomic import torch_save_atomic
from chauffeurnet.baselines.actions import NUM_CLASSES
from chauffeurnet.baselines.network import BCNet


@dataclass
class EpochStats:
    epoch: int
    train_loss: float
    val_loss: float
    val_accuracy: float
    wall_s: float


@dataclass
class TrainResult:
    model: BCNet
    history: list[EpochStats] = field(default_factory=list)


def print_epoch(s: EpochStats) -> None:
    """The one-line progress report of an epoch (a ``log`` for ``train_classifier``)."""
    print(
        f"epoch {s.epoch:3d} train loss {s.train_loss:.4f} val loss {s.val_loss:.4f} "
        f"val acc {s.val_accuracy:.3f} ({s.wall_s:.1f} s)",
        flush=True,
    )


def _check(frames: np.ndarray, labels: np.ndarray, name: str) -> None:
    if frames.ndim != 4 or frames.shape[1:] != (1, 84, 84):
        raise ValueError(f"{name} frames must be [N, 1, 84, 84], got {frames.shape}")
    if labels.shape != (len(frames),):
        raise ValueError(f"{name} labels must be [{len(frames)}], got {labels.shape}")
    if len(labels) and (labels.min() < 0 or labels.max() >= NUM_CLASSES):
        raise ValueError(f"{name} labels must be in [0, {NUM_CLASSES})")


@torch.no_grad()
def evaluate_classifier(
    model: nn.Module, frames: np.ndarray, labels: np.ndarray, batch_size: int = 512
) -> tuple[float, float]:
    """(mean cross-entropy, accuracy) of model on frames [N, 1, 84, 84] and labels [N]."""
    model.eval()
    loss_sum, correct = 0.0, 0
    for i in range(0, len(frames), batch_size):
        x = torch.from_numpy(frames[i : i + batch_size])
        y = torch.from_numpy(labels[i : i + batch_size])
        logits = model(x)
        loss_sum += float(nn.functional.cross_entropy(logits, y, reduction="sum"))
        correct += int((logits.argmax(1) == y).sum())
    n = max(len(frames), 1)
    return loss_sum / n, correct / n


def train_classifier(
    train_frames: np.ndarray,
    train_labels: np.ndarray,
    val_frames: np.ndarray,
    val_labels: np.ndarray,
    epochs: int,
    batch_size: int,
    seed: int,
    log: Callable[[EpochStats], None] | None = None,
    init_model: BCNet | None = None,
) -> TrainResult:
    """Cross-entropy and Adam (default settings), shuffled mini-batches; deterministic per seed.

    frames [N, 1, 84, 84] float32 in [0, 1], labels [N] int64 class indices. `init_model`
    warm-starts from its weights (it is trained in place); otherwise a fresh net.
    """
    train_labels = np.asarray(train_labels, dtype=np.int64)
    val_labels = np.asarray(val_labels, dtype=np.int64)
    _check(train_frames, train_labels, "train")
    _check(val_frames, val_labels, "validation")
    if epochs < 1 or batch_size < 2:
        raise ValueError(
            f"need epochs >= 1 and batch_size >= 2 (batch norm), got {epochs}, {batch_size}"
        )
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    model = BCNet() if init_model is None else init_model
    optimiser = torch.optim.Adam(model.parameters())
    result = TrainResult(model)
    n = len(train_frames)
    for epoch in range(1, epochs + 1):
        t0 = time.perf_counter()
        model.train()
        order = rng.permutation(n)
        loss_sum, seen = 0.0, 0
        # A last batch of one sample would break batch norm: it joins the previous batch.
        n_batches = max(1, n // batch_size)
        for idx in np.array_split(order, n_batches):
            x = torch.from_numpy(train_frames[np.sort(idx)])
            y = torch.from_numpy(train_labels[np.sort(idx)])
            loss = nn.functional.cross_entropy(model(x), y)
            optimiser.zero_grad(set_to_none=True)
            loss.backward()
            optimiser.step()
            loss_sum += loss.item() * len(idx)
            seen += len(idx)
        val_loss, val_acc = (
            evaluate_classifier(model, val_frames, val_labels)
            if len(val_frames)
            else (float("nan"), float("nan"))
        )
        stats = EpochStats(epoch, loss_sum / seen, val_loss, val_acc, time.perf_counter() - t0)
        result.history.append(stats)
        if log is not None:
            log(stats)
    model.eval()
    return result


def save_checkpoint(path: str | Path, model: BCNet, meta: dict) -> None:
    """Weights plus `meta` (config, history); written to a temp name, then renamed."""
    torch_save_atomic(path, {"model": model.state_dict(), "meta": meta})


def load_checkpoint(path: str | Path) -> tuple[BCNet, dict]:
    """(model in eval mode, meta) from a file written by save_checkpoint."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint not found: {path}")
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
        model = BCNet()
        model.load_state_dict(blob["model"])
    except Exception as e:  # torch raises many types for a truncated or foreign file
        raise ValueError(f"{path}: not a baseline checkpoint ({e})") from e
    model.eval()
    return model, blob.get("meta", {})
