"""The ChauffeurNet input stack: one uint8 image per channel, in the agent-centred view.

Channels (``Rasterizer.channel_names``; T = ``config.history_steps`` frames, oldest first):
- ``roadmap_r/g/b``: the map layers of ``rasterizer.map_layers`` (boundaries, centre and stop
  lines, drivable area).
- ``lights_t-0.8 .. lights_t-0.0``: surfaces of light-controlled lanes at ``LIGHT_LEVELS`` of
  the light's state at that age; missing history counts as UNKNOWN.
- ``speed_limit``: lane surfaces at 255 * limit / 40 m/s (``map_layers.SPEED_FULL_SCALE_MPS``).
- ``route``: the route polyline, 255, ``ROUTE_WIDTH_M`` wide.
- ``agent_box``: the ego's box now, filled 255.
- ``objects_t-0.8 .. objects_t-0.0``: other agents' boxes, filled 255; empty slots skipped.
- ``past_poses``: 255 at the pixel of each ego pose over T_pose (present included).
"""

from __future__ import annotations

from collections import OrderedDict

import cv2
import numpy as np

from rasterizer.draw import draw_points, draw_polyline, fill_boxes, visible_runs
from rasterizer.frame import RasterConfig, transform_points, world_to_pixel_matrix
from rasterizer.map_cache import MapTileCache
from rasterizer.map_layers import MAP_LAYERS, MapGeometry
from rasterizer.scene import LightState, Scene
from rasterizer.targets import RasterTargets, build_targets
from rasterizer.validate import check_scene

# Lights: red brightest, yellow between, green and unknown darkest but still visible.
LIGHT_LEVELS = {LightState.UNKNOWN: 85, LightState.GREEN: 85, LightState.YELLOW: 170,
                LightState.RED: 255}
ROUTE_WIDTH_M = 2.0
BOX_LEVEL = 255
POSE_LEVEL = 255
ROUTE_LEVEL = 255
_MAX_CACHED_MAPS = 8

_LIGHT_LUT = np.zeros(256, np.uint8)  # LightState -> gray level
for _state, _level in LIGHT_LEVELS.items():
    _LIGHT_LUT[int(_state)] = _level


def stack_channel_names(history_steps: int, dt_s: float) -> list[str]:
    """Names of the input channels, in stack order; history frames are named by their age."""
    ages = [f"{(history_steps - 1 - t) * dt_s:.1f}" for t in range(history_steps)]
    return ["roadmap_r", "roadmap_g", "roadmap_b", *[f"lights_t-{a}" for a in ages],
            "speed_limit", "route", "agent_box", *[f"objects_t-{a}" for a in ages], "past_poses"]


