"""The seed ranges, one place for them: which seeds each stage may use.

Every scenario maps a seed to one episode (0..19 are its 20 standard variations, any other seed
draws a variation of its own). Keeping the stages on disjoint ranges keeps what is reported
apart from what was trained and tuned on:

- evaluation  0 .. 99: the standard variations and the suite's reported runs;
- tuning      100 .. 999: checkpoint picking, controller and hyper-parameter tuning;
- training    1000 .. 9999: expert collection and closed-loop data aggregation;
- held-out    10000 and up: touched only to report the generalization suite.

Collection keeps to the training seeds and the checkpoint pick to the tuning seeds
(``require_within``): neither may touch an evaluation or held-out seed.
"""

from __future__ import annotations

EVALUATION_SEEDS = range(0, 100)
TUNING_SEEDS = range(100, 1000)
TRAINING_SEEDS = range(1000, 10000)
HELD_OUT_FIRST_SEED = 10000  # the held-out range has no upper end


def describe(seed: int) -> str:
    """The name of the range a seed lies in: evaluation, tuning, training or held-out."""
    if seed < 0:
        raise ValueError(f"seed {seed} is negative; seeds are 0 and up")
    if seed >= HELD_OUT_FIRST_SEED:
        return "held-out"
    for name, seeds in (("evaluation", EVALUATION_SEEDS), ("tuning", TUNING_SEEDS),
                        ("training", TRAINING_SEEDS)):
        if seed in seeds:
            return name
    raise AssertionError("the ranges cover every seed")


def require_within(first_seed: int, count: int, allowed: range, what: str) -> None:
    """Raise ValueError, naming ``what``, both ranges and the way out, unless every seed of
    ``first_seed .. first_seed + count - 1`` lies in ``allowed`` (one of the ranges above)."""
    if count <= 0:
        return
    last_seed = first_seed + count - 1
    if first_seed in allowed and last_seed in allowed:
        return
    offending = first_seed if first_seed not in allowed else last_seed
    raise ValueError(
        f"{what}: seeds {first_seed}..{last_seed} leave the {describe(allowed.start)} seeds "
        f"{allowed.start}..{allowed.stop - 1} (seed {offending} lies in the {describe(offending)} "
        f"range; evaluation seeds {EVALUATION_SEEDS.start}..{EVALUATION_SEEDS.stop - 1} and "
        f"held-out seeds {HELD_OUT_FIRST_SEED} and up only report results)")
