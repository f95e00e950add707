"""The generalization suite's table: several planners evaluated on the same held-out seeds, one
row per scenario, each cell the planner's success rate with its 95 % Wilson interval, its
collisions (how many of them ego-caused) and its mean progress relative to the first planner's
(the expert's) on the same seeds.

    python -m experiments.generalization.report LABEL=DIR [LABEL=DIR ...] [--out FILE.md]

Each DIR is the folder of one ``python -m chauffeurnet.evaluate`` run (its episodes.csv); the
first is the reference (the expert's, normally): every other planner's seeds must be among its
seeds, and a planner run on fewer of them shows its n in the cell.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np

from chauffeurnet.atomic import write_text_atomic
from chauffeurnet.evaluation.outcomes import success_of
from chauffeurnet.evaluation.statistics import wilson_interval


def read_rows(folder: Path) -> list[dict[str, str]]:
    path = folder / "episodes.csv"
    if not path.is_file():
        raise SystemExit(f"{path}: no such file (the folder of an evaluation)")
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _rate(k: int, n: int) -> str:
    low, high = wilson_interval(k, n)
    return f"{100 * k / n:.0f} [{100 * low:.0f}, {100 * high:.0f}]"


def cell(rows: list[dict[str, str]], scenario: str,
         reference_progress_m: dict[tuple[str, int], float], reference_n: int) -> str:
    """``success % [interval] · collide % (ego-caused) · progress``, for one scenario; progress
    is each episode's ``progress_m`` over the reference's on the same seed (1 where the
    reference made under 1 m, as ``episode_metrics`` counts it), capped at 1."""
    mine = [r for r in rows if r["scenario"] == scenario]
    n = len(mine)
    if not n:
        return "not run"
    success = sum(r["outcome"] == success_of(scenario) for r in mine)
    collided = sum(r["outcome"] == "collide" for r in mine)
    caused = sum(r.get("ego_caused_collision") == "True" for r in mine
                 if r["outcome"] == "collide")
    progress = []
    for r in mine:
        reference_m = reference_progress_m.get((scenario, int(r["seed"])))
        if r["outcome"] == "error" or reference_m is None:
            continue
        progress.append(min(float(r["progress_m"]) / reference_m, 1.0)
                        if reference_m > 1.0 else 1.0)
    shown = f"{np.mean(progress):.2f}" if progress else "–"
    count = f" (n={n})" if n != reference_n else ""
    return f"{_rate(success, n)} · {100 * collided / n:.0f} ({caused}) · {shown}{count}"


def table(planners: list[tuple[str, Path]]) -> str:
    loaded = [(label, read_rows(folder)) for label, folder in planners]
    reference_label, reference = loaded[0]
    scenarios = list(dict.fromkeys(r["scenario"] for r in reference))
    seeds = {s: sorted(int(r["seed"]) for r in reference if r["scenario"] == s)
             for s in scenarios}
    for label, rows in loaded[1:]:
        for s in scenarios:
            theirs = sorted(int(r["seed"]) for r in rows if r["scenario"] == s)
            outside = sorted(set(theirs) - set(seeds[s]))
            if outside:
                raise SystemExit(f"{label}: {s} has seeds {outside[:3]} that "
                                 f"{reference_label} lacks: not the same episodes")
    n = {s: len(seeds[s]) for s in scenarios}
    reference_progress_m = {(r["scenario"], int(r["seed"])): float(r["progress_m"])
                            for r in reference if r["outcome"] != "error"}
    lines = ["| scenario (success, n) | " + " | ".join(label for label, _ in loaded) + " |",
             "|---|" + "---|" * len(loaded)]
    for s in scenarios:
        lines.append(f"| {s} ({success_of(s)}, {n[s]}) | "
                     + " | ".join(cell(rows, s, reference_progress_m, n[s]) for _, rows in loaded)
                     + " |")
    return "\n".join(lines) + "\n"


def soundness_table(rows: list[dict[str, str]]) -> str:
    """The reference planner's own figures per scenario: outcomes with intervals, collisions and
    how many it caused, and route completion over its successes (mean and least)."""
    lines = ["| scenario | n | success | collide (ego-caused) | offroad | stuck | "
             "route completion on successes (mean / least) |", "|---|---|---|---|---|---|---|"]
    for s in dict.fromkeys(r["scenario"] for r in rows):
        mine = [r for r in rows if r["scenario"] == s]
        n = len(mine)
        count = {label: sum(r["outcome"] == label for r in mine)
                 for label in (success_of(s), "collide", "offroad", "stuck")}
        caused = sum(r.get("ego_caused_collision") == "True" for r in mine
                     if r["outcome"] == "collide")
        on_success = [float(r["route_completion"]) for r in mine
                      if r["outcome"] == success_of(s) and r["route_completion"] != ""]
        completion = [c for c in on_success if math.isfinite(c)]
        if completion:
            shown = f"{np.mean(completion):.2f} / {min(completion):.2f}"
        else:
            shown = "no destination" if on_success else "no success"
        lines.append(f"| {s} | {n} | {_rate(count[success_of(s)], n)} | "
                     f"{_rate(count['collide'], n)} ({caused}) | {_rate(count['offroad'], n)} | "
                     f"{_rate(count['stuck'], n)} | {shown} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("planners", nargs="+", help="LABEL=DIR, the reference first")
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--soundness", action="store_true",
                        help="the reference planner's own table (outcomes, blame, completion)")
    args = parser.parse_args()
    planners = []
    for item in args.planners:
        label, sep, folder = item.partition("=")
        if not sep:
            parser.error(f"{item!r}: expected LABEL=DIR")
        planners.append((label, Path(folder)))
    if args.soundness:
        text = soundness_table(read_rows(planners[0][1]))
        print(text)
        if args.out is not None:
            write_text_atomic(args.out, text)
        return
    text = ("Per cell: success % [95 % Wilson interval] · collisions % (of them ego-caused) · "
            "mean progress relative to the first column's on the same seed, capped at 1\n\n"
            + table(planners))
    print(text)
    if args.out is not None:
        write_text_atomic(args.out, text)


if __name__ == "__main__":
    main()
