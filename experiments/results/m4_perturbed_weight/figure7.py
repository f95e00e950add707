"""This folder's Figure 7 chart: our M0 and M4 on the paper's 20 variations, beside the paper's.

    PYTHONPATH=. python experiments/results/m4_perturbed_weight/figure7.py

Reads the per-episode rows of the evaluations (seeds 0..19 of each of the paper's scenarios) with
the study's own readers, and draws them with its chart (experiments/paper_ablation/) to
``figure7.png`` here.
"""

from __future__ import annotations

from pathlib import Path

from experiments.paper_ablation.figures import figure7_chart
from experiments.paper_ablation.paper import EPISODES_PER_SCENARIO
from experiments.paper_ablation.results import read_episodes, summaries
from experiments.paper_ablation.tables import figure7_entries

HERE = Path(__file__).resolve().parent
RESULTS = HERE.parent
EVALUATIONS = {  # model -> the evaluation folders that hold its three scenarios
    "m0": [RESULTS / "m4_fine_tuning_v5/test/m0_ema_2500",
           RESULTS / "m4_fine_tuning_v5/test/m0_ema_2500_slow"],
    "m4": [HERE / "test/nudge", HERE / "test/recovery", HERE / "test/slow"],
}


def main() -> None:
    ours = {}
    for model, folders in EVALUATIONS.items():
        rows = [r for r in read_episodes(folders) if int(r["seed"]) < EPISODES_PER_SCENARIO]
        ours[model] = summaries(rows)
    entries = figure7_entries(ours, models=tuple(EVALUATIONS))
    if short := [(e.model, e.scenario, e.episodes) for e in entries
                 if e.episodes != EPISODES_PER_SCENARIO]:
        raise ValueError(f"(model, scenario, episodes among seeds 0..19) short of "
                         f"{EPISODES_PER_SCENARIO}: {short}")
    print(figure7_chart(entries, HERE / "figure7.png"))


if __name__ == "__main__":
    main()
