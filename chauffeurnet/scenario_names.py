"""Short scenario names (``nudge``) <-> Gymnasium ids (``chauffeurnet/nudge-v0``).

Names without a namespace are ours; ``stock/<id>`` names a highway-env environment
(``stock/highway-v0``: any of highway-env's driving environments; those of
``chauffeurnet.stock_envs.STOCK_ENVS`` have a time limit and destination of their own). Full
ids are accepted anywhere a name is.
"""

from __future__ import annotations

from chauffeurnet.stock_envs import STOCK_ENVS

# Our scenarios, the one table of them: short name -> the class Gymnasium makes (a
# ``module:Class`` string, so highway-env is only imported when an env is made). Importing
# ``chauffeurnet`` registers each as ``chauffeurnet/<name>-v0``. Adding a scenario: README, "Add
# a scenario".
ENTRY_POINTS = {
    "highway": "chauffeurnet.sim.scenarios.straight:HighwayEnv",
    "merge": "chauffeurnet.sim.scenarios.stock_roads:MergeEnv",
    "roundabout": "chauffeurnet.sim.scenarios.stock_roads:RoundaboutEnv",
    "signalized-intersection": "chauffeurnet.sim.scenarios.intersection:SignalizedIntersectionEnv",
    "curvy-road": "chauffeurnet.sim.scenarios.curvy:CurvyRoadEnv",
    "nudge": "chauffeurnet.sim.scenarios.straight:NudgeEnv",
    "slow-car": "chauffeurnet.sim.scenarios.straight:SlowCarEnv",
    "recovery": "chauffeurnet.sim.scenarios.curvy:RecoveryEnv",
    # harder variants, for the generalization suite (conf/suite/generalization.yaml)
    "dense-highway": "chauffeurnet.sim.scenarios.harder:DenseHighwayEnv",
    "nudge-two-oncoming": "chauffeurnet.sim.scenarios.harder:NudgeTwoOncomingEnv",
    "busy-intersection": "chauffeurnet.sim.scenarios.harder:BusyIntersectionEnv",
    "hard-recovery": "chauffeurnet.sim.scenarios.harder:HardRecoveryEnv",
}
# Each harder variant -> the scenario whose outcome rules judge it.
HARDER_VARIANTS = {"dense-highway": "highway", "nudge-two-oncoming": "nudge",
                   "busy-intersection": "signalized-intersection", "hard-recovery": "recovery"}
# The eight scenarios of the demo, the training mix and the paper suite.
SCENARIOS = tuple(name for name in ENTRY_POINTS if name not in HARDER_VARIANTS)


def env_id(name: str) -> str:
    """The Gymnasium id of a scenario name; raises ValueError naming the unknown name."""
    if name in ENTRY_POINTS:
        return f"chauffeurnet/{name}-v0"
    if name.startswith("stock/") and name.count("/") == 1 and len(name) > len("stock/"):
        return name.removeprefix("stock/")
    if "/" in name or name in STOCK_ENVS:
        return name
    known = ", ".join((*ENTRY_POINTS, *(f"stock/{s}" for s in STOCK_ENVS)))
    raise ValueError(f"unknown scenario '{name}'; known: {known}")


def judged_as(name: str) -> str:
    """The scenario whose outcome rules and success label apply: a harder variant's parent,
    else the name itself."""
    return HARDER_VARIANTS.get(name, name)


def is_ours(name: str) -> bool:
    """Whether a scenario name or id is one of ``chauffeurnet.sim``'s (not highway-env's own)."""
    return env_id(name).startswith("chauffeurnet/")


def file_stem(name: str, seed: int) -> str:
    """A file-system-safe stem for one episode of a scenario."""
    return f"{name.replace('/', '_')}_{seed:06d}"
