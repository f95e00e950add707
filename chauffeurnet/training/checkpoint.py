"""Checkpoints that hold everything a run needs to continue, written atomically."""

from __future__ import annotations

import os
import random
from pathlib import Path
from typing import Any

import numpy as np
import torch

from chauffeurnet.atomic import torch_save_atomic


def rng_state() -> dict[str, Any]:
    return {
        "python": random.getstate(),
        "numpy": np.random.get_state(),
        "torch": torch.get_rng_state(),
        "cuda": torch.cuda.get_rng_state_all() if torch.cuda.is_available() else [],
    }


def set_rng_state(state: dict[str, Any]) -> None:
    random.setstate(state["python"])
    np.random.set_state(state["numpy"])
    torch.set_rng_state(state["torch"])
    if state.get("cuda") and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])


def save_checkpoint(path: str | os.PathLike, state: dict[str, Any]) -> Path:
    """torch.save to a temporary file in the same folder, then rename into place; the same state
    gives the same bytes."""
    return torch_save_atomic(path, state)


def evaluation_settings(state: dict[str, Any]) -> dict[str, Any]:
    """The settings a checkpoint is evaluated under unless the command line says otherwise,
    e.g. ``{"controller": {"lookahead_time_s": 0.6}}``: its training config's ``evaluation``
    block (conf/train.yaml), which the training run and ``export`` record."""
    return dict(state["config"].get("evaluation") or {})


def load_checkpoint(path: str | os.PathLike, map_location: str | torch.device = "cpu") -> dict:
    """Read a checkpoint; a missing or damaged file raises an error naming it."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"checkpoint {path} does not exist")
    try:
        state = torch.load(path, map_location=map_location, weights_only=False)
    except Exception as e:  # torch raises several types for damaged zip / pickle data
        raise ValueError(f"checkpoint {path} cannot be read ({e})") from e
    for key in ("model", "config", "step"):
        if key not in state:
            raise ValueError(f"checkpoint {path} lacks the field '{key}'")
    return state
