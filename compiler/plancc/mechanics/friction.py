"""Friction: slide or roll, and the thesis' friction rule for planning
(thesis chapter 4, §4.2; §5.2).

The critical vertex of a state is the one downhill during the next tilt: on
the left palm the next tilt is clockwise (towards the right palm), so it is
the right end of the resting edge; on the right palm it is the left end.
mu_crit = w / h for that vertex. For mu < mu_crit the part slides once
|tilt| > atan(mu); for mu > mu_crit it rolls about the critical vertex once
|tilt| > atan(mu_crit).
"""

from __future__ import annotations

from typing import Callable, Iterable

import numpy as np

from plancc.model.geometry import PartGeometry
from plancc.mechanics.stability import EdgeSupport, edge_support, next_stable_edge
from plancc.model.states import LEFT, RIGHT, State

# Which states an arrival in `state` may end in. The planner only ever asks
# this question, so a less conservative rule can replace the thesis' one.
FrictionRule = Callable[[State], frozenset]


def mu_crit(geom: PartGeometry, support: EdgeSupport | None = None) -> dict[str, np.ndarray]:
    """mu_crit of every edge on each palm (thesis §4.2; Table 4.1).

    Left palm: w_right / h; right palm: w_left / h. NaN for unstable edges,
    which are not rest states.
    """
    sup = edge_support(geom) if support is None else support
    left = np.where(sup.stable, sup.w_right / sup.h, np.nan)
    right = np.where(sup.stable, sup.w_left / sup.h, np.nan)
    return {LEFT: left, RIGHT: right}


def sticking_angle(mu: float, mu_critical: float) -> float:
    """Palm tilt (rad) beyond which the part moves: atan(min(mu, mu_crit)) (§4.2)."""
    return float(np.arctan(min(mu, mu_critical)))


def slides(mu: float, mu_critical: float) -> bool:
    """True if, once it moves, the part slides rather than rolls (§4.2)."""
    return mu < mu_critical


def frictionally_unstable(geom: PartGeometry, mu_max: float,
                          support: EdgeSupport | None = None) -> list[State]:
    """Rest states with mu_crit < mu_max (thesis Definition 4.1, §4.2)."""
    sup = edge_support(geom) if support is None else support
    mc = mu_crit(geom, sup)
    out = []
    for palm in (LEFT, RIGHT):
        for e in np.flatnonzero(sup.stable):
            if mc[palm][e] < mu_max:
                out.append(State(int(e), palm))
    return out


def friction_roll_state(geom: PartGeometry, state: State,
                        support: EdgeSupport | None = None) -> State:
    """The rest state a frictionally unstable state rolls to (thesis §4.2, §5.2).

    The part rolls about its critical vertex, so the next edge over it comes
    down on the same palm: e+1 on the left palm, e-1 on the right palm; if
    that edge is unstable it keeps rolling the same way to the next stable
    edge (the thesis: "roll to the next stable edge and stay there").
    """
    sup = edge_support(geom) if support is None else support
    step = 1 if state.palm == LEFT else -1
    return State(next_stable_edge(sup.stable, state.edge, step), state.palm)


def thesis_friction_rule(geom: PartGeometry, mu_max: float) -> FrictionRule:
    """The thesis' conservative rule (§4.2, §5.2): an arrival in a frictionally
    unstable state may end in that state or in the state it rolls to; plans
    built on it hold for every mu <= mu_max."""
    sup = edge_support(geom)
    unstable = set(frictionally_unstable(geom, mu_max, sup))
    rolls = {s: friction_roll_state(geom, s, sup) for s in unstable}

    def rule(state: State) -> frozenset:
        if state in unstable:
            return frozenset((state, rolls[state]))
        return frozenset((state,))

    return rule


def outcomes_of_set(rule: FrictionRule, states: Iterable[State]) -> frozenset:
    out: set = set()
    for s in states:
        out |= rule(s)
    return frozenset(out)
