"""Episode logs: the static map, the route and 5 Hz frames of vector data, saved compressed.

Every coordinate is in the world frame of ``rasterizer.scene`` (right-handed, metres, radians).
The same class serves recorded data and live closed-loop rollouts: ``append`` grows it frame by
frame and ``scene(i)`` slices the history and future the rasterizer needs.
"""

from __future__ import annotations

import copy
import io
import json
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from chauffeurnet.atomic import atomic_path
from rasterizer.scene import Lane, LineKind, MapData, Scene, StopLine, TrafficLight

FORMAT_VERSION = 1
EGO_FIELDS = ("x_m", "y_m", "heading_rad", "speed_mps", "length_m", "width_m")
AGENT_FIELDS = EGO_FIELDS
CONTROL_FIELDS = ("steering_rad", "acceleration_mps2")


class EpisodeFormatError(ValueError):
    """An episode file is unreadable, truncated, of another version or inconsistent, or an
    episode holds values that no file may (NaN or infinite where valid); the message names the
    file and, where known, the field."""


@dataclass
class Frame:
    """The state of one moment, as the Recorder reads it from the simulator."""

    time_s: float
    ego: np.ndarray  # [6] EGO_FIELDS, world
    controls: np.ndarray  # [2] CONTROL_FIELDS last applied to the ego (NaN when none yet)
    agent_ids: np.ndarray  # [K] int64, stable across frames
    agent_kinds: list[str]  # [K] e.g. "car", "truck", "parked"
    agents: np.ndarray  # [K, 6] AGENT_FIELDS, world
    light_states: np.ndarray  # [L] uint8 LightState, one per map light
    crashed: bool = False
    offroad: bool = False
    red_light_violation: bool = False


