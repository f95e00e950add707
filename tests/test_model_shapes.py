"""Output shapes per preset, training-only heads, input checks, determinism."""

from __future__ import annotations

import pytest
import torch

from chauffeurnet.model import ChauffeurNet, model_preset

N = 10


def make_model(preset: str = "tiny", seed: int = 0, **overrides) -> ChauffeurNet:
    torch.manual_seed(seed)
    return ChauffeurNet(**{**model_preset(preset), **overrides})


def random_raster(batch: int, size_px: tuple[int, int], seed: int = 0) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    return torch.randint(0, 256, (batch, 17, *size_px), dtype=torch.uint8, generator=g)


@pytest.mark.parametrize(
    ("preset", "grid_hw"),
    [("tiny", (16, 16)), ("cpu", (50, 50)), ("cpu_far", (82, 50)), ("paper", (50, 50))],
)
def test_output_shapes_per_preset(preset: str, grid_hw: tuple[int, int]) -> None:
    model = make_model(preset).eval()
    size_px = model_preset(preset)["image_size_px"]
    with torch.inference_mode():
        out = model(random_raster(1, size_px), heads=("perception", "road_mask"))
    h, w = grid_hw
    assert out.waypoint_logits.shape == (1, N, h, w)
    assert out.box_logits.shape == (1, N, h, w)
    assert out.subpixel.shape == (1, N, 2)
    assert out.heading_rad.shape == (1, N)
    assert out.speed_mps.shape == (1, N)
    assert out.waypoints_px.shape == (1, N, 2)
    assert out.memory.shape == (1, h, w)
    assert out.perception_logits.shape == (1, N, h, w)
    assert out.road_mask_logits.shape == (1, h, w)
    assert out.stride * h == size_px[0]
    assert out.readout_cells.shape == (1, N)
    # inference reads the meta head at the arg-max cell
    assert torch.equal(out.readout_cells, out.waypoint_logits.flatten(2).argmax(-1))
    width_height_px = torch.tensor(size_px[::-1], dtype=out.waypoints_px.dtype)  # (col, row)
    assert ((out.waypoints_px >= 0) & (out.waypoints_px <= width_height_px)).all()


def test_training_heads_skipped_at_inference() -> None:
    model = make_model()
    calls = {"perception": 0, "road_mask": 0}
    model.perception_rnn.register_forward_hook(lambda *_: calls.__setitem__("perception", 1))
    model.road_mask_net.register_forward_hook(lambda *_: calls.__setitem__("road_mask", 1))
    out = model(random_raster(2, (64, 64)))
    assert out.perception_logits is None and out.road_mask_logits is None
    assert calls == {"perception": 0, "road_mask": 0}
    out = model(random_raster(2, (64, 64)), heads=("road_mask",))
    assert out.perception_logits is None and out.road_mask_logits is not None
    assert calls == {"perception": 0, "road_mask": 1}


def test_models_without_training_heads_refuse_them() -> None:
    model = make_model(with_perception=False, with_road_mask=False)
    assert model.perception_rnn is None and model.road_mask_net is None
    raster = random_raster(1, (64, 64))
    model(raster)
    with pytest.raises(ValueError, match="with_perception"):
        model(raster, heads=("perception",))
    with pytest.raises(ValueError, match="unknown heads"):
        model(raster, heads=("lidar",))


def test_raster_contract_is_checked() -> None:
    model = make_model()
    with pytest.raises(ValueError, match="does not match"):
        model(random_raster(1, (128, 128)))
    with pytest.raises(ValueError, match="does not match"):
        model(torch.zeros(1, 16, 64, 64, dtype=torch.uint8))
    with pytest.raises(ValueError, match="past_poses_channel"):
        ChauffeurNet(**model_preset("tiny"), in_channels=10)


def test_uint8_and_float_inputs_agree() -> None:
    model = make_model().eval()
    raster = random_raster(2, (64, 64))
    with torch.inference_mode():
        a = model(raster)
        b = model(raster.float() / 255.0)
    torch.testing.assert_close(a.waypoint_logits, b.waypoint_logits)


def test_channels_last_matches_contiguous() -> None:
    raster = random_raster(2, (64, 64))
    outs = []
    for channels_last in (True, False):
        model = make_model(channels_last=channels_last).eval()
        with torch.inference_mode():
            outs.append(model(raster, heads=("perception", "road_mask")))
    for field in ("waypoint_logits", "box_logits", "subpixel", "perception_logits"):
        torch.testing.assert_close(getattr(outs[0], field), getattr(outs[1], field))


def test_deterministic_given_seed() -> None:
    raster = random_raster(2, (64, 64))
    a = make_model(seed=3)(raster, heads=("perception",))
    b = make_model(seed=3)(raster, heads=("perception",))
    c = make_model(seed=4)(raster, heads=("perception",))
    assert torch.equal(a.waypoint_logits, b.waypoint_logits)
    assert torch.equal(a.perception_logits, b.perception_logits)
    assert not torch.equal(a.waypoint_logits, c.waypoint_logits)


def test_unknown_preset() -> None:
    with pytest.raises(KeyError, match="tiny"):
        model_preset("huge")


def test_bf16_autocast_keeps_regressions_in_fp32() -> None:
    model = make_model().eval()
    raster = random_raster(2, (64, 64))
    with torch.inference_mode(), torch.autocast("cpu", dtype=torch.bfloat16):
        out = model(raster)
    assert out.waypoint_logits.dtype == torch.bfloat16  # the convolutions did run in bf16
    for field in ("subpixel", "heading_rad", "speed_mps", "waypoints_px"):
        assert getattr(out, field).dtype == torch.float32, field


def test_channel_indices_are_found_by_the_rasterizers_names(tmp_path) -> None:
    from dataclasses import replace

    from chauffeurnet.model.chauffeurnet import raster_channels
    from chauffeurnet.training.checkpoint import load_checkpoint, save_checkpoint
    from chauffeurnet.training.loop import check_channels, load_inference_model
    from rasterizer.frame import RasterConfig
    from rasterizer.rasterizer import Rasterizer

    rasterizer = Rasterizer(RasterConfig.cpu())
    channels = raster_channels(rasterizer.channel_names)
    assert channels == {"in_channels": rasterizer.num_channels,
                        "past_poses_channel": rasterizer.channel_index("past_poses"),
                        "current_objects_channel": rasterizer.channel_index("objects_t-0.0"),
                        "agent_box_channel": rasterizer.channel_index("agent_box")}
    model = ChauffeurNet(**model_preset("tiny"))
    assert {name: getattr(model, name) for name in channels} == channels
    check_channels(model, RasterConfig.tiny(), "tiny")
    # a longer scene history moves the agent box, objects and past poses
    longer = replace(RasterConfig.tiny(), t_scene_s=1.6)
    with pytest.raises(ValueError, match="reads raster channels"):
        check_channels(model, longer, "longer")
    from pathlib import Path

    state = load_checkpoint(Path(__file__).resolve().parents[1] / "models" / "chauffeurnet.pt")
    state["raster"] = {**state["raster"], "t_scene_s": 1.6}
    save_checkpoint(tmp_path / "longer.pt", state)
    with pytest.raises(ValueError, match=r"longer\.pt: the model reads raster channels"):
        load_inference_model(tmp_path / "longer.pt")
