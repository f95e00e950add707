"""The trained clone as a closed-loop policy: Scene -> picture -> class -> held command.

The evaluation rollout calls ``plan`` every 0.2 s frame and holds the Command it returns for the
frame's simulation ticks (no Plan, no controller): the clone drives the car directly, as in
CarRacing.
"""

from __future__ import annotations

from pathlib import Path

import torch

from chauffeurnet.baselines.highway_frames import make_rasterizer, network_input, scene_frame
from chauffeurnet.baselines.highway_labels import LabelConfig, class_command
from chauffeurnet.baselines.network import BCNet
from chauffeurnet.baselines.trainer import load_checkpoint
from chauffeurnet.planning.driver import Command
from rasterizer.scene import Scene


class BCPolicy:
    """Arg-max class of the clone, played with the commands it was labelled with."""

    def __init__(self, model: BCNet, labels: LabelConfig, name: str = "bc") -> None:
        self.model = model.eval()
        self.labels = labels
        self.name = name
        self.rasterizer = make_rasterizer()

    @classmethod
    def from_checkpoint(cls, path: str | Path) -> BCPolicy:
        model, meta = load_checkpoint(path)
        if "labels" not in meta:
            raise ValueError(f"{path}: not a highway-env clone (no label config in its meta)")
        return cls(model, LabelConfig(**meta["labels"]), name=f"bc:{path}")

    def reset(self, scenario: str, seed: int) -> None:
        """The clone keeps no state between frames."""

    @torch.no_grad()
    def classify(self, scene: Scene) -> int:
        x = torch.from_numpy(network_input(scene_frame(self.rasterizer, scene)[None]))
        return int(self.model(x).argmax(1))  # arg-max of the softmax is that of the logits

    def plan(self, scene: Scene) -> Command:
        """The command to hold until the next frame (a Driver's decision)."""
        return Command(*class_command(self.classify(scene), self.labels))