@dataclass
class Episode:
    """A growing log. Public arrays are views of the frames recorded so far (F of them)."""

    map: MapData
    route_m: np.ndarray  # [R, 2] world
    dt_s: float = 0.2
    scenario: str = ""
    seed: int = 0
    config: dict[str, Any] = field(default_factory=dict)
    # Frames before this one are history only, never training samples: in an aggregated
    # episode (chauffeurnet.data.aggregation) the planner drove them, so their futures are not
    # the expert's.
    sample_from_frame: int = 0

    def __post_init__(self) -> None:
        self._n = 0
        self._capacity = 0
        self._slot_of_id: dict[int, int] = {}
        self.agent_ids = np.zeros(0, np.int64)  # [A]
        self.agent_kinds: list[str] = []  # [A]
        self._times = np.zeros(0)
        self._ego = np.zeros((0, 6))
        self._controls = np.zeros((0, 2))
        self._agents = np.zeros((0, 0, 6))
        self._agents_valid = np.zeros((0, 0), bool)
        self._lights = np.zeros((0, len(self.map.lights)), np.uint8)
        self._flags = np.zeros((0, 3), bool)

    # ---- growing -------------------------------------------------------------------------
    def append(self, frame: Frame) -> None:
        """Add one frame; new road users get a new slot, known ones keep theirs."""
        if len(frame.light_states) != len(self.map.lights):
            raise ValueError(
                f"frame has {len(frame.light_states)} light states, map has {len(self.map.lights)}"
            )
        slots = np.empty(len(frame.agent_ids), np.int64)
        for k, (agent_id, kind) in enumerate(zip(frame.agent_ids, frame.agent_kinds, strict=True)):
            slot = self._slot_of_id.get(int(agent_id))
            if slot is None:
                slot = len(self._slot_of_id)
                self._slot_of_id[int(agent_id)] = slot
                self.agent_ids = np.append(self.agent_ids, int(agent_id))
                self.agent_kinds.append(kind)
            slots[k] = slot
        self._reserve(self._n + 1, len(self._slot_of_id))
        i = self._n
        self._times[i] = frame.time_s
        self._ego[i] = frame.ego
        self._controls[i] = frame.controls
        self._agents[i] = np.nan
        self._agents_valid[i] = False
        if len(slots):
            self._agents[i, slots] = frame.agents
            self._agents_valid[i, slots] = True
        self._lights[i] = frame.light_states
        self._flags[i] = (frame.crashed, frame.offroad, frame.red_light_violation)
        self._n += 1

    def _reserve(self, frames: int, agents: int) -> None:
        grow_frames = frames > self._capacity
        grow_agents = agents > self._agents.shape[1]
        if not (grow_frames or grow_agents):
            return
        capacity = max(frames, 2 * self._capacity, 64) if grow_frames else self._capacity
        width = max(agents, 2 * self._agents.shape[1]) if grow_agents else self._agents.shape[1]

        def grown(array: np.ndarray, fill: Any, agent_axis: bool = False) -> np.ndarray:
            rest = array.shape[2:] if agent_axis else array.shape[1:]
            shape = (capacity, width, *rest) if agent_axis else (capacity, *rest)
            out = np.full(shape, fill, array.dtype)
            out[tuple(slice(0, s) for s in array.shape)] = array
            return out

        self._times = grown(self._times, np.nan)
        self._ego = grown(self._ego, np.nan)
        self._controls = grown(self._controls, np.nan)
        self._agents = grown(self._agents, np.nan, agent_axis=True)
        self._agents_valid = grown(self._agents_valid, False, agent_axis=True)
        self._lights = grown(self._lights, 0)
        self._flags = grown(self._flags, False)
        self._capacity = capacity

    def sliced(self, start: int, stop: int | None = None) -> Episode:
        """A copy of frames ``start`` .. ``stop - 1`` (to the last when None), with the map,
        route and agent slots kept (``sample_from_frame`` counted from ``start``)."""
        stop = self._n if stop is None else min(stop, self._n)
        if not 0 <= start < stop:
            raise ValueError(f"sliced({start}, {stop}): the episode has {self._n} frames")
        out = Episode(self.map, self.route_m.copy(), self.dt_s, self.scenario, self.seed,
                      copy.deepcopy(self.config), max(self.sample_from_frame - start, 0))
        width = len(self.agent_ids)
        out._n = out._capacity = stop - start
        out._slot_of_id = dict(self._slot_of_id)
        out.agent_ids, out.agent_kinds = self.agent_ids.copy(), list(self.agent_kinds)
        out._times = self._times[start:stop].copy()
        out._ego = self._ego[start:stop].copy()
        out._controls = self._controls[start:stop].copy()
        out._agents = self._agents[start:stop, :width].copy()
        out._agents_valid = self._agents_valid[start:stop, :width].copy()
        out._lights = self._lights[start:stop].copy()
        out._flags = self._flags[start:stop].copy()
        return out

    # ---- views ---------------------------------------------------------------------------
    def __len__(self) -> int:
        return self._n

    @property
    def times_s(self) -> np.ndarray:  # [F]
        return self._times[: self._n]

    @property
    def ego(self) -> np.ndarray:  # [F, 6] EGO_FIELDS
        return self._ego[: self._n]

    @property
    def controls(self) -> np.ndarray:  # [F, 2] CONTROL_FIELDS
        return self._controls[: self._n]

    @property
    def agents(self) -> np.ndarray:  # [F, A, 6] AGENT_FIELDS, NaN where absent
        return self._agents[: self._n, : len(self.agent_ids)]

    @property
    def agents_valid(self) -> np.ndarray:  # [F, A]
        return self._agents_valid[: self._n, : len(self.agent_ids)]

    @property
    def light_states(self) -> np.ndarray:  # [F, L] uint8 LightState
        return self._lights[: self._n]

    @property
    def crashed(self) -> np.ndarray:  # [F] bool
        return self._flags[: self._n, 0]

    @property
    def offroad(self) -> np.ndarray:  # [F] bool
        return self._flags[: self._n, 1]

    @property
    def red_light_violation(self) -> np.ndarray:  # [F] bool
        return self._flags[: self._n, 2]

    # ---- slicing for the rasterizer ------------------------------------------------------
    def scene(
        self,
        i: int,
        t_pose_s: float = 8.0,
        t_scene_s: float = 1.0,
        future_steps: int = 10,
    ) -> Scene:
        """The Scene at frame ``i`` (negative counts from the end).

        Past poses cover ``t_pose_s`` (fewer at the start of the log); lights and agents cover
        ``round(t_scene_s / dt_s)`` frames ending at i (5 frames, t-0.8 s .. t, for the paper's
        1.0 s), with frames before the log's start marked invalid; the future holds up to
        ``future_steps`` frames after i (fewer near the end: callers that need all of them check).
        """
        n = self._n
        if not -n <= i < n:
            raise IndexError(f"frame {i} out of range for an episode of {n} frames")
        i = i % n
        pose_steps = round(t_pose_s / self.dt_s)
        scene_frames = max(1, round(t_scene_s / self.dt_s))
        ego = self.ego
        past = ego[max(0, i - pose_steps) : i + 1, :3]

        hist_idx = np.arange(i - scene_frames + 1, i + 1)  # may start before frame 0
        hist_ok = hist_idx >= 0
        clipped = np.clip(hist_idx, 0, None)
        fut_idx = np.arange(i + 1, min(n, i + 1 + future_steps))

        agents, valid = self.agents, self.agents_valid
        window_valid = valid[clipped] & hist_ok[:, None]  # [T, A]
        fut_valid = valid[fut_idx]  # [N, A]
        slots = np.flatnonzero(window_valid.any(0) | fut_valid.any(0))
        columns = [0, 1, 2, 4, 5]  # x, y, heading, length, width
        hist_agents = agents[clipped][:, slots][..., columns]
        fut_agents = agents[fut_idx][:, slots][..., columns]
        lights = self.light_states[clipped]
        return Scene(
            map=self.map,
            ego_pose=ego[i, :3].copy(),
            ego_speed_mps=float(ego[i, 3]),
            ego_length_m=float(ego[i, 4]),
            ego_width_m=float(ego[i, 5]),
            past_poses=past.copy(),
            route_m=self.route_m,
            light_states=lights.copy(),
            agents=np.where(window_valid[:, slots, None], hist_agents, 0.0),
            agents_valid=window_valid[:, slots],
            future_poses=ego[fut_idx, :4].copy(),
            future_agents=np.where(fut_valid[:, slots, None], fut_agents, 0.0),
            future_agents_valid=fut_valid[:, slots],
            dt_s=self.dt_s,
        )

    # ---- files ---------------------------------------------------------------------------
    def save(self, path: str | os.PathLike) -> Path:
        """Write a compressed ``.npz``; the file appears only once complete (temp + rename).
        An episode with a NaN or infinite value where it is valid is refused, naming the field,
        frame and slot: saved, it would stop training at the sample that reads it."""
        path = Path(path)
        arrays = _map_arrays(self.map)
        arrays.update(
            route_m=np.asarray(self.route_m, np.float64).reshape(-1, 2),
            times_s=self.times_s,
            ego=self.ego,
            controls=self.controls,
            agent_ids=self.agent_ids,
            agents=self.agents,
            agents_valid=self.agents_valid,
            light_states=self.light_states,
            flags=self._flags[: self._n],
        )
        bad = _first_nonfinite(arrays, [lane.lane_id for lane in self.map.lanes])
        if bad is not None:
            raise EpisodeFormatError(f"{path}: cannot be saved: {bad}")
        path.parent.mkdir(parents=True, exist_ok=True)
        header = {
            "format_version": FORMAT_VERSION,
            "scenario": self.scenario,
            "seed": int(self.seed),
            "dt_s": float(self.dt_s),
            "config": self.config,
            "sample_from_frame": int(self.sample_from_frame),
            "agent_kinds": self.agent_kinds,
            **_map_header(self.map),
        }
        buffer = io.BytesIO()
        header_bytes = np.frombuffer(json.dumps(header).encode(), np.uint8)
        np.savez_compressed(buffer, header=header_bytes, **arrays)
        with atomic_path(path) as tmp, tmp.open("wb") as f:
            f.write(buffer.getvalue())
            f.flush()
            os.fsync(f.fileno())
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> Episode:
        """Read and validate a saved episode; errors name the file and the bad field."""
        path = Path(path)
        return _from_arrays(path, _read_arrays(path))


