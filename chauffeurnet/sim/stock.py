"""highway-env's own environments (highway-v0, merge-v0, ...) driven like ours: the stock ego is
replaced by our EgoVehicle at the same state, so the expert can drive the warm-up and external
commands drive the rest, and the simulation is stepped tick by tick with the same info flags.
Stock traffic keeps highway-env's own behaviour, except that wrecks of traffic that did not
involve the ego are cleared (``chauffeurnet.sim.wrecks``). Time limits and destinations:
``chauffeurnet.stock_envs``.
"""

from __future__ import annotations

import types

import gymnasium
import numpy as np
from gymnasium.envs.registration import registry
from highway_env.envs.common.abstract import AbstractEnv
from highway_env.vehicle.behavior import IDMVehicle

from chauffeurnet.sim.expert import EgoVehicle
from chauffeurnet.sim.nearby import stock_neighbour_vehicles
from chauffeurnet.sim.road import is_offroad, lanes_ahead, reached
from chauffeurnet.sim.wrecks import clear_wrecks
from chauffeurnet.stock_envs import ARRIVAL_MARGIN_M, ROUTE_HORIZON_M, STOCK_ENVS

# IntersectionEnv assigns IDMVehicle.DISTANCE_WANTED and friends on the class at every reset,
# so in a process that ran it first, other stock envs' traffic would drive differently (and
# results would depend on the order of a worker's jobs). The pristine values, restored before
# every stock env is made:
_IDM_CLASS_DEFAULTS = {k: v for k, v in vars(IDMVehicle).items() if k.isupper()}
# Stock lanes carry 20 m/s whatever their radius (roundabout-v0's ring: 20 m); the expert keeps
# its lateral acceleration on curves within this instead, as a driver would
STOCK_CURVE_LATERAL_ACC_MPS2 = 3.0


def stock_time_limit_s(env_id: str) -> float | None:
    """The closed loop's time limit of a stock env; None for one outside the table (it keeps
    its own ``duration``)."""
    spec = STOCK_ENVS.get(env_id)
    return spec.time_limit_s if spec is not None else None


def check_drivable(env_id: str) -> None:
    """Raise ValueError naming the env unless it is a highway-env driving environment: an
    AbstractEnv with a road to follow, not a goal-conditioned task such as parking."""
    if env_id not in registry:
        import highway_env  # noqa: F401  (registers highway-env's ids)
    if env_id not in registry:
        raise ValueError(f"stock/{env_id}: no such Gymnasium environment")
    entry_point = registry[env_id].entry_point
    cls = gymnasium.envs.registration.load_env_creator(entry_point) \
        if isinstance(entry_point, str) else entry_point
    if not (isinstance(cls, type) and issubclass(cls, AbstractEnv)):
        raise ValueError(f"stock/{env_id}: not a highway-env environment ({entry_point})")
    if "GoalEnv" in {base.__name__ for base in cls.__mro__}:
        raise ValueError(f"stock/{env_id}: a goal-conditioned task ({cls.__name__}) with no "
                         "route to drive; our ego only drives along roads")


def make_stock_env(env_id: str, config: dict, render_mode: str | None = None):
    """gymnasium.make for a stock env, with pristine IDMVehicle class constants."""
    check_drivable(env_id)
    for name, value in _IDM_CLASS_DEFAULTS.items():
        setattr(IDMVehicle, name, value)
    return gymnasium.make(env_id, config=config, render_mode=render_mode)


def adopt_stock_env(env) -> EgoVehicle:
    """Swap the stock ego for an EgoVehicle (expert mode) on the same lane, pose and speed, with
    its route to the env's destination, and fix that destination for ``step_stock``."""
    u = env.unwrapped
    if len(getattr(u, "controlled_vehicles", [])) > 1:
        raise ValueError(f"{u.spec.id if u.spec else type(u).__name__}: controls "
                         f"{len(u.controlled_vehicles)} vehicles; our ego drives one")
    stock = u.vehicle
    ego = EgoVehicle(u.road, stock.position.copy(), float(stock.heading), float(stock.speed))
    ego.target_lane_index = stock.lane_index
    ego.curve_lateral_acc_mps2 = STOCK_CURVE_LATERAL_ACC_MPS2
    spec = STOCK_ENVS.get(u.spec.id if u.spec else "")
    node = (spec.destination_node if spec else None) or u.config.get("destination")
    route = getattr(stock, "route", None)
    if node:
        ego.plan_route_to(node)
    elif route:
        ego.route = list(route)
    u.road.vehicles[u.road.vehicles.index(stock)] = ego
    # the same search as the stock road's, without projecting every vehicle on every lane
    u.road.neighbour_vehicles = types.MethodType(stock_neighbour_vehicles, u.road)
    u.controlled_vehicles = [ego]
    u.chauffeur_destination, u.chauffeur_destination_along_m = _route_end(u, ego)
    u.chauffeur_wrecks = {}  # id -> time of the crash, for clear_wrecks
    return ego


def _route_end(u, ego: EgoVehicle) -> tuple[tuple[str, str, float] | None, float | None]:
    """Where the ego arrives, (from, to, s_m): ``ARRIVAL_MARGIN_M`` before the end of the last
    lane of its route (or of the road ahead), and how far along the path from the ego that is;
    (None, None) when the end lies beyond ``ROUTE_HORIZON_M`` or the road loops."""
    path = lanes_ahead(u.road.network, ego.lane_index, getattr(ego, "route", None),
                       ego.position, ROUTE_HORIZON_M, max_lanes=64)
    for k in range(1, len(path)):  # a lane that turns back (two-way-v0's far end) is no way on
        before, after = path[k - 1][1], path[k][1]
        turn_rad = after.heading_at(0.0) - before.heading_at(before.length)
        if abs((turn_rad + np.pi) % (2 * np.pi) - np.pi) > np.pi / 2:
            path = path[:k]
            break
    edges = [index[:2] for index, _, _ in path]
    if len(set(edges)) < len(edges):  # a loop (racetrack): no end
        return None, None
    index, lane, start_m = path[-1]
    if start_m + lane.length > ROUTE_HORIZON_M:
        return None, None
    s_m = max(lane.length - ARRIVAL_MARGIN_M, 0.0)
    return (index[0], index[1], s_m), start_m + s_m


def destination_along_m(env) -> float | None:
    """Distance along the route from where the ego was adopted to its destination (None:
    no destination)."""
    return getattr(env.unwrapped, "chauffeur_destination_along_m", None)


def has_arrived(env) -> bool:
    """Whether the ego reached the destination ``adopt_stock_env`` fixed."""
    u = env.unwrapped
    return reached(u.vehicle, getattr(u, "chauffeur_destination", None))


def step_stock(env, action: dict[str, float] | None, ticks: int, dt_s: float):
    """``ticks`` simulation ticks of ``dt_s``; returns (terminated, truncated, info) like ours:
    terminated on a crash or on arrival, truncated at the config's ``duration``."""
    u = env.unwrapped
    ego: EgoVehicle = u.vehicle
    if action is not None:
        ego.set_controls(float(action["steering"]), float(action["acceleration"]))
    for _ in range(ticks):
        u.road.act()
        u.road.step(dt_s)
        u.steps += 1
        u.time += dt_s
        clear_wrecks(u.road, ego, u.time, u.chauffeur_wrecks)
    arrived = has_arrived(env)
    info = {"crashed": bool(ego.crashed), "offroad": bool(is_offroad(u.road, ego)),
            "red_light_violation": False, "arrived": arrived}
    truncated = bool(u.time >= u.config.get("duration", 40) - 1e-9)
    return bool(ego.crashed) or arrived, truncated, info
