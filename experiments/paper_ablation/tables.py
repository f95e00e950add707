"""The report's tables, as Markdown (and Figure 7 also as long-format CSV rows)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from chauffeurnet.evaluation.outcomes import labels_of, success_of
from chauffeurnet.evaluation.statistics import wilson_interval
from chauffeurnet.scenario_names import SCENARIOS
from experiments.paper_ablation.paper import (
    EPISODES_PER_SCENARIO,
    FIGURE7_LABELS,
    FIGURE7_PCT,
    MODELS,
    PAPER_SCENARIOS,
    model_title,
)

Summaries = Mapping[str, Mapping[str, Any]]  # scenario -> the suite's summary of it
Interval = tuple[float, float]  # 95 % Wilson interval (low, high), percent
MISSING = "—"


@dataclass(frozen=True)
class Figure7Entry:
    """One (scenario, model) cell of Figure 7: ours beside the paper's."""

    scenario: str
    model: str
    paper_pct: tuple[float, ...]  # per FIGURE7_LABELS[scenario]
    paper_ci_pct: tuple[Interval, ...]  # of paper_pct, from the paper's 20 variations
    ours_pct: tuple[float, ...] | None  # the same labels; None: no episodes of ours
    ours_ci_pct: tuple[Interval, ...] | None  # of ours_pct
    other_pct: dict[str, float]  # our outcomes the paper has no column for (non-zero only)
    other_ci_pct: dict[str, Interval]  # of other_pct
    episodes: int


def _interval(summary: Mapping[str, Any], label: str) -> Interval:
    return summary[f"{label}_ci_low_pct"], summary[f"{label}_ci_high_pct"]


def _paper_interval(pct: float) -> Interval:
    """The interval of one of the paper's percentages of its 20 variations."""
    successes = round(pct * EPISODES_PER_SCENARIO / 100)
    low, high = wilson_interval(successes, EPISODES_PER_SCENARIO)
    return 100 * low, 100 * high


def figure7_entries(ours: Mapping[str, Summaries],
                    models: tuple[str, ...] = MODELS) -> list[Figure7Entry]:
    """Every (scenario, model) of the paper's Figure 7; ``ours`` maps model -> summaries."""
    entries = []
    for scenario, labels in FIGURE7_LABELS.items():
        for model in models:
            paper = FIGURE7_PCT[scenario][model]
            paper_ci = tuple(_paper_interval(v) for v in paper)
            summary = ours.get(model, {}).get(scenario)
            if summary is None:
                entries.append(Figure7Entry(scenario, model, paper, paper_ci, None, None, {},
                                            {}, 0))
                continue
            others = [x for x in labels_of(scenario)
                      if x not in labels and summary[f"{x}_pct"] > 0]
            entries.append(Figure7Entry(
                scenario, model, paper, paper_ci, tuple(summary[f"{x}_pct"] for x in labels),
                tuple(_interval(summary, x) for x in labels),
                {x: summary[f"{x}_pct"] for x in others},
                {x: _interval(summary, x) for x in others}, summary["episodes"]))
    return entries


def _rate(pct: float, ci: Interval) -> str:
    return f"{pct:.0f} [{ci[0]:.0f}, {ci[1]:.0f}]"


def _cell(pct: tuple[float, ...], ci: tuple[Interval, ...],
          other: Mapping[str, tuple[float, Interval]] | None = None,
          episodes: int = EPISODES_PER_SCENARIO) -> str:
    """``55 [34, 74] / 45 [26, 66]``, then ``+ 5 [1, 24] offroad`` per outcome in ``other``
    (label -> percent, interval), then ``(n=...)`` where the episodes are not 20."""
    text = " / ".join(_rate(v, c) for v, c in zip(pct, ci, strict=True))
    if other:
        text += " + " + ", ".join(f"{_rate(v, c)} {label}" for label, (v, c) in other.items())
    if episodes != EPISODES_PER_SCENARIO:
        text += f" (n={episodes})"
    return text


