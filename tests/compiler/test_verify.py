"""`plancc verify` (compiler/plancc/verify/, cli/verify.py) against a fake
simulator that follows the simulator's interface (docs/simulation.md), and
end-to-end tests with the real plancc.sim."""

from __future__ import annotations

import io
import json
import math
import multiprocessing
from pathlib import Path
from typing import NamedTuple

import jsonschema
import numpy as np
import pytest

from plancc.cli import verify as cli_verify
from plancc.plan import trajectory as tr
from plancc.verify import statistics as vs
from plancc.verify import trials as vf
from plancc.cli.progress import Progress
from plancc.sim.classify import pose_state
from plancc.cli.main import Parser
from plancc.cli.verify import add_verify_parser
from plancc.errors import EXIT_BAD_INPUT, EXIT_INTERNAL
from plancc.plan.replay import check_fingerprint, plan_analysis, propagate, start_set
from plancc.formats.partfile import load_part
from plancc.formats.planfile import read_plan
from plancc.model.rig import THESIS_RIG
from plancc.sim import Physics
from plancc.model.states import LEFT, RIGHT, State
from plancc.mechanics.transitions import rest_states

ROOT = Path(__file__).resolve().parents[2]
PARTS = ROOT / "parts"
VECTORS = ROOT / "tests" / "vectors"
SCHEMA = json.loads((ROOT / "compiler" / "plancc" / "formats" / "schemas" / "verify-report.schema.json").read_text())

CASES = {  # vector -> part
    "house-known-a-to-e": "house",
    "rectangle-homing-a-left": "rectangle-3x2",
    "bracket-homing-c-left": "bracket-L",
    "rectangle-homing-settle": "rectangle-3x2",
}


def load_case(name):
    part = load_part(PARTS / f"{CASES[name]}.json")
    rig = THESIS_RIG.in_units(part.units)
    plan = read_plan(VECTORS / f"{name}.bin")
    return part, rig, plan


@pytest.fixture(scope="module")
def setups():
    out = {}
    for name in CASES:
        part, rig, plan = load_case(name)
        check_fingerprint(plan, part.geometry, rig)
        a = plan_analysis(plan, part.geometry, rig)
        final = propagate(plan, a, start_set(plan, part.geometry))[-1]["states"]
        goal_set, _ = vf.goal_set_of(plan, part.geometry, final)
        out[name] = (part, rig, plan, vf.make_setup(plan, part.geometry, rig, goal_set=goal_set, analysis=a))
    return out


# ---------------------------------------------------------------- the fake simulator

# the fake backend hands out the real parameter record
FakePhysics = Physics


class FakeOutcome(NamedTuple):
    kind: str
    state: State | None
    t_end: float
    trace: np.ndarray | None


def pose(geom, rig, state, psi_l, psi_r, along):
    """(x, y, theta) of the part lying on edge state.edge on palm state.palm with
    the edge's middle at distance `along` from the hinge (the forward model the
    classifier inverts)."""
    n = geom.n
    vi, vj = geom.hull[state.edge], geom.hull[(state.edge + 1) % n]
    psi = psi_l if state.palm == LEFT else psi_r
    u = np.array([math.cos(psi), math.sin(psi)])
    target = -u if state.palm == LEFT else u   # v_i -> v_j runs left to right on a level palm
    d = vj - vi
    theta = math.atan2(target[1], target[0]) - math.atan2(d[1], d[0])
    c, s = math.cos(theta), math.sin(theta)
    rot = np.array([[c, -s], [s, c]])
    mid_world = along * u
    cg = mid_world - rot @ ((vi + vj) / 2.0 - geom.cg)
    return cg[0], cg[1], theta


# Rules of the fake, in this order (so the tests can count what must come out):
NARROW = math.radians(-9.0)   # cone narrower by more than 9 deg: falls off during step 2
MU_WRONG = 0.17               # mu above: ends in a wrong state, leaving the expected states at step 2
E_MOVING = 0.27               # restitution above: still moving at the end
POS_JAM = 0.9                 # start position above: jammed


def fake_rule(p: vf.TrialParams) -> str:
    if p.calib_error[0] - p.calib_error[1] < NARROW:
        return "fell_off"
    if p.mu > MU_WRONG:
        return "wrong_state"
    if p.restitution > E_MOVING:
        return "moving"
    if p.start_pos > POS_JAM:
        return "jammed"
    return "success"


