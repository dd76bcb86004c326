"""The motion profile (docs/plan-format.md, "Motion profile"): durations of
trapezoids and triangles, speed and acceleration limits, straight segments,
pure tilts and fixed-theta squeezes, continuity, dwells and sampling."""

import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from plancc.plan import trajectory as tr
from plancc.formats.planfile import Plan, Step, decode_plan, quantise_plan
from plancc.model.states import State

ROOT = Path(__file__).resolve().parents[2]
PI = math.pi


def bmax(phi):
    return (PI - phi) / 2.0


def plan_of(steps, load=(0.9599, 0.0), accel=2.0):
    return Plan(steps=steps, load_phi=load[0], load_beta=load[1], accel=accel, start=None,
                goal=State(0, "left"), edge_count=5, mu_max=0.2, restitution=0.1, fingerprint=0,
                margin_min_deg=1.0)


def mixed_plan(quantised=True):
    """Tilts, squeezes both ways, a move, zero and nonzero dwells, short and long steps."""
    p = plan_of([
        Step("TILT_CW", 0.9599, -bmax(0.9599), 0.5, 0.0),
        Step("SQUEEZE_HOLD_RIGHT", 1.4, -bmax(0.9599) + (1.4 - 0.9599) / 2, 0.3, 0.2),
        Step("TILT_CCW", 1.4, bmax(1.4), 1.5, 0.0),
        Step("SQUEEZE_HOLD_LEFT", 1.0, bmax(1.4) + 0.2, 0.4, 0.1),
        Step("MOVE", 1.01, 0.5, 0.8, 0.0),  # a short move: a triangle
        Step("MOVE", 2.0, 0.0, 0.7, 0.3),
        Step("TILT_CW", 2.0, -bmax(2.0), 0.25, 0.0),
    ], accel=3.0)
    return quantise_plan(p) if quantised else p


def which_step(segs, t):
    starts = np.array([s.t_start for s in segs])
    return np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(segs) - 1)


# --------------------------------------------------------------- durations

@pytest.mark.parametrize("phi,omega,accel", [(0.9599, 0.5, 2.0), (1.4, 0.3, 0.5), (2.5, 1.0, 10.0)])
def test_single_tilt_trapezoid_duration(phi, omega, accel):
    plan = plan_of([Step("TILT_CW", phi, -bmax(phi), omega, 0.0)], load=(phi, 0.0), accel=accel)
    d = bmax(phi)  # a pure tilt turns both palms by d beta
    assert d >= omega ** 2 / accel
    (seg,) = tr.segments(plan)
    assert seg.length == pytest.approx(d, rel=1e-12)
    assert seg.duration == pytest.approx(d / omega + omega / accel, rel=1e-12)
    assert tr.duration(plan) == pytest.approx(d / omega + omega / accel, rel=1e-12)
    assert seg.peak == omega


@pytest.mark.parametrize("phi,omega,accel", [(0.9599, 5.0, 2.0), (2.9, 1.0, 1.0), (1.0, 65.0, 0.1)])
def test_single_tilt_triangle_duration(phi, omega, accel):
    plan = plan_of([Step("TILT_CCW", phi, bmax(phi), omega, 0.0)], load=(phi, 0.0), accel=accel)
    d = bmax(phi)
    assert d < omega ** 2 / accel
    (seg,) = tr.segments(plan)
    assert seg.duration == pytest.approx(2 * math.sqrt(d / accel), rel=1e-12)
    assert seg.peak == pytest.approx(math.sqrt(accel * d), rel=1e-12)
    # the sampled peak speed comes close to sqrt(a D) and never beyond
    rows = tr.sample(plan, 5000)
    speed = np.abs(np.diff(rows[:, 3])) * 5000
    assert speed.max() <= math.sqrt(accel * d) * (1 + 1e-9)
    assert speed.max() >= math.sqrt(accel * d) * 0.99


def test_trapezoid_and_triangle_meet_at_d_equals_v2_over_a():
    v, a = 0.5, 2.0
    d = v * v / a
    t_trap, _ = tr.profile_time(d, v, a)
    t_tri, _ = tr.profile_time(d * (1 - 1e-12), v, a)
    assert t_trap == pytest.approx(2 * v / a) and t_tri == pytest.approx(2 * v / a)


