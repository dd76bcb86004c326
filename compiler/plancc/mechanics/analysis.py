"""The mechanical analysis of a part in a rig: everything `plancc analyze`
reports and the planner builds on (thesis chapters 3, 4, 7).

`analyze` is a pure function of the part geometry, the rig and the friction
bound; `analysis_json` turns its result into the report of
docs/analysis-report.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import networkx as nx
import numpy as np

from plancc.mechanics.friction import FrictionRule, friction_roll_state, mu_crit, thesis_friction_rule
from plancc.model.geometry import PartGeometry
from plancc.mechanics.graph import certain_subgraph, frictionless_subgraph, is_orientable, transition_graph
from plancc.mechanics.regions import beta_interval, shadow_pieces
from plancc.model.rig import Rig
from plancc.mechanics.stability import EdgeSupport, edge_support, roll_targets
from plancc.model.states import LEFT, RIGHT, State
from plancc.model.symmetry import rotational_symmetries
from plancc.mechanics.transitions import Transition, critical_openings_by_direction, rest_states, tilt_transitions

REPORT_FORMAT = "plancc-analysis"
REPORT_VERSION = 1


@dataclass(frozen=True)
class Analysis:
    geometry: PartGeometry
    rig: Rig
    mu_max: float
    model: str
    support: EdgeSupport
    mu_crit: dict
    roll_targets: np.ndarray
    rest_states: list
    frictionally_unstable: list
    friction_rolls: dict
    transitions: list
    critical_openings: dict
    graph: nx.DiGraph
    symmetry_shifts: list
    orientable: bool
    orientable_at_mu_max: bool

    @property
    def symmetry_order(self) -> int:
        return len(self.symmetry_shifts)


def analyze(geom: PartGeometry, rig: Rig, mu_max: float,
            rule: FrictionRule | None = None, model: str = "quasistatic",
            tilter=None) -> Analysis:
    """Stable edges, friction, tilt transitions, transition graph, symmetry
    and orientability of a part (lengths in the part's units, angles in rad).

    `rule` is the friction rule (default: the thesis' rule for mu_max);
    `model` the transition model (plancc.mechanics.transitions.MODELS); `tilter` a
    plancc.mechanics.tilting.Tilter of this part to reuse (its caches).
    Orientability (§7.3) is judged on the frictionless graph, as in the
    thesis; `orientable_at_mu_max` only uses arcs the friction rule keeps
    certain.
    """
    support = edge_support(geom)
    rule = thesis_friction_rule(geom, mu_max) if rule is None else rule
    rests = rest_states(geom)
    unstable = [s for s in rests if len(rule(s)) > 1]
    rolls = {s: friction_roll_state(geom, s, support) for s in unstable}
    transitions = tilt_transitions(geom, rig, rule, model, tilter)
    graph = transition_graph(rests, transitions)
    return Analysis(
        geometry=geom,
        rig=rig,
        mu_max=mu_max,
        model=model,
        support=support,
        mu_crit=mu_crit(geom, support),
        roll_targets=roll_targets(geom, support),
        rest_states=rests,
        frictionally_unstable=unstable,
        friction_rolls=rolls,
        transitions=transitions,
        critical_openings=critical_openings_by_direction(transitions, rig),
        graph=graph,
        symmetry_shifts=rotational_symmetries(geom),
        orientable=is_orientable(frictionless_subgraph(graph), rests),
        orientable_at_mu_max=is_orientable(certain_subgraph(graph), rests),
    )


def _num(x: float) -> float | None:
    """JSON number, or null for NaN."""
    return None if x is None or not math.isfinite(x) else round(float(x), 12)


def _point(p) -> list:
    return [_num(p[0]), _num(p[1])]


def analysis_json(a: Analysis, part_name: str, units: str, source: str,
                  shadows: bool = False, shadow_step: float = math.radians(1.0)) -> dict:
    """The `plancc analyze --json` report (schema: compiler/plancc/formats/schemas/analysis.schema.json)."""
    g = a.geometry
    names = g.edge_names
    sup = a.support
    lo_rig, hi_rig = a.rig.tilt_phi_range()
    edges = []
    for i in range(g.n):
        left, right = g.edge_ends(i)
        edges.append({
            "index": i,
            "name": names[i],
            "ends": [_point(left), _point(right)],
            "stable": bool(sup.stable[i]),
            "rolls_to": int(a.roll_targets[i]),
            "h": _num(sup.h[i]),
            "w_left": _num(sup.w_left[i]),
            "w_right": _num(sup.w_right[i]),
            "mu_crit": {"left": _num(a.mu_crit[LEFT][i]), "right": _num(a.mu_crit[RIGHT][i])},
        })
    report = {
        "format": REPORT_FORMAT,
        "version": REPORT_VERSION,
        "part": {
            "name": part_name,
            "source": source,
            "units": units,
            "area": _num(g.area),
            "center_of_mass": _point(g.cg),
            "radius_of_gyration": _num(g.rho),
            "hull": [_point(p) for p in g.hull],
            "hull_input_index": [int(i) for i in g.hull_index],
        },
        "rig": {
            "palm_length": _num(a.rig.palm_length),
            "hinge_gap": _num(a.rig.hinge_gap),
            "sliding_transfer": a.rig.sliding_transfer,
            "phi_min": _num(a.rig.phi_min),
            "left_range": [_num(a.rig.left_range[0]), _num(a.rig.left_range[1])],
            "right_range": [_num(a.rig.right_range[0]), _num(a.rig.right_range[1])],
            "omega_max": _num(a.rig.omega_max),
            "gravity": _num(a.rig.gravity),
            "tilt_phi_range": [_num(lo_rig), _num(hi_rig)],
        },
        "mu_max": _num(a.mu_max),
        "model": a.model,
        "edges": edges,
        "rest_states": [s.as_json(names) for s in a.rest_states],
        "frictionally_unstable": [s.as_json(names) for s in a.frictionally_unstable],
        "friction_rolls": [{"from": s.as_json(names), "to": t.as_json(names)}
                           for s, t in a.friction_rolls.items()],
        "transitions": [_transition_json(t, names) for t in a.transitions],
        "critical_openings": {d: [_num(x) for x in v] for d, v in a.critical_openings.items()},
        "symmetry_order": a.symmetry_order,
        "symmetry_shifts": a.symmetry_shifts,
        "orientable": a.orientable,
        "orientable_at_mu_max": a.orientable_at_mu_max,
    }
    if shadows:
        report["shadows"] = [_shadow_json(g, s, shadow_step) for s in a.rest_states]
    return report


def _transition_json(t: Transition, names) -> dict:
    return {
        "from": t.start.as_json(names),
        "direction": t.direction,
        "phi_lo": _num(t.phi_lo),
        "phi_hi": _num(t.phi_hi),
        "to": [s.as_json(names) for s in sorted(t.to)],
        "to_frictionless": t.to_frictionless.as_json(names),
        "landing_edge": t.landing,
        "sliding_transfer": t.sliding,
    }


def _shadow_json(g: PartGeometry, s: State, step: float) -> dict:
    pieces = []
    for p in shadow_pieces(g, s):
        samples = []
        n = max(1, int(math.ceil((p.phi_hi - p.phi_lo) / step)))
        for j in range(n + 1):
            phi = p.phi_lo + (p.phi_hi - p.phi_lo) * j / n
            bi = beta_interval(g, s, phi)
            if bi is not None:
                samples.append([_num(phi), _num(bi.beta_lo), _num(bi.beta_hi)])
        pieces.append({"phi_lo": _num(p.phi_lo), "phi_hi": _num(p.phi_hi),
                       "contact_vertex": p.contact_vertex, "beta": samples})
    return {"state": s.as_json(g.edge_names), "pieces": pieces}
