"""Damaged and invalid episode files: every failure to read one is an EpisodeFormatError naming
the file, and no NaN or infinity where a value is valid is written or read."""

from __future__ import annotations

import struct
import zipfile

import numpy as np
import pytest

from chauffeurnet.data.collection import EpisodeJob, run_expert_episode
from chauffeurnet.data.dataset import EpisodeDataset, SampleConfig
from chauffeurnet.data.episode import Episode, EpisodeFormatError
from rasterizer.frame import RasterConfig
from tests.helpers import driving_episode

ARRAYS = ("times_s", "ego", "controls", "agent_ids", "agents", "agents_valid", "light_states",
          "crashed", "offroad", "red_light_violation", "route_m")


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """The bytes of a short expert episode as collection saves it, and the episode it loads to."""
    episode = run_expert_episode(EpisodeJob("nudge", 1000, {}, max_steps=15))
    path = episode.save(tmp_path_factory.mktemp("recorded") / "nudge_001000.npz")
    return path.read_bytes(), Episode.load(path)


def assert_same(a: Episode, b: Episode) -> None:
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert (a.scenario, a.seed, a.dt_s, a.config, a.agent_kinds) == (
        b.scenario, b.seed, b.dt_s, b.config, b.agent_kinds)
    assert a.map.map_id == b.map.map_id and len(a.map.lanes) == len(b.map.lanes)
    for x, y in zip(a.map.lanes, b.map.lanes, strict=True):
        assert (x.lane_id, x.left_line, x.right_line, x.width_m) == (
            y.lane_id, y.left_line, y.right_line, y.width_m)
        np.testing.assert_array_equal(x.centre_m, y.centre_m)


def damaged_loads_alike_or_is_named(path, data: bytes, original: Episode) -> str:
    """Write ``data`` to ``path`` and load it: the same episode, or an error naming the file."""
    path.write_bytes(data)
    try:
        loaded = Episode.load(path)
    except EpisodeFormatError as e:
        assert str(path) in str(e)
        return "error"
    assert_same(loaded, original)
    return "same"


def fuzz(recorded, tmp_path, flips: int, cuts: int, seed: int) -> dict[str, int]:
    data, original = recorded
    rng = np.random.default_rng(seed)
    path = tmp_path / "damaged.npz"
    seen = {"same": 0, "error": 0}
    for _ in range(flips):
        damaged = bytearray(data)
        damaged[rng.integers(len(data))] ^= int(rng.integers(1, 256))
        seen[damaged_loads_alike_or_is_named(path, bytes(damaged), original)] += 1
    for cut in rng.integers(0, len(data), cuts):
        seen[damaged_loads_alike_or_is_named(path, data[:cut], original)] += 1
    return seen


def test_single_byte_flips_and_truncations_load_alike_or_name_the_file(recorded, tmp_path):
    seen = fuzz(recorded, tmp_path, flips=400, cuts=100, seed=0)
    assert seen["error"] > 300  # most bytes are compressed data, guarded by its CRC


@pytest.mark.slow
def test_many_more_single_byte_flips(recorded, tmp_path):
    fuzz(recorded, tmp_path, flips=5000, cuts=500, seed=1)


def member_offsets(path) -> dict[str, tuple[int, int]]:
    """Per member: (offset of its central directory entry, offset of its compressed data)."""
    data = path.read_bytes()
    with zipfile.ZipFile(path) as archive:
        infos = archive.infolist()
    data_at = {}
    for info in infos:
        name_length, extra_length = struct.unpack_from("<HH", data, info.header_offset + 26)
        data_at[info.filename] = info.header_offset + 30 + name_length + extra_length
    entry = data_at[infos[-1].filename] + infos[-1].compress_size  # the central directory
    offsets = {}
    for info in infos:
        assert data[entry:entry + 4] == b"PK\x01\x02"
        offsets[info.filename] = (entry, data_at[info.filename])
        entry += 46 + sum(struct.unpack_from("<HHH", data, entry + 28))
    return offsets