# ---- serialisation helpers ---------------------------------------------------------------
def _read_arrays(path: Path) -> dict[str, np.ndarray]:
    """The arrays of an ``.npz``, each member read whole: only a whole read checks the member's
    CRC, so a damaged byte is an error here rather than wrong values later. Whatever fails to
    read (zip structure, zlib stream, CRC, npy header) is an EpisodeFormatError naming the file,
    and the member once known; a missing file stays a FileNotFoundError."""
    try:
        archive = zipfile.ZipFile(path)
    except FileNotFoundError:
        raise
    except Exception as e:  # BadZipFile, OSError, struct and size errors of a damaged directory
        raise EpisodeFormatError(
            f"{path}: not a readable episode file ({type(e).__name__}: {e})") from e
    data: dict[str, np.ndarray] = {}
    with archive:
        for info in archive.infolist():
            name = info.filename.removesuffix(".npy")
            try:
                raw = archive.read(info)
                data[name] = np.lib.format.read_array(io.BytesIO(raw), allow_pickle=False)
            except Exception as e:  # zlib.error, BadZipFile (CRC), NotImplementedError, ...
                raise EpisodeFormatError(
                    f"{path}: field '{name}': unreadable ({type(e).__name__}: {e})") from e
    return data


def _map_header(m: MapData) -> dict[str, Any]:
    return {
        "map_id": m.map_id,
        "lane_ids": [lane.lane_id for lane in m.lanes],
        "lane_lines": [[int(lane.left_line), int(lane.right_line)] for lane in m.lanes],
        "stop_line_lane_ids": [s.lane_id for s in m.stop_lines],
        "light_ids": [light.light_id for light in m.lights],
        "light_lanes": [list(light.controlled_lane_ids) for light in m.lights],
    }


