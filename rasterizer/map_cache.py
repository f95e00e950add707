"""World-aligned tiles of the static map layers, warped into each frame's view.

The map does not move, but the view does (the ego translates and turns every frame), so the
layers are drawn once into north-up tiles at the raster's resolution and each frame samples
them with ``cv2.warpAffine`` (nearest neighbour: the layers hold levels and ids, not
intensities to blend). Tiles are drawn on first use and kept in a bounded LRU, so a 10 km
highway costs only the tiles that frames actually look at.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Sequence

import cv2
import numpy as np

from rasterizer.frame import transform_points
from rasterizer.map_layers import MAP_LAYERS, MapGeometry, draw_map_layers


def _as_3x3(matrix: np.ndarray) -> np.ndarray:
    return np.vstack([matrix, [0.0, 0.0, 1.0]])


# continuous pixel <-> OpenCV pixel (centres at integers)
_CV_TO_CONTINUOUS = np.array([[1.0, 0.0, 0.5], [0.0, 1.0, 0.5], [0.0, 0.0, 1.0]])
_CONTINUOUS_TO_CV = np.array([[1.0, 0.0, -0.5], [0.0, 1.0, -0.5], [0.0, 0.0, 1.0]])


class MapTileCache:
    """Tiles [5, T, T] (``MAP_LAYERS``) of one map at one resolution.

    Cache pixel grid: column = x_m / pixel_size_m, row = -y_m / pixel_size_m (north up), with
    the continuous convention of ``rasterizer.frame``; tile (i, j) holds columns
    [i T, (i+1) T) and rows [j T, (j+1) T).
    """

    def __init__(
        self, geometry: MapGeometry, pixel_size_m: float, tile_px: int = 256, max_tiles: int = 256
    ) -> None:
        self.geometry = geometry
        self.pixel_size_m = pixel_size_m
        self.tile_px = tile_px
        self.max_tiles = max_tiles
        self._tiles: OrderedDict[tuple[int, int], np.ndarray | None] = OrderedDict()
        inv = 1.0 / pixel_size_m
        self._world_to_cache = np.array([[inv, 0.0, 0.0], [0.0, -inv, 0.0]])  # [2, 3]
        self._cache_to_world = np.array([[pixel_size_m, 0.0, 0.0], [0.0, -pixel_size_m, 0.0]])

    def tile(self, i: int, j: int) -> np.ndarray | None:
        """Tile (i, j), drawn on first use; None where no lane comes near it."""
        key = (i, j)
        if key in self._tiles:
            self._tiles.move_to_end(key)
            return self._tiles[key]
        size = self.tile_px
        world_to_tile = self._world_to_cache - np.array([[0, 0, i * size], [0, 0, j * size]])
        corners_m = transform_points(
            self._cache_to_world, np.array([[i, j], [i + 1, j + 1]], np.float64) * size
        )
        margin_m = 2.0 * self.pixel_size_m  # lines are a pixel or two wide
        bounds_m = np.array([
            corners_m[:, 0].min() - margin_m, corners_m[:, 1].min() - margin_m,
            corners_m[:, 0].max() + margin_m, corners_m[:, 1].max() + margin_m,
        ])
        lanes = self.geometry.lanes_near(bounds_m)
        tile: np.ndarray | None = None
        if lanes or self.geometry.stop_lines_m:
            tile = np.zeros((len(MAP_LAYERS), size, size), np.uint8)
            draw_map_layers(tile, self.geometry, world_to_tile, self.pixel_size_m, lanes)
            if not tile.any():
                tile = None
        self._tiles[key] = tile
        if len(self._tiles) > self.max_tiles:
            self._tiles.popitem(last=False)
        return tile

    def warp(self, world_to_dst: np.ndarray, outputs: Sequence[tuple[int, np.ndarray]]) -> None:
        """Sample layers into same-sized images: ``outputs`` holds (layer index, dst [H, W]).

        ``world_to_dst`` [2, 3] maps world metres to the destination's continuous pixels. Pixels
        off the map keep their value (callers pass zeroed images).
        """
        if not outputs:
            return
        height_px, width_px = outputs[0][1].shape
        dst_from_world = _as_3x3(world_to_dst)
        world_from_dst = np.linalg.inv(dst_from_world)
        view_corners = np.array([[0, 0], [width_px, 0], [width_px, height_px], [0, height_px]],
                                np.float64)
        cache_corners = transform_points(
            (_as_3x3(self._world_to_cache) @ world_from_dst)[:2], view_corners
        )
        size = self.tile_px
        i_lo, j_lo = np.floor(cache_corners.min(0) / size).astype(int)
        i_hi, j_hi = np.floor(cache_corners.max(0) / size).astype(int)
        dst_from_cache = dst_from_world @ _as_3x3(self._cache_to_world)
        tile_corners = np.array([[0, 0], [size, 0], [size, size], [0, size]], np.float64)
        for j in range(j_lo, j_hi + 1):
            for i in range(i_lo, i_hi + 1):
                tile = self.tile(i, j)
                if tile is None:
                    continue
                # tile pixels -> destination pixels, continuous
                dst_from_tile = dst_from_cache @ np.array(
                    [[1.0, 0.0, i * size], [0.0, 1.0, j * size], [0.0, 0.0, 1.0]]
                )
                footprint = transform_points(dst_from_tile[:2], tile_corners)
                c0, r0 = np.maximum(np.floor(footprint.min(0)).astype(int) - 1, 0)
                c1 = min(int(np.ceil(footprint[:, 0].max())) + 1, width_px)
                r1 = min(int(np.ceil(footprint[:, 1].max())) + 1, height_px)
                if c0 >= c1 or r0 >= r1:
                    continue
                roi_from_cv_tile = (
                    np.array([[1.0, 0.0, -c0], [0.0, 1.0, -r0], [0.0, 0.0, 1.0]])
                    @ _CONTINUOUS_TO_CV @ dst_from_tile @ _CV_TO_CONTINUOUS
                )[:2]
                for layer, dst in outputs:
                    cv2.warpAffine(
                        tile[layer], roi_from_cv_tile, (c1 - c0, r1 - r0), dst=dst[r0:r1, c0:c1],
                        flags=cv2.INTER_NEAREST, borderMode=cv2.BORDER_TRANSPARENT,
                    )
