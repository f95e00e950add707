"""Top-down mid-level rendering of Scenes (numpy + OpenCV only)."""

from rasterizer.frame import RasterConfig, transform_points, world_to_pixel_matrix
from rasterizer.rasterizer import Rasterizer
from rasterizer.scene import (
    Lane,
    LightState,
    LineKind,
    MapData,
    Scene,
    StopLine,
    TrafficLight,
)
from rasterizer.targets import RasterTargets

__all__ = [
    "Lane",
    "LightState",
    "LineKind",
    "MapData",
    "RasterConfig",
    "RasterTargets",
    "Rasterizer",
    "Scene",
    "StopLine",
    "TrafficLight",
    "transform_points",
    "world_to_pixel_matrix",
]
