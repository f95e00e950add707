"""python -m chauffeurnet.compare: two planners' episodes.csv paired by (scenario, seed)."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import pytest

from chauffeurnet.compare import compare, main


def write_episodes(path: Path, outcomes: dict[str, list[str]],
                   columns: tuple[str, ...] = ("scenario", "seed", "planner", "outcome")) -> Path:
    """An episodes.csv with seeds 0.. per scenario."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, columns, extrasaction="ignore")
        writer.writeheader()
        for scenario, labels in outcomes.items():
            for seed, label in enumerate(labels):
                writer.writerow({"scenario": scenario, "seed": seed, "planner": path.parent.name,
                                 "outcome": label})
    return path


@pytest.fixture
def pair(tmp_path) -> tuple[Path, Path]:
    # nudge: A passes seeds 0..9, B 0..15; recovery: both recover on 0..7, A alone on 8.
    a = write_episodes(tmp_path / "a" / "episodes.csv", {
        "nudge": ["pass"] * 10 + ["collide"] * 10,
        "recovery": ["recover"] * 9 + ["stuck"]})
    b = write_episodes(tmp_path / "b" / "episodes.csv", {
        "nudge": ["pass"] * 16 + ["collide"] * 4,
        "recovery": ["recover"] * 8 + ["stuck", "error"]})
    return a, b


def test_compare_pairs_seeds_per_scenario(pair):
    nudge, recovery = compare(*pair)
    assert (nudge.scenario, nudge.success, nudge.paired.pairs) == ("nudge", "pass", 20)
    assert (nudge.paired.only_a, nudge.paired.only_b) == (0, 6)
    assert nudge.paired.mcnemar_p == pytest.approx(2 * 0.5**6)
    assert nudge.paired.difference == pytest.approx(0.3)
    assert (recovery.success, recovery.paired.only_a, recovery.paired.only_b) == ("recover", 1, 0)
    assert recovery.errors_b == (9,) and recovery.errors_a == ()


def test_cli_prints_the_table_and_writes_it(pair, tmp_path, capsys):
    out = tmp_path / "comparison.md"
    main([str(pair[0]), str(pair[1]), "--out", str(out)])
    printed = capsys.readouterr().out
    assert out.read_text() == printed
    assert ("| nudge (pass) | 20 | 50% [30, 70] | 80% [58, 92] | +30 [" in printed)
    assert "| 0 | 6 | 0.0312 |" in printed
    assert "- recovery: B's rollout raised on seed(s) 9, counted as no success." in printed


def test_success_labels_choose_what_counts(pair):
    nudge, _ = compare(*pair, success_labels={"nudge": "collide"})
    assert (nudge.paired.rate_a, nudge.paired.rate_b) == (0.5, 0.2)
    with pytest.raises(ValueError, match="'slow' is no outcome of nudge"):
        compare(*pair, success_labels={"nudge": "slow"})


def test_different_seeds_are_refused_naming_them(pair, tmp_path, capsys):
    short = write_episodes(tmp_path / "short" / "episodes.csv", {
        "nudge": ["pass"] * 17, "recovery": ["recover"] * 10, "slow-car": ["slow"]})
    with pytest.raises(ValueError) as error:
        compare(pair[0], short)
    message = str(error.value)
    assert f"nudge: only in {pair[0]} seed(s) 17..19" in message
    assert f"slow-car: only in {short} seed(s) 0" in message
    assert "recovery" not in message
    with pytest.raises(SystemExit) as exit_:
        main([str(pair[0]), str(short)])
    assert exit_.value.code == 2
    assert "cannot be paired" in capsys.readouterr().err


def test_a_file_without_a_needed_column_is_named(pair, tmp_path):
    no_outcome = write_episodes(tmp_path / "c" / "episodes.csv", {"nudge": ["pass"]},
                                columns=("scenario", "seed", "planner"))
    with pytest.raises(ValueError, match=re.escape(f"{no_outcome} lacks the column")):
        compare(pair[0], no_outcome)


def test_the_same_episode_twice_is_refused(pair, tmp_path):
    twice = tmp_path / "twice.csv"
    twice.write_text("scenario,seed,outcome\nnudge,0,pass\nnudge,0,collide\n")
    with pytest.raises(ValueError, match="holds nudge seed 0 twice"):
        compare(twice, pair[1])
