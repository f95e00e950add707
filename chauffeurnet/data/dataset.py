"""Training samples: (episode, frame) -> rasterised inputs and targets as tensors.

Augmentation is a pure function of (seed, epoch, sample index), the epoch read from the key: the
same seed gives the same batch whatever the number of loader workers, and a resumed run sees
what it would have seen.
"""

from __future__ import annotations

import copy
import hashlib
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import Dataset

from chauffeurnet.data.episode import Episode
from chauffeurnet.data.lights import released_by_light_mask, signalled_stops
from chauffeurnet.data.perturb import PerturbationConfig, drop_past_motion, perturb_scene
from rasterizer.frame import RasterConfig
from rasterizer.rasterizer import Rasterizer


@dataclass(frozen=True)
class SampleConfig:
    """How samples are chosen and augmented. Defaults: the paper where it speaks, else ours."""

    perturb_prob: float = 0.0  # share of samples perturbed (M0: 0; M1..M4: ours, 0.5)
    perturbed_imitation_weight: float = 0.1  # the paper's 1/10
    past_dropout_prob: float = 0.5  # the paper's 50%
    rotation_max_deg: float = 25.0  # the paper's +-25 deg; 0 at validation
    # Long stationary stretches (ours: speed under 0.5 m/s and under 0.5 m of motion over the
    # next N steps) are thinned to this fraction, as the paper filtered them out.
    stationary_speed_mps: float = 0.5
    stationary_keep_fraction: float = 0.1
    # Leave out frames that a red or yellow light holds and that it releases (turns green)
    # within the label horizon (ours; the paper is silent): the input shows no sign of the
    # change, so the part of the label after it cannot be foreseen.
    drop_light_releases: bool = False
    perturbation: PerturbationConfig = field(default_factory=PerturbationConfig)


def split_episodes(
    files: list[Path], val_fraction: float, seed: int
) -> tuple[list[Path], list[Path]]:
    """Train / validation split by episode, reproducible from the seed and the file names."""
    if not 0.0 <= val_fraction < 1.0:
        raise ValueError(f"val_fraction must be in [0, 1), got {val_fraction}")
    names = sorted(files, key=lambda p: Path(p).name)
    order = np.random.default_rng(seed).permutation(len(names))
    n_val = round(val_fraction * len(names))
    if val_fraction > 0 and len(names) > 1:
        n_val = min(max(n_val, 1), len(names) - 1)
    val = sorted((names[i] for i in order[:n_val]), key=lambda p: Path(p).name)
    train = sorted((names[i] for i in order[n_val:]), key=lambda p: Path(p).name)
    return train, val


def check_share(share: float) -> None:
    """``aggregation.share`` (of the training samples drawn from aggregated episodes) must lie
    in (0, 1)."""
    if not 0.0 < share < 1.0:
        raise ValueError(f"aggregation.share must lie in (0, 1), got {share}")


STANDING_MOTION_M = 0.5  # at most this much motion over the future horizon counts as standing


def standing_mask(ego: np.ndarray, future_steps: int, speed_mps: float) -> np.ndarray:
    """[F - future_steps] bool for an episode's ego track [F, 6]: frame i stands (under
    ``speed_mps`` now and under ``STANDING_MOTION_M`` from frame i to i + future_steps), the
    frames the stationary filter thins."""
    present, future = ego[: len(ego) - future_steps], ego[future_steps:]
    moved_m = np.linalg.norm(future[:, :2] - present[:, :2], axis=1)
    return (present[:, 3] < speed_mps) & (moved_m < STANDING_MOTION_M)


def keep_stationary(name: str, frame: int, fraction: float) -> bool:
    """Whether the stationary filter keeps standing frame ``frame`` of episode file ``name``.
    A hash, not an RNG: the same frames are kept whatever the order the files are read in."""
    digest = hashlib.blake2b(f"{name}:{frame}".encode(), digest_size=4).digest()
    return int.from_bytes(digest, "little") / 2**32 < fraction


