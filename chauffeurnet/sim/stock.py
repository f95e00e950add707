"""highway-env's own environments (highway-v0, merge-v0, ...) driven like ours: the stock ego is
replaced by our EgoVehicle at the same state, so the expert can drive the warm-up and external
commands drive the rest, and the simulation is stepped tick by tick with the same info flags.
Stock traffic keeps highway-env's own behaviour."""

from __future__ import annotations

from chauffeurnet.sim.expert import EgoVehicle
from chauffeurnet.sim.road import is_offroad


def adopt_stock_env(env) -> EgoVehicle:
    """Swap the stock ego for an EgoVehicle (expert mode) on the same lane, pose and speed."""
    u = env.unwrapped
    stock = u.vehicle
    ego = EgoVehicle(u.road, stock.position.copy(), float(stock.heading), float(stock.speed))
    ego.target_lane_index = stock.lane_index
    route = getattr(stock, "route", None)
    if route:
        ego.route = list(route)
    u.road.vehicles[u.road.vehicles.index(stock)] = ego
    u.controlled_vehicles = [ego]
    return ego


def step_stock(env, action: dict[str, float] | None, ticks: int, dt_s: float):
    """``ticks`` simulation ticks of ``dt_s``; returns (terminated, truncated, info) like ours."""
    u = env.unwrapped
    ego: EgoVehicle = u.vehicle
    if action is not None:
        ego.set_controls(float(action["steering"]), float(action["acceleration"]))
    for _ in range(ticks):
        u.road.act()
        u.road.step(dt_s)
        u.steps += 1
        u.time += dt_s
    info = {"crashed": bool(ego.crashed), "offroad": bool(is_offroad(u.road, ego)),
            "red_light_violation": False, "arrived": False}
    truncated = bool(u.time >= u.config.get("duration", 40) - 1e-9)
    return bool(ego.crashed), truncated, info
