"""Palm speed limits (thesis chapter 6; derivation in docs/speed-limits.md).

Two bounds per tilt:
- the impact-energy bound (§6.1, eq. 6.6-6.11): after the first impact the
  part keeps the fraction pK(alpha) = sin^2 alpha + e^2 cos^2 alpha of its
  kinetic energy; that plus the rest potential must stay below the potential
  barrier out of the target state;
- the centrifugal bound (§6.2, eq. 6.21-6.23): the part, treated as a point
  mass on the rotating palm, must not slide off a palm of the rig's length.
The formulas are pure functions; `tilt_impact_limit` and
`centrifugal_limit` apply them to one tilt of a part. The planner takes the
smaller bound, capped by the rig's top speed.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from plancc.mechanics.regions import ShadowCache
from plancc.mechanics.stability import edge_support
from plancc.mechanics.tilting import Tilter
from plancc.model.geometry import PartGeometry, mirror_edge, resting_frame
from plancc.model.rig import Rig
from plancc.model.states import LEFT, State


def retained_fraction(cos_alpha: float, e: float) -> float:
    """pK(alpha) = sin^2 alpha + e^2 cos^2 alpha (eq. 6.6): the share of kinetic
    energy a frictionless impact leaves, alpha being the configuration-space
    angle between the velocity and the contact normal."""
    c2 = cos_alpha * cos_alpha
    return (1.0 - c2) + e * e * c2


def impact_speed_limit(cos_alpha: float, e: float, h_lose: float, h_rest: float,
                       h_barrier: float, r2: float, rho2: float, g: float) -> float:
    """Largest palm speed omega (rad/s) with which a tilt cannot tumble the part
    out of its target (generalised eq. 6.11); 0.0 if there is none.

    Energy per unit mass when the part loses stability: g*h_lose + K0 with
    K0 = (r^2 + rho^2) omega^2 / 2 (the palm carried the CG, r from the hinge,
    and turned the part at omega: eq. 6.8). At the first impact it has fallen
    to the rest pose; afterwards E+ = g*h_rest + pK*(K0 + g*(h_lose - h_rest))
    (eq. 6.10). E+ < g*h_barrier gives
        omega^2 < 2 g [(h_barrier - h_rest)/pK - (h_lose - h_rest)] / (r^2 + rho^2),
    which is eq. 6.11 when h_lose = h_barrier. No positive solution means the
    fall alone carries enough energy to tumble past the target.
    """
    pk = retained_fraction(cos_alpha, e)
    if pk <= 0.0:
        return math.inf
    room = (h_barrier - h_rest) / pk - (h_lose - h_rest)
    if room <= 0.0:
        return 0.0
    return math.sqrt(2.0 * g * room / (r2 + rho2))


def impact_cos_alpha(cg: np.ndarray, pivot: np.ndarray, impact: np.ndarray,
                     normal: np.ndarray, rho: float) -> float:
    """cos alpha for a part rotating about `pivot` when vertex `impact` meets a
    palm with unit normal `normal` (pointing into the part).

    Configuration-space velocity of a rotation about the pivot:
    (omega x (cg - pivot), rho*omega); contact normal (eq. 2.10, 6.2):
    (n, (r x n)/rho) with r = impact - cg. alpha is the angle between them.
    """
    d = cg - pivot
    v = np.array([-d[1], d[0], rho])
    r = impact - cg
    n = np.array([normal[0], normal[1], (r[0] * normal[1] - r[1] * normal[0]) / rho])
    return float(abs(v @ n) / (np.linalg.norm(v) * np.linalg.norm(n)))


# --- centrifugal effect: the point mass of §6.2.2 ------------------------------

@dataclass(frozen=True)
class SlideResult:
    """Outcome of a point mass carried through one tilt (distances from the hinge)."""

    max_out_first: float   # farthest out on the first palm
    max_out_second: float  # farthest out on the second palm
    rest: float            # where it comes to rest on the second palm
    on_first: bool         # still on the first palm at the end


def hinge_transfer_speed(speed_in: float, phi: float, e: float) -> float:
    """Speed out along the second palm of a mass that reaches the hinge at
    `speed_in` along the first palm: the component along the second palm,
    speed_in * cos(pi - phi), is kept; the normal one is lost (e only bounces
    it off the palm, and the thesis keeps the mass in contact)."""
    return max(speed_in * -math.cos(phi), 0.0)


@functools.lru_cache(maxsize=4096)   # pure; the planner asks the same tilts for many goals
def point_mass_tilt(phi: float, omega: float, q0: float, mu: float, e: float, g: float,
                    wait: float = 1.0, dt: float = 1e-4) -> SlideResult:
    """Integrate eq. 6.23 for a point mass through a full tilt (thesis §6.2.2).

    The mass starts at rest q0 > 0 out on the level first palm; the cone
    turns at |omega| for (pi - phi)/|omega| s, until the second palm is
    level, then waits `wait` s. With q the distance from the hinge and w =
    |omega|, on the first palm (tipped down towards the hinge by w*t)
        q'' = q w^2 - g sin(w t) - mu * lam * sgn(q'),  lam = g cos(w t) + 2 q' w,
    sticking while |q w^2 - g sin(w t)| <= mu * lam. At the hinge the mass
    meets the second palm (hinge_transfer_speed) and slides on it, the palm
    rising outwards by (pi - phi) - w*t until level, Coriolis term reversed.
    Semi-implicit Euler with step dt (docs/speed-limits.md).
    """
    w = abs(omega)
    t_end = (math.pi - phi) / w
    t_stop = t_end + wait
    q, v, t = q0, 0.0, 0.0
    max1 = q0
    # phase 1: on the first palm, q measured outwards from the hinge
    while t < t_stop:
        tilt = min(w * t, math.pi - phi)
        wt = w if t < t_end else 0.0
        drive = q * wt * wt - g * math.sin(tilt)
        lam = g * math.cos(tilt) + 2.0 * v * wt
        lam = max(lam, 0.0)
        if v == 0.0 and abs(drive) <= mu * lam:
            a = 0.0
        else:
            s = math.copysign(1.0, v if v != 0.0 else drive)
            a = drive - mu * lam * s
            if v != 0.0 and (v + a * dt) * v < 0.0 and abs(drive) <= mu * lam:
                v, a = 0.0, 0.0
        v += a * dt
        q += v * dt
        t += dt
        max1 = max(max1, q)
        if q <= 0.0:
            break
    if q > 0.0:
        return SlideResult(max1, 0.0, q, True)
    # the impact at the hinge: keep the component along the second palm
    v2 = hinge_transfer_speed(-v, phi, e)
    q2, max2 = 0.0, 0.0
    while t < t_stop + 10.0:
        rise = max(math.pi - phi - w * t, 0.0)  # slope of the second palm, outer end up
        wt = w if t < t_end else 0.0
        drive = q2 * wt * wt - g * math.sin(rise)
        lam = max(g * math.cos(rise) - 2.0 * v2 * wt, 0.0)
        if v2 == 0.0:
            if abs(drive) <= mu * lam:
                if t >= t_stop:
                    break
                a = 0.0
            else:
                a = drive - mu * lam * math.copysign(1.0, drive)
        else:
            a = drive - mu * lam * math.copysign(1.0, v2)
            if (v2 + a * dt) * v2 < 0.0 and abs(drive) <= mu * lam:
                v2, a = 0.0, 0.0
        v2 += a * dt
        q2 += v2 * dt
        if q2 < 0.0:
            q2, v2 = 0.0, max(-e * v2, 0.0)
        t += dt
        max2 = max(max2, q2)
    return SlideResult(max1, max2, q2, False)


# --- the bounds of one tilt ------------------------------------------------------

def impact_cos_alpha_of(geom: PartGeometry, state: State) -> float:
    """cos alpha of the impact that lands the part on the edge of `state`: it
    pivots on one end of the edge while the other strikes the palm; the
    smaller of the two choices (the one that keeps more energy)."""
    n = geom.n
    rr = resting_frame(geom.hull, geom.cg, state.edge)
    pa, pb = rr[state.edge], rr[(state.edge + 1) % n]
    up = np.array([0.0, 1.0])
    return min(impact_cos_alpha(np.zeros(2), pa, pb, up, geom.rho),
               impact_cos_alpha(np.zeros(2), pb, pa, up, geom.rho))


def tilt_impact_limit(tilter: Tilter, state: State, phi: float, e: float, g: float) -> float:
    """Impact-energy bound (generalised eq. 6.11) of the tilt from `state` at
    phi; 0.0 when no palm speed is safe.

    For each fall on the way, the energy when stability is lost is the
    potential there plus what the palm gave the part, (r^2 + rho^2) w^2 / 2;
    after the first impact at the rest pose it keeps pK of its kinetic
    energy, and it must stay below the potential barrier out of the rest pose
    in the direction it was turning (all at the cone pose where it fell).
    A fall whose overshoot would not change where the tilt ends (the part
    rolls on to a pose the rest of the tilt brings it to anyway) does not
    limit the speed; one whose overshoot changes the outcome and has no
    positive bound makes the tilt unsafe.
    """
    geom = tilter.geom
    result = tilter.outcome(state, phi)
    limit = math.inf
    for i, fall in enumerate(result.falls):
        e_from, e_to, barrier, r2 = tilter.well(fall, phi)
        ca = impact_cos_alpha_of(geom, fall.to)
        w = impact_speed_limit(ca, e, e_from, e_to, barrier, r2, geom.rho ** 2, g)
        if w >= limit:
            continue
        try:
            alt = tilter.outcome(state, phi, overshoot=i)
        except ArithmeticError:
            alt = None
        if alt is not None and alt.state == result.state and alt.sliding == result.sliding:
            continue  # overshooting this fall is harmless
        limit = w
    return limit


@dataclass(frozen=True)
class TiltGeometry:
    q0: float  # CG distance from the hinge along the resting palm before the tilt


def tilt_geometry(geom: PartGeometry, shadows: ShadowCache, state: State, phi: float) -> TiltGeometry:
    """Where the part sits on its palm before a tilt: touching the other palm."""
    if state.palm == LEFT:
        g, edge = geom, state.edge
    else:
        g, edge = shadows.mirror, mirror_edge(geom.n, state.edge)
    r = resting_frame(g.hull, g.cg, edge)
    h = edge_support(g).h[edge]
    nrm = np.array([math.sin(phi), math.cos(phi)])
    k = int(np.argmax(r @ nrm))
    # the hinge: where the resting palm (y = -h) meets the far palm (p . n = r_k . n)
    return TiltGeometry(q0=(float(r[k] @ nrm) + h * math.cos(phi)) / math.sin(phi))


def centrifugal_limit(tg: TiltGeometry, geom: PartGeometry, phi: float, rig: Rig,
                      mu: float, e: float, min_speed: float, _cache: dict | None = None) -> float:
    """Largest palm speed (from rig.omega_max down in 15 % steps) at which the
    part, as a point mass carried through the tilt (eq. 6.23), stays on palms
    of the rig's length with its whole size; min_speed if none does."""
    key = (round(phi, 6), round(tg.q0, 6), round(mu, 6), round(e, 6))
    if _cache is not None and key in _cache:
        return _cache[key]
    room = rig.palm_length - geom.size
    w = rig.omega_max
    out = min_speed
    while w >= min_speed:
        res = point_mass_tilt(phi, -w, max(tg.q0, 0.0), mu, e, rig.gravity, wait=1.0, dt=1e-3)
        if res.max_out_first <= room and res.max_out_second <= room:
            out = w
            break
        w *= 0.85
    if _cache is not None:
        _cache[key] = out
    return out
