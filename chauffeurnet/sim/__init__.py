"""highway-env extensions: traffic lights, speed-limit zones, the expert, the scenarios.

Importing this registers the scenarios of ``chauffeurnet.scenario_names.ENTRY_POINTS`` with
Gymnasium under the ``chauffeurnet/`` namespace. Entry points are strings, so highway-env is
only imported when an env is made. It also gives SDL a runtime directory where none is set
(chauffeurnet.sim.display), so that rendering an env prints no error.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from chauffeurnet.scenario_names import ENTRY_POINTS, env_id
from chauffeurnet.sim.display import ensure_runtime_dir

# Gymnasium id -> entry point, of every scenario of the table when this was imported.
SCENARIOS = {env_id(name): entry_point for name, entry_point in ENTRY_POINTS.items()}


def register_scenarios() -> None:
    """Register every scenario of the table that Gymnasium does not know yet (run at import)."""
    for name, entry_point in ENTRY_POINTS.items():
        if env_id(name) not in registry:
            register(id=env_id(name), entry_point=entry_point)


register_scenarios()
ensure_runtime_dir()
