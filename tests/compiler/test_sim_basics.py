"""The simulated rig (plancc.sim): interface, determinism, servo error,
falling off, classification of a resting part, start placement."""

import math
from pathlib import Path

import numpy as np
import pytest

from plancc.formats.partfile import load_part
from plancc.model.rig import THESIS_RIG
from plancc.sim import OUTCOME_KINDS, Outcome, Physics, hold_samples, simulate, tilt_samples
from plancc.sim.classify import rest_state
from plancc.sim.placement import start_pose
from plancc.model.geometry import outward_normal_angles, rotation
from plancc.model.states import LEFT, RIGHT, State
from plancc.plan.trajectory import COLUMNS

ROOT = Path(__file__).resolve().parents[2]
PI = math.pi


@pytest.fixture(scope="module")
def house():
    part = load_part(ROOT / "parts/house.json")
    return part.geometry, THESIS_RIG.in_units(part.units)


def level(palm, seconds=0.3):
    """Palms standing still, `palm` horizontal, the other at 90 degrees to it."""
    return hold_samples(PI, PI / 2, seconds) if palm == LEFT else hold_samples(PI / 2, 0.0, seconds)


def test_tilt_samples_rows(house):
    _, rig = house
    phi = math.radians(80)
    s = tilt_samples(rig, phi, "cw", omega=0.5, accel=1.0, rate_hz=200.0, dwell=0.5)
    assert s.shape[1] == len(COLUMNS)
    bmax = (PI - phi) / 2
    assert s[0, 2] == pytest.approx(bmax) and s[-1, 2] == pytest.approx(-bmax)
    assert np.allclose(s[:, 1], phi)
    assert s[0, 3] == pytest.approx(PI) and s[-1, 4] == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(np.diff(s[:, 0]), 1 / 200.0)
    # trapezoid: D/v + v/a, then the dwell
    assert s[-1, 0] == pytest.approx((PI - phi) / 0.5 + 0.5 + 0.5, abs=1 / 200.0)
    assert np.max(np.abs(np.diff(s[:, 2]))) * 200.0 == pytest.approx(0.5, rel=1e-3)
    ccw = tilt_samples(rig, phi, "ccw")
    assert ccw[0, 2] == pytest.approx(-bmax) and ccw[-1, 2] == pytest.approx(bmax)
    with pytest.raises(ValueError):
        tilt_samples(rig, phi, "sideways")


def test_determinism(house):
    geom, rig = house
    s = tilt_samples(rig, math.radians(100), "cw")
    ph = Physics(mu=0.2, restitution=0.1, start_pos=0.3)
    a = simulate(geom, rig, s, State(0, LEFT), ph, record=True)
    b = simulate(geom, rig, s, State(0, LEFT), ph, record=True)
    assert isinstance(a, Outcome) and a.kind in OUTCOME_KINDS
    assert (a.kind, a.state, a.t_end) == (b.kind, b.state, b.t_end)
    assert np.array_equal(a.trace, b.trace)
    assert a.kind == "rest" and a.state == State(1, RIGHT)


def test_trace_rows_and_calib_error(house):
    geom, rig = house
    s = tilt_samples(rig, math.radians(100), "cw")
    err = (math.radians(3.0), math.radians(-2.0))
    ph = Physics(mu=0.3, restitution=0.0, calib_error=err, start_pos=0.2)
    out = simulate(geom, rig, s, State(0, LEFT), ph, record=True, record_every=0.05)
    tr = out.trace
    assert tr.shape[1] == 6
    assert tr[0, 0] == 0.0 and tr[-1, 0] == pytest.approx(out.t_end)
    assert np.allclose(np.diff(tr[:-1, 0]), 0.05)
    # the actual palm angles are the commanded ones (interpolated) plus the error
    for col, k in ((1, 3), (2, 4)):
        cmd = np.interp(np.minimum(tr[:, 0], s[-1, 0]), s[:, 0], s[:, k])
        assert np.allclose(tr[:, col], cmd + err[col - 1], atol=1e-9)
    # the part starts flat on the (miscalibrated) left palm
    assert tr[0, 5] == pytest.approx(err[0])


def test_start_pose(house):
    geom, rig = house
    nu = outward_normal_angles(geom.hull)
    for palm, psi in ((LEFT, PI), (RIGHT, 0.0), (LEFT, PI - 0.3), (RIGHT, 0.4)):
        for f in (0.0, 0.5, 1.0):
            x, y, th = start_pose(geom, rig, State(2, palm), PI if palm == RIGHT else psi,
                                  0.0 if palm == LEFT else psi, f)
            pts = (geom.hull - geom.cg) @ rotation(th).T + (x, y)
            u = np.array([math.cos(psi), math.sin(psi)])
            along = pts @ u
            height = pts @ np.array([-u[1], u[0]]) * (1 if palm == RIGHT else -1)
            assert height.min() == pytest.approx(0.0, abs=1e-9)     # touching the palm
            assert np.sum(np.abs(height) < 1e-9) == 2                # on one edge
            assert along.min() >= rig.hinge_gap / 2 and along.max() <= rig.palm_length
            if f == 0.0:
                assert along.min() == pytest.approx(rig.hinge_gap / 2, abs=0.01)
            if f == 1.0:
                assert along.max() == pytest.approx(rig.palm_length, abs=0.01)
    # a narrow cone: nearest the hinge = just clear of the other palm
    x, y, th = start_pose(geom, rig, State(0, LEFT), PI, PI - 0.6, 0.0)
    pts = (geom.hull - geom.cg) @ rotation(th).T + (x, y)
    n_o = np.array([math.cos(PI - 0.6 + PI / 2), math.sin(PI - 0.6 + PI / 2)])
    assert (pts @ n_o).min() == pytest.approx(0.0, abs=0.01) and (pts @ n_o).min() > 0