def test_length_is_the_travel_of_the_faster_palm():
    # a squeeze holding the right palm: the left palm turns by d phi, the right one not at all
    plan = plan_of([Step("SQUEEZE_HOLD_RIGHT", 1.4, 0.0 + (1.4 - 0.9599) / 2, 0.5, 0.0)])
    assert tr.segments(plan)[0].length == pytest.approx(1.4 - 0.9599)
    plan = plan_of([Step("MOVE", 0.5, 0.1, 0.5, 0.0)], load=(1.0, 0.0))
    # d psi_L = -0.25 + 0.1, d psi_R = 0.25 + 0.1
    assert tr.segments(plan)[0].length == pytest.approx(0.35)


def test_cycle_time_adds_durations_and_dwells():
    plan = mixed_plan()
    segs = tr.segments(plan)
    assert tr.duration(plan) == pytest.approx(sum(s.duration + s.dwell for s in segs))
    for a, b in zip(segs, segs[1:]):
        assert b.t_start == pytest.approx(a.t_end) and b.p0 == a.p1
    assert segs[0].t_start == 0.0 and segs[0].p0 == (plan.load_phi, plan.load_beta)


# ------------------------------------------------------- limits of the profile

def _limits_hold(plan, rate):
    rows = tr.sample(plan, rate)
    segs = tr.segments(plan)
    dt = 1.0 / rate
    omega = np.array([s.omega for s in segs])
    k = which_step(segs, rows[:, 0])
    lim = np.maximum(omega[k[:-1]], omega[k[1:]])  # an interval may straddle a boundary
    for col in (3, 4):
        v = np.diff(rows[:, col]) / dt
        assert np.all(np.abs(v) <= lim * (1 + 1e-9) + 1e-9), (col, np.max(np.abs(v) - lim))
        acc = np.diff(rows[:, col], 2) / dt ** 2
        assert np.all(np.abs(acc) <= plan.accel * (1 + 1e-6) + 1e-6), (col, np.max(np.abs(acc)))
    return rows


def test_speed_and_acceleration_limits_on_a_mixed_plan():
    plan = mixed_plan()
    rows = _limits_hold(plan, 4000)
    # the faster palm does reach the speed limit on the long steps
    v = np.maximum(np.abs(np.diff(rows[:, 3])), np.abs(np.diff(rows[:, 4]))) * 4000
    segs = tr.segments(plan)
    for s in segs:
        if s.length >= s.omega ** 2 / plan.accel * 1.5:
            inside = (rows[:-1, 0] >= s.t_start) & (rows[1:, 0] <= s.t_start + s.duration)
            assert v[inside].max() >= s.omega * 0.999


def test_each_palm_accelerates_at_a_at_most_and_the_faster_one_at_a():
    plan = mixed_plan()
    rate = 4000
    rows = tr.sample(plan, rate)
    acc = np.maximum(np.abs(np.diff(rows[:, 3], 2)), np.abs(np.diff(rows[:, 4], 2))) * rate ** 2
    assert acc.max() <= plan.accel * (1 + 1e-6)
    assert acc.max() >= plan.accel * 0.99


@st.composite
def random_plans(draw):
    unit = st.floats(0.0, 1.0)
    phi = 0.3 + 2.8 * draw(unit)
    beta = (2 * draw(unit) - 1) * bmax(phi)
    load = (phi, beta)
    steps = []
    for _ in range(draw(st.integers(1, 5))):
        kind = draw(st.sampled_from(["TILT_CW", "TILT_CCW", "MOVE", "SQUEEZE_HOLD_LEFT", "SQUEEZE_HOLD_RIGHT"]))
        if kind == "TILT_CW":
            beta = -bmax(phi)
        elif kind == "TILT_CCW":
            beta = bmax(phi)
        elif kind == "SQUEEZE_HOLD_LEFT":
            new = 0.3 + draw(unit) * max(0.0, min(PI, (PI + phi) / 2 + beta) - 0.3)
            beta, phi = beta - (new - phi) / 2, new
        elif kind == "SQUEEZE_HOLD_RIGHT":
            new = 0.3 + draw(unit) * max(0.0, min(PI, PI - ((PI - phi) / 2 + beta)) - 0.3)
            beta, phi = beta + (new - phi) / 2, new
        else:
            phi = 0.3 + 2.8 * draw(unit)
            beta = (2 * draw(unit) - 1) * bmax(phi)
        steps.append(Step(kind, phi, beta, draw(st.floats(0.2, 3.0)), draw(st.sampled_from([0.0, 0.02, 0.3]))))
    return quantise_plan(plan_of(steps, load=load, accel=draw(st.floats(0.5, 20.0))))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_plans())