def _map_arrays(m: MapData) -> dict[str, np.ndarray]:
    counts = [len(lane.centre_m) for lane in m.lanes]
    points = [np.concatenate([ln.centre_m, ln.left_boundary_m, ln.right_boundary_m], 1)
              for ln in m.lanes]
    return {
        "lane_points": np.concatenate(points, 0) if points else np.zeros((0, 6)),  # [sum P, 6]
        "lane_offsets": np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),  # [L+1]
        "lane_width_m": np.array([lane.width_m for lane in m.lanes], np.float64),
        "lane_speed_limit_mps": np.array([lane.speed_limit_mps for lane in m.lanes], np.float64),
        "stop_lines_m": np.array([s.points_m for s in m.stop_lines], np.float64).reshape(-1, 2, 2),
        "light_positions_m": np.array([x.position_m for x in m.lights], np.float64).reshape(-1, 2),
    }


_REQUIRED = {
    "header": 1,
    "lane_points": 2,
    "lane_offsets": 1,
    "lane_width_m": 1,
    "lane_speed_limit_mps": 1,
    "stop_lines_m": 3,
    "light_positions_m": 2,
    "route_m": 2,
    "times_s": 1,
    "ego": 2,
    "controls": 2,
    "agent_ids": 1,
    "agents": 3,
    "agents_valid": 2,
    "light_states": 2,
    "flags": 2,
}


