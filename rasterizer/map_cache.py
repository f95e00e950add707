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


class MapTileCache:
    """Tiles [5, T, T] (``MAP_LAYERS``) of one map at one resolution.

    Cache pixel grid: column = x_m / pixel_size_m, row = -y_m / pixel_size_m (north up), with
    the continuous convention of ``rasterizer.frame``; tile (i, j) holds columns
    [i T, (i+1) T) and rows [j T, (j+1) T).
    """

    def __init__(
        self, geometry: MapGeometry, pixel_size_m: float, tile_px: int = 512, max_tiles: int = 64
    ) -> None:
        self.geometry = geometry
        self.pixel_size_m = pixel_size_m
        self.tile_px = tile_px
        self.max_tiles = max_tiles
        # (i, j) -> (tile [5, T, T], content box [4] col0, row0, col1, row1), None when empty
        self._tiles: OrderedDict[tuple[int, int], tuple[np.ndarray, np.ndarray] | None] = \
            OrderedDict()
        inv = 1.0 / pixel_size_m
        self._world_to_cache = np.array([[inv, 0.0, 0.0], [0.0, -inv, 0.0]])  # [2, 3]
        self._cache_to_world = np.array([[pixel_size_m, 0.0, 0.0], [0.0, -pixel_size_m, 0.0]])

    def tile(self, i: int, j: int) -> tuple[np.ndarray, np.ndarray] | None:
        """Tile (i, j) and the box [4] (col0, row0, col1, row1) of its non-zero pixels, drawn on
        first use; None where nothing is drawn. Warping only the content box matters on
        highways, where a band of road crosses tiles that are mostly empty."""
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
        entry: tuple[np.ndarray, np.ndarray] | None = None
        if lanes or self.geometry.stop_lines_m:
            tile = np.zeros((len(MAP_LAYERS), size, size), np.uint8)
            draw_map_layers(tile, self.geometry, world_to_tile, self.pixel_size_m, lanes)
            used = tile.any(0)  # [T, T]
            rows, cols = np.flatnonzero(used.any(1)), np.flatnonzero(used.any(0))
            if len(rows):
                box = np.array([cols[0], rows[0], cols[-1] + 1, rows[-1] + 1], np.float64)
                entry = (tile, box)
        self._tiles[key] = entry
        if len(self._tiles) > self.max_tiles:
            self._tiles.popitem(last=False)
        return entry

    def warp(self, world_to_dst: np.ndarray, outputs: Sequence[tuple[int, np.ndarray]]) -> None:
        """Sample layers into same-sized images: ``outputs`` holds (layer index, dst [H, W]).

        ``world_to_dst`` [2, 3] maps world metres to the destination's continuous pixels. Pixels
        off the map keep their value (callers pass zeroed images).
        """
        if not outputs:
            return
        height_px, width_px = outputs[0][1].shape
        size = self.tile_px
        # dst = A cache + b (continuous pixels of both)
        a = world_to_dst[:, :2] @ self._cache_to_world[:, :2]  # [2, 2]
        b = world_to_dst[:, 2]
        a_inv = np.linalg.inv(a)
        view_corners = np.array([[0, 0], [width_px, 0], [width_px, height_px], [0, height_px]],
                                np.float64)
        cache_corners = (view_corners - b) @ a_inv.T
        i_lo, j_lo = np.floor(cache_corners.min(0) / size).astype(int)
        i_hi, j_hi = np.floor(cache_corners.max(0) / size).astype(int)
        for j in range(j_lo, j_hi + 1):
            for i in range(i_lo, i_hi + 1):
                entry = self.tile(i, j)
                if entry is None:
                    continue
                tile, (c_lo, r_lo, c_hi, r_hi) = entry
                # tile pixel p -> destination pixel A p + offset (continuous)
                offset = a @ np.array([i * size, j * size]) + b
                content = np.array([[c_lo, r_lo], [c_hi, r_lo], [c_hi, r_hi], [c_lo, r_hi]])
                footprint = content @ a.T + offset
                lo = footprint.min(0)
                hi = footprint.max(0)
                c0, r0 = max(int(lo[0]) - 1, 0), max(int(lo[1]) - 1, 0)
                c1, r1 = min(int(hi[0]) + 2, width_px), min(int(hi[1]) + 2, height_px)
                if c0 >= c1 or r0 >= r1:
                    continue
                # OpenCV pixel centres are at integers: continuous = cv + 0.5 on both sides
                shift = a @ np.array([0.5, 0.5]) + offset - 0.5 - np.array([c0, r0])
                roi_from_cv_tile = np.concatenate([a, shift[:, None]], 1)
                for layer, dst in outputs:
                    cv2.warpAffine(
                        tile[layer], roi_from_cv_tile, (c1 - c0, r1 - r0), dst=dst[r0:r1, c0:c1],
                        flags=cv2.INTER_NEAREST, borderMode=cv2.BORDER_TRANSPARENT,
                    )
