"""Fixtures shared by test modules."""

from __future__ import annotations

from pathlib import Path

import pytest

from chauffeurnet.evaluation.suite import evaluate
from tests.helpers import SHORT_ROLLOUT


@pytest.fixture(scope="package")  # one run for every module of tests/
def short_evaluation(tmp_path_factory) -> Path:
    """One evaluation run (constant velocity on nudge and slow car, seeds 0 and 1, short
    episodes), its folder as the evaluate command leaves it; tests copy it before changing it."""
    out = tmp_path_factory.mktemp("short_evaluation")
    evaluate("constant-velocity", ["nudge", "slow-car"], 2, out, videos=0,
             compare_to_expert=False, progress=False, rollout=SHORT_ROLLOUT)
    return out
