"""One closed-loop episode: the expert drives the warm-up, then the planner drives.

The Recorder logs a frame every 0.2 s exactly as in data collection, so the planner sees the
Scene training saw; between replans the controller runs at the simulation rate. A policy with
``act(scene) -> (steering_left_rad, acceleration_mps2)`` instead of ``plan`` (the end-to-end
clone of chauffeurnet.baselines) drives without Plan or controller: its command is held for the
frame's ticks.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import gymnasium
import numpy as np

import chauffeurnet.sim  # noqa: F401  (registers the environments)
from chauffeurnet.data.episode import Episode
from chauffeurnet.data.recorder import Recorder
from chauffeurnet.evaluation.geometry import truncate_polyline
from chauffeurnet.evaluation.outcomes import Trace
from chauffeurnet.planning.controller import ControllerConfig, PurePursuitController
from chauffeurnet.planning.plan import Plan, Planner
from chauffeurnet.scenario_names import env_id, is_ours
from chauffeurnet.sim.blame import ego_caused_collision
from chauffeurnet.sim.control import action_from, ego_state, take_over
from chauffeurnet.sim.stock import (
    adopt_stock_env,
    destination_along_m,
    make_stock_env,
    step_stock,
    stock_time_limit_s,
)


@dataclass(frozen=True)
class RolloutConfig:
    warmup_s: float = 8.0  # the paper's max(T_pose, T_scene): the expert drives first
    simulation_hz: int = 10
    plan_dt_s: float = 0.2
    t_pose_s: float = 8.0
    t_scene_s: float = 1.0
    env_config: dict[str, Any] = field(default_factory=dict)
    controller: ControllerConfig = field(default_factory=ControllerConfig)


@dataclass
class Rollout:
    trace: Trace
    takeover_frame: int
    plans: list[tuple[int, Plan]]  # (frame index, plan made there)
    wall_s: dict[str, float]  # seconds in "simulation", "planning" (render + model), "other"
    episode: Episode  # the whole recorded episode, warm-up included
    frames_rgb: list[np.ndarray] = field(default_factory=list)  # simulator views, if asked


def run_rollout(
    scenario: str, seed: int, planner: Planner | None, config: RolloutConfig | None = None,
    render: bool = False,
) -> Rollout:
    """``planner=None`` lets the expert drive the whole episode (the upper baseline); it is
    judged on the same window, from the end of the warm-up on."""
    config = config or RolloutConfig()
    ticks_per_frame = round(config.simulation_hz * config.plan_dt_s)
    env_config = {"ego": "expert", "simulation_frequency": config.simulation_hz,
                  "policy_frequency": config.simulation_hz}
    stock = not is_ours(scenario)  # highway-env's own: driven through chauffeurnet.sim.stock
    render_mode = "rgb_array" if render else None
    if stock:  # long enough for the expert to arrive (chauffeurnet.stock_envs)
        limit_s = stock_time_limit_s(env_id(scenario))
        if limit_s is not None:
            env_config["duration"] = limit_s
    else:  # ours: the event (parked car, leader, light...) after the warm-up
        env_config["event_delay_s"] = config.warmup_s
    env_config.update(config.env_config)
    if stock:
        env = make_stock_env(env_id(scenario), env_config, render_mode)
    else:
        env = gymnasium.make(env_id(scenario), config=env_config, render_mode=render_mode)
    clock = {"simulation": 0.0, "planning": 0.0, "other": 0.0}
    try:
        t0 = time.perf_counter()
        _, info = env.reset(seed=seed)
        if stock:
            adopt_stock_env(env)
        clock["simulation"] += time.perf_counter() - t0
        recorder = Recorder(env)
        episode = recorder.episode
        episode.scenario, episode.dt_s = scenario, config.plan_dt_s
        recorder.record()
        frames_rgb = [env.render()] if render else []
        warmup_ticks = round(config.warmup_s * config.simulation_hz)
        controller = PurePursuitController(config.controller)
        plans: list[tuple[int, Plan]] = []
        plan = origin = command = None
        direct = hasattr(planner, "act")  # the end-to-end clone: (steering_left_rad, accel)
        speed_at_plan = elapsed_s = 0.0
        takeover_frame = 0
        crashed, ego_caused, offroad_ticks, red = False, False, 0, 0
        tick, done = 0, False
        while not done:
            if tick == warmup_ticks:
                takeover_frame = len(episode) - 1
                if planner is not None:
                    take_over(env)
            in_control = planner is not None and tick >= warmup_ticks
            if in_control and tick % ticks_per_frame == 0:
                t0 = time.perf_counter()
                scene = episode.scene(-1, config.t_pose_s, config.t_scene_s, 0)
                if direct:  # a policy commands the car itself, held for the frame's ticks
                    command = planner.act(scene)
                    clock["planning"] += time.perf_counter() - t0
                else:
                    plan = planner.plan(scene)
                    clock["planning"] += time.perf_counter() - t0
                    state = ego_state(env)
                    origin, speed_at_plan, elapsed_s = state[:3], float(state[3]), 0.0
                    plans.append((len(episode) - 1, plan))
            if in_control and direct:
                action = action_from(*command)
            elif in_control:
                state = ego_state(env)
                control = controller.control(plan, origin, state[:3], float(state[3]),
                                             elapsed_s, speed_at_plan)
                action = action_from(control.steering_rad, control.acceleration_mps2)
            else:
                action = None
            t0 = time.perf_counter()
            if stock:
                terminated, truncated, info = step_stock(env, action, 1, 1 / config.simulation_hz)
            else:
                _, _, terminated, truncated, info = env.step(action)
            clock["simulation"] += time.perf_counter() - t0
            tick += 1
            elapsed_s += 1.0 / config.simulation_hz
            # A crash in the warm-up (stock traffic hitting the expert) ends the episode before
            # the planner drives; it counts as the episode's collision, the same for every
            # planner on that seed. Blame is read at the crash's own tick.
            if info["crashed"] and not crashed:
                ego_caused = ego_caused_collision(env)
                crashed = True
            if tick > warmup_ticks:
                offroad_ticks += int(info["offroad"])
                red += int(info["red_light_violation"])
            done = terminated or truncated
            if tick % ticks_per_frame == 0 or done:
                t0 = time.perf_counter()
                recorder.record()
                if render:
                    frames_rgb.append(env.render())
                clock["other"] += time.perf_counter() - t0
        route_m, must_arrive, route_has_end = episode.route_m, False, True
        if stock:  # judged along the route to the env's destination, if it has one
            along_m = destination_along_m(env)
            must_arrive = route_has_end = along_m is not None
            if along_m is not None:
                route_m = truncate_polyline(route_m, along_m)
        trace = Trace(
            scenario=scenario, the_map=episode.map, route_m=route_m,
            times_s=episode.times_s[takeover_frame:], ego=episode.ego[takeover_frame:],
            agents=episode.agents[takeover_frame:],
            agents_valid=episode.agents_valid[takeover_frame:],
            agent_kinds=list(episode.agent_kinds),
            light_states=episode.light_states[takeover_frame:],
            crashed=crashed, offroad_ticks=offroad_ticks, red_light_violations=red,
            arrived=bool(info.get("arrived", False)), dt_s=config.plan_dt_s,
            sim_dt_s=1.0 / config.simulation_hz, ego_caused_collision=ego_caused,
            must_arrive=must_arrive, route_has_end=route_has_end,
        )
        return Rollout(trace, takeover_frame, plans, clock, episode, frames_rgb)
    finally:
        env.close()
