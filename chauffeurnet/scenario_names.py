"""Short scenario names (``nudge``) <-> Gymnasium ids (``chauffeurnet/nudge-v0``).

Names without a namespace are ours; ``stock/<id>`` names a highway-env environment
(``stock/highway-v0``). Full ids are accepted anywhere a name is.
"""

from __future__ import annotations

SCENARIOS = (
    "highway",
    "merge",
    "roundabout",
    "signalized-intersection",
    "curvy-road",
    "nudge",
    "slow-car",
    "recovery",
)
STOCK_ENVS = ("highway-v0", "merge-v0", "roundabout-v0", "intersection-v1", "racetrack-v0")


def env_id(name: str) -> str:
    """The Gymnasium id of a scenario name; raises ValueError naming the unknown name."""
    if name in SCENARIOS:
        return f"chauffeurnet/{name}-v0"
    if name.startswith("stock/") and name.removeprefix("stock/") in STOCK_ENVS:
        return name.removeprefix("stock/")
    if "/" in name or name in STOCK_ENVS:
        return name
    known = ", ".join(SCENARIOS + tuple(f"stock/{s}" for s in STOCK_ENVS))
    raise ValueError(f"unknown scenario '{name}'; known: {known}")


def is_ours(name: str) -> bool:
    """Whether a scenario name or id is one of ``chauffeurnet.sim``'s (not highway-env's own)."""
    return env_id(name).startswith("chauffeurnet/")


def file_stem(name: str, seed: int) -> str:
    """A file-system-safe stem for one episode of a scenario."""
    return f"{name.replace('/', '_')}_{seed:06d}"
