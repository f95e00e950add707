"""Signal timing, and traffic that stops at red and goes on green."""

from __future__ import annotations

import numpy as np
import pytest
from highway_env.road.lane import StraightLane
from highway_env.road.road import RoadNetwork

from chauffeurnet.sim.lights import (
    PhaseTiming,
    SignalController,
    SignalHead,
    StopPoint,
    split_phase_timings,
)
from chauffeurnet.sim.road import SignalRoad
from chauffeurnet.sim.vehicles import TrafficVehicle
from rasterizer.scene import LightState

G, Y, R = LightState.GREEN, LightState.YELLOW, LightState.RED


def test_phase_cycles_as_configured() -> None:
    timing = PhaseTiming(green_s=5.0, yellow_s=2.0, red_s=3.0, offset_s=1.0)
    times = [1.0, 5.9, 6.0, 7.9, 8.0, 10.9, 11.0, 0.9]
    assert [timing.state_at(t) for t in times] == [G, G, Y, Y, R, R, G, R]
    assert timing.cycle_s == 10.0


def test_split_phase_gives_one_green_at_a_time_with_all_red_between() -> None:
    groups = split_phase_timings(["a", "b", "c"], green_s=4.0, yellow_s=1.0, all_red_s=1.0)
    for t in np.arange(0.0, 36.0, 0.1):
        states = [g.state_at(t) for g in groups.values()]
        assert sum(s != R for s in states) <= 1
    assert [g.state_at(5.5) for g in groups.values()] == [R, R, R]  # clearance
    assert [g.state_at(6.0) for g in groups.values()] == [R, G, R]


def test_controller_answers_per_lane() -> None:
    heads = [SignalHead("l0", "a", (StopPoint(("x", "y", 0), 50.0),))]
    controller = SignalController({"a": PhaseTiming(3.0, 1.0, 2.0)}, heads)
    assert controller.lane_state(("x", "y", 0), 3.5) == Y
    assert controller.lane_state(("x", "y", 1), 3.5) is None
    assert controller.stop_on(("x", "y", 0)).s_m == 50.0
    with pytest.raises(ValueError):
        SignalController({}, heads)


def _road_with_light(timing: PhaseTiming) -> SignalRoad:
    net = RoadNetwork()
    net.add_lane("a", "b", StraightLane([0, 0], [100, 0], speed_limit=12.0))
    net.add_lane("b", "c", StraightLane([100, 0], [300, 0], speed_limit=12.0))
    heads = [SignalHead("l0", "g", (StopPoint(("a", "b", 0), 100.0),))]
    return SignalRoad(net, np.random.default_rng(0), SignalController({"g": timing}, heads))


def _front_s(vehicle: TrafficVehicle) -> float:
    return vehicle.position[0] + vehicle.LENGTH / 2


def test_traffic_stops_at_red_and_goes_on_green() -> None:
    road = _road_with_light(PhaseTiming(green_s=10.0, yellow_s=3.0, red_s=20.0, offset_s=20.0))
    car = TrafficVehicle(road, [40.0, 0.0], 0.0, 10.0, target_speed=12.0)
    car.plan_route_to("c")
    road.vehicles.append(car)
    dt_s = 0.1
    while road.time_s < 19.9:  # red until t = 20 s
        road.act()
        road.step(dt_s)
        assert _front_s(car) < 100.0
    assert car.speed < 0.1 and _front_s(car) > 95.0
    while road.time_s < 28.0:
        road.act()
        road.step(dt_s)
    assert car.position[0] > 110.0 and car.speed > 5.0


def test_yellow_when_too_close_to_stop_goes_on() -> None:
    # yellow from t = 0 with the car 8 m before the line at 11 m/s: 7.6 m/s2 to stop, so go
    road = _road_with_light(PhaseTiming(green_s=0.0, yellow_s=3.0, red_s=20.0, offset_s=0.0))
    car = TrafficVehicle(road, [100.0 - 8.0 - 2.5, 0.0], 0.0, 11.0, target_speed=12.0)
    car.plan_route_to("c")
    road.vehicles.append(car)
    for _ in range(15):
        road.act()
        road.step(0.1)
    assert _front_s(car) > 100.0


def test_yellow_with_room_to_stop_stops() -> None:
    road = _road_with_light(PhaseTiming(green_s=0.0, yellow_s=3.0, red_s=20.0, offset_s=0.0))
    car = TrafficVehicle(road, [40.0, 0.0], 0.0, 11.0, target_speed=12.0)
    car.plan_route_to("c")
    road.vehicles.append(car)
    for _ in range(150):
        road.act()
        road.step(0.1)
        assert _front_s(car) < 100.0
