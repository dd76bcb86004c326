"""The simulated rig against the thesis' friction experiments (Zumel §4.3,
Tables 4.1 and 4.3) and against plancc.mechanics.friction, the independent prediction.

The part rests on one stable edge on the right palm, pre-tilted so that its
free end is up (the part is pushed towards the hinge, the thesis' set-up:
"the palm was pre-positioned to an angle where sticking was no longer
feasible"), just past the sticking angle atan(min(mu, mu_crit)). Within one
simulated second it either slides (translates down the palm without turning)
or rolls (turns about its downhill vertex, the left one on the right palm).
0.25 degrees below the sticking angle it stays put, 0.25 degrees above it moves.
"""

import math

import numpy as np
import pytest

from plancc.mechanics.friction import mu_crit, slides, sticking_angle
from plancc.formats.partfile import load_part
from plancc.model.rig import THESIS_RIG
from plancc.sim import Physics, hold_samples, simulate
from plancc.model.states import RIGHT, State

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# The thesis' tables, on the right palm: side -> (mu_crit, outcome at 0.2, outcome at 0.9).
TABLE_4_1 = {"a": (0.79, "slide", "roll"), "b": (1.27, "slide", "slide"),
             "c": (0.15, "roll", "roll"), "d": (1.0, "slide", "slide"),
             "e": (0.73, "slide", "roll")}
# Table 4.3, rectangle 3 x 2: a = a long side, b = a short side (e_0 and e_1 of
# parts/rectangle-3x2.json; the opposite sides are the same by symmetry).
TABLE_4_3 = {0: (1.5, "slide", "slide"), 1: (0.67, "slide", "roll")}

PAST = math.radians(2.0)     # how far past the sticking angle the palm is set
ONSET = math.radians(0.25)   # the onset angle is checked to within this


def load(name):
    part = load_part(ROOT / f"parts/{name}.json")
    return part.geometry, THESIS_RIG.in_units(part.units)


def run(geom, rig, edge, mu, tilt, seconds=1.0):
    """Part at rest on `edge` on the right palm at angle `tilt` (left palm 90
    degrees further, out of the way); returns (rotation in deg, displacement
    along the palm towards the hinge, final time)."""
    samples = hold_samples(tilt + math.pi / 2, tilt, seconds)
    out = simulate(geom, rig, samples, State(edge, RIGHT),
                   Physics(mu=mu, restitution=0.0, settle_time=0.0, start_pos=0.5),
                   record=True, record_every=0.01)
    tr = out.trace
    rot = float(np.degrees(np.max(np.abs(tr[:, 5] - tr[0, 5]))))
    u = np.array([math.cos(tilt), math.sin(tilt)])
    down = float(-np.min((tr[:, 3:5] - tr[0, 3:5]) @ u))
    return rot, down, tr


def behaviour(rot, down, size):
    if rot > 20.0:
        return "roll"
    if rot < 0.5 and down > 0.2 * size:
        return "slide"
    return f"unclear (turned {rot:.2f} deg, moved {down:.3f})"


def tilt_past(mu, mc):
    """Just past the sticking angle; for a rolling part also below atan(mu),
    so that it cannot slide as well (the thesis' experiment is one or the other)."""
    if slides(mu, mc):
        return math.atan(mu) + PAST
    return math.atan(mc) + min(PAST, 0.5 * (math.atan(mu) - math.atan(mc)))


def cases():
    for part, table in (("house", TABLE_4_1), ("rectangle-3x2", TABLE_4_3)):
        for side, (mc_thesis, at02, at09) in table.items():
            for mu, expect in ((0.2, at02), (0.9, at09)):
                yield pytest.param(part, side, mc_thesis, mu, expect, id=f"{part}-{side}-mu{mu}")


@pytest.mark.parametrize("part, side, mc_thesis, mu, expect", list(cases()))
def test_thesis_slide_or_roll(part, side, mc_thesis, mu, expect):
    geom, rig = load(part)
    edge = geom.edge_index(side)
    mc = float(mu_crit(geom)[RIGHT][edge])
    # our analysis agrees with the thesis' table ...
    assert mc == pytest.approx(mc_thesis, abs=0.006)
    assert ("slide" if slides(mu, mc) else "roll") == expect
    # ... and so does the physics engine
    rot, down, _ = run(geom, rig, edge, mu, tilt_past(mu, mc))
    assert behaviour(rot, down, geom.size) == expect


@pytest.mark.parametrize("part, side, mc_thesis, mu, expect", list(cases()))
def test_onset_at_the_sticking_angle(part, side, mc_thesis, mu, expect):
    """The part stays put ONSET below atan(min(mu, mu_crit)) and moves ONSET
    above it (docs/mechanics.md: earlier runs measured +-0.25 degrees)."""
    geom, rig = load(part)
    edge = geom.edge_index(side)
    onset = sticking_angle(mu, float(mu_crit(geom)[RIGHT][edge]))
    rot, down, _ = run(geom, rig, edge, mu, onset - ONSET)
    assert rot < 0.01 and down < 1e-3 * geom.size
    rot, down, _ = run(geom, rig, edge, mu, onset + ONSET)
    assert rot > 5.0 or down > 0.02 * geom.size


def test_sliding_acceleration_is_coulombs():
    """A sliding part accelerates down the palm at g (sin d - mu cos d)."""
    geom, rig = load("house")
    mu, tilt = 0.2, math.radians(20.0)
    rot, down, tr = run(geom, rig, 0, mu, tilt, seconds=0.5)
    t = tr[-1, 0] - tr[0, 0]
    expect = 0.5 * rig.gravity * (math.sin(tilt) - mu * math.cos(tilt)) * t * t
    assert rot < 0.05
    assert down == pytest.approx(expect, rel=0.01)
