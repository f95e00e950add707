"""One closed-loop episode: the expert drives the warm-up, then the Driver drives.

The Recorder logs a frame every 0.2 s exactly as in data collection, so the Driver sees the Scene
training saw. Every frame the Driver decides (chauffeurnet.planning.driver): a Plan is tracked
by the controller at the simulation rate, a Command (the end-to-end clone of
chauffeurnet.baselines) is held for the frame's ticks, and None leaves the simulator's expert at
the wheel. The car is handed over at the first decision that is not None. An ``on_frame``
observer sees the Simulation at every frame after the warm-up (closed-loop data aggregation
forks it there: ``Simulation.fork``).
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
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
from chauffeurnet.planning.driver import Command, Driver, Expert
from chauffeurnet.planning.plan import Plan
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
    """The closed loop's settings; conf/evaluate.yaml's ``rollout`` block overrides them."""

    warmup_s: float = 8.0  # the paper's max(T_pose, T_scene): the expert drives first
    simulation_hz: int = 10  # the controller runs at this rate
    plan_dt_s: float = 0.2  # the Driver decides once a frame, this far apart
    t_pose_s: float = 8.0
    t_scene_s: float = 1.0
    env_config: dict[str, Any] = field(default_factory=dict)  # into every gymnasium.make config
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
    scenario: str, seed: int, driver: Driver | None = None, config: RolloutConfig | None = None,
    render: bool = False, on_frame: Callable[[Simulation], None] | None = None,
) -> Rollout:
    """One episode of ``driver`` (the Expert when None) on ``scenario`` and ``seed``;
    ``on_frame(sim)`` after each frame recorded from the take-over on, while the episode goes on."""
    config = config or RolloutConfig()
    driver = Expert() if driver is None else driver
    env = _make_env(scenario, config, render)
    try:
        sim = Simulation(env, scenario, seed, config, render)
        warmup_ticks = round(config.warmup_s * config.simulation_hz)
        takeover_frame = 0  # a crash in the warm-up leaves the whole episode to judge
        done = sim.run_warmup(warmup_ticks)
        if not done:
            takeover_frame = len(sim.episode) - 1
        steering = _Steering(config.controller)
        while not done:
            done = sim.step(steering.control_step(sim, driver), in_control=True)
            if on_frame is not None and not done and sim.at_frame():
                on_frame(sim)
        trace = _trace(sim, takeover_frame)
        return Rollout(trace, takeover_frame, steering.plans, sim.clock, sim.episode,
                       sim.frames_rgb)
    finally:
        env.close()


def _make_env(scenario: str, config: RolloutConfig, render: bool):
    env_config = {"ego": "expert", "simulation_frequency": config.simulation_hz,
                  "policy_frequency": config.simulation_hz}
    render_mode = "rgb_array" if render else None
    if not is_ours(scenario):  # long enough for the expert to arrive (chauffeurnet.stock_envs)
        limit_s = stock_time_limit_s(env_id(scenario))
        if limit_s is not None:
            env_config["duration"] = limit_s
        env_config.update(config.env_config)
        return make_stock_env(env_id(scenario), env_config, render_mode)
    env_config["event_delay_s"] = config.warmup_s  # the event (parked car, light...) after it
    env_config.update(config.env_config)
    return gymnasium.make(env_id(scenario), config=env_config, render_mode=render_mode)


class Simulation:
    """The env one tick at a time, with the Recorder, the clock and the episode's flags."""

    def __init__(self, env, scenario: str, seed: int, config: RolloutConfig,
                 render: bool) -> None:
        self.env, self.config, self.render = env, config, render
        # highway-env's own envs are driven through chauffeurnet.sim.stock
        self.stock = not is_ours(scenario)
        self.ticks_per_frame = round(config.simulation_hz * config.plan_dt_s)
        self.clock = {"simulation": 0.0, "planning": 0.0, "other": 0.0}
        t0 = time.perf_counter()
        _, self.info = env.reset(seed=seed)
        if self.stock:
            adopt_stock_env(env)
        self.clock["simulation"] += time.perf_counter() - t0
        self.recorder = Recorder(env)
        self.episode = self.recorder.episode
        self.episode.scenario, self.episode.dt_s = scenario, config.plan_dt_s
        self.recorder.record()
        self.frames_rgb = [env.render()] if render else []
        self.tick = 0
        self.crashed, self.ego_caused, self.offroad_ticks, self.red_light_violations = (
            False, False, 0, 0)

    def at_frame(self) -> bool:
        """Whether this tick recorded a frame: the Driver decides at the next."""
        return self.tick % self.ticks_per_frame == 0

    def fork(self) -> Simulation:
        """An independent copy of the simulation, recorder and episode so far: stepping it
        leaves this one as it was."""
        return copy.deepcopy(self)

    def run_warmup(self, ticks: int) -> bool:
        """The expert drives ``ticks`` ticks; True when the episode ended in them."""
        while self.tick < ticks:
            if self.step(None, in_control=False):
                return True
        return False

    def step(self, action: dict[str, float] | None, in_control: bool) -> bool:
        """One simulation tick (a frame recorded when one is due); True when the episode ends.
        Off-road time and red lights count only ``in_control``."""
        t0 = time.perf_counter()
        if self.stock:
            terminated, truncated, self.info = step_stock(self.env, action, 1,
                                                          1 / self.config.simulation_hz)
        else:
            _, _, terminated, truncated, self.info = self.env.step(action)
        self.clock["simulation"] += time.perf_counter() - t0
        self.tick += 1
        # A crash in the warm-up (stock traffic hitting the expert) ends the episode before
        # the Driver drives; it counts as the episode's collision, the same for every Driver
        # on that seed. Blame is read at the crash's own tick.
        if self.info["crashed"] and not self.crashed:
            self.ego_caused = ego_caused_collision(self.env)
            self.crashed = True
        if in_control:
            self.offroad_ticks += int(self.info["offroad"])
            self.red_light_violations += int(self.info["red_light_violation"])
        done = terminated or truncated
        if self.at_frame() or done:
            t0 = time.perf_counter()
            self.recorder.record()
            if self.render:
                self.frames_rgb.append(self.env.render())
            self.clock["other"] += time.perf_counter() - t0
        return done