def test_limits_and_path_on_random_plans(plan):
    rows = _limits_hold(plan, 1000)
    _on_segments(plan, rows)
    _continuous(plan)


# ------------------------------------------------------------------ the path

def _on_segments(plan, rows):
    segs = tr.segments(plan)
    k = which_step(segs, rows[:, 0])
    for i, s in enumerate(segs):
        p = rows[k == i][:, 1:3]
        if len(p) == 0:
            continue
        p0, p1 = np.array(s.p0), np.array(s.p1)
        d = p1 - p0
        rel = p - p0
        cross = rel[:, 0] * d[1] - rel[:, 1] * d[0]
        assert np.all(np.abs(cross) <= 1e-12), (i, np.abs(cross).max())
        along = rel @ d
        assert np.all(along >= -1e-12) and np.all(along <= d @ d + 1e-12)
        # and it moves monotonically towards p1
        assert np.all(np.diff(along) >= -1e-12)


def test_path_stays_on_the_straight_segments():
    plan = mixed_plan()
    _on_segments(plan, tr.sample(plan, 2000))


def test_pure_tilt_keeps_phi():
    plan = mixed_plan()
    rows = tr.sample(plan, 2000)
    segs = tr.segments(plan)
    k = which_step(segs, rows[:, 0])
    n = 0
    for i, s in enumerate(segs):
        if s.kind.startswith("TILT"):
            assert np.all(rows[k == i, 1] == s.p0[0])
            assert np.ptp(rows[k == i, 2]) > 0.1  # beta does move
            n += 1
    assert n == 3


@pytest.mark.parametrize("quantised,tol", [(False, 1e-12), (True, 2e-4 + 1e-12)])
def test_fixed_theta_squeeze_keeps_the_held_palm(quantised, tol):
    plan = mixed_plan(quantised)
    rows = tr.sample(plan, 2000)
    segs = tr.segments(plan)
    k = which_step(segs, rows[:, 0])
    seen = set()
    for i, s in enumerate(segs):
        if s.kind.startswith("SQUEEZE"):
            held, other = (3, 4) if s.kind == "SQUEEZE_HOLD_LEFT" else (4, 3)
            assert np.ptp(rows[k == i, held]) <= tol
            assert np.ptp(rows[k == i, other]) > 0.1
            seen.add(s.kind)
    assert seen == {"SQUEEZE_HOLD_LEFT", "SQUEEZE_HOLD_RIGHT"}


def _continuous(plan):
    segs = tr.segments(plan)
    for a, b in zip(segs, segs[1:]):
        tb = b.t_start
        eps = 1e-7
        phi, beta = tr.path_at(plan, np.array([tb - eps, tb, tb + eps]))
        assert (phi[1], beta[1]) == pytest.approx(b.p0, abs=1e-12)
        assert np.all(np.abs(np.diff(phi)) <= 1e-9) and np.all(np.abs(np.diff(beta)) <= 1e-9)
        # the step before has arrived: at the end of its motion it is at its end point
        phi, beta = tr.path_at(plan, np.array([a.t_start + a.duration]))
        assert (phi[0], beta[0]) == pytest.approx(a.p1, abs=1e-12)


def test_continuity_at_step_boundaries():
    _continuous(mixed_plan())
    # also inside a step: no jumps between neighbouring samples beyond omega * dt
    rows = tr.sample(mixed_plan(), 1000)
    assert np.abs(np.diff(rows[:, 3:], axis=0)).max() <= 1.5 / 1000 * (1 + 1e-9)


def test_dwell_holds_still():
    plan = mixed_plan()
    rows = tr.sample(plan, 1000)
    n = 0
    for s in tr.segments(plan):
        if s.dwell > 0:
            t0 = s.t_start + s.duration
            inside = (rows[:, 0] >= t0) & (rows[:, 0] <= t0 + s.dwell)
            assert inside.sum() >= int(s.dwell * 1000) - 1
            assert np.all(rows[inside, 1] == s.p1[0]) and np.all(rows[inside, 2] == s.p1[1])
            n += 1
    assert n == 3


def test_zero_length_step():
    plan = plan_of([Step("MOVE", 0.9599, 0.0, 0.5, 0.1), Step("TILT_CW", 0.9599, -bmax(0.9599), 0.5, 0.0)])
    segs = tr.segments(plan)
    assert segs[0].length == 0 and segs[0].duration == 0 and segs[1].t_start == pytest.approx(0.1)
    rows = tr.sample(plan, 100)
    assert np.all(np.isfinite(rows))
    assert np.all(rows[:11, 1:3] == [0.9599, 0.0])