@pytest.mark.parametrize("palm", [LEFT, RIGHT])
def test_start_pose_in_a_reflex_cone(house, palm):
    """A nearly flat cone opened past pi by a servo error: the other palm drops
    away and is not in the way (it once made the start 'not fit')."""
    geom, rig = house
    err = math.radians(5.0)
    psi_l, psi_r = (PI, 1e-3 - err) if palm == LEFT else (PI - 1e-3 + err, 0.0)
    x, y, th = start_pose(geom, rig, State(0, palm), psi_l, psi_r, 0.0)
    pts = (geom.hull - geom.cg) @ rotation(th).T + (x, y)
    psi = psi_l if palm == LEFT else psi_r
    u = np.array([math.cos(psi), math.sin(psi)])
    assert (pts @ u).min() == pytest.approx(rig.hinge_gap / 2, abs=0.01)  # at the hinge end


@pytest.mark.parametrize("palm", [LEFT, RIGHT])
@pytest.mark.parametrize("edge", range(5))
def test_rest_on_level_palm(house, palm, edge):
    geom, rig = house
    out = simulate(geom, rig, level(palm), State(edge, palm),
                   Physics(mu=0.3, restitution=0.0, settle_time=1.0))
    assert out.kind == "rest" and out.state == State(edge, palm)
    assert out.t_end < 0.3 + 0.5     # settled early


def test_rest_state_of_poses(house):
    """The classifier alone: flat on a palm -> that state; tipped -> None."""
    geom, rig = house
    x, y, th = start_pose(geom, rig, State(1, RIGHT), PI / 2, 0.0, 0.5)
    nu = outward_normal_angles(geom.hull)
    assert rest_state(geom, rig, nu, x, y, th, PI / 2, 0.0) == State(1, RIGHT)
    assert rest_state(geom, rig, nu, x, y, th + math.radians(3), PI / 2, 0.0) is None
    assert rest_state(geom, rig, nu, x, y + 0.1, th, PI / 2, 0.0) is None
    # carried by the palm it lies on, or squeezed against the other one
    assert rest_state(geom, rig, nu, x, y, th, PI / 2, 0.0, {LEFT: 0.1, RIGHT: 0.9}) == State(1, RIGHT)
    assert rest_state(geom, rig, nu, x, y, th, PI / 2, 0.0, {LEFT: 0.5, RIGHT: 0.5}) is None
    # beyond the free end: no support
    assert rest_state(geom, rig, nu, x + rig.palm_length, y, th, PI / 2, 0.0) is None


def test_pushed_off_the_free_end(house):
    geom, rig = house
    # the right palm tilted down by 25 degrees: the part slides off its free end
    s = hold_samples(PI / 2 - 0.44, -0.44, 4.0)
    out = simulate(geom, rig, s, State(0, RIGHT), Physics(mu=0.2, restitution=0.0, start_pos=0.9))
    assert out.kind == "fell_off" and out.state is None
    assert out.t_end < 4.0          # stopped as soon as it was off


def test_moving_when_time_runs_out(house):
    geom, rig = house
    s = hold_samples(PI / 2 - 0.44, -0.44, 0.2)
    out = simulate(geom, rig, s, State(0, RIGHT),
                   Physics(mu=0.2, restitution=0.0, start_pos=0.1, settle_time=0.1))
    assert out.kind == "moving" and out.state is None
    assert out.t_end == pytest.approx(0.3)


def test_jammed_on_a_vertex(house):
    """A wide-open cone with both palms steep: the part ends wedged in the V."""
    geom, rig = house
    # palms at 30 degrees from vertical on either side, part on the left palm
    s = hold_samples(PI / 2 + 0.5, PI / 2 - 0.5, 1.5)
    out = simulate(geom, rig, s, State(0, LEFT), Physics(mu=0.3, restitution=0.0, start_pos=0.3))
    assert out.kind == "jammed" and out.state is None


def test_units_do_not_matter(house):
    """The same house in millimetres on the same rig in millimetres: the same trial."""
    from plancc.model.geometry import part_geometry
    geom, rig = house
    geom_mm = part_geometry(np.array([[-2, 0], [2, 0], [2, 4], [0, 6], [-2, 4]]) * 10.0)
    rig_mm = THESIS_RIG.in_units("mm")
    phi = math.radians(100)
    ph = Physics(mu=0.2, restitution=0.1, start_pos=0.3)
    a = simulate(geom, rig, tilt_samples(rig, phi, "cw"), State(0, LEFT), ph, record=True)
    b = simulate(geom_mm, rig_mm, tilt_samples(rig_mm, phi, "cw"), State(0, LEFT), ph, record=True)
    assert (a.kind, a.state) == (b.kind, b.state) == ("rest", State(1, RIGHT))
    assert b.t_end == pytest.approx(a.t_end, abs=0.05)
    assert np.allclose(b.trace[-1, 3:5], 10.0 * a.trace[-1, 3:5], atol=0.5)


def test_through_a_wide_hinge_gap(house):
    """A gap wider than the part: it slides down the V and drops through."""
    from dataclasses import replace
    geom, rig = house
    wide = replace(rig, hinge_gap=10.0)
    s = hold_samples(PI / 2 + 0.7, PI / 2 - 0.7, 3.0)
    out = simulate(geom, wide, s, State(0, LEFT), Physics(mu=0.2, restitution=0.0, start_pos=0.2),
                   record=True)
    assert out.kind == "fell_off" and out.t_end < 3.0
    assert out.trace[-1, 4] < 0.0      # below the hinge, not over a free end
