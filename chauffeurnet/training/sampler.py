"""Batches as a pure function of (seed, step): resuming at step s gives the batches s, s+1, ..."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from torch.utils.data import Sampler


class StepBatchSampler(Sampler[list[int]]):
    """Endless shuffled batches; each epoch is a fresh permutation of the dataset.

    Yields dataset keys ``epoch * n + i``: the dataset reads the epoch from the key, so its
    augmentation varies by epoch without any state shared with loader workers. Under DDP each
    rank takes its own share of every global batch.
    """

    def __init__(
        self,
        dataset_size: int,
        batch_size: int,
        seed: int,
        start_step: int = 0,
        rank: int = 0,
        world_size: int = 1,
    ) -> None:
        if dataset_size < batch_size * world_size:
            raise ValueError(
                f"dataset of {dataset_size} samples is smaller than one global batch "
                f"({batch_size} x {world_size} ranks): collect more episodes or lower batch_size"
            )
        self.n = dataset_size
        self.batch_size = batch_size
        self.seed = seed
        self.start_step = start_step
        self.rank = rank
        self.world_size = world_size
        self.steps_per_epoch = dataset_size // (batch_size * world_size)
        self._order_epoch = -1
        self._order = np.zeros(0, np.int64)

    def _permutation(self, epoch: int) -> np.ndarray:
        if epoch != self._order_epoch:
            self._order = np.random.default_rng([self.seed, epoch]).permutation(self.n)
            self._order_epoch = epoch
        return self._order

    def batch(self, step: int) -> list[int]:
        """The keys of this rank's batch at ``step``."""
        epoch, within = divmod(step, self.steps_per_epoch)
        order = self._permutation(epoch)
        global_batch = self.batch_size * self.world_size
        start = within * global_batch + self.rank * self.batch_size
        return [epoch * self.n + int(i) for i in order[start : start + self.batch_size]]

    def __iter__(self) -> Iterator[list[int]]:
        step = self.start_step
        while True:
            yield self.batch(step)
            step += 1