class FakeSim:
    """Deterministic stand-in for plancc.sim: follows the plan's expected states
    (the smallest state of each expected set) unless a rule above says otherwise.
    Checks that it is called as the interface says."""

    Physics = FakePhysics
    OUTCOME_KINDS = ("rest", "fell_off", "jammed", "moving")

    def __init__(self, setup, record_samples=False):
        self.setup = setup
        self.calls = [] if record_samples else None

    def wrong_state(self, start, k):
        ex = self.setup.expected[start]
        rests = sorted(rest_states(self.setup.geom))
        return next(s for s in rests if s not in ex[k] and s not in self.setup.goal_set)

    def simulate(self, geom, rig, samples, start, physics, *, record=False, record_every=0.02):
        assert isinstance(physics, FakePhysics)
        assert samples.ndim == 2 and samples.shape[1] == 5 and samples[0, 0] == 0.0
        assert isinstance(start, State) and record is True
        if self.calls is not None:
            self.calls.append((samples.copy(), start, physics))
        su = self.setup
        ends = su.step_ends
        t_traj = float(samples[-1, 0])
        p = vf.TrialParams(0, start, physics.start_pos, physics.mu, physics.restitution,
                           physics.calib_error, physics.seed)
        rule = fake_rule(p)
        ex = su.expected[start]
        path = [min(e) for e in ex]
        if rule == "success":
            path[-1] = min(ex[-1] & su.goal_set)
        if rule == "wrong_state":
            k = 1 if len(ends) > 1 else 0
            w = self.wrong_state(start, k)
            path[k:] = [w] * (len(path) - k)
        if rule == "fell_off":
            t_end = ends[0] + 0.5 * (ends[1] - ends[0]) if len(ends) > 1 else 0.5 * ends[0]
        else:
            t_end = t_traj + 0.5
        ts = np.append(np.arange(0.0, t_end, record_every), t_end)
        rows = []
        for t in ts:
            k = int(np.searchsorted(ends, t - 1e-9))  # the step t belongs to (its dwell included)
            st = start if t <= 0.0 else path[min(k, len(path) - 1)]
            psi_l = np.interp(t, samples[:, 0], samples[:, 3]) + physics.calib_error[0]
            psi_r = np.interp(t, samples[:, 0], samples[:, 4]) + physics.calib_error[1]
            along = rig.hinge_gap / 2 + geom.size + physics.start_pos * 0.5 * rig.palm_length
            rows.append((t, psi_l, psi_r, *pose(geom, rig, st, psi_l, psi_r, along)))
        trace = np.array(rows)
        if rule in ("success", "wrong_state"):
            return FakeOutcome("rest", path[-1], t_end, trace)
        return FakeOutcome(rule, None, t_end, trace)


# ---------------------------------------------------------------- Wilson interval

def wilson_by_roots(s, n, z=vs.WILSON_Z):
    """Independently: the roots of (p_hat - p)^2 = z^2 p (1 - p) / n."""
    ph = s / n
    a = 1 + z * z / n
    b = -(2 * ph + z * z / n)
    c = ph * ph
    r = np.sort(np.roots([a, b, c]).real)
    return max(0.0, r[0]), min(1.0, r[1])


@pytest.mark.parametrize("s,n", [(0, 1), (1, 1), (13, 15), (4, 15), (15, 16), (500, 1000), (999, 1000), (3, 7)])
def test_wilson_matches_the_quadratic(s, n):
    lo, hi = vs.wilson_interval(s, n)
    rlo, rhi = wilson_by_roots(s, n)
    assert lo == pytest.approx(rlo, abs=1e-12) and hi == pytest.approx(rhi, abs=1e-12)
    assert lo <= s / n <= hi


def test_wilson_known_values():
    # Newcombe (1998), Statistics in Medicine 17:857, Table I, method 3 (score, no correction)
    for (s, n), (lo, hi) in {(81, 263): (0.2553, 0.3662), (15, 148): (0.0624, 0.1605),
                             (0, 20): (0.0, 0.1611), (1, 29): (0.0061, 0.1718)}.items():
        got = vs.wilson_interval(s, n)
        assert got[0] == pytest.approx(lo, abs=5e-5) and got[1] == pytest.approx(hi, abs=5e-5)
    # closed forms at the ends: 0/n -> [0, z^2/(n+z^2)], n/n -> [n/(n+z^2), 1]
    z2 = vs.WILSON_Z ** 2
    assert vs.wilson_interval(0, 10) == (0.0, pytest.approx(z2 / (10 + z2)))
    assert vs.wilson_interval(10, 10) == (pytest.approx(10 / (10 + z2)), 1.0)
    # symmetric under s -> n - s
    lo, hi = vs.wilson_interval(4, 15)
    lo2, hi2 = vs.wilson_interval(11, 15)
    assert lo == pytest.approx(1 - hi2) and hi == pytest.approx(1 - lo2)
    with pytest.raises(ValueError):
        vs.wilson_interval(1, 0)
    with pytest.raises(ValueError):
        vs.wilson_interval(3, 2)


# ---------------------------------------------------------------- ranges, draws

def test_parse_range():
    assert vf.parse_range("0.05..0.2") == (0.05, 0.2)
    assert vf.parse_range(" 0.1 ") == (0.1, 0.1)
    assert vf.parse_range("0..0") == (0.0, 0.0)
    for bad, why in [("0.3..0.1", "low end above"), ("-1..2", ">= 0"), ("a..b", "expected LO..HI"),
                     ("nan..1", "not finite"), ("0..inf", "not finite"), ("", "expected"), ("0.1..", "expected")]:
        with pytest.raises(ValueError, match=why):
            vf.parse_range(bad)
    with pytest.raises(ValueError, match="<= 1"):
        vf.parse_range("0..1.5", 1.0)


def test_draws_are_row_stable_and_seeded():
    a = vf.draw_uniforms(7, 50)
    b = vf.draw_uniforms(7, 200)
    assert a.shape == (50, vf.UNIFORMS)
    assert np.array_equal(a, b[:50])          # trial k does not depend on the trial count
    assert np.array_equal(a, np.random.default_rng(7).random((50, vf.UNIFORMS)))
    assert not np.array_equal(a, vf.draw_uniforms(8, 50))


