"""A plan for people and for the shared vectors: its header and steps as
JSON (`plancc show --json`, tests/vectors/*.json) and as text (`plancc show`)."""

from __future__ import annotations

import math

from plancc.formats.planfile import FLAG_SLIDING_TRANSFER, FLAG_THESIS_MODEL, FLAG_UNKNOWN_START, Plan
from plancc.plan import trajectory as tr

STATE_NOTE = ("states are EDGE:PALM with EDGE the hull edge index; edge names are not "
              "stored in the plan file and the part is not known here")
PART_NOTE = "states are EDGE:PALM with the edge names of the part given (--part)"


def state_label(state, names=None) -> str | None:
    """'EDGE:PALM' with the edge index (or its name in `names`), or None for an unknown start."""
    if state is None:
        return None
    return state.label(names) if names else f"{state.edge}:{state.palm}"


def uncertainty_text(plan: Plan) -> str:
    """What the plan was made for, in one line."""
    u = plan.uncertainty
    if u is None:
        return ("made for: not recorded (a version 1 plan: mu_max "
                f"{plan.mu_max:g}, restitution e {plan.restitution:g})")
    (m0, m1), (e0, e1), (sl, sr) = u.mu, u.restitution, u.servo_error_deg
    return (f"made for: mu {m0:g}..{m1:g}, restitution {e0:g}..{e1:g}, servo error "
            f"left ±{sl:g} deg, right ±{sr:g} deg")


def certificate_text(plan: Plan) -> str:
    c = plan.certificate
    if c is None:
        return "certificate: none (a version 1 plan)" if plan.version == 1 else "certificate: not certified"
    return (f"certificate: {c.successes} of {c.trials} trials reached the goal, Wilson 95 % lower bound "
            f"{c.wilson_lower:.4f}; engine {c.engine}, seed {c.seed}")


def _deg(x: float) -> float:
    return math.degrees(x)


def show_rows(plan: Plan) -> list[dict]:
    """One dict per step, in order: step (from 1), kind, the end point (phi,
    beta in rad and deg), both palm angles at the end (deg), omega (rad/s),
    dwell (s), the motion's length (deg of the faster palm) and duration (s),
    and when the step starts (s)."""
    rows = []
    for i, (s, seg) in enumerate(zip(plan.steps, tr.segments(plan)), 1):
        psi_l, psi_r = tr.palm_angles(s.phi, s.beta)
        rows.append({
            "step": i,
            "kind": s.kind,
            "phi": s.phi,
            "beta": s.beta,
            "phi_deg": _deg(s.phi),
            "beta_deg": _deg(s.beta),
            "psi_left_deg": _deg(psi_l),
            "psi_right_deg": _deg(psi_r),
            "omega": s.omega,
            "dwell": s.dwell,
            "length_deg": _deg(seg.length),
            "duration": seg.duration,
            "t_start": seg.t_start,
        })
    return rows


def show_json(plan: Plan, pid: int, names=None) -> dict:
    """What `plancc show --json` prints; states by edge index, and with
    `names` (the part's, `show --part`) also by name (start_name, goal_name)."""
    flags = ((FLAG_UNKNOWN_START if plan.start is None else 0)
             | (FLAG_THESIS_MODEL if plan.thesis_model else 0)
             | (FLAG_SLIDING_TRANSFER if plan.sliding_transfer else 0))
    psi_l, psi_r = tr.palm_angles(plan.load_phi, plan.load_beta)
    return {
        "version": plan.version,
        "flags": {"value": flags, "unknown_start": plan.start is None,
                  "thesis_model": plan.thesis_model, "sliding_transfer": plan.sliding_transfer},
        "model": plan.model,
        "uncertainty": None if plan.uncertainty is None else plan.uncertainty.as_json(),
        "certificate": None if plan.certificate is None else plan.certificate.as_json(),
        "state_note": STATE_NOTE,
        "start": state_label(plan.start),
        "goal": state_label(plan.goal),
        "edge_count": plan.edge_count,
        "mu_max": plan.mu_max,
        "restitution": plan.restitution,
        "loading_pose": {"phi": plan.load_phi, "beta": plan.load_beta,
                         "phi_deg": _deg(plan.load_phi), "beta_deg": _deg(plan.load_beta),
                         "psi_left_deg": _deg(psi_l), "psi_right_deg": _deg(psi_r)},
        "accel": plan.accel,
        "fingerprint": f"0x{plan.fingerprint:08X}",
        "plan_id": f"0x{pid:08X}",
        "margin_min_deg": plan.margin_min_deg,
        "steps": show_rows(plan),
        "cycle_time": tr.duration(plan),
    } | ({"start_name": state_label(plan.start, names), "goal_name": state_label(plan.goal, names),
          "state_note": STATE_NOTE.replace("the part is not known here",
                                           "start_name and goal_name use the names of the part given")}
         if names else {})


def show_text(plan: Plan, pid: int, names=None) -> str:
    """What `plancc show` prints: the header, then one line per step."""
    d = show_json(plan, pid, names)
    if names:
        d = d | {"start": d["start_name"], "goal": d["goal_name"], "state_note": PART_NOTE}
    flags = [name for name in ("unknown_start", "thesis_model", "sliding_transfer") if d["flags"][name]]
    lp = d["loading_pose"]
    lines = [
        f"plan.bin version {d['version']}, plan id {d['plan_id']}, {len(plan.steps)} steps",
        f"flags 0x{d['flags']['value']:02X}" + (f" ({', '.join(flags)})" if flags else ""),
        f"start {d['start'] or 'unknown (homing plan)'}, goal {d['goal']}; "
        f"part with {plan.edge_count} hull edges, fingerprint {d['fingerprint']}",
        f"  ({d['state_note']})",
        f"model {plan.model or 'not recorded (version 1)'}; {uncertainty_text(plan)}",
        certificate_text(plan),
        f"mu_max {plan.mu_max:g}, restitution e {plan.restitution:g}, accel {plan.accel:g} rad/s^2, "
        f"smallest phi margin {plan.margin_min_deg:.2f} deg",
        f"loading pose: phi {lp['phi_deg']:.2f} deg, beta {lp['beta_deg']:.2f} deg "
        f"(psi_L {lp['psi_left_deg']:.2f}, psi_R {lp['psi_right_deg']:.2f} deg)",
        "",
        f"{'step':>4} {'kind':<18} {'phi deg':>8} {'beta deg':>8} {'psi_L deg':>9} {'psi_R deg':>9} "
        f"{'omega':>7} {'dwell s':>7} {'move s':>7}",
    ]
    for r in d["steps"]:
        lines.append(f"{r['step']:>4} {r['kind']:<18} {r['phi_deg']:8.2f} {r['beta_deg']:8.2f} "
                     f"{r['psi_left_deg']:9.2f} {r['psi_right_deg']:9.2f} {r['omega']:7.3f} "
                     f"{r['dwell']:7.2f} {r['duration']:7.3f}")
    lines += ["", f"cycle time {d['cycle_time']:.3f} s (omega in rad/s; 'move s' is the motion, "
                  f"without the dwell)"]
    return "\n".join(lines) + "\n"