def figure7_markdown(entries: list[Figure7Entry], looked_in: Mapping[str, list[Path]]) -> str:
    """The table of Figure 7, ours beside the paper's, then a line for each model with missing
    results saying where they were looked for."""
    models = list(dict.fromkeys(e.model for e in entries))
    header = ["scenario (outcomes)"] + [f"{model_title(m)} {who}" for m in models
                                        for who in ("ours", "paper")]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for scenario in dict.fromkeys(e.scenario for e in entries):
        row = [f"{scenario} ({' / '.join(FIGURE7_LABELS[scenario])})"]
        for e in (e for e in entries if e.scenario == scenario):
            other = {x: (v, e.other_ci_pct[x]) for x, v in e.other_pct.items()}
            ours = (MISSING if e.ours_pct is None or e.ours_ci_pct is None else
                    _cell(e.ours_pct, e.ours_ci_pct, other, e.episodes))
            row += [ours, _cell(e.paper_pct, e.paper_ci_pct)]
        lines.append("| " + " | ".join(row) + " |")
    lines += ["", f"Percent of episodes (seeds 0..{EPISODES_PER_SCENARIO - 1}; the paper's: its "
              f"{EPISODES_PER_SCENARIO} variations) per outcome [95 % Wilson interval]. "
              "\"+ x label\": our episodes with an outcome the paper has no column for; "
              f"\"n=\": the episodes counted where they are not {EPISODES_PER_SCENARIO}; "
              f"{MISSING}: no results."]
    for model in models:
        absent = [e.scenario for e in entries if e.model == model and e.ours_pct is None]
        if absent:
            where = ", ".join(f"`{p}`" for p in looked_in.get(model, [])) or "no folder given"
            lines.append(f"- {model_title(model)}: no closed-loop episodes of "
                         f"{', '.join(absent)} (looked for episodes.csv in {where}).")
    return "\n".join(lines) + "\n"


def figure7_csv_rows(entries: list[Figure7Entry]) -> list[dict[str, Any]]:
    """Long format: one row per (scenario, model, source, outcome), with the 95 % Wilson
    interval of its percent."""
    rows = []
    for e in entries:
        labels = FIGURE7_LABELS[e.scenario]
        sources = [("paper", EPISODES_PER_SCENARIO, dict(zip(labels, e.paper_pct, strict=True)),
                    dict(zip(labels, e.paper_ci_pct, strict=True)))]
        if e.ours_pct is not None and e.ours_ci_pct is not None:
            sources.append(("ours", e.episodes,
                            {**dict(zip(labels, e.ours_pct, strict=True)), **e.other_pct},
                            {**dict(zip(labels, e.ours_ci_pct, strict=True)),
                             **e.other_ci_pct}))
        for source, episodes, pct, ci in sources:
            rows += [{"scenario": e.scenario, "model": e.model, "source": source,
                      "outcome": label, "pct": value, "ci_low_pct": ci[label][0],
                      "ci_high_pct": ci[label][1], "episodes": episodes}
                     for label, value in pct.items()]
    return rows


def _suite_order(scenarios: set[str]) -> list[str]:
    ordered = [*PAPER_SCENARIOS, *SCENARIOS, *sorted(scenarios)]
    return [s for s in dict.fromkeys(ordered) if s in scenarios]


def suite_markdown(planners: Mapping[str, Summaries]) -> str:
    """Every scenario of any planner: success percent with its 95 % Wilson interval and mean
    score per planner."""
    scenarios = _suite_order({s for summaries in planners.values() for s in summaries})
    names = list(planners)
    lines = ["| scenario (success) | " + " | ".join(names) + " |", "|" + "---|" * (len(names) + 1)]
    for scenario in scenarios:
        success = success_of(scenario)
        row = [f"{scenario} ({success})"]
        for name in names:
            s = planners[name].get(scenario)
            if s is None:
                row.append(MISSING)
                continue
            text = (f"{s[f'{success}_pct']:.0f} % [{s[f'{success}_ci_low_pct']:.0f}, "
                    f"{s[f'{success}_ci_high_pct']:.0f}] · {s['mean_score']:.2f}")
            if s["episodes"] != EPISODES_PER_SCENARIO:
                text += f" (n={s['episodes']})"
            row.append(text)
        lines.append("| " + " | ".join(row) + " |")
    lines += ["", "Each cell: percent of episodes with the scenario's success outcome [95 % "
              "Wilson interval] · mean nuPlan-style score (0..1; README, Evaluate). "
              f"\"n=\": episodes where they are not {EPISODES_PER_SCENARIO}; {MISSING}: not run."]
    return "\n".join(lines) + "\n"


def open_loop_markdown(open_loop: Mapping[str, Mapping[str, Mapping[str, float]]]) -> str:
    """Mean L2 over waypoints w0..w9 in metres, per model, beside constant velocity."""
    lines = ["| model | clean: model | clean: constant velocity | perturbed: model | "
             "perturbed: constant velocity | validation samples |", "|---|---|---|---|---|---|"]
    for model, m in open_loop.items():
        cells = [f"{m[split][f'{who}_l2_m_mean']:.2f} m" for split in ("clean", "perturbed")
                 for who in ("model", "cv")]
        lines.append(f"| {model_title(model)} | " + " | ".join(cells)
                     + f" | {m['clean']['samples']} |")
    return "\n".join(lines) + "\n"