def test_trial_params_follow_the_ranges():
    starts = [State(0, LEFT), State(2, LEFT), State(1, RIGHT)]
    u = vf.draw_uniforms(3, 3000)
    ps = vf.trial_params(u, starts, (0.05, 0.15), (0.1, 0.2), 5.0)
    d = math.radians(5.0)
    assert [p.index for p in ps] == list(range(3000))
    mus = np.array([p.mu for p in ps])
    es = np.array([p.restitution for p in ps])
    cal = np.array([p.calib_error for p in ps])
    pos = np.array([p.start_pos for p in ps])
    assert mus.min() >= 0.05 and mus.max() <= 0.15 and abs(mus.mean() - 0.1) < 0.003
    assert es.min() >= 0.1 and es.max() <= 0.2
    assert np.all(np.abs(cal) <= d) and abs(cal.mean()) < 0.05 * d
    assert np.std(cal[:, 0]) == pytest.approx(d / math.sqrt(3), rel=0.05)   # uniform on [-d, d]
    assert abs(np.corrcoef(cal[:, 0], cal[:, 1])[0, 1]) < 0.06               # independent servos
    assert pos.min() >= 0 and pos.max() < 1
    counts = {s: sum(p.start == s for p in ps) for s in starts}
    assert all(abs(c - 1000) < 120 for c in counts.values())                # uniform over the start set
    # exactly the uniform matrix's mapping
    p5 = ps[5]
    assert p5.start == starts[int(u[5, vf.U_START] * 3)]
    assert p5.mu == pytest.approx(0.05 + 0.1 * u[5, vf.U_MU])
    assert p5.calib_error[1] == pytest.approx(d * (2 * u[5, vf.U_CAL_R] - 1))
    # sign mode: exactly +-d, all four sign pairs
    sg = np.array([p.calib_error for p in vf.trial_params(u[:400], starts, (0.1, 0.1), (0, 0), 5.0, "sign")])
    assert np.allclose(np.abs(sg), d)
    assert len({(a > 0, b > 0) for a, b in sg}) == 4
    # zero error is exactly zero (no -0.0 either)
    z = vf.trial_params(u[:20], starts, (0.1, 0.1), (0, 0), 0.0, "sign")
    assert all(p.calib_error == (0.0, 0.0) and math.copysign(1, p.calib_error[0]) == 1 for p in z)
    with pytest.raises(ValueError):
        vf.trial_params(u, [], (0.1, 0.1), (0, 0), 0.0)
    with pytest.raises(ValueError):
        vf.trial_params(u, starts, (0.1, 0.1), (0, 0), 0.0, "gauss")


# ---------------------------------------------------------------- pose classifier

@pytest.mark.parametrize("case", list(CASES))
def test_classify_pose_inverts_the_forward_model(setups, case):
    part, rig, _plan, _ = setups[case]
    g = part.geometry
    for psi_l, psi_r in [(math.pi, math.radians(62.5)), (math.radians(117.5), 0.0),
                         (math.radians(150), math.radians(30)), (math.radians(100), math.radians(-3))]:
        for palm in (LEFT, RIGHT):
            for e in range(g.n):
                st = State(e, palm)
                row = (1.0, psi_l, psi_r, *pose(g, rig, st, psi_l, psi_r, rig.palm_length / 2))
                assert pose_state(g, rig, row) == st
                # lifted off the palm by a fifth of the part's size: no state
                x, y, th = row[3:]
                psi = psi_l if palm == LEFT else psi_r
                nrm = (math.sin(psi), -math.cos(psi)) if palm == LEFT else (-math.sin(psi), math.cos(psi))
                lifted = (1.0, psi_l, psi_r, x + 0.2 * g.size * nrm[0], y + 0.2 * g.size * nrm[1], th)
                assert pose_state(g, rig, lifted) is None
                # tipped by 20 degrees about the CG: no state
                assert pose_state(g, rig, (1.0, psi_l, psi_r, x, y, th + math.radians(20))) is None
                # beyond the palm's free end: no state
                off_palm = (1.0, psi_l, psi_r, 40.0 * rig.palm_length, 0.0, th)
                assert pose_state(g, rig, off_palm) is None


def test_classify_pose_small_errors_and_wedged(setups):
    part, rig, _plan, _ = setups["house-known-a-to-e"]
    g = part.geometry
    st = State(0, LEFT)
    x, y, th = pose(g, rig, st, math.pi, 0.0, 10.0)
    # a little sunk in and turned (an engine's contact slop): still that state
    assert pose_state(g, rig, (0, math.pi, 0.0, x, y - 0.01 * g.size, th + math.radians(2))) == st
    # far from any palm
    assert pose_state(g, rig, (0, math.pi, 0.0, x, y + 5.0, th)) is None


