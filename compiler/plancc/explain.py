"""What a plan does to the part: the expected state set after every step and
each tilt's margin, replayed through the analysis (`plancc show --part`)."""

from __future__ import annotations

import math

from plancc.analysis import analyze
from plancc.errors import PlanError
from plancc.planfile import Plan, fingerprint
from plancc.states import LEFT, RIGHT, State
from plancc.transitions import rest_states

TILTS = {"TILT_CW": ("cw", LEFT), "TILT_CCW": ("ccw", RIGHT)}


def expected_states(plan: Plan, geom, rig, source: str = "plan") -> list[dict]:
    """Per step: the states the part may be in after it, and for a tilt the
    margin (deg) from its phi to the nearest end of the band each moving state
    is in (the smallest over the states). Raises PlanError if the plan was
    made for another part or rig (fingerprint)."""
    if fingerprint(geom, rig) != plan.fingerprint:
        raise PlanError(source, "header", "the plan was made for another part or rig "
                        "(fingerprint 0x%08X, this part and rig give 0x%08X)"
                        % (plan.fingerprint, fingerprint(geom, rig)))
    a = analyze(geom, rig, plan.mu_max, model="lemma9" if plan.thesis_model else "quasistatic")
    cur = set(rest_states(geom)) if plan.start is None else {plan.start}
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
                ts = [t for t in a.transitions if t.start == s and t.direction == direction
                      and t.phi_lo <= step.phi <= t.phi_hi]
                if not ts:
                    nxt.add(State(-1, "?"))  # no modelled outcome: a forbidden opening
                    continue
                nxt |= set(ts[0].to)
                margins.append(math.degrees(min(step.phi - ts[0].phi_lo, ts[0].phi_hi - step.phi)))
            cur = nxt
            margin = min(margins) if margins else None
        out.append({"states": sorted(cur), "margin_deg": margin})
    return out
