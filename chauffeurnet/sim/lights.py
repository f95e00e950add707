"""Traffic signals: fixed-time phase plans per light group, stop points on controlled lanes.

highway-env has no traffic lights. A ``SignalController`` holds light groups (each a
green -> yellow -> red cycle with an offset) and signal heads (each in one group, controlling
one or more lanes, with a stop point on each). Everything is a pure function of simulation
time, so the state of any light at any time can be queried without stepping anything.
"""

from __future__ import annotations

from dataclasses import dataclass

from rasterizer.scene import LightState

LaneIndex = tuple[str, str, int]


@dataclass(frozen=True)
class PhaseTiming:
    """One light group's fixed-time cycle: green, then yellow, then red, repeating.

    ``offset_s`` is when (in simulation time) a green phase starts; the cycle repeats every
    ``green_s + yellow_s + red_s`` seconds before and after it.
    """

    green_s: float
    yellow_s: float
    red_s: float
    offset_s: float = 0.0

    def __post_init__(self) -> None:
        if min(self.green_s, self.yellow_s, self.red_s) < 0 or self.cycle_s <= 0:
            raise ValueError(f"phase durations must be >= 0 with a positive cycle: {self}")

    @property
    def cycle_s(self) -> float:
        return self.green_s + self.yellow_s + self.red_s

    def state_at(self, time_s: float) -> LightState:
        t_in_cycle_s = (time_s - self.offset_s) % self.cycle_s
        if t_in_cycle_s < self.green_s:
            return LightState.GREEN
        if t_in_cycle_s < self.green_s + self.yellow_s:
            return LightState.YELLOW
        return LightState.RED


@dataclass(frozen=True)
class StopPoint:
    """Where traffic on ``lane_index`` stops: ``s_m`` metres along that lane."""

    lane_index: LaneIndex
    s_m: float


@dataclass(frozen=True)
class SignalHead:
    """A light: its group's timing decides its state; it controls the lanes of ``stops``."""

    light_id: str
    group: str
    stops: tuple[StopPoint, ...]


class SignalController:
    """All lights of a road. Query by light or by lane, at any simulation time."""

    def __init__(self, groups: dict[str, PhaseTiming], heads: list[SignalHead]) -> None:
        for head in heads:
            if head.group not in groups:
                raise ValueError(f"light {head.light_id} is in unknown group {head.group!r}")
        self.groups = dict(groups)
        self.heads = list(heads)
        self._by_lane: dict[LaneIndex, tuple[SignalHead, StopPoint]] = {}
        for head in heads:
            for stop in head.stops:
                if stop.lane_index in self._by_lane:
                    raise ValueError(f"lane {stop.lane_index} is controlled by two lights")
                self._by_lane[stop.lane_index] = (head, stop)

    def light_state(self, head: SignalHead, time_s: float) -> LightState:
        return self.groups[head.group].state_at(time_s)

    def states(self, time_s: float) -> list[LightState]:
        """State of every head, in ``heads`` order."""
        return [self.light_state(head, time_s) for head in self.heads]

    def stop_on(self, lane_index: LaneIndex) -> StopPoint | None:
        """The stop point on a lane, or None when no light controls it."""
        entry = self._by_lane.get(tuple(lane_index))
        return entry[1] if entry else None

    def lane_state(self, lane_index: LaneIndex, time_s: float) -> LightState | None:
        """The light state governing a lane, or None when the lane is uncontrolled."""
        entry = self._by_lane.get(tuple(lane_index))
        return self.light_state(entry[0], time_s) if entry else None

    def stop_points(self) -> list[tuple[SignalHead, StopPoint]]:
        return [(head, stop) for head in self.heads for stop in head.stops]


def split_phase_timings(
    group_names: list[str],
    green_s: float,
    yellow_s: float,
    all_red_s: float,
    shift_s: float = 0.0,
) -> dict[str, PhaseTiming]:
    """Groups served one after another, with an all-red clearance between them.

    Only one group has right of way at any time, so turning traffic never meets conflicting
    traffic inside the junction (our choice: it keeps yielding logic out of the signalised
    scenario). ``shift_s`` moves the whole plan in time (the seed uses it to vary arrival).
    """
    slot_s = green_s + yellow_s + all_red_s
    red_s = slot_s * len(group_names) - green_s - yellow_s
    return {
        name: PhaseTiming(green_s, yellow_s, red_s, offset_s=shift_s + k * slot_s)
        for k, name in enumerate(group_names)
    }