def test_observe_steps(setups):
    part, rig, plan, su = setups["house-known-a-to-e"]
    fake = FakeSim(su)
    samples = su.samples
    start = plan.start
    o = fake.simulate(part.geometry, rig, samples, start, FakePhysics(0.1, 0.1), record=True)
    assert vf.observe_steps(su, o) == tuple(min(e) for e in su.expected[start][:-1]) + (o.state,)
    o = fake.simulate(part.geometry, rig, samples, start,
                      FakePhysics(0.1, 0.1, (math.radians(-5), math.radians(5))), record=True)
    assert o.kind == "fell_off"
    obs = vf.observe_steps(su, o)
    assert obs[0] == min(su.expected[start][0]) and obs[1:] == ("fell_off",) * (len(obs) - 1)
    # not flat on a palm at the end of step 1: still -> jammed, else moving
    g = part.geometry
    t1 = su.step_ends[0]
    row = np.array(o.trace[np.searchsorted(o.trace[:, 0], t1 + 1e-9) - 1])
    row[4] += 0.5 * g.size                                # lifted off the palm
    before = row.copy()
    before[0] -= 0.02
    later = row.copy()
    later[0] = t1 + 1.0                                     # the trace goes on after step 1
    o2 = o._replace(trace=np.array([o.trace[0], before, row, later]), kind="rest", state=plan.goal)
    assert vf.observe_steps(su, o2)[0] == "jammed"
    before[4] -= 0.1 * g.size                              # it moved 0.1 S in 20 ms
    o3 = o2._replace(trace=np.array([o.trace[0], before, row, later]))
    assert vf.observe_steps(su, o3)[0] == "moving"
    before[4] += 0.1 * g.size
    before[5] -= 0.2                                       # it turned 0.2 rad in 20 ms
    o4 = o2._replace(trace=np.array([o.trace[0], before, row, later]))
    assert vf.observe_steps(su, o4)[0] == "moving"
    # no trace: every step is the outcome
    assert vf.observe_steps(su, o._replace(trace=None)) == ("fell_off",) * len(obs)


# ---------------------------------------------------------------- goal set

def test_goal_set(setups):
    part, _rig, plan, su = setups["rectangle-homing-a-left"]
    final = propagate(plan, plan_analysis(plan, part.geometry, _rig), start_set(plan, part.geometry))[-1]["states"]
    assert vf.goal_set_of(plan, part.geometry, final) == (frozenset([State(0, LEFT), State(2, LEFT)]), "plan")
    assert su.goal_set == {State(0, LEFT), State(2, LEFT)}
    part, _rig, plan, su = setups["house-known-a-to-e"]
    assert vf.goal_set_of(plan, part.geometry, [plan.goal]) == (frozenset([plan.goal]), "goal")
    # the house has no rotational symmetry: the option changes nothing
    assert vf.goal_set_of(plan, part.geometry, [plan.goal], True) == (frozenset([plan.goal]), "option")


def test_setup_is_the_plans_trajectory(setups):
    _part, _rig, plan, su = setups["bracket-homing-c-left"]
    assert np.array_equal(su.samples, tr.sample(plan, vf.DEFAULT_RATE_HZ))
    assert su.step_ends == tuple(s.t_end for s in tr.segments(plan))
    assert set(su.expected) == set(rest_states(_part.geometry))   # unknown start: both palms
    for s, ex in su.expected.items():
        assert len(ex) == len(plan.steps) and plan.goal in ex[-1]


def test_expected_states_are_the_start_sets(setups):
    """A trial is judged against where the plan takes its whole start set: a
    homing trial that moves to another state of that set has not left the plan."""
    part, rig, plan, su = setups["bracket-homing-c-left"]
    whole = tuple(frozenset(e["states"]) for e in propagate(plan, plan_analysis(plan, part.geometry, rig),
                                                           start_set(plan, part.geometry)))
    assert all(ex == whole for ex in su.expected.values())
    # a single start's own propagation is narrower at some step: the old, per-start rule
    one = min(su.expected)
    own = [frozenset(e["states"]) for e in propagate(plan, plan_analysis(plan, part.geometry, rig), [one])]
    assert any(o < w for o, w in zip(own, whole))


def test_settle_step_expects_no_rest_state(setups):
    """The settle at the loading V (a homing plan's leading MOVE) is unmodelled:
    a part lying in the V against both palms there is no divergence."""
    from plancc.plan.replay import UNMODELLED

    _part, _rig, plan, su = setups["rectangle-homing-settle"]
    assert plan.start is None and plan.steps[0].kind == "MOVE" and plan.steps[1].kind != "MOVE"
    for ex in su.expected.values():
        assert ex[0] == frozenset([UNMODELLED])
        assert UNMODELLED not in ex[1] and plan.goal in ex[-1]
    assert vs.first_divergence((vf.JAMMED,) + tuple(min(e) for e in ex[1:]), ex) is None
    # a known-start plan keeps its leading steps modelled
    _p, _r, kplan, ksu = setups["house-known-a-to-e"]
    assert all(UNMODELLED not in e for ex in ksu.expected.values() for e in ex)


# ---------------------------------------------------------------- running and statistics

def expected_counts(params, setup):
    out = {c: 0 for c in vs.CLASSES}
    for p in params:
        out[fake_rule(p)] += 1
    return out


def test_a_calibrated_plans_tilt_is_judged_after_its_release():
    """A calibrated table classifies a tilt after the release that follows it:
    the tilt's own end (the part may still lean against the upper palm) is
    unmodelled, the release expects the tilt's outcome. A squeeze that opens
    the cone after a tilt in a geometric plan is judged as before."""
    from plancc.plan.replay import UNMODELLED
    from plancc.formats.planfile import Plan, Step

    a, b = State(0, LEFT), State(1, RIGHT)
    bm = lambda p: (math.pi - p) / 2  # noqa: E731  (beta_max)
    phi, top = math.radians(60), math.radians(80)
    steps = (Step("TILT_CW", phi, -bm(phi), 0.5, 0.5), Step("SQUEEZE_HOLD_RIGHT", top, -bm(top), 0.5, 0.5),
             Step("SQUEEZE_HOLD_RIGHT", phi, -bm(phi), 0.5, 0.1))
    plan = Plan(steps=steps, load_phi=phi, load_beta=bm(phi), accel=1.0, start=a, goal=b, edge_count=5,
                mu_max=0.2, restitution=0.1, fingerprint=0, margin_min_deg=1.0)
    prop = [{"states": [b]}, {"states": [b]}, {"states": [b]}]
    assert vf.expected_after_steps(plan, prop) == (frozenset([b]),) * 3
    assert vf.expected_after_steps(plan, prop, released=True) == (frozenset([UNMODELLED]),
                                                                  frozenset([b]), frozenset([b]))
    # a squeeze that narrows, or holds the other palm, is no release
    from dataclasses import replace

    narrowing = replace(plan, steps=(steps[0], Step("SQUEEZE_HOLD_RIGHT", math.radians(50),
                                                    -bm(math.radians(50)), 0.5, 0.1)))
    assert vf.expected_after_steps(narrowing, prop[:2], released=True) == (frozenset([b]),) * 2


