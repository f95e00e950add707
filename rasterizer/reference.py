"""A straightforward rasterizer that redraws every lane polyline in every frame.

It exists to check the tile cache (same pictures, within resampling) and to measure what the
cache buys (``experiments/benchmarks/raster_speed.py``); nothing else should use it.
"""

from __future__ import annotations

import numpy as np

from rasterizer.draw import fill_polygon
from rasterizer.frame import transform_points
from rasterizer.map_cache import MapTileCache
from rasterizer.map_layers import MAP_LAYERS, draw_map_layers
from rasterizer.rasterizer import _LIGHT_LUT, Rasterizer
from rasterizer.scene import Scene


class ReferenceRasterizer(Rasterizer):
    """``Rasterizer`` with the map drawn straight into the view instead of warped from tiles."""

    def _draw_map(
        self, out: np.ndarray, scene: Scene, world_to_px: np.ndarray, tiles: MapTileCache
    ) -> None:
        geometry = tiles.geometry
        layers = np.zeros((len(MAP_LAYERS), *out.shape[1:]), np.uint8)
        draw_map_layers(layers, geometry, world_to_px, self.config.pixel_size_m)
        out[0:3] = layers[0:3]
        out[self.channel_index("speed_limit")] = layers[MAP_LAYERS.index("speed_limit")]
        controlled = [lane for lane in geometry.lanes if lane.light_id]
        for t, states in enumerate(self._light_history(scene)):
            for lane in controlled:
                level = int(_LIGHT_LUT[states[lane.light_id - 1]])
                fill_polygon(out[self._lights.start + t],
                             transform_points(world_to_px, lane.surface_m), level)

    def _draw_road_mask(
        self, road_mask: np.ndarray, scene: Scene, world_to_cell: np.ndarray, tiles: MapTileCache
    ) -> None:
        layers = np.zeros((len(MAP_LAYERS), *road_mask.shape), np.uint8)
        draw_map_layers(layers, tiles.geometry, world_to_cell,
                        self.config.pixel_size_m * self.config.target_stride)
        road_mask[:] = layers[MAP_LAYERS.index("roadmap_b")]
