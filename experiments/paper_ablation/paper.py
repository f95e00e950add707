"""The paper's ablation as data: Table 3's definitions and Figure 7's closed-loop outcomes.

Source: Bansal, Krizhevsky, Ogale, "ChauffeurNet", arXiv 1812.03079, Table 3 and Figure 7, as
transcribed in the project notes (shared/chauffeurnet-notes.md, section 6). Percent of the 20
variations of each scenario; the paper prints no numbers for Figure 8 (open loop).
"""

from __future__ import annotations

MODELS = ("m0", "m1", "m2", "m3", "m4")

DEFINITIONS = {
    "m0": "imitation with past motion dropout",
    "m1": "M0 + trajectory perturbation",
    "m2": "M1 + environment losses",
    "m3": "M2 with less imitation",
    "m4": "M2 with imitation dropout",
}

# The outcomes the paper reports per scenario, in its order, named as our outcome labels
# (chauffeurnet/evaluation/outcomes.py): the first is the scenario's success.
FIGURE7_LABELS = {
    "nudge": ("pass", "collide", "stuck"),
    "recovery": ("recover", "stuck"),
    "slow-car": ("slow", "collide", "stuck"),
}

# Percent of episodes per label of FIGURE7_LABELS, per model.
FIGURE7_PCT: dict[str, dict[str, tuple[float, ...]]] = {
    "nudge": {"m0": (20, 50, 30), "m1": (55, 45, 0), "m2": (40, 60, 0), "m3": (55, 45, 0),
              "m4": (90, 10, 0)},
    "recovery": {"m0": (0, 100), "m1": (50, 50), "m2": (50, 50), "m3": (100, 0),
                 "m4": (100, 0)},
    "slow-car": {"m0": (75, 0, 25), "m1": (95, 5, 0), "m2": (95, 5, 0), "m3": (100, 0, 0),
                 "m4": (85, 5, 10)},
}
PAPER_SCENARIOS = tuple(FIGURE7_LABELS)
EPISODES_PER_SCENARIO = 20


def model_title(model: str) -> str:
    """``m2`` -> ``M2``, as the paper writes it."""
    return model.upper()
