"""Tilter.outcome at degenerate openings: where, at the pose in which the
part loses stability, another hull edge lies flat on the far palm as well (a
two-edge contact; the far palm is parallel to a hull edge, a cut between
vertex-equivalent pieces of the shadow, Theorem 6).

There the coinciding edge-flat pose used to be ordered last (its angle
rounded to just behind the start pose) and the rotation probe straddled its
kink of the potential, so the tilt was followed onto a far pose while the
part was already in equilibrium. The outcome at such an opening must be that
of the openings around it (a slow pymunk tilt agrees: docs/mechanics.md).
"""

import math
from pathlib import Path

import pytest

from plancc.formats.partfile import load_part
from plancc.mechanics.regions import shadow_pieces
from plancc.model.states import LEFT, State
from plancc.mechanics.tilting import Tilter
from plancc.mechanics.transitions import rest_states

PARTS_DIR = Path(__file__).resolve().parents[2] / "parts"
PARTS = ["house", "rectangle-3x2", "triangle", "pseudotriangle", "bracket-L", "hexagon-regular"]
GRID_PARTS = PARTS + ["disc-offset"]  # 24 sides, 15-degree symmetric: ties at many whole degrees
A, B, C, D, E = range(5)
DEG = math.pi / 180.0


def _tilter(name):
    return Tilter(load_part(PARTS_DIR / f"{name}.json").geometry)


def _outcome(tilter, state, phi):
    try:
        r = tilter.outcome(state, phi)
    except ArithmeticError as exc:
        return ("error", str(exc))
    return (r.state, r.sliding)


@pytest.mark.parametrize("start, deg, expected", [
    (State(B, LEFT), 45, (State(D, "right"), False)),
    (State(A, LEFT), 90, (State(B, "right"), False)),
    (State(D, LEFT), 45, (State(A, "right"), False)),
    # the same kind of tie: at 135 degrees the roof e lands flat on the right
    # palm as d leaves the left one; it used to be reported as a slide of e
    # across the hinge (which a rig without sliding transfers drops)
    (State(D, LEFT), 135, (State(E, "right"), False)),
])
@pytest.mark.parametrize("offset", [0.0, -1e-9, 1e-9, -1e-12, 1e-12, -0.01 * DEG, 0.01 * DEG])
def test_house_degenerate_openings(start, deg, expected, offset):
    assert _outcome(_tilter("house"), start, deg * DEG + offset) == expected


def _degrees():
    return sorted({k * 0.5 for k in range(60, 360)} | set(range(30, 180)))


@pytest.mark.parametrize("name", GRID_PARTS)
def test_no_isolated_outcomes_on_grid(name):
    """Every rest state, phi on a 0.5 degree grid (and every integer degree)
    from 30 to 179.5 degrees: where the outcomes 0.01 degrees either side
    agree, the outcome at phi is the same."""
    tilter = _tilter(name)
    bad = []
    for s in rest_states(tilter.geom):
        for d in _degrees():
            lo = _outcome(tilter, s, (d - 0.01) * DEG)
            if lo == _outcome(tilter, s, (d + 0.01) * DEG):
                at = _outcome(tilter, s, d * DEG)
                if at != lo:
                    bad.append((s, d, at, lo))
    assert not bad, bad


@pytest.mark.parametrize("name", PARTS)
def test_no_isolated_outcomes_next_to_two_edge_contacts(name):
    """Openings 1e-5 ... 1e-13 rad from each opening where the far palm is
    parallel to a hull edge (so the rotation probe of 1e-7 rad would straddle
    the second kink): same outcome as 1e-4 rad either side when those agree."""
    tilter = _tilter(name)
    g = tilter.geom
    cuts = sorted({p.phi_lo for s in tilter.states for p in shadow_pieces(g, s)})
    cuts = [c for c in cuts if 5 * DEG < c < math.pi - 1e-3]
    assert cuts
    bad = []
    for s in rest_states(g):
        for c in cuts:
            lo = _outcome(tilter, s, c - 1e-4)
            if lo != _outcome(tilter, s, c + 1e-4):
                continue
            for x in [c] + [c + sg * 10.0 ** -k for k in range(5, 14) for sg in (-1, 1)]:
                at = _outcome(tilter, s, x)
                if at != lo:
                    bad.append((s, c / DEG, x - c, at, lo))
    assert not bad, bad