def _from_arrays(path: Path, data: dict[str, np.ndarray]) -> Episode:
    def fail(field_name: str, why: str) -> EpisodeFormatError:
        return EpisodeFormatError(f"{path}: field '{field_name}': {why}")

    for name, ndim in _REQUIRED.items():
        if name not in data:
            raise fail(name, "missing")
        if data[name].ndim != ndim:
            raise fail(name, f"expected {ndim} dimensions, found shape {data[name].shape}")
        if data[name].dtype.kind not in "biuf":
            raise fail(name, f"expected numbers, found dtype {data[name].dtype}")
    try:
        header = json.loads(data["header"].tobytes().decode())
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise fail("header", f"not valid JSON ({e})") from e
    if not isinstance(header, dict):
        raise fail("header", f"expected a JSON object, found {type(header).__name__}")
    version = header.get("format_version")
    if version != FORMAT_VERSION:
        raise fail("format_version", f"version {version!r}, this code reads {FORMAT_VERSION}")
    for key in ("map_id", "lane_ids", "lane_lines", "stop_line_lane_ids", "light_ids",
                "light_lanes", "agent_kinds", "dt_s"):
        if key not in header:
            raise fail(f"header.{key}", "missing")
    for key in ("lane_ids", "lane_lines", "stop_line_lane_ids", "light_ids", "light_lanes",
                "agent_kinds"):
        if not isinstance(header[key], list):
            raise fail(f"header.{key}", f"expected a list, found {header[key]!r:.60}")

    n_lanes = len(header["lane_ids"])
    for name in ("lane_width_m", "lane_speed_limit_mps"):
        if len(data[name]) != n_lanes:
            raise fail(name, f"{len(data[name])} values for {n_lanes} lanes")
    offsets = data["lane_offsets"]
    if len(offsets) != n_lanes + 1 or offsets[0] != 0 or np.any(np.diff(offsets) < 0) or \
            offsets[-1] != len(data["lane_points"]):
        raise fail("lane_offsets", f"inconsistent with {n_lanes} lanes and "
                   f"{len(data['lane_points'])} lane points")
    if data["lane_points"].shape[1] != 6:
        raise fail("lane_points", f"expected 6 columns, found shape {data['lane_points'].shape}")
    try:
        lanes = []
        for k, lane_id in enumerate(header["lane_ids"]):
            pts = data["lane_points"][offsets[k] : offsets[k + 1]]
            left, right = header["lane_lines"][k]
            lanes.append(Lane(lane_id, pts[:, 0:2], pts[:, 2:4], pts[:, 4:6], LineKind(left),
                              LineKind(right), float(data["lane_width_m"][k]),
                              float(data["lane_speed_limit_mps"][k])))
        stops = tuple(StopLine(lid, pts) for lid, pts in
                      zip(header["stop_line_lane_ids"], data["stop_lines_m"], strict=True))
        lights = tuple(TrafficLight(lid, pos, tuple(lanes_)) for lid, pos, lanes_ in
                       zip(header["light_ids"], data["light_positions_m"],
                           header["light_lanes"], strict=True))
        the_map = MapData(header["map_id"], tuple(lanes), stops, lights)
    except (TypeError, ValueError, IndexError) as e:  # lists of other lengths or kinds
        raise fail("map", f"lanes, stop lines and lights disagree ({type(e).__name__}: {e})") \
            from e

    n = len(data["times_s"])
    n_agents = len(data["agent_ids"])
    expected = {
        "ego": (n, 6),
        "controls": (n, 2),
        "agents": (n, n_agents, 6),
        "agents_valid": (n, n_agents),
        "light_states": (n, len(lights)),
        "flags": (n, 3),
    }
    for name, shape in expected.items():
        if data[name].shape != shape:
            raise fail(name, f"expected shape {shape}, found {data[name].shape}")
    if len(header["agent_kinds"]) != n_agents:
        raise fail("header.agent_kinds",
                   f"{len(header['agent_kinds'])} kinds for {n_agents} agents")
    if data["route_m"].shape[1] != 2:
        raise fail("route_m", f"expected [R, 2], found shape {data['route_m'].shape}")
    bad = _first_nonfinite(data, list(header["lane_ids"]))
    if bad is not None:
        raise EpisodeFormatError(f"{path}: {bad}")
    if np.any(np.diff(data["times_s"]) <= 0):
        raise fail("times_s", "not strictly increasing")
    try:
        episode = Episode(the_map, data["route_m"], float(header["dt_s"]),
                          str(header.get("scenario", "")), int(header.get("seed", 0)),
                          dict(header.get("config", {})),
                          int(header.get("sample_from_frame", 0)))
    except (TypeError, ValueError) as e:
        raise fail("header", f"dt_s, scenario, seed or config of the wrong kind ({e})") from e
    if not 0 <= episode.sample_from_frame <= n:
        raise fail("header.sample_from_frame",
                   f"{episode.sample_from_frame} outside the episode's {n} frames")
    episode._n = episode._capacity = n
    episode._slot_of_id = {int(a): k for k, a in enumerate(data["agent_ids"])}
    episode.agent_ids = data["agent_ids"].astype(np.int64)
    episode.agent_kinds = list(header["agent_kinds"])
    episode._times = data["times_s"].astype(np.float64)
    episode._ego = data["ego"].astype(np.float64)
    episode._controls = data["controls"].astype(np.float64)
    episode._agents = data["agents"].astype(np.float64)
    episode._agents_valid = data["agents_valid"].astype(bool)
    episode._lights = data["light_states"].astype(np.uint8)
    episode._flags = data["flags"].astype(bool)
    return episode


