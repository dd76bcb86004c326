"""A plan's (phi, beta) waypoints from its motions (thesis chapter 3: the
fixed-theta squeeze and the tilt; docs/planning.md, "The trajectory")."""

from __future__ import annotations

import math

from plancc.calibration.trials import release_phi
from plancc.formats.planfile import Plan, Step as PlanStep, fingerprint
from plancc.mechanics.regions import beta_max
from plancc.model.states import CW, LEFT, RIGHT, State
from plancc.planning.search import start_palm


def build_plan(planner, res, start: State | None) -> Plan:
    """The loading pose, then per motion a fixed-theta squeeze to its opening
    (the resting palm held horizontal) and the tilt; with a model that
    releases, the release after every tilt."""
    opts, rig = planner.opts, planner.rig
    prof = planner.model.motion_profile(planner)
    common = dict(accel=prof.accel, start=start, goal=res.goal, edge_count=planner.geom.n,
                  mu_max=planner.mu_max, restitution=planner.e,
                  fingerprint=fingerprint(planner.geom, rig), model=planner.model.name,
                  uncertainty=planner.model.plan_uncertainty(planner), sliding_transfer=rig.sliding_transfer)
    if not res.steps:  # already there: hold the start palm level
        phi = 0.5 * math.pi
        bm = beta_max(phi) if res.goal.palm == LEFT else -beta_max(phi)
        return Plan(steps=(PlanStep("MOVE", phi, bm, rig.omega_max, 0.0),), load_phi=phi,
                    load_beta=bm, margin_min_deg=0.0, **common)
    first = res.steps[0].window
    if start is None:
        load = (first.phi, 0.0)  # a symmetric V at the first opening: drop the part in
    else:
        bm = beta_max(first.phi)
        load = (first.phi, bm if start.palm == LEFT else -bm)
    out: list[PlanStep] = []
    if start is None and opts.settle > 0:
        # let a part dropped into the loading V slide down to the hinge first
        out.append(PlanStep("MOVE", load[0], load[1], rig.omega_max, opts.settle))
    release = planner.model.releases
    sq = planner.calibration.uncertainty.squeeze_deg if release else 0.0

    def squeeze(palm, phi, dwell):
        bm = beta_max(phi)
        out.append(PlanStep("SQUEEZE_HOLD_LEFT" if palm == LEFT else "SQUEEZE_HOLD_RIGHT", phi,
                            bm if palm == LEFT else -bm, prof.squeeze_omega, dwell))

    phi_prev = first.phi
    for i, info in enumerate(res.steps):
        w = info.window
        on = start_palm(w.direction)
        if i > 0 and release:
            # open (the release of the last tilt) to squeeze_deg above both
            # openings, then squeeze to this one
            top = release_phi(max(phi_prev, w.phi), sq)
            squeeze(on, top, prof.dwell_tilt)
            if top - w.phi > 1e-9:
                squeeze(on, w.phi, prof.dwell_squeeze)
        elif i > 0 and abs(w.phi - phi_prev) > 1e-9:
            squeeze(on, w.phi, prof.dwell_squeeze)
        bm = beta_max(w.phi)
        kind = "TILT_CW" if w.direction == CW else "TILT_CCW"
        out.append(PlanStep(kind, w.phi, -bm if w.direction == CW else bm, info.omega, prof.dwell_tilt))
        phi_prev = w.phi
    if release:
        last = res.steps[-1].window.direction
        squeeze(RIGHT if last == CW else LEFT, release_phi(phi_prev, sq), prof.dwell_tilt)
    return Plan(steps=tuple(out), load_phi=load[0], load_beta=load[1],
                margin_min_deg=res.margin_min_deg, **common)
