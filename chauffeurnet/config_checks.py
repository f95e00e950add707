"""Checks of configuration values before any work starts: each error names the option and the
value, so that ``episodes=2.5`` or ``rollout.plan_dt_s=0`` stops at once with a sentence rather
than as an exception deep inside a worker."""

from __future__ import annotations

import math
from typing import Any


class ConfigError(ValueError):
    """An option holds a value the code cannot run with; the message names the option."""


def require_int(option: str, value: Any, minimum: int | None = None) -> int:
    """``value`` as an int (booleans and floats such as 2.5 or 3.0 are refused), at least
    ``minimum`` where given."""
    bound = "" if minimum is None else f" >= {minimum}"
    not_int = isinstance(value, bool) or not isinstance(value, int)
    if not_int or (minimum is not None and value < minimum):
        raise ConfigError(f"{option}={value!r}: expected an integer{bound}")
    return value


def require_number(option: str, value: Any, minimum: float | None = None,
                   positive: bool = False) -> float:
    """``value`` as a finite float: above zero with ``positive``, at least ``minimum`` where
    given."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{option}={value!r}: expected a finite number")
    if positive and value <= 0:
        raise ConfigError(f"{option}={value!r}: expected a number above 0")
    if minimum is not None and value < minimum:
        raise ConfigError(f"{option}={value!r}: expected a number >= {minimum}")
    return float(value)
