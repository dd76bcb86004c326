"""The friction, restitution and servo-error ranges `plancc verify` uses:
the options given, else the ones the plan's header says it was made for
(plan.bin v2), else the defaults (a version 1 plan records none). Each
range comes with where it came from, for the report (docs/cli.md).

    >>> from plancc.formats.planfile import Plan, Step
    >>> from plancc.formats.planmeta import PlanUncertainty
    >>> p = Plan((Step("MOVE", 1.0, 0.0, 0.5, 0.0),), 1.0, 0.0, 1.0, None, (0, "left"), 5, 0.2, 0.1, 0, 0.0,
    ...          model="calibrated", uncertainty=PlanUncertainty((0.1, 0.2), (0.0, 0.3), (5.0, 5.0)))
    >>> verify_ranges(p).mu, verify_ranges(p, mu=(0.05, 0.2)).sources["mu"]
    ((0.1, 0.2), '--mu')
"""

from __future__ import annotations

from typing import NamedTuple

from plancc.verify.trials import DEFAULT_CALIB_DEG, DEFAULT_MU_LO, DEFAULT_RESTITUTION

HEADER = "the plan's header"


class Ranges(NamedTuple):
    mu: tuple[float, float]
    restitution: tuple[float, float]
    calib_error_deg: float | None     # None with --calib-sweep
    sources: dict                     # "mu", "restitution", "calib_error_deg": where each came from


def verify_ranges(plan, mu=None, restitution=None, calib_error_deg=None, calib_sweep: bool = False) -> Ranges:
    """The ranges of a verify run (the options override the plan's own)."""
    u = plan.uncertainty
    src = {}
    if mu is not None:
        src["mu"] = "--mu"
    elif u is not None:
        lo, hi = u.mu
        mu = (max(lo, min(DEFAULT_MU_LO, hi)), hi)
        src["mu"] = HEADER + ("" if mu[0] == lo else
                              f" ({lo:g}..{hi:g}, raised to {mu[0]:g}: a simulated part never comes to rest at mu 0)")
    else:
        mu = (min(DEFAULT_MU_LO, plan.mu_max), plan.mu_max)
        src["mu"] = f"default ({DEFAULT_MU_LO:g}..the plan's mu_max; a version 1 plan records no range)"
    if restitution is not None:
        src["restitution"] = "--restitution"
    elif u is not None:
        restitution, src["restitution"] = u.restitution, HEADER
    else:
        restitution = DEFAULT_RESTITUTION
        src["restitution"] = "default (a version 1 plan records no range)"
    if calib_sweep:
        calib, src["calib_error_deg"] = None, "--calib-sweep"
    elif calib_error_deg is not None:
        calib, src["calib_error_deg"] = calib_error_deg, "--calib-error"
    elif u is not None:
        left, right = u.servo_error_deg
        calib = max(left, right)
        src["calib_error_deg"] = HEADER + ("" if left == right else
                                           f" (left ±{left:g}, right ±{right:g} deg: the larger for both)")
    else:
        calib = DEFAULT_CALIB_DEG
        src["calib_error_deg"] = "default (a version 1 plan records no servo error)"
    return Ranges(tuple(mu), tuple(restitution), calib, src)