@pytest.mark.parametrize("case", ["house-known-a-to-e", "rectangle-homing-a-left"])
def test_summary_counts_what_the_fake_did(setups, case):
    part, rig, plan, su = setups[case]
    starts = start_set(plan, part.geometry)
    params = vf.trial_params(vf.draw_uniforms(11, 120), starts, (0.02, 0.2), (0.0, 0.3), 8.0)
    fake = FakeSim(su)
    res = vf.run_trials(su, params, fake, jobs=1)
    doc = vs.summarize(su, params, res)
    run = {"calib_error_deg": 8.0, "calib_mode": "uniform", **doc}   # what the command adds
    jsonschema.validate({"x": run}, {"type": "object", "properties": {"x": {"$ref": "#/$defs/run"}},
                                     "$defs": SCHEMA["$defs"]})  # the run part of the report schema
    want = expected_counts(params, su)
    assert doc["outcomes"] == want
    assert all(v > 0 for v in want.values())   # the draw exercises every rule
    assert doc["trials"] == 120 and doc["success"] == want["success"]
    assert doc["success_rate"] == want["success"] / 120
    assert doc["wilson95"] == list(vs.wilson_interval(want["success"], 120))
    names = part.geometry.edge_names
    wrong = {}
    for p in params:
        if fake_rule(p) == "wrong_state":
            lab = fake.wrong_state(p.start, 1).label(names)
            wrong[lab] = wrong.get(lab, 0) + 1
    assert doc["wrong_states"] == wrong
    # by start
    for s in starts:
        mine = [p for p in params if p.start == s]
        b = doc["by_start"].get(s.label(names))
        if mine:
            assert b == {"trials": len(mine), "success": sum(fake_rule(p) == "success" for p in mine)}
    # divergences: wrong-state and fell-off trials leave the expected states at step 2;
    # moving and jammed trials at the last step (their final outcome is no state)
    steps = doc["steps"]
    last = len(steps)
    assert steps[1]["first_divergences"] == want["wrong_state"] + want["fell_off"]
    assert steps[last - 1]["first_divergences"] == want["moving"] + want["jammed"]
    assert doc["diverged"] == sum(want.values()) - want["success"]
    assert doc["first_divergence_step"] == 2
    assert doc["diverged_but_succeeded"] == 0
    trans = {(t["from"], t["to"]): t["count"] for t in steps[1]["transitions"]}
    assert sum(trans.values()) == steps[1]["first_divergences"]
    assert sum(v for (a, b), v in trans.items() if b == "fell_off") == want["fell_off"]
    # each transition's expected set: the model's, for the trials that made it (from their starts)
    tl = doc["trial_list"]
    for t in steps[1]["transitions"]:
        group = [p for p, x in zip(params, tl) if x["first_divergence_step"] == 2
                 and (x["observed"][0], x["observed"][1]) == (t["from"], t["to"])]
        assert len(group) == t["count"]
        assert t["expected"] == [s.label(names) for s in sorted(set().union(*(su.expected[p.start][1] for p in group)))]
    tried = {p.start for p in params}
    assert steps[0]["expected"] == [x.label(names) for x in sorted(set().union(*(su.expected[s][0] for s in tried)))]
    # the trial list
    tl = doc["trial_list"]
    assert [t["index"] for t in tl] == list(range(120))
    assert [t["outcome"] for t in tl] == [fake_rule(p) for p in params]
    assert all((t["first_divergence_step"] is None) == (t["outcome"] == "success") for t in tl)


def test_results_do_not_depend_on_jobs_or_order(setups):
    part, rig, plan, su = setups["rectangle-homing-a-left"]
    starts = start_set(plan, part.geometry)
    params = vf.trial_params(vf.draw_uniforms(5, 60), starts, (0.02, 0.2), (0.0, 0.3), 8.0)
    fake = FakeSim(su)
    r1 = vf.run_trials(su, params, fake, jobs=1)
    seen = []
    r2 = vf.run_trials(su, params, fake, jobs=2, progress=seen.append)
    strip = [(r.index, r.kind, r.state, r.t_end, r.observed) for r in r1]
    assert [(r.index, r.kind, r.state, r.t_end, r.observed) for r in r2] == strip
    assert seen == sorted(seen) and seen[-1] == 60
    # reversed order: the same per trial
    r3 = vf.run_trials(su, params[::-1], fake, jobs=2)
    assert [(r.index, r.kind, r.state, r.t_end, r.observed) for r in r3][::-1] == strip
    assert vs.summarize(su, params, r1) == vs.summarize(su, params, r2)


