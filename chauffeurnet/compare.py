"""``python -m chauffeurnet.compare A/episodes.csv B/episodes.csv [--out FILE.md]``: planner B
against planner A on the same (scenario, seed) episodes, per scenario: both success rates, the
difference B - A, the seeds only one of them succeeded on and the exact McNemar test.

Success is the scenario's success outcome (``outcomes.success_of``);
``--success-labels nudge=pass slow-car=slow`` chooses others. An episode whose rollout raised
(outcome ``error``) counts as no success, and the output says which.
"""

from __future__ import annotations

import argparse
import csv
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from chauffeurnet.atomic import write_text_atomic
from chauffeurnet.evaluation.outcomes import labels_of, success_of
from chauffeurnet.evaluation.statistics import CONFIDENCE, PairedComparison, paired_comparison

COLUMNS = ("scenario", "seed", "outcome")


@dataclass(frozen=True)
class ScenarioComparison:
    scenario: str
    success: str  # the outcome label counted as success
    paired: PairedComparison
    errors_a: tuple[int, ...]  # seeds whose rollout raised in A
    errors_b: tuple[int, ...]


def read_outcomes(path: str | os.PathLike) -> dict[tuple[str, int], str]:
    """(scenario, seed) -> outcome of an episodes.csv; a missing column, a seed that is not an
    integer or the same episode twice is an error naming the file."""
    path = Path(path)
    with path.open(newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in COLUMNS if c not in (reader.fieldnames or ())]
        if missing:
            raise ValueError(f"{path} lacks the column(s) {', '.join(missing)}; an episodes.csv "
                             f"has {', '.join(COLUMNS)}")
        outcomes: dict[tuple[str, int], str] = {}
        for line, row in enumerate(reader, start=2):
            try:
                key = (row["scenario"], int(row["seed"]))
            except ValueError:
                raise ValueError(f"{path} line {line}: seed {row['seed']!r} is not an "
                                 "integer") from None
            if key in outcomes:
                raise ValueError(f"{path} holds {key[0]} seed {key[1]} twice")
            outcomes[key] = row["outcome"]
    return outcomes


def _seeds(outcomes: Mapping[tuple[str, int], str], scenario: str) -> set[int]:
    return {seed for s, seed in outcomes if s == scenario}


def _ranges(seeds: set[int]) -> str:
    """``0..3, 7``: sorted seeds with runs shortened."""
    ordered = sorted(seeds)
    runs: list[list[int]] = []
    for seed in ordered:
        if runs and seed == runs[-1][-1] + 1:
            runs[-1].append(seed)
        else:
            runs.append([seed])
    return ", ".join(f"{r[0]}..{r[-1]}" if len(r) > 2 else ", ".join(map(str, r)) for r in runs)


def compare(path_a: str | os.PathLike, path_b: str | os.PathLike,
            success_labels: Mapping[str, str] | None = None) -> list[ScenarioComparison]:
    """Pair the episodes of two episodes.csv by (scenario, seed) and compare them per scenario
    (in A's order). Both files must hold the same seeds of the same scenarios: an error says
    which seeds only one of them has."""
    a, b = read_outcomes(path_a), read_outcomes(path_b)
    scenarios = list(dict.fromkeys(s for s, _ in [*a, *b]))
    differ = []
    for scenario in scenarios:
        seeds_a, seeds_b = _seeds(a, scenario), _seeds(b, scenario)
        parts = [f"only in {path} seed(s) {_ranges(only)}"
                 for path, only in ((path_a, seeds_a - seeds_b), (path_b, seeds_b - seeds_a))
                 if only]
        if parts:
            differ.append(f"{scenario}: {'; '.join(parts)}")
    if differ:
        raise ValueError("the two files do not hold the same episodes, so they cannot be "
                         "paired:\n  " + "\n  ".join(differ))
    chosen = dict(success_labels or {})
    for scenario, label in chosen.items():
        if scenario not in scenarios:
            raise ValueError(f"a success label is given for {scenario}, which neither file "
                             f"holds (they hold {', '.join(scenarios)})")
        if label not in labels_of(scenario):
            raise ValueError(f"{label!r} is no outcome of {scenario}; its outcomes are "
                             f"{', '.join(labels_of(scenario))}")
    out = []
    for scenario in scenarios:
        success = chosen.get(scenario, success_of(scenario))
        seeds = sorted(_seeds(a, scenario))
        paired = paired_comparison([a[(scenario, s)] == success for s in seeds],
                                   [b[(scenario, s)] == success for s in seeds])
        errors_a = tuple(s for s in seeds if a[(scenario, s)] == "error")
        errors_b = tuple(s for s in seeds if b[(scenario, s)] == "error")
        out.append(ScenarioComparison(scenario, success, paired, errors_a, errors_b))
    return out


