"""What a plan does to the part: the expected state set after every step and
each tilt's margin, replayed through the analysis (`plancc show --part`,
`plancc verify`)."""

from __future__ import annotations

import math

from plancc.mechanics.analysis import analyze
from plancc.errors import PlanError
from plancc.formats.planfile import Plan, fingerprint
from plancc.model.states import LEFT, RIGHT, State
from plancc.mechanics.transitions import rest_states

TILTS = {"TILT_CW": ("cw", LEFT), "TILT_CCW": ("ccw", RIGHT)}
# In an expected set: the tilt has no modelled outcome for a state (a forbidden opening).
UNMODELLED = State(-1, "?")


def check_fingerprint(plan: Plan, geom, rig, source: str = "plan") -> None:
    """Raise PlanError if the plan was made for another part or rig."""
    if fingerprint(geom, rig) != plan.fingerprint:
        raise PlanError(source, "header", "the plan was made for another part or rig "
                        "(fingerprint 0x%08X, this part and rig give 0x%08X)"
                        % (plan.fingerprint, fingerprint(geom, rig)))


def plan_analysis(plan: Plan, geom, rig):
    """The analysis in the plan's own geometric model (thesis, else robust)
    at its mu_max (a calibrated plan's model is its calibration table:
    plancc.api.plan_model)."""
    return analyze(geom, rig, plan.mu_max, model="lemma9" if plan.thesis_model else "quasistatic")


def start_set(plan: Plan, geom) -> list[State]:
    """The plan's start set: its start state, or for an unknown start (a
    homing plan) every rest state on either palm (docs/planning.md)."""
    return sorted(rest_states(geom)) if plan.start is None else [plan.start]


def propagate(plan: Plan, analysis, starts) -> list[dict]:
    """Per step: the states the part may be in after it, starting from any of
    `starts`, and for a tilt the margin (deg) from its phi to the nearest end
    of the band each moving state is in (the smallest over the states). An
    analysis whose outcomes depend on the palm speed (a calibration with a
    slower speed) gives them by `transitions_at(omega)`."""
    at_speed = getattr(analysis, "transitions_at", None)
    cur = set(starts)
    out = []
    for step in plan.steps:
        margin = None
        if step.kind in TILTS:
            direction, palm = TILTS[step.kind]
            nxt, margins = set(), []
            for s in cur:
                if s.palm != palm:
                    nxt.add(s)
                    continue
                pool = analysis.transitions if at_speed is None else at_speed(step.omega)
                ts = [t for t in pool if t.start == s and t.direction == direction
                      and t.phi_lo <= step.phi <= t.phi_hi]
                if not ts:
                    nxt.add(UNMODELLED)
                    continue
                nxt |= set(ts[0].to)
                margins.append(math.degrees(min(step.phi - ts[0].phi_lo, ts[0].phi_hi - step.phi)))
            cur = nxt
            margin = min(margins) if margins else None
        out.append({"states": sorted(cur), "margin_deg": margin})
    return out


def expected_states(plan: Plan, geom, rig, source: str = "plan", analysis=None) -> list[dict]:
    """`propagate` from the plan's start set, through `analysis` (default:
    the plan's geometric model, plan_analysis). Raises PlanError if the plan
    was made for another part or rig (fingerprint)."""
    check_fingerprint(plan, geom, rig, source)
    if analysis is None:
        analysis = plan_analysis(plan, geom, rig)
    return propagate(plan, analysis, start_set(plan, geom))
