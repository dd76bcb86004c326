"""The quantisation rule of plan.bin (docs/plan-format.md): a value x is
stored as the integer nearest to x · scale, halves rounded away from zero.

    >>> quantise(0.00005, 10_000), quantise(-2.5, 1)
    (1, -3)
"""

from __future__ import annotations

import math


def quantise(x: float, scale: int) -> int:
    """The integer nearest to x * scale, halves away from zero (docs/plan-format.md)."""
    y = abs(float(x)) * scale
    if not math.isfinite(y):
        raise ValueError(f"not a finite number: {x!r}")
    f = math.floor(y)
    q = f + 1 if y - f >= 0.5 else f  # y - f is exact for |y| < 2**52
    return int(-q if x < 0 else q)