def _pct(rate: float, ci: tuple[float, float]) -> str:
    return f"{100 * rate:.0f}% [{100 * ci[0]:.0f}, {100 * ci[1]:.0f}]"


def comparison_markdown(comparisons: list[ScenarioComparison], name_a: str,
                        name_b: str) -> str:
    """The comparison as a Markdown table, with what each column means."""
    level = f"{100 * CONFIDENCE:.0f} %"
    lines = [f"A: `{name_a}`", f"B: `{name_b}`", "",
             "| scenario (success) | paired seeds | A | B | B - A | A only | B only | "
             "McNemar p |", "|---|---|---|---|---|---|---|---|"]
    for c in comparisons:
        p = c.paired
        low, high = p.difference_ci
        lines.append(f"| {c.scenario} ({c.success}) | {p.pairs} | {_pct(p.rate_a, p.rate_a_ci)} "
                     f"| {_pct(p.rate_b, p.rate_b_ci)} | {100 * p.difference:+.0f} "
                     f"[{100 * low:+.0f}, {100 * high:+.0f}] | {p.only_a} | {p.only_b} | "
                     f"{p.mcnemar_p:.3g} |")
    lines += ["", f"A, B: percent of the paired seeds with the success outcome [{level} Wilson "
              "interval]. B - A: the difference in percentage points [its "
              f"{level} interval, Newcombe's square-and-add interval for paired proportions]. "
              "A only / B only: seeds only A / only B succeeded on. McNemar p: exact two-sided "
              "test of A only against B only."]
    raised = [(c.scenario, who, seeds) for c in comparisons
              for who, seeds in (("A", c.errors_a), ("B", c.errors_b)) if seeds]
    if raised:
        lines.append("")
    for scenario, who, seeds in raised:
        lines.append(f"- {scenario}: {who}'s rollout raised on seed(s) {_ranges(set(seeds))}, "
                     "counted as no success.")
    return "\n".join(lines) + "\n"


def _label_pair(text: str) -> tuple[str, str]:
    scenario, sep, label = text.partition("=")
    if not sep or not scenario or not label:
        raise argparse.ArgumentTypeError(f"{text!r} is not SCENARIO=LABEL")
    return scenario, label


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m chauffeurnet.compare",
        description="compare two planners' closed-loop episodes on the same seeds")
    parser.add_argument("episodes_a", type=Path, help="planner A's episodes.csv")
    parser.add_argument("episodes_b", type=Path, help="planner B's episodes.csv")
    parser.add_argument("--success-labels", nargs="+", type=_label_pair, default=[],
                        metavar="SCENARIO=LABEL",
                        help="the outcome counted as success in a scenario (default: its own)")
    parser.add_argument("--out", type=Path, help="also write the table to this Markdown file")
    args = parser.parse_args(argv)
    try:
        comparisons = compare(args.episodes_a, args.episodes_b, dict(args.success_labels))
    except (OSError, ValueError) as e:
        parser.exit(2, f"{parser.prog}: error: {e}\n")
    text = comparison_markdown(comparisons, str(args.episodes_a), str(args.episodes_b))
    print(text, end="")
    if args.out is not None:
        write_text_atomic(args.out, text)


if __name__ == "__main__":
    main()