# ---------------------------------------------------------------- sampling

@pytest.mark.parametrize("rate", [1, 7, 50, 333.3, 1000])
def test_rows_at_k_over_f_to_the_end_rounded_up(rate):
    plan = mixed_plan()
    rows = tr.sample(plan, rate)
    total = tr.duration(plan)
    k = np.arange(len(rows))
    assert np.array_equal(rows[:, 0], k / rate)
    assert rows[-1, 0] >= total - 1e-9 and rows[-2, 0] < total
    assert len(rows) == tr.sample_count(plan, rate) == math.ceil(total * rate - 1e-6) + 1
    assert tuple(rows[0, 1:3]) == (plan.load_phi, plan.load_beta)
    assert tuple(rows[-1, 1:3]) == (plan.steps[-1].phi, plan.steps[-1].beta)
    psi_l, psi_r = tr.palm_angles(rows[:, 1], rows[:, 2])
    assert np.array_equal(rows[:, 3], psi_l) and np.array_equal(rows[:, 4], psi_r)


def test_a_cycle_ending_on_a_sample_adds_no_row():
    # one step of exactly 2 s: D = 0.5 at v 0.5, a 1 -> T = 1 + 0.5 = 1.5; dwell 0.5
    plan = plan_of([Step("MOVE", 1.0, 0.5, 0.5, 0.5)], load=(1.0, 0.0), accel=1.0)
    assert tr.duration(plan) == pytest.approx(2.0)
    for rate in (10, 50, 100, 3):
        rows = tr.sample(plan, rate)
        assert len(rows) == round(2.0 * rate) + 1 and rows[-1, 0] == pytest.approx(2.0)


@pytest.mark.parametrize("rate", [0, -1, float("nan"), float("inf")])
def test_bad_rates(rate):
    with pytest.raises(ValueError):
        tr.sample(mixed_plan(), rate)


def test_sample_rows_in_pieces_equal_the_whole():
    plan = mixed_plan()
    whole = tr.sample(plan, 200)
    n = len(whole)
    parts = np.vstack([tr.sample_rows(plan, 200, k, min(n, k + 37)) for k in range(0, n, 37)])
    assert np.array_equal(parts, whole)


def test_palm_angles():
    assert tr.palm_angles(PI / 2, 0.0) == pytest.approx((3 * PI / 4, PI / 4))
    # the left palm is horizontal at +beta_max, the right one at -beta_max
    assert tr.palm_angles(1.0, bmax(1.0))[0] == pytest.approx(PI)
    assert tr.palm_angles(1.0, -bmax(1.0))[1] == pytest.approx(0.0)
    phi = np.linspace(0.1, PI, 7)
    l, r = tr.palm_angles(phi, np.zeros(7))
    assert np.allclose(l - r, phi) and np.allclose((l + r) / 2, PI / 2)


def test_palm_extremes_match_dense_sampling():
    plan = mixed_plan()
    rows = tr.sample(plan, 2000)
    ext = tr.palm_extremes(plan)
    # the palms are at rest at the waypoints, so a sample is within a dt^2 / 2 of the extreme
    slack = plan.accel / 2000 ** 2
    for col, name in ((3, "psi_left"), (4, "psi_right")):
        lo, hi = ext[name]
        assert lo - 1e-12 <= rows[:, col].min() <= lo + slack
        assert hi - slack <= rows[:, col].max() <= hi + 1e-12


def test_doc_worked_example_profile():
    text = (ROOT / "docs" / "plan-format.md").read_text(encoding="utf-8").split("## Worked example", 1)[1]
    block = re.search(r"```text\n(.*?)```", text, re.S).group(1)
    data = bytes(int(h, 16) for line in block.strip().splitlines() for h in line.split()[1:])
    plan = decode_plan(data, "doc")
    segs = tr.segments(plan)
    assert [round(s.duration, 4) for s in segs] == [2.4316, 1.1301, 3.7332]
    assert [round(s.t_start, 4) for s in segs] == [0.0, 2.9316, 4.2617]
    assert tr.duration(plan) == pytest.approx(8.4949, abs=1e-9)
    rows = tr.sample(plan, 50)
    assert len(rows) == 426 and rows[-1, 0] == pytest.approx(8.5)