def test_the_fake_gets_the_plans_trajectory_and_the_drawn_physics(setups):
    part, rig, plan, su = setups["house-known-a-to-e"]
    params = vf.trial_params(vf.draw_uniforms(2, 3), [plan.start], (0.05, 0.1), (0.1, 0.2), 3.0)
    fake = FakeSim(su, record_samples=True)
    vf.run_trials(su, params, fake, jobs=1)
    ref = tr.sample(read_plan(VECTORS / "house-known-a-to-e.bin"), vf.DEFAULT_RATE_HZ)
    for (samples, start, phys), p in zip(fake.calls, params):
        assert np.array_equal(samples, ref) and start == plan.start
        assert (phys.mu, phys.restitution, phys.calib_error, phys.start_pos, phys.seed) == \
               (p.mu, p.restitution, p.calib_error, p.start_pos, p.seed)
        assert (phys.dt, phys.iterations, phys.settle_time) == (1e-3, 10, 3.0)


def test_first_divergence():
    a, b, c = State(0, LEFT), State(1, RIGHT), State(2, LEFT)
    exp = [frozenset([a, b]), frozenset([c]), frozenset([a])]
    assert vs.first_divergence((a, c, a), exp) is None
    assert vs.first_divergence((c, c, a), exp) == 0
    assert vs.first_divergence((b, "moving", a), exp) == 1
    from plancc.plan.replay import UNMODELLED
    assert vs.first_divergence((c, b, a), [frozenset([UNMODELLED]), frozenset([b]), exp[2]]) is None


# ---------------------------------------------------------------- the command line

def parser():
    p = Parser(prog="plancc")
    sub = p.add_subparsers(dest="command", parser_class=Parser, metavar="COMMAND")
    add_verify_parser(sub)
    return p


class Tty(io.StringIO):
    def isatty(self):
        return True


@pytest.fixture
def fake_backend(monkeypatch, setups):
    """cli_verify.load_backend returns a FakeSim for the setup the command builds."""
    made = {}

    def make_setup(plan, geom, rig, rate_hz=vf.DEFAULT_RATE_HZ, goal_set=None, physics=None, analysis=None):
        su = real_make_setup(plan, geom, rig, rate_hz, goal_set, physics, analysis)
        made["fake"].setup = su
        return su

    real_make_setup = vf.make_setup
    made["fake"] = FakeSim(None)
    monkeypatch.setattr(vf, "make_setup", make_setup)
    monkeypatch.setattr(cli_verify, "load_backend", lambda engine=None: made["fake"])
    return made


def run(capsys, *argv):
    from plancc.cli.main import main
    code = main(["verify", *[str(a) for a in argv]])
    out, err = capsys.readouterr()
    return code, out, err


def args_for(case):
    return [PARTS / f"{CASES[case]}.json", VECTORS / f"{case}.bin"]


def test_cli_json_report(capsys, fake_backend):
    code, out, err = run(capsys, *args_for("rectangle-homing-a-left"), "--trials", "40", "--seed", "3",
                         "--jobs", "1", "--json", "--calib-error", "8")
    assert code == 0, err
    doc = json.loads(out)
    jsonschema.validate(doc, SCHEMA)
    assert doc["start"] == "unknown" and doc["goal"] == "a:left"
    assert doc["goal_set"] == ["a:left", "c:left"] and doc["goal_set_source"] == "plan"
    assert doc["start_set"] == [s.label(load_part(PARTS / "rectangle-3x2.json").geometry.edge_names)
                                for s in sorted(rest_states(load_part(PARTS / "rectangle-3x2.json").geometry))]
    s = doc["settings"]
    assert s["mu"] == [0.02, 0.2] and s["restitution"] == [0.0, 0.3] and s["calib_error_deg"] == 8.0
    assert s["trials"] == 40 and s["seed"] == 3 and s["jobs"] == 1 and not s["calib_sweep"]
    (r,) = doc["runs"]
    part = load_part(PARTS / "rectangle-3x2.json")
    params = vf.trial_params(vf.draw_uniforms(3, 40), sorted(rest_states(part.geometry)), (0.02, 0.2),
                             (0.0, 0.3), 8.0)
    assert r["outcomes"] == expected_counts(params, None)
    # progress: not a terminal -> one line per 10 %, on stderr only
    lines = err.splitlines()
    assert lines == [f"verify: {10 * k}% ({4 * k}/40 trials)" for k in range(1, 11)]


def test_cli_jobs_do_not_change_the_report(capsys, fake_backend):
    reports = []
    for jobs in ("1", "2"):
        code, out, _err = run(capsys, *args_for("house-known-a-to-e"), "--trials", "30", "--seed", "9",
                              "--jobs", jobs, "--json", "--quiet")
        assert code == 0
        doc = json.loads(out)
        doc["settings"].pop("jobs")
        reports.append(doc)
    assert reports[0] == reports[1]
    code, out, _err = run(capsys, *args_for("house-known-a-to-e"), "--trials", "30", "--seed", "10",
                          "--jobs", "1", "--json", "--quiet")
    assert json.loads(out)["runs"][0]["trial_list"] != reports[0]["runs"][0]["trial_list"]


