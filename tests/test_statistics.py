"""Intervals and tests of closed-loop rates, and the rates with intervals in summary tables."""

from __future__ import annotations

import pytest
from scipy.stats import binomtest

from chauffeurnet.evaluation.statistics import paired_comparison, wilson_interval
from chauffeurnet.evaluation.suite import summarise, summary_markdown


@pytest.mark.parametrize(("successes", "published"), [
    (0, (0.0, 0.161)), (10, (0.299, 0.701)), (20, (0.839, 1.0))])
def test_wilson_interval_of_20_episodes(successes, published):
    low, high = wilson_interval(successes, 20)
    ci = binomtest(successes, 20).proportion_ci(confidence_level=0.95, method="wilson")
    assert (low, high) == pytest.approx((ci.low, ci.high))
    assert (low, high) == pytest.approx(published, abs=5e-4)


def test_a_rate_of_no_episodes_is_refused():
    with pytest.raises(ValueError, match="at least one trial"):
        wilson_interval(0, 0)


def outcomes(both: int, only_a: int, only_b: int, neither: int) -> tuple[list[bool], list[bool]]:
    """Paired success lists with the given cells of the 2x2 table."""
    a = [True] * both + [True] * only_a + [False] * only_b + [False] * neither
    b = [True] * both + [False] * only_a + [True] * only_b + [False] * neither
    return a, b


def test_mcnemar_exact_p_of_six_seeds_only_b_passes():
    result = paired_comparison(*outcomes(both=10, only_a=0, only_b=6, neither=4))
    assert (result.pairs, result.only_a, result.only_b) == (20, 0, 6)
    assert result.mcnemar_p == pytest.approx(2 * 0.5**6)
    assert (result.rate_a, result.rate_b, result.difference) == pytest.approx((0.5, 0.8, 0.3))
    assert result.rate_b_ci == pytest.approx(wilson_interval(16, 20))


def test_paired_difference_interval_matches_the_published_one():
    # Cavo et al. 2012 in Fagerland, Lydersen & Laake (2017), ch. 8: 59 both, 6 first only,
    # 16 second only, 80 neither; first - second = -0.0621, Newcombe's interval
    # [-0.1186, -0.0046], exact McNemar p = 0.0525. Here B is "first".
    result = paired_comparison(*outcomes(both=59, only_a=16, only_b=6, neither=80))
    assert result.difference == pytest.approx(-0.0621, abs=5e-5)
    assert result.difference_ci == pytest.approx((-0.1186, -0.0046), abs=5e-5)
    assert result.mcnemar_p == pytest.approx(0.0525, abs=5e-5)


def test_identical_planners_differ_by_nothing():
    result = paired_comparison(*outcomes(both=12, only_a=0, only_b=0, neither=8))
    assert result.difference == 0.0 and result.mcnemar_p == 1.0
    low, high = result.difference_ci
    assert low < 0 < high


def test_paired_outcomes_of_different_lengths_are_refused():
    with pytest.raises(ValueError, match="3 outcomes of A but 2 of B"):
        paired_comparison([True, True, False], [True, False])


def rows(outcomes_: list[str], **extra) -> list[dict]:
    return [{"scenario": "nudge", "seed": k, "outcome": o, "score": 1.0, "route_completion": 1.0,
             **{key: values[k] for key, values in extra.items()}}
            for k, o in enumerate(outcomes_)]


def test_summary_rows_carry_each_rate_with_its_wilson_interval():
    (summary,) = summarise(rows(["pass"] * 18 + ["collide"] * 2))
    assert summary["episodes"] == 20
    assert summary["pass_pct"] == 90.0
    low, high = wilson_interval(18, 20)
    assert (summary["pass_ci_low_pct"], summary["pass_ci_high_pct"]) == pytest.approx(
        (100 * low, 100 * high))
    assert (summary["stuck_pct"], summary["stuck_ci_low_pct"]) == (0.0, 0.0)
    assert "ego_caused_collision_pct" not in summary
    text = summary_markdown([summary], "p")
    assert "| nudge | 20 | 90% pass [70, 97] / 10% collide [3, 30] / 0% stuck [0, 16] | " in text
    assert "ego-caused" not in text


def test_ego_caused_collisions_are_a_rate_over_the_episodes_that_carry_the_flag():
    # As episodes.csv gives them back: text, and nothing for the episode that raised.
    flags = ["True", "False", "False", ""]
    (summary,) = summarise(rows(["collide", "collide", "pass", "error"],
                                ego_caused_collision=flags))
    assert summary["ego_caused_collision_pct"] == pytest.approx(100 / 3)
    assert summary["ego_caused_collision_episodes"] == 3
    low, high = wilson_interval(1, 3)
    assert summary["ego_caused_collision_ci_high_pct"] == pytest.approx(100 * high)
    lines = summary_markdown([summary], "p").splitlines()
    assert lines[2] == ("| scenario | episodes | outcomes | ego-caused collisions | mean score | "
                        "route completion |")
    assert f"| 33% [{100 * low:.0f}, {100 * high:.0f}] (n=3) |" in lines[4]
