"""Human-readable text of an analysis (the default output of `plancc analyze`)."""

from __future__ import annotations

import math

from plancc.mechanics.analysis import Analysis
from plancc.model.states import LEFT, RIGHT


def _f(x: float, nd: int = 3) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.{nd}f}"


def _pt(p) -> str:
    return f"({p[0]:.4g}, {p[1]:.4g})"


def _deg(x: float) -> str:
    return f"{math.degrees(x):.1f}"


def analysis_table(a: Analysis, name: str, units: str) -> str:
    g = a.geometry
    names = g.edge_names
    sup = a.support
    lo, hi = a.rig.tilt_phi_range()
    out = [
        f"part {name}: {g.n} hull edges, area {g.area:.4g} {units}^2, "
        f"CG {_pt(g.cg)}, radius of gyration {g.rho:.4g} {units}",
        f"mu_max {a.mu_max:g}; tilts at phi {_deg(lo)}..{_deg(hi)} deg; "
        f"sliding transfers {'allowed' if a.rig.sliding_transfer else 'not possible'}",
        "",
        f"{'edge':>4} {'name':<6} {'left end':>18} {'right end':>18} {'stable':<10} "
        f"{'h':>8} {'w_left':>8} {'w_right':>8} {'mu_crit L':>9} {'mu_crit R':>9}",
    ]
    for i in range(g.n):
        left, right = g.edge_ends(i)
        stable = "yes" if sup.stable[i] else f"-> {names[a.roll_targets[i]]}"
        out.append(
            f"{i:>4} {names[i]:<6} {_pt(left):>18} {_pt(right):>18} {stable:<10} "
            f"{_f(sup.h[i]):>8} {_f(sup.w_left[i]):>8} {_f(sup.w_right[i]):>8} "
            f"{_f(a.mu_crit[LEFT][i]):>9} {_f(a.mu_crit[RIGHT][i]):>9}")
    out.append("")
    if a.frictionally_unstable:
        items = ", ".join(f"{s.label(names)} (may roll to {a.friction_rolls[s].label(names)})"
                          for s in a.frictionally_unstable)
        out.append(f"frictionally unstable at mu_max {a.mu_max:g}: {items}")
    else:
        out.append(f"frictionally unstable at mu_max {a.mu_max:g}: none")
    out.append("")
    out.append("tilt transitions (phi in degrees; '|' separates friction outcomes):")
    by_start: dict = {}
    for t in a.transitions:
        by_start.setdefault(t.start, []).append(t)
    for s in a.rest_states:
        ts = sorted(by_start.get(s, []), key=lambda t: t.phi_lo)
        if not ts:
            out.append(f"  {s.label(names):<12} no tilt leaves this state inside the rig limits")
            continue
        parts = []
        for t in ts:
            to = " | ".join(x.label(names) for x in sorted(t.to, key=lambda x: x != t.to_frictionless))
            extra = " (sliding transfer)" if t.sliding else ""
            parts.append(f"{_deg(t.phi_lo)}-{_deg(t.phi_hi)} -> {to}{extra}")
        out.append(f"  {s.label(names):<12} {ts[0].direction:<4} " + "; ".join(parts))
    out.append("")
    co = a.critical_openings
    out.append("Theorem-16 critical openings (deg): "
               + "; ".join(f"{d} " + " ".join(_deg(x) for x in co[d]) for d in ("cw", "ccw")))
    shifts = ", ".join(str(k) for k in a.symmetry_shifts[1:])
    out.append(f"symmetry order {a.symmetry_order}" +
               (f" (edge shifts {shifts}): orient only modulo these rotations" if shifts else ""))
    out.append(f"orientable (frictionless graph): {'yes' if a.orientable else 'no'}; "
               f"with only friction-certain arcs: {'yes' if a.orientable_at_mu_max else 'no'}")
    return "\n".join(out) + "\n"