class _Steering:
    """The Driver's latest decision, turned into the env's action every tick."""

    def __init__(self, controller: ControllerConfig) -> None:
        self.controller = PurePursuitController(controller)
        self.plans: list[tuple[int, Plan]] = []
        self.decision: Plan | Command | None = None
        self.taken_over = False
        self.origin = np.zeros(3)  # world pose when the plan was made
        self.speed_at_plan_mps = self.since_plan_s = 0.0

    def control_step(self, sim: Simulation, driver: Driver) -> dict[str, float] | None:
        """The action of this tick; the Driver decides on the frame's ticks."""
        config = sim.config
        if sim.at_frame():
            t0 = time.perf_counter()
            scene = sim.episode.scene(-1, config.t_pose_s, config.t_scene_s, 0)
            self.decision = driver.plan(scene)
            sim.clock["planning"] += time.perf_counter() - t0
            self._after_decision(sim, driver)
        elapsed_s = self.since_plan_s
        self.since_plan_s += 1 / config.simulation_hz
        if isinstance(self.decision, Command):
            return action_from(self.decision.steering_left_rad, self.decision.acceleration_mps2)
        if isinstance(self.decision, Plan):
            state = ego_state(sim.env)
            control = self.controller.control(self.decision, self.origin, state[:3],
                                              float(state[3]), elapsed_s, self.speed_at_plan_mps)
            return action_from(control.steering_rad, control.acceleration_mps2)
        return None

    def _after_decision(self, sim: Simulation, driver: Driver) -> None:
        if self.decision is None:
            if self.taken_over:
                raise ValueError(f"{driver.name}: no decision after taking the car over")
            return
        if not self.taken_over:
            take_over(sim.env)
            self.taken_over = True
        if isinstance(self.decision, Plan):
            state = ego_state(sim.env)
            self.origin, self.speed_at_plan_mps, self.since_plan_s = (
                state[:3], float(state[3]), 0.0)
            self.plans.append((len(sim.episode) - 1, self.decision))


def _trace(sim: Simulation, takeover_frame: int) -> Trace:
    """What the outcome rules judge: the episode from the take-over on."""
    episode = sim.episode
    route_m, must_arrive, route_has_end = episode.route_m, False, True
    if sim.stock:  # judged along the route to the env's destination, if it has one
        along_m = destination_along_m(sim.env)
        must_arrive = route_has_end = along_m is not None
        if along_m is not None:
            route_m = truncate_polyline(route_m, along_m)
    return Trace(
        scenario=episode.scenario, the_map=episode.map, route_m=route_m,
        times_s=episode.times_s[takeover_frame:], ego=episode.ego[takeover_frame:],
        agents=episode.agents[takeover_frame:],
        agents_valid=episode.agents_valid[takeover_frame:],
        agent_kinds=list(episode.agent_kinds),
        light_states=episode.light_states[takeover_frame:],
        crashed=sim.crashed, offroad_ticks=sim.offroad_ticks,
        red_light_violations=sim.red_light_violations,
        arrived=bool(sim.info.get("arrived", False)), dt_s=sim.config.plan_dt_s,
        sim_dt_s=1.0 / sim.config.simulation_hz, ego_caused_collision=sim.ego_caused,
        must_arrive=must_arrive, route_has_end=route_has_end,
    )
