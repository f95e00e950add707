from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from chauffeurnet.data.episode import Episode, EpisodeFormatError
from tests.helpers import driving_episode


def test_round_trip_keeps_every_field(tmp_path):
    episode = driving_episode()
    loaded = Episode.load(episode.save(tmp_path / "ep.npz"))
    assert len(loaded) == len(episode)
    for name in ("times_s", "ego", "controls", "agents", "agents_valid", "light_states",
                 "crashed", "offroad", "red_light_violation", "agent_ids"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(episode, name), err_msg=name)
    assert loaded.agent_kinds == episode.agent_kinds
    assert (loaded.scenario, loaded.seed, loaded.dt_s) == ("test", 0, 0.2)
    assert loaded.map.map_id == episode.map.map_id
    for a, b in zip(loaded.map.lanes, episode.map.lanes, strict=True):
        assert (a.lane_id, a.left_line, a.right_line, a.width_m, a.speed_limit_mps) == (
            b.lane_id, b.left_line, b.right_line, b.width_m, b.speed_limit_mps)
        np.testing.assert_array_equal(a.left_boundary_m, b.left_boundary_m)
    assert loaded.map.lights[0].controlled_lane_ids == ("a->b:0",)
    np.testing.assert_array_equal(loaded.map.stop_lines[0].points_m,
                                  episode.map.stop_lines[0].points_m)


def test_a_slice_keeps_frames_slots_and_where_samples_start(tmp_path):
    episode = driving_episode(frames=30)
    episode.sample_from_frame = 12
    part = Episode.load(episode.sliced(10, 25).save(tmp_path / "part.npz"))
    assert len(part) == 15 and part.sample_from_frame == 2
    np.testing.assert_array_equal(part.ego, episode.ego[10:25])
    np.testing.assert_array_equal(part.agents, episode.agents[10:25])
    np.testing.assert_array_equal(part.agent_ids, episode.agent_ids)
    np.testing.assert_array_equal(part.scene(5, 8.0, 1.0, 4).future_poses,
                                  episode.scene(15, 8.0, 1.0, 4).future_poses)
    with pytest.raises(ValueError, match="30 frames"):
        episode.sliced(30)


def test_save_leaves_no_temporary_file(tmp_path):
    driving_episode().save(tmp_path / "ep.npz")
    assert [p.name for p in tmp_path.iterdir()] == ["ep.npz"]


def test_agents_keep_their_slot_and_new_ones_get_one():
    episode = driving_episode(frames=10)
    assert list(episode.agent_ids) == [7, 9, 11]
    assert episode.agents_valid[:5, 2].sum() == 0 and episode.agents_valid[5:, 2].all()
    np.testing.assert_allclose(episode.agents[3, 1, 0], 40 + 9 * 0.6)


@pytest.mark.parametrize("cut", [100, 2000])
def test_truncated_file_names_the_file(tmp_path, cut):
    path = driving_episode().save(tmp_path / "ep.npz")
    path.write_bytes(path.read_bytes()[:cut])
    with pytest.raises(EpisodeFormatError, match=r"ep\.npz"):
        Episode.load(path)


def _rewrite(path, **changes):
    with np.load(path) as z:
        data = {k: z[k] for k in z.files}
    data.update(changes)
    np.savez_compressed(path, **data)


def test_wrong_version_is_named(tmp_path):
    path = driving_episode().save(tmp_path / "ep.npz")
    with np.load(path) as z:
        header = json.loads(z["header"].tobytes())
    header["format_version"] = 99
    _rewrite(path, header=np.frombuffer(json.dumps(header).encode(), np.uint8))
    with pytest.raises(EpisodeFormatError, match=r"ep\.npz.*format_version.*99"):
        Episode.load(path)


def test_inconsistent_field_is_named(tmp_path):
    path = driving_episode().save(tmp_path / "ep.npz")
    _rewrite(path, ego=np.zeros((3, 6)))
    with pytest.raises(EpisodeFormatError, match=r"field 'ego'"):
        Episode.load(path)


def test_not_a_zip_is_a_format_error(tmp_path):
    path = tmp_path / "ep.npz"
    path.write_text("hello")
    with pytest.raises(EpisodeFormatError, match=r"ep\.npz"):
        Episode.load(path)
    assert not zipfile.is_zipfile(path)


def test_scene_slices_history_and_future():
    episode = driving_episode(frames=80)
    scene = episode.scene(50)
    assert scene.past_poses.shape == (41, 3)  # 8 s at 0.2 s, plus the present
    np.testing.assert_allclose(scene.past_poses[-1], scene.ego_pose)
    np.testing.assert_allclose(scene.past_poses[0, 0], 10 * 0.2 * 10)  # frame 10
    assert scene.agents.shape[:2] == (5, 3)  # t-0.8 .. t, three road users in the window
    assert scene.light_states.shape == (5, 1)
    assert scene.future_poses.shape == (10, 4)
    np.testing.assert_allclose(scene.future_poses[0, 0], 10 * 0.2 * 51)


def test_scene_at_the_start_and_end():
    episode = driving_episode(frames=30)
    first = episode.scene(0)
    assert first.past_poses.shape == (1, 3)
    assert not first.agents_valid[:4].any() and first.agents_valid[4].all()
    last = episode.scene(-1)
    assert last.future_poses.shape == (0, 4)
    np.testing.assert_allclose(last.ego_pose, episode.ego[-1, :3])
    with pytest.raises(IndexError):
        episode.scene(30)