def test_cli_text_report(capsys, fake_backend):
    code, out, err = run(capsys, *args_for("house-known-a-to-e"), "--trials", "50", "--jobs", "1",
                         "--mu", "0.1..0.2", "--restitution", "0.2..0.3", "--quiet")
    assert code == 0 and err == ""
    assert out.startswith("house (")
    assert "start a:left, goal e:left" in out
    assert "mu 0.1..0.2, e 0.2..0.3, calibration error ±5 deg per servo (uniform)" in out
    assert "Wilson 95%" in out and "wrong state" in out and "fell off" in out
    assert "first step at which the part left the expected states" in out
    assert "step  2 SQUEEZE_HOLD_RIGHT" in out and "(expected b:right)" in out
    assert "by start state" not in out   # one start


def test_cli_text_report_by_start(capsys, fake_backend):
    code, out, err = run(capsys, *args_for("rectangle-homing-a-left"), "--trials", "20", "--jobs", "1", "--quiet")
    assert code == 0 and "goal a:left, c:left (modulo symmetry: plan)" in out
    line = next(x for x in out.splitlines() if x.startswith("  by start state: "))
    pairs = [p.split() for p in line.split(": ", 1)[1].split(", ")]
    assert sum(int(n.split("/")[1]) for _s, n in pairs) == 20


def test_cli_progress_on_a_terminal(monkeypatch, capsys, fake_backend):
    tty = Tty()
    monkeypatch.setattr("sys.stderr", tty)
    from plancc.cli.main import main
    assert main(["verify", *map(str, args_for("house-known-a-to-e")), "--trials", "5", "--jobs", "1",
                 "--json"]) == 0
    out, _ = capsys.readouterr()
    json.loads(out)  # stdout is the report only
    shown = tty.getvalue()
    assert shown.startswith("\rverify [") and shown.endswith("] 5/5 trials\x1b[K\n") and shown.count("\r") == 5


def test_cli_calib_sweep(capsys, fake_backend):
    code, out, err = run(capsys, *args_for("house-known-a-to-e"), "--trials", "40", "--jobs", "2",
                         "--calib-sweep", "--json", "--quiet", "--mu", "0.05", "--restitution", "0.1")
    assert code == 0, err
    doc = json.loads(out)
    jsonschema.validate(doc, SCHEMA)
    assert [r["calib_error_deg"] for r in doc["runs"]] == [0.0, 2.0, 5.0, 8.0, 11.0]
    assert all(r["calib_mode"] == "sign" for r in doc["runs"])
    assert doc["settings"]["calib_sweep"] and doc["settings"]["calib_error_deg"] is None
    # the fake drops the part when the cone is > 9 deg narrower: from 5 deg up, the (-, +) quarter
    u = vf.draw_uniforms(0, 40)
    narrow = int(np.sum((u[:, vf.U_CAL_L] < 0.5) & (u[:, vf.U_CAL_R] >= 0.5)))
    jam = int(np.sum(u[:, vf.U_POS] > POS_JAM))
    falls = [r["outcomes"]["fell_off"] for r in doc["runs"]]
    assert falls == [0, 0, narrow, narrow, narrow]
    for r in doc["runs"]:
        okay = 40 - r["outcomes"]["fell_off"] - r["outcomes"]["jammed"]
        assert r["success"] == okay
    assert doc["runs"][0]["outcomes"]["jammed"] == jam
    code, out, err = run(capsys, *args_for("house-known-a-to-e"), "--trials", "10", "--jobs", "1",
                         "--calib-sweep", "--quiet")
    assert code == 0
    assert "calibration error per servo" in out and "  11°" in out and out.count("/10") == 5


def test_cli_gif(capsys, monkeypatch, fake_backend, tmp_path):
    got = []
    monkeypatch.setattr(cli_verify, "load_gif_writer",
                        lambda: lambda geom, rig, trace, path: got.append((geom.n, trace.shape, path)))
    code, out, err = run(capsys, *args_for("house-known-a-to-e"), "--trials", "4", "--jobs", "2",
                         "--gif", tmp_path / "a.gif", "--quiet")
    assert code == 0, err
    (n, shape, path), = got
    assert n == 5 and shape[1] == 6 and shape[0] > 10 and path == str(tmp_path / "a.gif")
    # a writer that takes fps gets the rows at that rate of simulated time, and a title
    seen = {}

    def writer(geom, rig, trace, path, fps=10.0, *, outline=None, title=None):
        seen.update(trace=trace, fps=fps, outline=outline, title=title)

    monkeypatch.setattr(cli_verify, "load_gif_writer", lambda: writer)
    code, out, err = run(capsys, *args_for("house-known-a-to-e"), "--trials", "2", "--jobs", "1",
                         "--gif", tmp_path / "a.gif", "--quiet")
    assert code == 0, err
    assert seen["fps"] == cli_verify.GIF_FPS and seen["title"] == "house, trial 0"
    assert len(seen["outline"]) == 5
    dt = np.diff(seen["trace"][:, 0])
    assert np.allclose(dt[:-1], 1 / cli_verify.GIF_FPS, atol=0.011)   # the fake records every 20 ms


def test_gif_rows():
    t = np.arange(0, 10.001, 0.02)
    trace = np.column_stack([t] + [t * k for k in range(1, 6)])
    rows = cli_verify.gif_rows(trace, 25.0)
    assert rows[0, 0] == 0 and rows[-1, 0] == pytest.approx(10.0)
    assert np.allclose(np.diff(rows[:, 0]), 0.04)
    assert len(cli_verify.gif_rows(trace[:1], 25.0)) == 1


