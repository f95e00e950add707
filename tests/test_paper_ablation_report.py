"""The ablation report (experiments/paper_ablation) from small hand-written evaluation folders."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from experiments.paper_ablation.layout import ModelSources
from experiments.paper_ablation.paper import FIGURE7_LABELS, FIGURE7_PCT, MODELS
from experiments.paper_ablation.report import build_report
from experiments.paper_ablation.results import read_episodes, summaries
from experiments.paper_ablation.tables import figure7_entries, figure7_markdown, suite_markdown


def write_episodes(folder: Path, outcomes: dict[str, list[str]], planner: str = "p") -> Path:
    """An episodes.csv with the columns the report reads, seeds 0.. per scenario."""
    folder.mkdir(parents=True, exist_ok=True)
    with (folder / "episodes.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, ["scenario", "seed", "planner", "outcome", "score",
                                    "route_completion"])
        writer.writeheader()
        for scenario, labels in outcomes.items():
            for seed, label in enumerate(labels):
                writer.writerow({"scenario": scenario, "seed": seed, "planner": planner,
                                 "outcome": label, "score": 1.0 if label in ("pass", "recover",
                                                                            "slow") else 0.0,
                                 "route_completion": 1.0})
    return folder


M2_OUTCOMES = {"nudge": ["pass", "pass", "collide", "stuck"],
               "recovery": ["recover", "recover", "offroad", "stuck"],
               "slow-car": ["slow"] * 20}


def open_loop_json(path: Path, scale: float) -> Path:
    metrics = {}
    for split, cv_slope in (("clean", 0.6), ("perturbed", 2.0)):
        m = {f"model_l2_px_w{k}": scale * (k + 1) for k in range(10)}
        m.update({f"cv_l2_px_w{k}": cv_slope * (k + 1) for k in range(10)})
        m.update(model_l2_px_mean=scale * 5.5, model_l2_m_mean=scale * 5.5 * 0.4,
                 cv_l2_px_mean=cv_slope * 5.5, cv_l2_m_mean=cv_slope * 5.5 * 0.4, samples=40)
        metrics[split] = m
    path.write_text(json.dumps(metrics))
    return path


def test_paper_numbers_cover_every_model_and_add_up():
    for scenario, labels in FIGURE7_LABELS.items():
        assert set(FIGURE7_PCT[scenario]) == set(MODELS)
        for pct in FIGURE7_PCT[scenario].values():
            assert len(pct) == len(labels) and sum(pct) == 100


def test_figure7_percentages_from_episode_rows(tmp_path):
    ours = {"m2": summaries(read_episodes([write_episodes(tmp_path / "m2", M2_OUTCOMES)]))}
    entries = {(e.scenario, e.model): e for e in figure7_entries(ours)}
    nudge = entries[("nudge", "m2")]
    assert nudge.ours_pct == (50.0, 25.0, 25.0) and nudge.episodes == 4
    assert nudge.ours_ci_pct[0] == pytest.approx((15.0, 85.0), abs=0.05)  # Wilson, 2 of 4
    assert nudge.paper_pct == (40, 60, 0)
    assert nudge.paper_ci_pct[0] == pytest.approx((21.9, 61.3), abs=0.05)  # 8 of 20
    # The paper has no off-road column for recovery: ours shows it beside recover / stuck.
    recovery = entries[("recovery", "m2")]
    assert recovery.ours_pct == (50.0, 25.0) and recovery.other_pct == {"offroad": 25.0}
    assert entries[("slow-car", "m2")].ours_pct == (100.0, 0.0, 0.0)
    table = figure7_markdown(list(entries.values()), {"m2": [tmp_path / "m2"]})
    row = {line.split(" | ")[0]: line.split(" | ") for line in table.splitlines()}
    header = table.splitlines()[0].split(" | ")
    m2_ours, m2_paper = header.index("M2 ours"), header.index("M2 paper")
    assert row["| nudge (pass / collide / stuck)"][m2_ours] == \
        "50 [15, 85] / 25 [5, 70] / 25 [5, 70] (n=4)"
    assert row["| nudge (pass / collide / stuck)"][m2_paper] == \
        "40 [22, 61] / 60 [39, 78] / 0 [0, 16]"
    assert row["| recovery (recover / stuck)"][m2_ours] == \
        "50 [15, 85] / 25 [5, 70] + 25 [5, 70] offroad (n=4)"
    assert row["| slow-car (slow / collide / stuck)"][m2_ours] == \
        "100 [84, 100] / 0 [0, 16] / 0 [0, 16]"  # n=20: no note


def test_a_missing_model_is_a_dash_and_a_line_saying_where_it_was_looked_for(tmp_path):
    ours = {"m2": summaries(read_episodes([write_episodes(tmp_path / "m2", M2_OUTCOMES)]))}
    table = figure7_markdown(figure7_entries(ours), {"m1": [tmp_path / "nowhere"]})
    header = table.splitlines()[0].split(" | ")
    nudge = next(line for line in table.splitlines() if line.startswith("| nudge"))
    assert nudge.split(" | ")[header.index("M1 ours")] == "—"
    assert (f"- M1: no closed-loop episodes of nudge, recovery, slow-car (looked for "
            f"episodes.csv in `{tmp_path / 'nowhere'}`).") in table
    assert "- M0: no closed-loop episodes of nudge, recovery, slow-car (looked for " \
           "episodes.csv in no folder given)." in table
    assert "- M2:" not in table


def test_the_same_episode_in_two_folders_is_an_error(tmp_path):
    a = write_episodes(tmp_path / "a", {"nudge": ["pass"]})
    b = write_episodes(tmp_path / "b", {"nudge": ["collide"]})
    with pytest.raises(ValueError, match="nudge seed 0 is in both"):
        read_episodes([a, b])


def test_suite_table_merges_folders_and_marks_short_runs(tmp_path):
    paper = write_episodes(tmp_path / "paper", M2_OUTCOMES)
    rest = write_episodes(tmp_path / "rest", {"highway": ["pass", "collide"]})
    table = suite_markdown({"M2": summaries(read_episodes([paper, rest])),
                            "expert": summaries(read_episodes([paper]))})
    lines = table.splitlines()
    assert lines[0] == "| scenario (success) | M2 | expert |"
    assert "| nudge (pass) | 50 % [15, 85] · 0.50 (n=4) | 50 % [15, 85] · 0.50 (n=4) |" in lines
    assert "| highway (pass) | 50 % [9, 91] · 0.50 (n=2) | — |" in lines


def test_report_end_to_end(tmp_path):
    models = {
        "m0": ModelSources(tmp_path / "runs/m0/best.pt", None, open_loop_json(
            tmp_path / "m0.json", 0.5), [write_episodes(tmp_path / "m0", M2_OUTCOMES)]),
        "m2": ModelSources(tmp_path / "runs/m2/best.pt", None, open_loop_json(
            tmp_path / "m2.json", 0.4), [write_episodes(tmp_path / "m2", M2_OUTCOMES)],
            given={"closed_loop"}),
        "m4": ModelSources(tmp_path / "runs/m4/best.pt", None, tmp_path / "absent.json", []),
    }
    references = {"expert": [write_episodes(tmp_path / "expert", {"nudge": ["pass"] * 20})]}
    study = {"git": {"commit": "abc123", "dirty": False}, "machine": {"cpu_count": 2},
             "stages": {"train": [{"status": "ran", "wall_s": 60.0,
                                   "commands": ["python -m chauffeurnet.train -m ..."]}]}}
    report = build_report(tmp_path / "report", models, references, study)
    text = report.read_text()
    for part in ("figure7.png", "figure8.png", "figure7.csv", "## The whole scenario suite",
                 "No open-loop metrics for M1, M3, M4.", "commit `abc123`",
                 "`python -m chauffeurnet.train -m ...`", "given: closed loop"):
        assert part in text, part
    for name in ("figure7.png", "figure8.png", "figure7.md", "suite.md", "open_loop.md"):
        assert (tmp_path / "report" / name).stat().st_size > 0
    with (tmp_path / "report/figure7.csv").open() as f:
        rows = list(csv.DictReader(f))
    ours_m2_nudge = [r for r in rows if (r["model"], r["scenario"], r["source"]) ==
                     ("m2", "nudge", "ours")]
    assert [(r["outcome"], float(r["pct"])) for r in ours_m2_nudge] == [
        ("pass", 50.0), ("collide", 25.0), ("stuck", 25.0)]
    intervals = [bound for r in ours_m2_nudge for bound in (r["ci_low_pct"], r["ci_high_pct"])]
    assert [float(b) for b in intervals] == pytest.approx([15.0, 85.0, 4.6, 69.9, 4.6, 69.9],
                                                          abs=0.05)  # Wilson, 2 and 1 of 4
    assert sum(r["source"] == "paper" for r in rows) == 5 * 8  # 5 models x (3 + 2 + 3) labels
