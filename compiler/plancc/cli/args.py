"""argparse types and option groups shared by the commands: each value is
checked where it is parsed, and a bad one is one line naming the option."""

from __future__ import annotations

import argparse
import math

MAX_RATE = 10_000.0   # trajectory samples per second


def nonnegative_number(text: str) -> float:
    """argparse type: a finite number >= 0."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(x) or x < 0:
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0: {text!r}")
    return x


def range_type(hi_max=None):
    """argparse type: 'LO..HI' or one number (plancc.verify.trials.parse_range)."""
    from plancc.verify.trials import parse_range

    def parse(text):
        try:
            return parse_range(text, hi_max)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
    return parse


def int_type(lo, hi, what):
    """argparse type: an integer in lo..hi."""
    def parse(text):
        try:
            x = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if not lo <= x <= hi:
            raise argparse.ArgumentTypeError(f"{what} must be {lo} … {hi}: {text!r}")
        return x
    return parse


def degrees_type(hi: float):
    """argparse type: a number of degrees in 0..hi."""
    def parse(text):
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not math.isfinite(x) or x < 0 or x > hi:
            raise argparse.ArgumentTypeError(f"must be a number of degrees 0 … {hi:g}: {text!r}")
        return x
    return parse


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None


def positive_number(text: str) -> float:
    """argparse type: a finite number > 0."""
    x = _number(text)
    if not math.isfinite(x) or x <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive number: {text!r}")
    return x


def rate_type(text: str) -> float:
    """argparse type: samples per second, 0 < rate <= MAX_RATE."""
    x = _number(text)
    if not math.isfinite(x) or x <= 0 or x > MAX_RATE:
        raise argparse.ArgumentTypeError(f"rate must be a positive finite number <= {MAX_RATE:g} Hz: {text!r}")
    return x


def add_engine_option(p) -> None:
    """--engine: which engine simulates the trials (docs/simulation.md, "The native trial
    engine", "The Box2D engine"); box2d is refused by the calibration (plancc.api.make_planner)."""
    from plancc.sim.engine import ENGINES

    p.add_argument("--engine", choices=ENGINES, default=None,
                   help="the trial engine: 'native' (C++ over Chipmunk, the default when it is built), "
                        "'pymunk' (the reference; without the native one, pymunk with a notice) "
                        "or 'box2d' (an independent engine, plancc verify only)")