class Rasterizer:
    """Renders Scenes for one RasterConfig; keeps map tiles cached by ``map.map_id``."""

    def __init__(self, config: RasterConfig, tile_px: int = 512, max_tiles_per_map: int = 64):
        self.config = config
        self._tile_px = tile_px
        self._max_tiles = max_tiles_per_map
        self._maps: OrderedDict[str, MapTileCache] = OrderedDict()
        steps = config.history_steps
        self.channel_names: list[str] = stack_channel_names(steps, config.dt_s)
        self._index = {name: k for k, name in enumerate(self.channel_names)}
        self._lights = slice(3, 3 + steps)
        self._objects = slice(self._index["agent_box"] + 1, self._index["agent_box"] + 1 + steps)
        height_px, width_px = config.height_px, config.width_px
        self._light_ids = np.zeros((height_px, width_px), np.uint8)  # scratch: map light ids
        self._lut = np.zeros(256, np.uint8)

    @property
    def num_channels(self) -> int:
        return len(self.channel_names)

    def channel_index(self, name: str) -> int:
        """Index of a channel in the [C, H, W] stack, by name."""
        if name not in self._index:
            raise KeyError(f"no channel {name!r}; channels are {self.channel_names}")
        return self._index[name]

    # ---- inputs --------------------------------------------------------------------------
    def render(
        self, scene: Scene, rotation_rad: float = 0.0, out: np.ndarray | None = None
    ) -> np.ndarray:
        """The input stack, uint8 [C, H, W]; ``out`` (same shape) is reused when given."""
        cfg = self.config
        tiles = self._tiles(scene)
        check_scene(scene, len(scene.map.lights))
        if abs(scene.dt_s - cfg.dt_s) > 1e-9:
            raise ValueError(f"scene dt {scene.dt_s} s differs from the raster's {cfg.dt_s} s")
        shape = (self.num_channels, cfg.height_px, cfg.width_px)
        if out is None:
            out = np.zeros(shape, np.uint8)
        else:
            if out.shape != shape or out.dtype != np.uint8:
                raise ValueError(f"out must be uint8 {shape}, got {out.dtype} {out.shape}")
            out.fill(0)
        world_to_px = world_to_pixel_matrix(cfg, scene.ego_pose, rotation_rad)
        self._draw_map(out, scene, world_to_px, tiles)

        route_px = max(1, round(ROUTE_WIDTH_M / cfg.pixel_size_m))
        route = np.asarray(scene.route_m, np.float64).reshape(-1, 2)
        for run in visible_runs(transform_points(world_to_px, route), cfg.image_size_px, route_px):
            draw_polyline(out[self._index["route"]], run, ROUTE_LEVEL, route_px)

        ego_box = np.array([[*scene.ego_pose[:3], scene.ego_length_m, scene.ego_width_m]])
        agents = _last_rows(scene.agents, cfg.history_steps)  # [T', A, 5]
        valid = _last_rows(scene.agents_valid, cfg.history_steps)  # [T', A]
        steps, _ = np.nonzero(valid)
        # older frames the scene lacks stay empty
        channels = self._objects.start + cfg.history_steps - len(agents) + steps
        boxes = np.concatenate([ego_box, agents[valid]], 0)
        channels = np.concatenate([[self._index["agent_box"]], channels])
        fill_boxes(out, boxes, channels, world_to_px, cfg.pixel_size_m, BOX_LEVEL)

        poses = np.asarray(scene.past_poses, np.float64).reshape(-1, 3)[-(cfg.pose_steps + 1):]
        draw_points(out[self._index["past_poses"]], transform_points(world_to_px, poses[:, :2]),
                    POSE_LEVEL)
        return out

    def _draw_map(
        self, out: np.ndarray, scene: Scene, world_to_px: np.ndarray, tiles: MapTileCache
    ) -> None:
        """Roadmap, speed-limit and light channels from the cached tiles."""
        layer = {name: k for k, name in enumerate(MAP_LAYERS)}
        outputs = [(layer["roadmap_r"], out[0]), (layer["roadmap_g"], out[1]),
                   (layer["roadmap_b"], out[2]),
                   (layer["speed_limit"], out[self._index["speed_limit"]])]
        n_lights = len(scene.map.lights)
        if n_lights:
            self._light_ids.fill(0)
            outputs.append((layer["light_id"], self._light_ids))
        tiles.warp(world_to_px, outputs)
        if not n_lights:
            return
        for t, states in enumerate(self._light_history(scene)):
            self._lut[1 : n_lights + 1] = _LIGHT_LUT[states]
            cv2.LUT(self._light_ids, self._lut, dst=out[self._lights.start + t])

    def _light_history(self, scene: Scene) -> np.ndarray:
        """uint8 [T, L] LightState per history step; steps older than the scene are UNKNOWN."""
        steps = self.config.history_steps
        states = _last_rows(np.asarray(scene.light_states, np.uint8), steps)
        missing = np.full((steps - len(states), states.shape[1]), LightState.UNKNOWN, np.uint8)
        return np.concatenate([missing, states], 0)

    def _tiles(self, scene: Scene) -> MapTileCache:
        key = scene.map.map_id
        tiles = self._maps.get(key)
        if tiles is None:
            tiles = MapTileCache(MapGeometry(scene.map), self.config.pixel_size_m,
                                 self._tile_px, self._max_tiles)
            self._maps[key] = tiles
            if len(self._maps) > _MAX_CACHED_MAPS:
                self._maps.popitem(last=False)
        self._maps.move_to_end(key)
        return tiles

    # ---- targets -------------------------------------------------------------------------
    def render_targets(self, scene: Scene, rotation_rad: float = 0.0) -> RasterTargets:
        """Training targets at ``config.target_stride``, with the same rotation as the inputs."""
        cfg = self.config
        tiles = self._tiles(scene)
        check_scene(scene, len(scene.map.lights), need_future=True)
        target_w, target_h = cfg.target_size_px
        road_mask = np.zeros((target_h, target_w), np.uint8)
        world_to_cell = world_to_pixel_matrix(cfg, scene.ego_pose, rotation_rad,
                                              cfg.target_stride)
        self._draw_road_mask(road_mask, scene, world_to_cell, tiles)
        np.minimum(road_mask, 1, out=road_mask)
        return build_targets(cfg, scene, rotation_rad, road_mask)

    def _draw_road_mask(
        self, road_mask: np.ndarray, scene: Scene, world_to_cell: np.ndarray, tiles: MapTileCache
    ) -> None:
        tiles.warp(world_to_cell, [(MAP_LAYERS.index("roadmap_b"), road_mask)])


def _last_rows(array: np.ndarray, rows: int) -> np.ndarray:
    return array[max(0, len(array) - rows):]
