"""Single tilts in the simulated rig against the analysis (Lemma 9 / the
quasi-static model, plancc.mechanics.tilting; the table of docs/mechanics.md).

The house starts at rest on each of its edges on the horizontal left palm,
near the hinge (start_pos 0.1), and the cone tilts clockwise at opening phi
until the right palm is horizontal: slowly (0.1 rad/s), mu = 0.3, e = 0.
The openings are the ends (8 degrees inside) and the middle of every
quasi-static band, within 25-130 degrees (docs/mechanics.md: beyond 130 the
part slides into the hinge notch, below 25 it wedges). At mu = 0.3 the left
roof d (mu_crit 0.154 on the left palm) is frictionally unstable: it rolls
onto the left wall e as soon as the palm tilts (thesis §4.2), so its
prediction is the tilt from e.

The cases where the simulation disagrees are kept, marked xfail(strict), and
explained by the second and third tests: a friction wedge the frictionless
analysis cannot have, or an overshoot into a shallow well.
"""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import nnls

from plancc.mechanics.friction import friction_roll_state, mu_crit
from plancc.model.geometry import rotation
from plancc.formats.partfile import load_part
from plancc.model.rig import THESIS_RIG
from plancc.sim import Physics, simulate, tilt_samples
from plancc.model.states import LEFT, RIGHT, State
from plancc.mechanics.tilting import Tilter
from plancc.mechanics.transitions import critical_openings, tilt_bands

ROOT = Path(__file__).resolve().parents[2]
MU, OMEGA, START = 0.3, 0.1, 0.1
PHYSICS = Physics(mu=MU, restitution=0.0, start_pos=START)
MARGIN = 8.0  # degrees from every band end

# (start edge, phi in degrees): ends and middle of each band (rounded inwards);
# b at 46 rather than 45, where Tilter.outcome is degenerate (see docs/simulation.md).
AGREE = [(0, 96), (0, 130), (0, 35), (0, 45),
         (1, 130), (1, 46), (1, 64), (1, 25), (1, 26), (1, 28),
         (2, 90), (2, 108), (2, 25), (2, 49), (2, 73),
         (3, 90), (3, 120), (3, 25), (3, 34), (3, 43),
         (4, 90), (4, 120), (4, 25), (4, 34), (4, 43)]
WEDGED = [(0, 25), (0, 62), (1, 98), (1, 114), (3, 60), (4, 60)]   # "jammed"
OVERSHOOT = [(1, 82), (2, 127)]                            # one edge further


@pytest.fixture(scope="module")
def house():
    part = load_part(ROOT / "parts/house.json")
    g = part.geometry
    return g, THESIS_RIG.in_units(part.units), Tilter(g)


def effective_start(geom, state):
    """The start state, or where friction rolls it first (mu > mu_crit)."""
    if mu_crit(geom)[state.palm][state.edge] < MU:
        return friction_roll_state(geom, state)
    return state


def run(geom, rig, edge, phi_deg, record=False):
    s = tilt_samples(rig, math.radians(phi_deg), "cw", omega=OMEGA)
    return simulate(geom, rig, s, State(edge, LEFT), PHYSICS, record=record, record_every=0.5)


def test_case_list_is_well_inside_the_bands(house):
    geom, _, _ = house
    for edge, phi in AGREE + WEDGED + OVERSHOOT:
        assert 25 <= phi <= 130
        eff = effective_start(geom, State(edge, LEFT))
        ends = [math.degrees(x) for b in tilt_bands(geom, eff) for x in (b.phi_lo, b.phi_hi)]
        ends += [math.degrees(x) for x in critical_openings(geom, eff.edge) if not np.isnan(x)]
        assert min(abs(phi - x) for x in ends if 0 < x < 180) >= MARGIN - 0.5, (edge, phi)
    assert len(AGREE + WEDGED + OVERSHOOT) == 33


def cases():
    for c in AGREE:
        yield pytest.param(*c, id=f"{'abcde'[c[0]]}-{c[1]}")
    for group, why in ((WEDGED, "friction wedge between the palms"),
                       (OVERSHOOT, "overshoots a shallow well")):
        for c in group:
            yield pytest.param(*c, id=f"{'abcde'[c[0]]}-{c[1]}",
                               marks=pytest.mark.xfail(strict=True, reason=why))


