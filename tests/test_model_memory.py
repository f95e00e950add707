"""AgentRNN's additive memory, feedback and read-out."""

from __future__ import annotations

import pytest
import torch
import torch.nn.functional as F

from chauffeurnet.model import AgentRNN

B, C_F, H, W, N = 3, 8, 12, 12, 10


def inputs(seed: int = 0) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    features = torch.randn(B, C_F, H, W, generator=g)
    memory = (torch.rand(B, 1, H, W, generator=g) > 0.9).float() * 0.5
    box = (torch.rand(B, 1, H, W, generator=g) > 0.95).float()
    return features, memory, box


def make_rnn() -> AgentRNN:
    torch.manual_seed(0)
    return AgentRNN(C_F, width=8, num_steps=N)


def counts(cells: torch.Tensor) -> torch.Tensor:
    """[B, N] flat cells -> [B, H, W] how often each cell was visited."""
    return F.one_hot(cells, H * W).sum(dim=1).float().view(B, H, W)


def test_memory_gains_one_at_each_predicted_cell() -> None:
    features, memory, box = inputs()
    out = make_rnn()(features, memory, box)
    predicted = out.waypoint_logits.flatten(2).argmax(-1)  # [B, N]
    torch.testing.assert_close(out.memory, memory.squeeze(1) + counts(predicted))
    assert not out.memory.requires_grad  # hard arg-max: the memory carries no gradient


def test_teacher_forcing_feeds_the_target_cells() -> None:
    features, memory, box = inputs()
    targets = torch.randint(0, H * W, (B, N), generator=torch.Generator().manual_seed(1))
    out = make_rnn()(features, memory, box, targets, teacher_forcing=True)
    torch.testing.assert_close(out.memory, memory.squeeze(1) + counts(targets))
    with pytest.raises(ValueError, match="teacher forcing"):
        make_rnn()(features, memory, box, teacher_forcing=True)


def test_targets_equal_to_predictions_change_nothing() -> None:
    """Reading out and feeding back at the predicted cells is exactly inference."""
    features, memory, box = inputs()
    rnn = make_rnn().eval()  # no read-out jitter
    free = rnn(features, memory, box)
    predicted = free.waypoint_logits.flatten(2).argmax(-1)
    forced = rnn(features, memory, box, predicted, teacher_forcing=True)
    for field in ("waypoint_logits", "box_logits", "subpixel", "heading_rad", "speed_mps"):
        torch.testing.assert_close(getattr(forced, field), getattr(free, field))


def test_memory_and_box_feed_the_next_steps() -> None:
    features, memory, box = inputs()
    rnn = make_rnn()
    base = rnn(features, memory, box)
    moved_memory = rnn(features, torch.roll(memory, 3, dims=-1), box)
    moved_box = rnn(features, memory, torch.roll(box, 3, dims=-1))
    assert not torch.allclose(base.waypoint_logits, moved_memory.waypoint_logits)
    assert not torch.allclose(base.waypoint_logits, moved_box.waypoint_logits)


def test_read_out_cell_sets_the_meta_predictions() -> None:
    features, memory, box = inputs()
    rnn = make_rnn().eval()
    g = torch.Generator().manual_seed(2)
    cells_a = torch.randint(0, H * W, (B, N), generator=g)
    cells_b = torch.randint(0, H * W, (B, N), generator=g)
    a = rnn(features, memory, box, cells_a)
    b = rnn(features, memory, box, cells_b)
    # the heatmaps do not depend on the read-out (memory fed from predictions in both) ...
    torch.testing.assert_close(a.waypoint_logits, b.waypoint_logits)
    # ... the sub-pixel, heading and speed do
    assert not torch.allclose(a.subpixel, b.subpixel)
    assert not torch.allclose(a.speed_mps, b.speed_mps)


def test_training_reads_out_around_the_targets_reproducibly() -> None:
    features, memory, box = inputs()
    rnn = make_rnn()
    targets = torch.full((B, N), 5 * W + 6)  # an interior cell
    a = rnn(features, memory, box, targets, generator=torch.Generator().manual_seed(3))
    b = rnn(features, memory, box, targets, generator=torch.Generator().manual_seed(3))
    assert torch.equal(a.readout_cells, b.readout_cells)
    d_row = torch.div(a.readout_cells, W, rounding_mode="floor") - 5
    d_col = a.readout_cells % W - 6
    assert d_row.abs().max() <= 1 and d_col.abs().max() <= 1
    assert not torch.equal(a.readout_cells, targets)  # jittered
    assert torch.equal(rnn.eval()(features, memory, box, targets).readout_cells, targets)
