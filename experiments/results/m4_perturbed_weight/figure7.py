"""This folder's Figure 7 chart: our M0 and M4 on the paper's 20 variations, beside the paper's.

    PYTHONPATH=. python experiments/results/m4_perturbed_weight/figure7.py

Reads the per-episode rows of the evaluations (seeds 0..19 of each of the paper's scenarios)
and draws them with the study's chart (experiments/paper_ablation/figures.py) to
``figure7.png`` here.
"""

from __future__ import annotations

import csv
from collections import Counter
from pathlib import Path

from chauffeurnet.evaluation.outcomes import labels_of
from experiments.paper_ablation.figures import figure7_chart
from experiments.paper_ablation.paper import EPISODES_PER_SCENARIO, FIGURE7_LABELS, FIGURE7_PCT
from experiments.paper_ablation.tables import Figure7Entry

HERE = Path(__file__).resolve().parent
RESULTS = HERE.parent
EPISODES = {  # model -> the episodes.csv files that hold its three scenarios
    "m0": [RESULTS / "m4_fine_tuning_v5/test/m0_ema_2500/episodes.csv",
           RESULTS / "m4_fine_tuning_v5/test/m0_ema_2500_slow/episodes.csv"],
    "m4": [HERE / "test/nudge/episodes.csv", HERE / "test/recovery/episodes.csv",
           HERE / "test/slow/episodes.csv"],
}


def outcome_pct(files: list[Path], scenario: str) -> tuple[dict[str, float], int]:
    """Percent of each outcome label over seeds 0..19 of ``scenario``, and the episode count."""
    outcomes = []
    for path in files:
        with path.open() as f:
            outcomes += [row["outcome"] for row in csv.DictReader(f)
                         if row["scenario"] == scenario
                         and int(row["seed"]) < EPISODES_PER_SCENARIO]
    counts = Counter(outcomes)
    return {label: 100.0 * counts[label] / len(outcomes) for label in labels_of(scenario)}, \
        len(outcomes)


def main() -> None:
    entries = []
    for scenario, labels in FIGURE7_LABELS.items():
        for model, files in EPISODES.items():
            pct, episodes = outcome_pct(files, scenario)
            if episodes != EPISODES_PER_SCENARIO:
                raise ValueError(f"{model} has {episodes} episodes of {scenario} among seeds "
                                 f"0..19 in {[str(p) for p in files]}")
            other = {x: v for x, v in pct.items() if x not in labels and v > 0}
            entries.append(Figure7Entry(scenario, model, FIGURE7_PCT[scenario][model],
                                        tuple(pct[x] for x in labels), other, episodes))
    print(figure7_chart(entries, HERE / "figure7.png"))


if __name__ == "__main__":
    main()