class EpisodeDataset(Dataset):
    """Every frame with a full future of ``raster.future_steps`` steps, from saved episodes
    (from each episode's ``sample_from_frame`` on)."""

    def __init__(
        self,
        files: list[str | os.PathLike],
        raster: RasterConfig,
        sample: SampleConfig = SampleConfig(),
        seed: int = 0,
    ) -> None:
        self.files = [Path(f) for f in files]
        self.raster = raster
        self.sample = sample
        self.seed = seed
        self._episodes: dict[int, Episode] = {}
        self._rasterizer: Rasterizer | None = None
        index = []
        n = raster.future_steps
        for e, path in enumerate(self.files):
            episode = self._episode(e)
            standing = standing_mask(episode.ego, n, sample.stationary_speed_mps)
            released = (released_by_light_mask(episode.ego, episode.light_states,
                                               signalled_stops(episode.map), n)
                        if sample.drop_light_releases else np.zeros(len(standing), bool))
            for i in range(episode.sample_from_frame, len(episode) - n):
                if standing[i] and not keep_stationary(path.name, i,
                                                       sample.stationary_keep_fraction):
                    continue
                if released[i]:
                    continue
                index.append((e, i))
        self.index = np.array(index, np.int64).reshape(-1, 2)  # [S, 2] (episode, frame)

    def with_sample(self, sample: SampleConfig) -> EpisodeDataset:
        """The same samples, sharing the loaded episodes, augmented as ``sample`` says. Its
        filter fields (stationary thinning, light releases) must be this dataset's: they chose
        the samples."""
        def chosen(c: SampleConfig) -> tuple:
            return c.stationary_speed_mps, c.stationary_keep_fraction, c.drop_light_releases

        if chosen(sample) != chosen(self.sample):
            raise ValueError("with_sample cannot change which frames are samples (stationary "
                             "filter, drop_light_releases): build a new EpisodeDataset")
        other = copy.copy(self)
        other.sample, other._rasterizer = sample, None
        return other

    def mixed(self, first_other_file: int, share: float, seed: int) -> EpisodeDataset:
        """The same samples re-weighted so that those of files ``first_other_file``.. (the
        aggregated episodes) make up ``share`` of the index: drawn from them with replacement,
        by ``seed``, to ``share / (1 - share)`` times the number of the others."""
        check_share(share)
        other = self.index[:, 0] >= first_other_file
        own, extra = self.index[~other], self.index[other]
        if not len(extra):
            return self
        count = max(1, round(share / (1.0 - share) * len(own)))
        picked = np.random.default_rng([seed, 7]).choice(len(extra), count, replace=True)
        out = copy.copy(self)
        out.index = np.concatenate([own, extra[np.sort(picked)]])
        return out

    def _episode(self, e: int) -> Episode:
        if e not in self._episodes:
            self._episodes[e] = Episode.load(self.files[e])
        return self._episodes[e]

    @property
    def rasterizer(self) -> Rasterizer:
        # Built lazily so that each loader worker owns its caches.
        if self._rasterizer is None:
            self._rasterizer = Rasterizer(self.raster)
        return self._rasterizer

    def __len__(self) -> int:
        return len(self.index)

    def __getitem__(self, key: int) -> dict[str, torch.Tensor]:
        """Sample ``key % len`` as augmented in epoch ``key // len`` (see StepBatchSampler).
        An error names the episode file and frame: inside a loader worker nothing else would."""
        epoch, k = divmod(int(key), len(self.index))
        e, i = (int(v) for v in self.index[k])
        try:
            return self._sample(epoch, k, e, i)
        except ValueError as error:
            raise ValueError(f"{self.files[e]} frame {i} (sample {key}): {error}") from error

    def _sample(self, epoch: int, k: int, e: int, i: int) -> dict[str, torch.Tensor]:
        cfg, raster = self.sample, self.raster
        rng = np.random.default_rng([self.seed, epoch, k])
        scene = self._episode(e).scene(i, raster.t_pose_s, raster.t_scene_s, raster.future_steps)
        perturbed = False
        if rng.random() < cfg.perturb_prob:
            result = perturb_scene(scene, rng, cfg.perturbation)
            scene, perturbed = result.scene, result.perturbed
        if rng.random() < cfg.past_dropout_prob:
            scene = drop_past_motion(scene)
        rotation_rad = np.deg2rad(rng.uniform(-cfg.rotation_max_deg, cfg.rotation_max_deg))
        inputs = self.rasterizer.render(scene, rotation_rad=rotation_rad)  # [C, H, W] uint8
        targets = self.rasterizer.render_targets(scene, rotation_rad=rotation_rad)
        weight = cfg.perturbed_imitation_weight if perturbed else 1.0
        return {
            "inputs": torch.from_numpy(np.ascontiguousarray(inputs)),
            "ego_boxes": torch.from_numpy(targets.ego_boxes),  # [N, h, w] uint8
            "object_boxes": torch.from_numpy(targets.object_boxes),  # [N, h, w] uint8
            "road_mask": torch.from_numpy(targets.road_mask),  # [h, w] uint8
            "geometry_mask": torch.from_numpy(targets.geometry_mask),  # [h, w] uint8
            "waypoints_px": torch.from_numpy(targets.waypoints_px),  # [N, 2] float32
            "headings_rad": torch.from_numpy(targets.headings_rad),  # [N] float32
            "speeds_mps": torch.from_numpy(targets.speeds_mps),  # [N] float32
            "valid": torch.from_numpy(targets.valid),  # [N] bool
            "imitation_weight": torch.tensor(weight, dtype=torch.float32),
            "perturbed": torch.tensor(perturbed),
            "speed_now_mps": torch.tensor(scene.ego_speed_mps, dtype=torch.float32),
        }
