"""A model widened to a taller view keeps what it learnt, and fine-tunes like any other."""

from __future__ import annotations

from dataclasses import replace

import pytest
import torch

from chauffeurnet.model import ChauffeurNet, model_preset
from chauffeurnet.model.chauffeurnet import config_channels
from chauffeurnet.model.featurenet import FeatureNet
from chauffeurnet.training.checkpoint import load_checkpoint, save_checkpoint
from chauffeurnet.training.loop import build_model, run_training
from chauffeurnet.training.widen import widen_state, widen_to_preset
from experiments.diagnostics.receptive_field import ego_cell_reach_m
from rasterizer.frame import RasterConfig
from tests.test_train import episodes, tiny_cfg  # noqa: F401 (the fixture)

# the tiny preset (64 x 64 px, FeatureNet levels at strides 4 and 8) with 16 rows added ahead
# and a third level
TALL_PX = (80, 64)  # (H, W)
TALL_EGO = (32, 67)
TALL_WIDTHS = (8, 16, 24)
TALL_OVERRIDES = (f"+model.overrides.image_size_px=[{TALL_PX[0]},{TALL_PX[1]}]",
                  f"+model.overrides.feature_widths=[{','.join(map(str, TALL_WIDTHS))}]",
                  f"+raster.overrides.image_size_px=[{TALL_PX[1]},{TALL_PX[0]}]",
                  f"+raster.overrides.ego_pixel=[{TALL_EGO[0]},{TALL_EGO[1]}]")


@pytest.fixture(scope="module")
def source(episodes, tmp_path_factory):  # noqa: F811
    out = tmp_path_factory.mktemp("source")
    run_training(tiny_cfg(episodes, out, "experiment=m4", "steps=2", "val_every=2"))
    return load_checkpoint(out / "last.pt")


def tall_model_cfg() -> dict:
    return {"preset": "tiny", "teacher_forcing": False,
            "overrides": {"image_size_px": list(TALL_PX), "feature_widths": list(TALL_WIDTHS)}}


def tall_raster() -> RasterConfig:
    return replace(RasterConfig.tiny(), image_size_px=TALL_PX[::-1], ego_pixel=TALL_EGO)


def test_the_added_level_adds_nothing_until_trained(source):
    widened = widen_state(source, tall_model_cfg(), tall_raster())
    prefix = "feature_net."
    three = FeatureNet(17, widths=TALL_WIDTHS, stride=4, out_channels=8).eval()
    three.load_state_dict({k[len(prefix):]: v for k, v in widened["model"].items()
                           if k.startswith(prefix)})
    two = FeatureNet(17, widths=TALL_WIDTHS[:2], stride=4, out_channels=8).eval()
    two.load_state_dict({k[len(prefix):]: v for k, v in source["model"].items()
                         if k.startswith(prefix)})
    raster = torch.randn(2, 17, *TALL_PX, generator=torch.Generator().manual_seed(0))
    with torch.no_grad():
        torch.testing.assert_close(three(raster), two(raster), rtol=0, atol=0)


def test_the_regression_head_reads_a_cell_at_the_same_offset_from_the_ego_as_before(source):
    widened = widen_state(source, tall_model_cfg(), tall_raster())
    weight, old_bias = source["model"]["agent_rnn.meta_conv.weight"], \
        source["model"]["agent_rnn.meta_conv.bias"]
    new_bias = widened["model"]["agent_rnn.meta_conv.bias"]
    patch = torch.randn(5, weight.shape[1] - 2, generator=torch.Generator().manual_seed(1))
    # a cell 3 columns right of and 2 rows ahead of the ego, from each grid's centre: the grid
    # of 16 x 16 cells has its centre at 7.5, the taller one of 16 x 20 at (7.5, 9.5)
    source_ego, tall_ego = torch.tensor([8 - 7.5, 12 - 7.5]), torch.tensor([8 - 7.5, 16 - 9.5])
    offset = torch.tensor([3.0, -2.0])
    before = torch.cat([patch, (source_ego + offset).expand(5, 2)], 1) @ weight.T + old_bias
    after = torch.cat([patch, (tall_ego + offset).expand(5, 2)], 1) @ weight.T + new_bias
    torch.testing.assert_close(after, before, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("change, message", [
    ({"ego_pixel": (32, 63)}, "rows added above"),  # the ego moved from the bottom
    ({"image_size_px": (64, 76), "ego_pixel": (32, 63)}, "multiples of 8 px"),
    ({"pixel_size_m": 1.0}, "pixel_size_m"),
])
def test_a_view_that_is_not_the_source_extended_ahead_is_refused(source, change, message):
    raster = replace(tall_raster(), **change)
    model_cfg = tall_model_cfg()
    model_cfg["overrides"]["image_size_px"] = list(raster.image_size_px[::-1])
    with pytest.raises(ValueError, match=message):
        widen_state(source, model_cfg, raster)


def test_a_widened_checkpoint_fine_tunes_from_its_weights(source, episodes, tmp_path):  # noqa: F811
    widened = save_checkpoint(tmp_path / "widened.pt",
                              widen_state(source, tall_model_cfg(), tall_raster()))
    run_training(tiny_cfg(episodes, tmp_path / "run", "experiment=m4", "steps=1", "val_every=1",
                          f"init_from={widened}", "optim.lr=0.0", *TALL_OVERRIDES))
    start, after = load_checkpoint(widened)["model"], load_checkpoint(tmp_path / "run" /
                                                                      "last.pt")["model"]
    for name, value in start.items():
        if value.is_floating_point() and "running" not in name:
            torch.testing.assert_close(value, after[name], msg=name)
    assert load_checkpoint(tmp_path / "run" / "last.pt")["raster"]["image_size_px"] == (64, 80)


def test_the_far_preset_sees_its_whole_view_and_the_cpu_model_does_not():
    far = RasterConfig.cpu_far()
    ahead_m = far.ego_pixel[1] * far.pixel_size_m
    reach = {}
    for name in ("cpu_far", "cpu"):
        keywords = {**model_preset(name), "image_size_px": far.image_size_px[::-1]}
        model = ChauffeurNet(**keywords, **config_channels(far), with_perception=False,
                             with_road_mask=False)
        reach[name] = ego_cell_reach_m(model, far)[0]
    assert reach["cpu_far"] == pytest.approx(ahead_m) and reach["cpu"] < 0.7 * ahead_m


def test_a_cpu_model_widens_to_the_far_preset():
    model_cfg = {"preset": "cpu", "teacher_forcing": False, "overrides": {}}
    cpu = {"model": build_model(model_cfg).state_dict(), "step": 7,
           "config": {"model": model_cfg, "raster": {"preset": "cpu"}},
           "raster": replace(RasterConfig.cpu(), target_stride=4).__dict__}
    widened = widen_to_preset(cpu, "cpu_far")
    assert widened["raster"] == replace(RasterConfig.cpu_far(), target_stride=4).__dict__
    assert widened["config"]["model"]["preset"] == widened["config"]["raster"]["preset"] \
        == "cpu_far"
    assert {name.split(".")[1:3] == ["levels", "4"] or name.split(".")[1:3] == ["laterals", "4"]
            for name in widened["widened_from"]["added"]} == {True}
