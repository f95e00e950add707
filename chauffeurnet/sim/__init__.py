"""highway-env extensions: traffic lights, speed-limit zones, the expert, the scenarios.

Importing this registers the scenarios with Gymnasium under the ``chauffeurnet/`` namespace.
Entry points are strings, so highway-env is only imported when an env is made.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

SCENARIOS = {
    "chauffeurnet/highway-v0": "chauffeurnet.sim.scenarios.straight:HighwayEnv",
    "chauffeurnet/merge-v0": "chauffeurnet.sim.scenarios.stock_roads:MergeEnv",
    "chauffeurnet/roundabout-v0": "chauffeurnet.sim.scenarios.stock_roads:RoundaboutEnv",
    "chauffeurnet/signalized-intersection-v0":
        "chauffeurnet.sim.scenarios.intersection:SignalizedIntersectionEnv",
    "chauffeurnet/curvy-road-v0": "chauffeurnet.sim.scenarios.curvy:CurvyRoadEnv",
    "chauffeurnet/nudge-v0": "chauffeurnet.sim.scenarios.straight:NudgeEnv",
    "chauffeurnet/slow-car-v0": "chauffeurnet.sim.scenarios.straight:SlowCarEnv",
    "chauffeurnet/recovery-v0": "chauffeurnet.sim.scenarios.curvy:RecoveryEnv",
}

for _env_id, _entry_point in SCENARIOS.items():
    if _env_id not in registry:
        register(id=_env_id, entry_point=_entry_point)
