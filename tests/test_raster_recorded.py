"""The rasterizer on scenes recorded from highway-env: boxes where the simulator has them, and
the driver's left (highway-env's smaller lane index) on the picture's left."""

from __future__ import annotations

import gymnasium
import numpy as np

import chauffeurnet.sim  # noqa: F401  (registers the environments)
from chauffeurnet.data.recorder import Recorder
from rasterizer.frame import RasterConfig, transform_points, world_to_pixel_matrix
from rasterizer.rasterizer import Rasterizer


def test_recorded_highway_scene_puts_everyone_where_the_simulator_has_them():
    env = gymnasium.make("chauffeurnet/highway-v0", config={"ego": "expert"})
    env.reset(seed=3)
    recorder = Recorder(env)
    u = env.unwrapped
    recorder.record()
    for _ in range(100):  # until the ego drives straight in its lane beside someone
        env.step(None)
        recorder.record()
        ego = u.vehicle
        lane = ego.lane
        steady = ego.lane_index == ego.target_lane_index and abs(
            lane.local_coordinates(ego.position)[1]) < 0.3 and abs(ego.heading) < 0.02
        beside = any(v.lane_index[2] != ego.lane_index[2]
                     and abs(v.position[0] - ego.position[0]) < 40 for v in u.road.vehicles)
        if steady and beside and len(recorder.episode) > 5:
            break
    episode = recorder.episode
    scene = episode.scene(-1)
    config = RasterConfig.paper()
    rasterizer = Rasterizer(config)
    image = rasterizer.render(scene)
    objects = image[rasterizer.channel_index("objects_t-0.0")]
    road = image[rasterizer.channel_index("roadmap_b")]
    to_pixel = world_to_pixel_matrix(config, scene.ego_pose)
    ego_col, ego_row = transform_points(to_pixel, scene.ego_pose[None, :2])[0]
    assert road[int(ego_row), int(ego_col)] == 255  # the ego is on the drivable area

    lane_of = {v.vehicle_id: v.lane_index[2] for v in u.road.vehicles}
    ego_lane = u.vehicle.lane_index[2]
    checked = sides = 0
    for slot in np.flatnonzero(scene.agents_valid[-1]):
        col, row = transform_points(to_pixel, scene.agents[-1, slot, None, :2])[0]
        if not (5 <= col < config.width_px - 5 and 5 <= row < config.height_px - 5):
            continue
        assert objects[int(row), int(col)] == 255, (slot, col, row)
        checked += 1
    for vehicle in u.road.vehicles:
        ahead_m = vehicle.position[0] - u.vehicle.position[0]
        if vehicle is u.vehicle or lane_of[vehicle.vehicle_id] == ego_lane or abs(ahead_m) > 40:
            continue
        x_m, y_m = vehicle.position[0], -vehicle.position[1]  # world frame: y up
        col, _ = transform_points(to_pixel, np.array([[x_m, y_m]]))[0]
        left = lane_of[vehicle.vehicle_id] < ego_lane
        assert (col < ego_col) == left
        sides += 1
    assert checked >= 1 and sides >= 1
