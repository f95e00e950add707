"""highway-env's own driving environments, as the closed loop judges them: each one's time limit
and destination. Free of highway-env imports, so that scenario names resolve without it.

Time limits count from reset, the expert's warm-up included, and are long enough for the
expert to complete its route on the held-out seeds 10000..10049 (``python -m
chauffeurnet.evaluate planner=expert scenarios=[stock/...] episodes=50 seed_offset=10000``,
README: the generalization suite); an env's own ``duration`` is often shorter than the
warm-up plus the route (roundabout-v0: 11 s, intersection-v1: 13 s).
``rollout.env_config.duration`` overrides them.

Destinations: the ego arrives when its centre is within ``ARRIVAL_MARGIN_M`` of the end of its
route. The route is the one the env plans for its ego (roundabout-v0, u-turn-v0), the exit it
assigns (intersection-v1's ``destination``, exit-v0's exit), or else the road ahead up to its end
(merge-v0, two-way-v0). Where the road ahead has no end within ``ROUTE_HORIZON_M`` (highway-v0's
10 km lanes, racetrack-v0's loop) there is no destination: the episode is judged on the time
limit (pass when it ends without collision, off-road or standing still with the way free) and
route completion is not defined (NaN).
"""

from __future__ import annotations

from dataclasses import dataclass

ARRIVAL_MARGIN_M = 5.0
ROUTE_HORIZON_M = 2000.0


@dataclass(frozen=True)
class StockEnv:
    time_limit_s: float  # [s] from reset, warm-up included
    destination_node: str | None = None  # route to this node; None: the env's route or the road


STOCK_ENVS: dict[str, StockEnv] = {
    "highway-v0": StockEnv(40.0),  # its own duration; no destination
    "highway-fast-v0": StockEnv(30.0),  # its own duration; no destination
    "merge-v0": StockEnv(40.0),  # to the end of the road after the merge
    "roundabout-v0": StockEnv(40.0),  # the exit its route takes
    "intersection-v1": StockEnv(40.0),  # the exit of its config's destination (o1 by default)
    "racetrack-v0": StockEnv(60.0),  # a loop: no destination (its own 300 s is only longer)
    "exit-v0": StockEnv(40.0, destination_node="exit"),  # the off-ramp
    "two-way-v0": StockEnv(60.0),  # to the end of the two-way road
    "u-turn-v0": StockEnv(60.0),  # its route through the U-turn
}
