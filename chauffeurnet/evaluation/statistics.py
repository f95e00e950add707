"""Uncertainty of closed-loop rates: the Wilson score interval of one rate, and the paired
comparison of two planners rolled out on the same seeds.

Rates are fractions (0..1) here; the tables turn them into percent.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from scipy.stats import binomtest

CONFIDENCE = 0.95


def wilson_interval(successes: int, trials: int,
                    confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The Wilson score interval (low, high) of ``successes`` in ``trials``, as fractions."""
    if trials < 1:
        raise ValueError(f"a rate needs at least one trial, got {trials}")
    ci = binomtest(successes, trials).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


@dataclass(frozen=True)
class PairedComparison:
    """Planner A against planner B on the same seeds: rates as fractions, intervals (low, high)
    at ``CONFIDENCE``, ``difference`` = rate of B - rate of A."""

    pairs: int
    successes_a: int
    successes_b: int
    only_a: int  # seeds where A succeeded and B did not
    only_b: int  # seeds where B succeeded and A did not
    rate_a: float
    rate_a_ci: tuple[float, float]
    rate_b: float
    rate_b_ci: tuple[float, float]
    difference: float
    difference_ci: tuple[float, float]
    mcnemar_p: float  # exact two-sided; 1.0 when no seed is discordant


def paired_comparison(success_a: Sequence[bool], success_b: Sequence[bool],
                      confidence: float = CONFIDENCE) -> PairedComparison:
    """Compare two planners whose ``i``-th outcomes come from the same seed.

    The interval of the difference is Newcombe's square-and-add interval for paired proportions
    (Newcombe 1998, Stat. Med. 17:2635, method 10; Fagerland, Lydersen & Laake 2017,
    "Statistical Analysis of Contingency Tables", ch. 8): the Wilson intervals of the two rates
    combined with the phi correlation of the paired table, phi's numerator shrunk towards 0 by
    n/2 when positive. The test is the exact McNemar test: a two-sided binomial test of the
    seeds only B succeeded on among the discordant seeds, p = 0.5 (statsmodels'
    ``mcnemar(exact=True)`` gives the same).
    """
    if len(success_a) != len(success_b):
        raise ValueError(f"{len(success_a)} outcomes of A but {len(success_b)} of B")
    n = len(success_a)
    if n == 0:
        raise ValueError("no paired seeds to compare")
    both = sum(a and b for a, b in zip(success_a, success_b, strict=True))
    only_a = sum(a and not b for a, b in zip(success_a, success_b, strict=True))
    only_b = sum(b and not a for a, b in zip(success_a, success_b, strict=True))
    neither = n - both - only_a - only_b
    k_a, k_b = both + only_a, both + only_b
    p_a, p_b = k_a / n, k_b / n
    low_a, high_a = wilson_interval(k_a, n, confidence)
    low_b, high_b = wilson_interval(k_b, n, confidence)

    margins = k_a * (n - k_a) * k_b * (n - k_b)
    cross = both * neither - only_a * only_b
    # Newcombe's correction: a positive cross product counts only beyond n/2.
    numerator = cross - n / 2 if cross > n / 2 else min(cross, 0)
    phi = numerator / math.sqrt(margins) if margins > 0 else 0.0
    # B - A: B's rate plays the paper's p1, A's its p2.
    down_b, up_a = p_b - low_b, high_a - p_a
    up_b, down_a = high_b - p_b, p_a - low_a
    difference = p_b - p_a
    low = difference - math.sqrt(down_b**2 - 2 * phi * down_b * up_a + up_a**2)
    high = difference + math.sqrt(down_a**2 - 2 * phi * down_a * up_b + up_b**2)

    discordant = only_a + only_b
    p_value = binomtest(only_b, discordant, 0.5).pvalue if discordant else 1.0
    return PairedComparison(n, k_a, k_b, only_a, only_b, p_a, (low_a, high_a), p_b,
                            (low_b, high_b), difference, (low, high), float(p_value))
