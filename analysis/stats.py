"""Means with confidence intervals, from scipy rather than hand-rolled formulas."""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

CONFIDENCE = 0.95


def mean_ci(values, confidence: float = CONFIDENCE) -> tuple[float, float, float, int]:
    """(mean, low, high, n) with a Student-t interval for the mean; the interval is NaN below two values.

    Observations are treated as independent: for CoT that pools the evaluation runs of every
    training seed, so the interval covers run-to-run and seed-to-seed spread together.
    """
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    n = int(values.size)
    if n == 0:
        return math.nan, math.nan, math.nan, 0
    mean = float(values.mean())
    if n < 2:
        return mean, math.nan, math.nan, n
    spread = stats.sem(values)
    if spread == 0:
        return mean, mean, mean, n
    low, high = stats.t.interval(confidence, df=n - 1, loc=mean, scale=spread)
    return mean, float(low), float(high), n
