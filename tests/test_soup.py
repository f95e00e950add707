"""Model soups: the mean of fine-tuned planners' weights, refused for planners that do not match."""

from pathlib import Path

import pytest
import torch

from chauffeurnet.training.checkpoint import load_checkpoint, save_checkpoint
from chauffeurnet.training.loop import load_inference_model
from chauffeurnet.training.soup import make_soup

REPO = Path(__file__).resolve().parents[1]
CONFIG = {"model": {"preset": "tiny"}, "raster": {"preset": "tiny"},
          "evaluation": {"controller": {"lookahead_time_s": 0.6}}}


def planner(path: Path, weight: list[float], steps: int = 3, config: dict = CONFIG,
            shape: tuple[int, ...] = (2,)) -> Path:
    model = {"conv.weight": torch.tensor(weight).reshape(shape),
             "bn.num_batches_tracked": torch.tensor(steps)}
    return save_checkpoint(path, {"model": model, "config": config, "step": steps,
                                  "raster": {"height_px": 8}})


def test_the_soup_is_the_mean_of_the_weights_with_the_first_config(tmp_path):
    a = planner(tmp_path / "a.pt", [1.0, 2.0], steps=3)
    b = planner(tmp_path / "b.pt", [3.0, 6.0], steps=5)
    soup = load_checkpoint(make_soup([a, b], tmp_path / "soup.pt"))
    assert torch.equal(soup["model"]["conv.weight"], torch.tensor([2.0, 4.0]))
    assert soup["model"]["conv.weight"].dtype == torch.float32
    assert int(soup["model"]["bn.num_batches_tracked"]) == 5
    assert soup["config"] == CONFIG and soup["raster"] == {"height_px": 8}
    assert soup["soup_of"] == [str(a), str(b)]


def test_planners_that_do_not_match_are_refused_naming_the_file(tmp_path):
    a = planner(tmp_path / "a.pt", [1.0, 2.0])
    wide = planner(tmp_path / "wide.pt", [1.0, 2.0, 3.0, 4.0], shape=(2, 2))
    other_settings = planner(tmp_path / "tuned.pt", [1.0, 2.0],
                             config={**CONFIG, "evaluation": {}})
    other_model = planner(tmp_path / "paper.pt", [1.0, 2.0],
                          config={**CONFIG, "model": {"preset": "paper"}})
    for odd, words in ((wide, "shape"), (other_settings, "evaluation settings"),
                       (other_model, "'model'")):
        with pytest.raises(ValueError, match=f"{odd.name}.*{words}"):
            make_soup([a, odd], tmp_path / "soup.pt")
    with pytest.raises(ValueError, match="at least two"):
        make_soup([a], tmp_path / "soup.pt")
    assert not (tmp_path / "soup.pt").exists()


def test_a_soup_of_a_committed_planner_with_itself_plans_like_it(tmp_path):
    demo = REPO / "models/chauffeurnet.pt"
    soup_path = make_soup([demo, demo], tmp_path / "soup.pt")
    model, state = load_inference_model(soup_path)
    original, original_state = load_inference_model(demo)
    for (name, mine), theirs in zip(model.state_dict().items(), original.state_dict().values(),
                                    strict=True):
        assert torch.equal(mine, theirs), name
    assert state["config"] == original_state["config"]