@pytest.mark.parametrize("extra,where", [
    (["--trials", "0"], "--trials must be 1"),
    (["--trials", "x"], "not an integer"),
    (["--mu", "0.3..0.1"], "argument --mu: low end above high end"),
    (["--mu=-0.1..0.1"], "argument --mu: must be >= 0"),
    (["--mu", "0.1-0.2"], "argument --mu: expected LO..HI"),
    (["--restitution", "0..1.5"], "argument --restitution: must be <= 1"),
    (["--calib-error=-2"], "argument --calib-error: must be"),
    (["--calib-error", "90"], "argument --calib-error"),
    (["--jobs", "0"], "--jobs must be 1"),
    (["--seed=-1"], "--seed must be 0"),
    (["--rate", "0"], "argument --rate"),
    (["--calib-sweep", "--calib-error", "3"], "--calib-sweep: sets the calibration error itself"),
])
def test_cli_bad_arguments(capsys, extra, where):
    code, out, err = run(capsys, *args_for("house-known-a-to-e"), *extra)
    assert code == EXIT_BAD_INPUT and out == ""
    assert err.startswith("plancc: error: ") and err.count("\n") == 1 and where in err


def test_cli_bad_files(capsys, tmp_path):
    house, plan = args_for("house-known-a-to-e")
    # another part: the fingerprint (or the edge count) does not match
    code, _out, err = run(capsys, PARTS / "rectangle-3x2.json", plan)
    assert code == EXIT_BAD_INPUT and "hull edges" in err and err.count("\n") == 1
    code, _out, err = run(capsys, PARTS / "pseudotriangle.json", VECTORS / "bracket-homing-c-left.bin")
    assert code == EXIT_BAD_INPUT and err.count("\n") == 1
    assert err.startswith("plancc: error: ") and "bracket-homing-c-left.bin: header: the plan was made for another part" in err
    # the same part, another rig
    rig = tmp_path / "rig.json"
    rig.write_text(json.dumps({"units": "cm", "palm_length": 40}))
    code, _out, err = run(capsys, house, plan, "--rig", rig)
    assert code == EXIT_BAD_INPUT and "made for another part or rig" in err and err.count("\n") == 1
    code, _out, err = run(capsys, house, tmp_path / "missing.bin")
    assert code == EXIT_BAD_INPUT and "missing.bin" in err and err.count("\n") == 1
    bad = tmp_path / "bad.bin"
    bad.write_bytes(b"PALM" + bytes(40))
    code, _out, err = run(capsys, house, bad)
    assert code == EXIT_BAD_INPUT and "bad.bin" in err and err.count("\n") == 1
    code, _out, err = run(capsys, tmp_path / "nopart.json", plan)
    assert code == EXIT_BAD_INPUT and "nopart.json" in err and err.count("\n") == 1


def test_progress_deciles():
    s = io.StringIO()
    p = vf_progress(s, 7)
    for k in range(1, 8):
        p(k)
    assert s.getvalue().splitlines()[-1] == "verify: 100% (7/7 trials)"
    assert len(s.getvalue().splitlines()) == 7   # 7 trials: every one crosses a decile
    s = io.StringIO()
    p = vf_progress(s, 1000)
    for k in range(1, 1001):
        p(k)
    assert len(s.getvalue().splitlines()) == 10
    s = io.StringIO()
    p = Progress(10, s, enabled=False)
    p(10)
    assert s.getvalue() == ""


def vf_progress(stream, total):
    return Progress(total, stream)


# ---------------------------------------------------------------- with the real simulator

def test_verify_end_to_end_with_the_simulator(capsys):
    """A short plan (3 steps, known start) on the real simulated rig, few trials."""
    code, out, err = run(capsys, *args_for("house-known-a-to-e"), "--trials", "4", "--jobs", "2",
                         "--json", "--quiet", "--calib-error", "0", "--mu", "0.1", "--restitution", "0.1")
    assert code == 0, err
    doc = json.loads(out)
    jsonschema.validate(doc, SCHEMA)
    (r,) = doc["runs"]
    assert r["trials"] == 4 and sum(r["outcomes"].values()) == 4
    assert all(len(t["observed"]) == 3 for t in r["trial_list"])
    # nominal conditions: the plan should work (the planner's model says it does)
    assert r["success"] >= 3, json.dumps(r["trial_list"], indent=1)


def test_a_failing_simulator_names_the_trial(setups):
    _part, _rig, plan, su = setups["house-known-a-to-e"]

    class Broken(FakeSim):
        def simulate(self, *a, **k):
            raise ValueError("no room for the part")

    params = vf.trial_params(vf.draw_uniforms(1, 4), [plan.start], (0.1, 0.1), (0.1, 0.1), 0.0)
    for jobs in (1, 2):
        with pytest.raises(vf.TrialFailed, match=r"trial \d \(start 0:left, .*ValueError: no room") as ei:
            vf.run_trials(su, params, Broken(su), jobs=jobs)
        assert ei.value.exit_code == EXIT_INTERNAL
        assert multiprocessing.active_children() == []   # the workers were stopped


def test_verify_gif_end_to_end(capsys, tmp_path):
    gif = tmp_path / "trial0.gif"
    code, out, err = run(capsys, *args_for("house-known-a-to-e"), "--trials", "1", "--jobs", "1",
                         "--quiet", "--gif", gif)
    assert code == 0, err
    assert gif.read_bytes()[:6] in (b"GIF87a", b"GIF89a")
