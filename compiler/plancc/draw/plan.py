"""`plancc draw plan`: a strip of cone snapshots, like the thesis' Figures
3.9 and 5.1 (docs/pictures.md).

One panel for the loading pose and one for the end of every step: the palms
at (psi_L, psi_R) = plancc.plan.trajectory.palm_angles(phi, beta) and the part in
the state(s) the plan's model expects there (plancc.plan.replay.expected_states,
the replay `plancc show --part` prints). How the expected set is drawn:

- one state: the part, solid, resting on its edge on its palm;
- two or three states (a friction branch, or the last stages of a homing
  plan): each of them, translucent and dashed, in its own colour, with its
  name in that colour in the panel's corner;
- more (the first stages of a homing plan, where the part may be anywhere):
  no part; the panel lists the possible states and the label their number.

Every panel's label gives the step number, its kind, phi, beta, the speed
limit and the expected states (or their number). The part is drawn slid
towards the hinge against the other palm (plancc.draw.common.rest_pose).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from plancc.draw.common import display_length, draw_palms, draw_part, new_figure, rest_pose
from plancc.plan.replay import expected_states
from plancc.model.geometry import PartGeometry
from plancc.formats.planfile import Plan
from plancc.model.rig import Rig
from plancc.plan.trajectory import palm_angles
from plancc.mechanics.transitions import rest_states

MAX_DRAWN = 3        # at most this many expected states are drawn in one panel
COLUMNS = 5          # panels per row of the strip
MULTI_COLORS = ("#ff7f0e", "#2ca02c", "#9467bd")  # one per drawn state, in label order
SHORT_KIND = {"TILT_CW": "tilt cw", "TILT_CCW": "tilt ccw", "SQUEEZE_HOLD_LEFT": "squeeze (hold L)",
              "SQUEEZE_HOLD_RIGHT": "squeeze (hold R)", "MOVE": "move"}


class Panel(NamedTuple):
    """One snapshot: `step` 0 for the loading pose, else the step number."""

    step: int
    kind: str               # "LOAD" or the step's kind
    phi: float
    beta: float
    psi_left: float
    psi_right: float
    omega: float | None     # the step's speed limit (rad/s); None for the loading pose
    states: tuple           # the expected states after it (State(-1, "?") if unmodelled)


def plan_panels(plan: Plan, geom: PartGeometry, rig: Rig, source: str = "plan", analysis=None) -> list[Panel]:
    """The strip's panels, in order: the loading pose, then every step's end,
    with the states `analysis` (default: the plan's geometric model) expects.
    Raises PlanError if the plan was made for another part or rig."""
    exp = expected_states(plan, geom, rig, source, analysis)
    start = tuple(rest_states(geom)) if plan.start is None else (plan.start,)
    psi_l, psi_r = palm_angles(plan.load_phi, plan.load_beta)
    panels = [Panel(0, "LOAD", plan.load_phi, plan.load_beta, psi_l, psi_r, None, tuple(sorted(start)))]
    for i, (s, e) in enumerate(zip(plan.steps, exp), 1):
        psi_l, psi_r = palm_angles(s.phi, s.beta)
        panels.append(Panel(i, s.kind, s.phi, s.beta, psi_l, psi_r, s.omega, tuple(e["states"])))
    return panels


def state_text(states, names) -> str:
    return ", ".join("?" if s.edge < 0 else s.label(names) for s in states)


def _wrap(text: str, per_line: int = 4) -> list[str]:
    parts = text.split(", ")
    return [", ".join(parts[i:i + per_line]) for i in range(0, len(parts), per_line)]


def panel_label(p: Panel, names, unknown_start: bool) -> str:
    """Two or three lines: what the step is, where it ends, what the part is expected to be in."""
    deg = math.degrees
    if p.step == 0:
        head = "load" + (" (unknown start)" if unknown_start else "")
    else:
        head = f"{p.step}. {SHORT_KIND.get(p.kind, p.kind)}"
    pose = f"φ {deg(p.phi):.1f}°  β {deg(p.beta):.1f}°"
    if p.omega is not None:
        pose += f"  ω {p.omega:.2f} rad/s"
    n = len(p.states)
    if n <= MAX_DRAWN:
        what = "→ " + state_text(p.states, names)
    else:
        what = f"→ any of {n} states"
    return f"{head}\n{pose}\n{what}"


def strip_figure(plan: Plan, geom: PartGeometry, rig: Rig, outline=None, title: str = "",
                 source: str = "plan", columns: int = COLUMNS, analysis=None):
    """The figure of `plancc draw plan`: one panel per pose (plan_panels)."""
    panels = plan_panels(plan, geom, rig, source, analysis)
    names = geom.edge_names
    cols = max(1, min(columns, len(panels)))
    rows = -(-len(panels) // cols)
    fig = new_figure(2.6 * cols, 2.15 * rows + (0.35 if title else 0.0))
    length = display_length(geom, rig.palm_length, factor=2.2)
    for j, p in enumerate(panels):
        ax = fig.add_subplot(rows, cols, j + 1)
        draw_palms(ax, p.psi_left, p.psi_right, length, rig.hinge_gap)
        known = [s for s in p.states if s.edge >= 0]
        if len(p.states) == 1 and known:
            draw_part(ax, geom, rest_pose(geom, known[0], p.psi_left, p.psi_right, rig.hinge_gap), outline)
        elif len(p.states) <= MAX_DRAWN:
            for k, s in enumerate(known):
                pose = rest_pose(geom, s, p.psi_left, p.psi_right, rig.hinge_gap)
                draw_part(ax, geom, pose, outline, alpha=0.4, linestyle="--", face=MULTI_COLORS[k],
                          edge=MULTI_COLORS[k], zorder=5 + 2 * k)
                ax.text(0.02, 0.97 - 0.12 * k, s.label(names), transform=ax.transAxes, fontsize=7,
                        color=MULTI_COLORS[k], ha="left", va="top")
        else:
            ax.text(0.02, 0.97, "\n".join(_wrap(state_text(p.states, names))), transform=ax.transAxes,
                    fontsize=6, color="#555555", ha="left", va="top")
        ax.set_xlim(-length, length)
        ax.set_ylim(-0.12 * length, 1.05 * length)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        for sp in ax.spines.values():
            sp.set_linewidth(0.5)
            sp.set_color("#bbbbbb")
        ax.set_title(panel_label(p, names, plan.start is None), fontsize=7.5, loc="left")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def plan_title(plan: Plan, part_name: str, names, model: str | None = None) -> str:
    """The strip's title; `model` the one the panels were replayed with
    (default: the plan's own, robust for a v1 plan that does not say)."""
    start = "unknown start (homing)" if plan.start is None else plan.start.label(names)
    model = f"{model or plan.model or 'robust'} model"
    return (f"{part_name}: {start} → {plan.goal.label(names)}, {len(plan.steps)} steps, "
            f"{model}, μ_max {plan.mu_max:g}")

