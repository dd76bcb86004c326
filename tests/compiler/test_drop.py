"""Drops into the loading V (plancc.sim.model.Drop, plancc.sim.placement.drop_pose):
the real start of a homing plan, a part let go above the V in any
orientation (docs/simulation.md, "Start")."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from plancc.api import load_part_and_rig
from plancc.model.geometry import rotation
from plancc.sim import Drop, Physics, native, simulate
from plancc.sim.placement import CLEARANCE_REL, drop_pose
from plancc.sim.samples import hold_samples
from plancc.sim.world import inward_normal_angle

ROOT = Path(__file__).resolve().parents[2]
PARTS = ("house", "bracket-L", "rectangle-3x2", "triangle")


def loading_psi(phi_deg: float, tilt_deg: float = 0.0) -> tuple[float, float]:
    phi, beta = math.radians(phi_deg), math.radians(tilt_deg)
    return (math.pi + phi) / 2 + beta, (math.pi - phi) / 2 + beta


def world_hull(geom, pose):
    x, y, th = pose
    return (geom.hull - geom.cg) @ rotation(th).T + np.array([x, y])


@settings(max_examples=150, deadline=None)
@given(st.sampled_from(PARTS), st.floats(40, 150), st.floats(-15, 15), st.floats(0, 1),
       st.floats(-math.pi, math.pi), st.floats(0, 2))
def test_a_drop_lies_inside_the_v(name, phi_deg, tilt_deg, across, theta, lift):
    part, rig = load_part_and_rig(ROOT / f"parts/{name}.json")
    geom = part.geometry
    psi_l, psi_r = loading_psi(phi_deg, tilt_deg)
    try:
        pose = drop_pose(geom, rig, Drop(across, theta, lift), psi_l, psi_r)
    except ValueError as e:
        assert "does not fit" in str(e)
        return
    pts = world_hull(geom, pose)
    clear = CLEARANCE_REL * geom.size
    for palm, psi in (("left", psi_l), ("right", psi_r)):
        n = np.array([math.cos(inward_normal_angle(palm, psi)), math.sin(inward_normal_angle(palm, psi))])
        u = np.array([math.cos(psi), math.sin(psi)])
        assert np.min(pts @ n) >= clear - 1e-9          # off the palm's line
        assert np.max(pts @ u) <= rig.palm_length - clear + 1e-9   # inside its free end
    assert pose[2] == theta


def test_lift_raises_the_part_and_the_lowest_drop_touches_both_palms():
    part, rig = load_part_and_rig(ROOT / "parts/house.json")
    geom = part.geometry
    psi_l, psi_r = loading_psi(90.0)
    p0 = drop_pose(geom, rig, Drop(0.5, 0.3, 0.0), psi_l, psi_r)
    p1 = drop_pose(geom, rig, Drop(0.5, 0.3, 1.0), psi_l, psi_r)
    assert p1[1] == pytest.approx(p0[1] + geom.size)
    pts = world_hull(geom, p0)
    clear = CLEARANCE_REL * geom.size
    for palm, psi in (("left", psi_l), ("right", psi_r)):
        n = np.array([math.cos(inward_normal_angle(palm, psi)), math.sin(inward_normal_angle(palm, psi))])
        assert np.min(pts @ n) == pytest.approx(clear, abs=1e-9)   # at the lowest place: touching both
    # across moves it from the left side to the right at the same height
    a = drop_pose(geom, rig, Drop(0.0, 0.3, 1.0), psi_l, psi_r)
    b = drop_pose(geom, rig, Drop(1.0, 0.3, 1.0), psi_l, psi_r)
    assert a[0] < p1[0] < b[0] and a[1] == b[1] == p1[1]


def test_no_v_no_drop():
    part, rig = load_part_and_rig(ROOT / "parts/house.json")
    with pytest.raises(ValueError, match="needs a V"):
        drop_pose(part.geometry, rig, Drop(0.5, 0.0, 0.5), *loading_psi(180.0))


@pytest.mark.parametrize("theta", [0.0, 1.0, 2.5, -2.0])
def test_a_dropped_part_comes_to_rest_in_the_v_in_both_engines(theta):
    part, rig = load_part_and_rig(ROOT / "parts/house.json")
    geom = part.geometry
    psi_l, psi_r = loading_psi(60.0)
    samples = hold_samples(psi_l, psi_r, 2.0)
    ph = Physics(mu=0.15, restitution=0.1)
    a = simulate(geom, rig, samples, Drop(0.5, theta, 0.5), ph)
    assert a.kind in ("rest", "jammed")     # in a V the part may lean on both palms
    assert a.t_end < 2.0 + ph.settle_time
    if native.available():
        b = native.simulate(geom, rig, samples, Drop(0.5, theta, 0.5), ph)
        assert (b.kind, b.state) == (a.kind, a.state)
    from plancc.sim.engine import available_engines, engine_named

    if "box2d" in available_engines():
        c = engine_named("box2d").simulate(geom, rig, samples, Drop(0.5, theta, 0.5), ph)
        assert c.kind in ("rest", "jammed") and c.t_end < 2.0 + ph.settle_time


@pytest.mark.skipif(not native.available(), reason="native engine not built")
def test_native_batch_keeps_a_drop_that_does_not_fit_as_that_trials_error():
    part, rig = load_part_and_rig(ROOT / "parts/house.json")
    geom = part.geometry
    samples = hold_samples(*loading_psi(180.0), 0.5)
    ph = Physics(mu=0.15, restitution=0.1)
    from plancc.model.states import State

    out = native.simulate_batch(geom, rig, hold_samples(*loading_psi(60.0), 0.5),
                                [(Drop(0.5, 0.0, 0.5), ph), (State(0, "left"), ph)])
    assert not isinstance(out[0], Exception) and not isinstance(out[1], Exception)
    out = native.simulate_batch(geom, rig, samples, [(Drop(0.5, 0.0, 0.5), ph)])
    assert isinstance(out[0], ValueError) and "needs a V" in str(out[0])
    with pytest.raises(ValueError, match="needs a V"):
        simulate(geom, rig, samples, Drop(0.5, 0.0, 0.5), ph)
