"""Where the part starts: flat on its start edge on its start palm, at
start_pos along the palm (docs/simulation.md, "Start")."""

from __future__ import annotations

import math

import numpy as np

from plancc.model.geometry import PartGeometry, outward_normal_angles, rotation
from plancc.model.rig import Rig
from plancc.model.states import LEFT, RIGHT, State, other_palm
from plancc.sim.world import inward_normal_angle

# Clearance kept between the part and the hinge end / free end / other palm,
# as a fraction of the part's size.
CLEARANCE_REL = 1e-3


def _unit(a: float) -> np.ndarray:
    return np.array([math.cos(a), math.sin(a)])


def flat_angle(geom: PartGeometry, state: State, psi: float) -> float:
    """Part rotation theta at which edge state.edge lies flat on the palm at angle psi:
    the edge's outward normal points into the palm."""
    nu = outward_normal_angles(geom.hull)[state.edge]
    a = inward_normal_angle(state.palm, psi) + math.pi - float(nu)
    return math.remainder(a, 2.0 * math.pi)     # in [-pi, pi]


def start_pose(geom: PartGeometry, rig: Rig, state: State, psi_left: float,
               psi_right: float, start_pos: float) -> tuple[float, float, float]:
    """(x, y, theta) of the CG and rotation with edge state.edge flat on palm
    state.palm, touching it, at fraction start_pos of the positions along the
    palm at which the part fits: 0 = its hull begins at the hinge end of the
    palm (or, in a narrow cone, where it just clears the other palm), 1 = its
    hull ends at the palm's free end. Raises ValueError if it does not fit."""
    psi = psi_left if state.palm == LEFT else psi_right
    psi_o = psi_right if state.palm == LEFT else psi_left
    theta = flat_angle(geom, state, psi)
    r = (geom.hull - geom.cg) @ rotation(theta).T
    u = _unit(psi)
    n_in = _unit(inward_normal_angle(state.palm, psi))
    n_o = _unit(inward_normal_angle(other_palm(state.palm), psi_o))
    clear = CLEARANCE_REL * geom.size
    a = r @ u
    lift = -float(np.min(r @ n_in))          # CG height above the palm surface
    s_lo = rig.hinge_gap / 2.0 - float(a.min()) + clear
    s_hi = rig.palm_length - float(a.max()) - clear
    # keep the part on the inner side of the other palm's line:
    # (s u + lift n_in + r_k) . n_o >= clear for all k, linear in s
    un = float(u @ n_o)
    c0 = float(np.min(r @ n_o)) + lift * float(n_in @ n_o)
    # (in a flat or reflex cone, psi_L - psi_R >= pi, which a servo error can make
    # of a nearly flat one, the other palm is not in the way)
    if un > 1e-9 and psi_left - psi_right < math.pi - 1e-9:
        s_lo = max(s_lo, (clear - c0) / un)
    if s_lo > s_hi:
        raise ValueError(f"the part does not fit on the {state.palm} palm at this pose "
                         f"(needs {s_lo:.4g} <= s <= {s_hi:.4g})")
    f = min(max(float(start_pos), 0.0), 1.0)
    s = s_lo + f * (s_hi - s_lo)
    c = s * u + lift * n_in
    return float(c[0]), float(c[1]), float(theta)


def drop_pose(geom: PartGeometry, rig: Rig, drop, psi_left: float,
              psi_right: float) -> tuple[float, float, float]:
    """(x, y, theta) of a Drop (plancc.sim.model.Drop) into the cone of palm
    angles (psi_left, psi_right): the part at rotation drop.theta keeps
    CLEARANCE_REL of its size off both palms' lines (through the hinge);
    the lowest CG that does so is where the two constraints meet; the CG goes
    drop.lift sizes higher, and across the width the cone leaves it there.
    Raises ValueError when the cone is not a V (psi_left - psi_right >= pi)
    or the part would stick out of the palms' free ends."""
    if psi_left - psi_right >= math.pi - 1e-9 or psi_left - psi_right <= 1e-9:
        raise ValueError("a drop needs a V: the cone is flat, reflex or closed")
    theta = float(drop.theta)
    r = (geom.hull - geom.cg) @ rotation(theta).T
    clear = CLEARANCE_REL * geom.size
    n_l = _unit(inward_normal_angle(LEFT, psi_left))
    n_r = _unit(inward_normal_angle(RIGHT, psi_right))
    # off both palms' lines: c . n >= clear - min_k r_k . n
    a_l = clear - float(np.min(r @ n_l))
    a_r = clear - float(np.min(r @ n_r))
    apex = np.linalg.solve(np.array([n_l, n_r]), np.array([a_l, a_r]))
    y = float(apex[1]) + max(float(drop.lift), 0.0) * geom.size
    # every constraint as g . c <= h: the two palms' lines, and inside both
    # palms' free ends (c + r_k) . u <= palm_length - clear
    cons = [(-n_l, -a_l), (-n_r, -a_r)]
    for psi in (psi_left, psi_right):
        u = _unit(psi)
        cons.append((u, rig.palm_length - clear - float(np.max(r @ u))))
    lo, hi = -math.inf, math.inf
    for g, h in cons:
        rhs = h - float(g[1]) * y
        if g[0] > 1e-12:
            hi = min(hi, rhs / float(g[0]))
        elif g[0] < -1e-12:
            lo = max(lo, rhs / float(g[0]))
        elif rhs < 0:
            lo, hi = math.inf, -math.inf
    if lo > hi and lo - hi < 1e-9 * geom.size:   # at the apex itself
        lo = hi = 0.5 * (lo + hi)
    if not lo <= hi:
        raise ValueError(f"the dropped part does not fit in the V at {drop.lift:.3g} sizes above its lowest pose")
    f = min(max(float(drop.across), 0.0), 1.0)
    return float(lo + f * (hi - lo)), y, theta