@pytest.mark.parametrize("edge, phi", list(cases()))
def test_slow_tilt_lands_as_predicted(house, edge, phi):
    geom, rig, tilter = house
    pred = tilter.outcome(effective_start(geom, State(edge, LEFT)), math.radians(phi))
    assert not pred.sliding
    out = run(geom, rig, edge, phi)
    assert (out.kind, out.state) == ("rest", pred.state)


def contacts(geom, rig, x, y, th, psi_l, psi_r, tol):
    """(point, inward normal of the palm) of every hull vertex touching a palm surface."""
    pts = (geom.hull - geom.cg) @ rotation(th).T + (x, y)
    out = []
    for psi, turn in ((psi_l, -1.0), (psi_r, 1.0)):
        u = np.array([math.cos(psi), math.sin(psi)])
        n = turn * np.array([-u[1], u[0]])
        for p in pts:
            if abs(p @ n) < tol and rig.hinge_gap / 2 - tol <= p @ u <= rig.palm_length + tol:
                out.append((p, n, u))
    return out


def statically_admissible(geom, rig, row, mu):
    """Can contact forces inside the friction cones (half-angle atan mu) at the
    touching vertices hold the part against gravity in this pose? (Force and
    torque balance, nonnegative combination of the cone edges: nnls.)"""
    t, psi_l, psi_r, x, y, th = row
    cols = []
    for p, n, u in contacts(geom, rig, x, y, th, psi_l, psi_r, 0.01 * geom.size):
        r = p - (x, y)
        for f in (n + mu * u, n - mu * u):
            cols.append([f[0], f[1], r[0] * f[1] - r[1] * f[0]])
    if not cols:
        return False
    w = np.array(cols).T
    lam, res = nnls(w, np.array([0.0, rig.gravity, 0.0]))
    return res < 1e-6 * rig.gravity


@pytest.mark.parametrize("edge, phi", WEDGED)
def test_disagreement_is_a_friction_wedge(house, edge, phi):
    """The part ends at rest in a pose that friction mu can hold and that a
    frictionless contact could not: the analysis (frictionless) lets it move on."""
    geom, rig, _ = house
    out = run(geom, rig, edge, phi, record=True)
    assert out.kind == "jammed"
    final = out.trace[-1]
    touching = contacts(geom, rig, *final[3:6], final[1], final[2], 0.01 * geom.size)
    palms = {tuple(np.round(n, 9)) for _, n, _ in touching}
    assert len(palms) == 2                              # against both palms
    assert statically_admissible(geom, rig, final, MU)
    assert not statically_admissible(geom, rig, final, 0.0)


@pytest.mark.parametrize("edge, phi", OVERSHOOT)
def test_disagreement_is_an_overshoot(house, edge, phi):
    """The part drops much farther into the predicted state than the depth of
    its potential well there, and rolls on to the next edge of the right palm
    (docs/mechanics.md, "What a physics engine showed")."""
    geom, rig, tilter = house
    pred = tilter.outcome(State(edge, LEFT), math.radians(phi))
    fall = pred.falls[-1]
    e_from, e_to, barrier, _ = tilter.well(fall, math.radians(phi))
    assert barrier - e_to < 0.05 * (e_from - e_to)
    out = run(geom, rig, edge, phi)
    n = geom.n
    assert out.kind == "rest" and out.state == State((pred.state.edge + 1) % n, RIGHT)


@pytest.mark.parametrize("edge, phi", [(0, 96), (1, 64), (2, 49), (3, 90), (4, 120)])
def test_counterclockwise_from_the_right_palm(house, edge, phi):
    """The mirror image (the house is symmetric: x -> -x maps a, b, c, d, e to
    a, e, d, c, b): from the mirrored edge on the right palm a counterclockwise
    tilt lands on the mirror of the clockwise case's edge, on the left palm."""
    geom, rig, tilter = house
    n = geom.n
    start = State(-edge % n, RIGHT)
    pred = tilter.outcome(effective_start(geom, start), math.radians(phi))
    cw = tilter.outcome(effective_start(geom, State(edge, LEFT)), math.radians(phi))
    assert pred.state == State(-cw.state.edge % n, LEFT)
    s = tilt_samples(rig, math.radians(phi), "ccw", omega=OMEGA)
    out = simulate(geom, rig, s, start, PHYSICS)
    assert (out.kind, out.state) == ("rest", pred.state)