def test_an_unknown_compression_method_names_the_file_and_field(tmp_path):
    path = driving_episode(frames=20).save(tmp_path / "ep.npz")
    entry, _ = member_offsets(path)["ego.npy"]
    data = bytearray(path.read_bytes())
    data[entry + 10] = 99  # the central directory's compression method of ego.npy
    path.write_bytes(bytes(data))
    with pytest.raises(EpisodeFormatError, match=r"ep\.npz: field 'ego': .*compression method"):
        Episode.load(path)


def test_a_broken_deflate_stream_names_the_file_and_field(tmp_path):
    path = driving_episode(frames=20).save(tmp_path / "ep.npz")
    _, start = member_offsets(path)["agents.npy"]
    data = bytearray(path.read_bytes())
    data[start] = 0xFF  # a deflate block of the reserved type 3: zlib's "invalid block type"
    path.write_bytes(bytes(data))
    with pytest.raises(EpisodeFormatError, match=r"ep\.npz: field 'agents': .*error"):
        Episode.load(path)


def rewrite(path, **changes) -> None:
    """Change arrays of a saved episode behind Episode.save's back."""
    with np.load(path) as z:
        data = {k: z[k] for k in z.files}
    data.update(changes)
    np.savez_compressed(path, **data)


def test_nan_in_a_valid_agent_slot_is_neither_saved_nor_loaded(tmp_path):
    episode = driving_episode(frames=20)
    path = episode.save(tmp_path / "ep.npz")
    # agent 11 appears at frame 10: the NaN of its absent slot before is no error
    assert np.isnan(Episode.load(path).agents[:10, 2]).all()
    agents = episode.agents.copy()
    assert episode.agents_valid[13, 2]
    agents[13, 2, 1] = np.nan  # slot 2 (agent 11), y_m, at frame 13
    rewrite(path, agents=agents)
    with pytest.raises(EpisodeFormatError,
                       match=r"ep\.npz: field 'agents': frame 13, slot 2 \(agent id 11\), y_m"):
        Episode.load(path)
    episode._agents[13, 2, 1] = np.inf
    with pytest.raises(EpisodeFormatError, match=r"new\.npz: cannot be saved: field 'agents': "
                                                 r"frame 13, slot 2"):
        episode.save(tmp_path / "new.npz")
    assert not (tmp_path / "new.npz").exists()


@pytest.mark.parametrize("field,index,named", [
    ("ego", (4, 3), r"field 'ego': frame 4, speed_mps"),
    ("route_m", (1, 0), r"field 'route_m': point 1"),
    ("lane_points", (23, 2), r"field 'lane_points': lane 'a->b:1', point 2"),
    ("light_positions_m", (0, 1), r"field 'light_positions_m': light 0"),
    ("times_s", (7,), r"field 'times_s': frame 7"),
])
def test_nan_in_the_ego_map_route_or_times_names_where(tmp_path, field, index, named):
    path = driving_episode(frames=20).save(tmp_path / "ep.npz")
    with np.load(path) as z:
        values = z[field].copy()
    values[index] = np.nan
    rewrite(path, **{field: values})
    with pytest.raises(EpisodeFormatError, match=rf"ep\.npz: {named}"):
        Episode.load(path)


def test_a_map_with_nan_is_not_saved(tmp_path):
    episode = driving_episode(frames=5)
    episode.map.lanes[0].centre_m[3, 0] = np.nan
    with pytest.raises(EpisodeFormatError, match=r"field 'lane_points': lane 'a->b:0', point 3"):
        episode.save(tmp_path / "ep.npz")


def test_a_sample_that_cannot_be_drawn_names_its_episode_file_and_frame(tmp_path):
    path = driving_episode(frames=40).save(tmp_path / "ep.npz")
    dataset = EpisodeDataset([path], RasterConfig.tiny(), SampleConfig(perturb_prob=0.0))
    dataset._episodes[0]._agents[15, 1, 0] = np.nan  # as a bug in augmentation would leave it
    with pytest.raises(ValueError, match=rf"{path} frame 12 \(sample 12\): agent slot 1 at "
                                         r"future step 3 has NaN"):
        dataset[12]