def _first_nonfinite(arrays: dict[str, np.ndarray], lane_ids: list[str]) -> str | None:
    """Where the first NaN or infinity lies among the values an episode holds as valid (the
    times, the ego, valid agent slots, the map's geometry and the route), or None. Absent agent
    slots are NaN by design, controls are NaN before the first one and a lane without a known
    limit has a NaN speed limit: those are not checked."""

    def first(values: np.ndarray) -> tuple[int, ...] | None:
        bad = ~np.isfinite(values)
        return tuple(int(v) for v in np.argwhere(bad)[0]) if bad.any() else None

    times = arrays["times_s"]
    if (at := first(times)) is not None:
        return f"field 'times_s': frame {at[0]} is {times[at]}"
    ego = arrays["ego"]  # [F, 6]
    if (at := first(ego)) is not None:
        return f"field 'ego': frame {at[0]}, {EGO_FIELDS[at[1]]} is {ego[at]}"
    agents, valid = arrays["agents"], arrays["agents_valid"].astype(bool)  # [F, A, 6], [F, A]
    if (at := first(np.where(valid[..., None], agents, 0.0))) is not None:
        frame, slot, column = at
        return (f"field 'agents': frame {frame}, slot {slot} (agent id "
                f"{int(arrays['agent_ids'][slot])}), {AGENT_FIELDS[column]} is {agents[at]}")
    points, offsets = arrays["lane_points"], arrays["lane_offsets"]  # [sum P, 6], [L+1]
    if (at := first(points)) is not None:
        lane = int(np.searchsorted(offsets, at[0], side="right")) - 1
        return (f"field 'lane_points': lane {lane_ids[lane]!r}, point {at[0] - offsets[lane]} "
                f"is {points[at[0]].tolist()}")
    for name, what in (("lane_width_m", "lane"), ("stop_lines_m", "stop line"),
                       ("light_positions_m", "light"), ("route_m", "point")):
        values = arrays[name]
        if (at := first(values)) is not None:
            which = repr(lane_ids[at[0]]) if name == "lane_width_m" else at[0]
            return f"field '{name}': {what} {which} is {values[at[0]].tolist()}"
    return None
