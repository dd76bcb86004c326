"""Plan search, speed limits and compiled plans (docs/planning.md).

Thesis numbers: §5.2.1 (house: homing to exactly 4 of 10 goals at
mu_max = 0.2), the reference counts of docs/mechanics.md (10 at 0.1, none at
>= 0.74), eq. 6.11's example (omega ~ 0.39 rad/s), §6.2.2's point mass.
Every plan is replayed from every start state through the transition model,
independently of the search's own bookkeeping."""

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from plancc.cli.main import main
from plancc.model.geometry import part_geometry
from plancc.formats.partfile import load_part
from plancc.formats.planfile import decode_plan, encode_plan
from plancc.planning.planner import Planner, PlanOptions, deepest_well
from plancc.model.rig import THESIS_RIG
from plancc.mechanics.speed import impact_speed_limit, point_mass_tilt
from plancc.model.states import LEFT, RIGHT, State
from plancc.mechanics.tilting import Tilter
from plancc.plan.trajectory import palm_angles

ROOT = Path(__file__).resolve().parents[2]
HOUSE = part_geometry(np.array([(-2, 0), (2, 0), (2, 4), (0, 6), (-2, 4)], float))


def planner(geom=HOUSE, mu=0.2, opts=None, e=0.1, rig=THESIS_RIG):
    return Planner(geom, rig, mu, e, opts or PlanOptions.thesis())


def reached(p):
    return {g for g in p.rests if p.plan(g).reachable}


# --- the thesis' counts ---------------------------------------------------------

def test_house_thesis_model_homes_to_exactly_4_of_10_goals_at_mu_0_2():
    p = planner()
    assert len(p.rests) == 10
    assert reached(p) == {State(0, LEFT), State(4, LEFT), State(0, RIGHT), State(1, RIGHT)}


def test_house_thesis_model_homes_to_all_10_goals_at_mu_0_1():
    assert len(reached(planner(mu=0.1))) == 10


@pytest.mark.parametrize("mu", [0.74, 0.8, 1.0])
def test_house_thesis_model_homes_to_none_above_0_74(mu):
    assert reached(planner(mu=mu)) == set()


def test_every_unreachable_goal_is_explained():
    p = planner()
    for g in p.rests:
        r = p.plan(g)
        if r.reachable:
            continue
        if g in (State(3, LEFT), State(2, RIGHT)):
            assert "goal itself is frictionally unstable" in r.reason
        else:
            assert "friction bound too high" in r.reason and "d:left" in r.reason


def test_hexagon_cannot_be_homed_to_one_edge_but_can_modulo_symmetry():
    hexagon = load_part(ROOT / "parts/hexagon-regular.json").geometry
    p = planner(hexagon)
    for g in p.rests:
        r = p.plan(g)
        assert not r.reachable and r.reason.startswith("symmetry")
    pm = planner(hexagon, opts=replace(PlanOptions.thesis(), modulo_symmetry=True))
    assert all(pm.plan(g).reachable for g in pm.rests)


def test_rectangle_homes_only_modulo_pi():
    rect = load_part(ROOT / "parts/rectangle-3x2.json").geometry
    p = planner(rect)
    assert reached(p) == set()
    pm = planner(rect, opts=replace(PlanOptions(), modulo_symmetry=True))
    r = pm.plan(State(0, LEFT))
    assert r.reachable and r.goal_set == {State(0, LEFT), State(2, LEFT)}


# --- replaying plans -------------------------------------------------------------

def replay_with_transitions(p, res, start):
    """Follow the plan's tilts through the analysis' transitions (with the
    friction branching), not through the search's own tables."""
    cur = {start}
    for st in res.steps:
        w = st.window
        src = LEFT if w.direction == "cw" else RIGHT
        nxt = set()
        for s in cur:
            if s.palm != src:
                nxt.add(s)  # already on the palm the tilt levels
                continue
            ts = [t for t in p.analysis.transitions if t.start == s and t.direction == w.direction
                  and t.phi_lo < w.phi < t.phi_hi]
            assert len(ts) == 1, (s, w)
            nxt |= set(ts[0].to)
        cur = nxt
    return cur


def replay_exactly(geom, rule, res, start):
    """Follow the plan with the quasistatic tilt itself (plancc.mechanics.tilting) and
    the friction rule: no bands, no search tables."""
    tilter = Tilter(geom)
    cur = {start}
    for st in res.steps:
        w = st.window
        src = LEFT if w.direction == "cw" else RIGHT
        nxt = set()
        for s in cur:
            if s.palm != src:
                nxt.add(s)
                continue
            nxt |= set(rule(tilter.outcome(s, w.phi).state))
        cur = nxt
    return cur


@pytest.mark.parametrize("model", ["thesis", "robust"])
@pytest.mark.parametrize("mu", [0.1, 0.2])
def test_every_house_plan_brings_every_start_state_to_the_goal(model, mu):
    opts = PlanOptions.thesis() if model == "thesis" else PlanOptions()
    p = planner(mu=mu, opts=opts)
    n_plans = 0
    for g in p.rests:
        r = p.plan(g)
        if not r.reachable:
            continue
        n_plans += 1
        for s in r.start:
            assert replay_with_transitions(p, r, s) <= r.goal_set
            if model == "robust":
                assert replay_exactly(HOUSE, p.rule, r, s) <= r.goal_set
    if model == "thesis":
        assert n_plans == (10 if mu == 0.1 else 4)


@pytest.mark.parametrize("name", ["bracket-L", "rectangle-3x2", "hexagon-regular", "pseudotriangle"])
def test_example_part_plans_replay(name):
    part = load_part(ROOT / f"parts/{name}.json")
    for opts in (PlanOptions.thesis(), PlanOptions(), replace(PlanOptions(), modulo_symmetry=True)):
        p = planner(part.geometry, opts=opts)
        for g in p.rests:
            r = p.plan(g)
            if r.reachable:
                for s in r.start:
                    assert replay_with_transitions(p, r, s) <= r.goal_set


def test_known_start_plan_is_short_and_replays():
    p = planner(mu=0.1)
    r = p.plan(State(1, LEFT), start=State(0, LEFT))
    assert r.reachable and 1 <= len(r.steps) <= 4
    assert replay_with_transitions(p, r, State(0, LEFT)) <= {State(1, LEFT)}
    assert r.plan.start == State(0, LEFT)
    assert r.plan.load_beta == pytest.approx((math.pi - r.plan.load_phi) / 2)  # left palm level


def test_plan_openings_are_inside_their_intervals_and_the_rig():
    p = planner(mu=0.1, opts=PlanOptions())
    lo_rig, _ = THESIS_RIG.tilt_phi_range()
    for g in p.rests:
        r = p.plan(g)
        if not r.reachable:
            continue
        for st in r.steps:
            w = st.window
            assert w.phi_lo < w.phi < w.phi_hi and lo_rig <= w.phi <= math.radians(130) + 1e-9
            assert w.margin_deg > 0
            assert min(w.phi - w.phi_lo, w.phi_hi - w.phi) >= math.radians(w.margin_deg) - 1e-9


def test_robust_margins_respect_the_friction_shift():
    p = planner(mu=0.1, opts=PlanOptions())
    for g in p.rests:
        r = p.plan(g)
        for st in r.steps if r.reachable else []:
            w = st.window
            if w.phi_lo > THESIS_RIG.tilt_phi_range()[0] + 1e-9:  # lower end is a breakpoint
                shift = 9.0 if w.phi_lo < math.radians(60) else 6.0
                assert w.phi - w.phi_lo >= math.radians(shift + w.margin_deg) - 1e-9


def test_compiled_plan_waypoints_stay_in_the_palm_ranges_and_round_trip():
    p = planner()
    r = p.plan(State(0, LEFT))
    data = encode_plan(r.plan)
    assert len(data) == 60 + 8 * len(r.plan.steps) <= 448 and data[4] == 2
    back = decode_plan(data)
    assert back.goal == State(0, LEFT) and back.start is None and back.thesis_model
    assert back.model == "thesis" and back.uncertainty.mu == (0.0, back.mu_max)
    assert back.uncertainty.restitution == (back.restitution,) * 2 and back.uncertainty.servo_error_deg == (0, 0)
    assert back.certificate is None
    pts = [(back.load_phi, back.load_beta)] + [(s.phi, s.beta) for s in back.steps]
    for phi, beta in pts:
        pl, pr = palm_angles(phi, beta)
        assert math.radians(30) - 2e-4 <= pl <= math.pi + 2e-4 and -2e-4 <= pr <= math.radians(150) + 2e-4
    kinds = [s.kind for s in back.steps]
    assert kinds[0] == "TILT_CW" and all(k.startswith(("TILT", "SQUEEZE")) for k in kinds)


def test_default_goal_is_the_deepest_well():
    # for the house the bottom (a) has the deepest well
    assert deepest_well(HOUSE, planner().rests).edge == 0


# --- speed limits (chapter 6) -------------------------------------------------------

def test_eq_6_11_rectangle_example():
    w = impact_speed_limit(0.148839, 0.1, math.sqrt(13), 3.0, math.sqrt(13), 13.0, 4.33, 98.0)
    assert w == pytest.approx(0.39, abs=0.005)
    # more restitution keeps more energy: slower
    assert impact_speed_limit(0.148839, 0.5, math.sqrt(13), 3.0, math.sqrt(13), 13.0, 4.33, 98.0) < w
    # a fall that alone carries the part over the barrier: no safe speed
    assert impact_speed_limit(0.148839, 0.1, 10.0, 3.0, math.sqrt(13), 13.0, 4.33, 98.0) == 0.0


@pytest.mark.parametrize("omega, out_cm", [(-2.0, 6.0), (-1.0, 5.0), (-0.5, 1.0)])
def test_section_6_2_2_point_mass(omega, out_cm):
    phi = math.pi / 2 + math.atan(2 / 3)
    r = point_mass_tilt(phi, omega, 5.0, 0.2, 0.1, 98.0)
    assert not r.on_first
    # the thesis reads these off its Figure 6.7 ("almost 6", "about 5", "about 1")
    assert r.rest == pytest.approx(out_cm, abs=1.0)


def test_point_mass_rests_farther_out_the_faster_the_tilt():
    phi = math.pi / 2 + math.atan(2 / 3)
    rests = [point_mass_tilt(phi, -w, 5.0, 0.2, 0.1, 98.0).rest for w in (0.25, 0.5, 1.0, 2.0)]
    assert rests == sorted(rests)


def test_thesis_plan_speed_limits_are_the_bounds():
    p = planner(mu=0.1)
    r = p.plan(State(0, LEFT))
    for st in r.steps:
        assert st.omega <= THESIS_RIG.omega_max + 1e-12
        assert st.omega == pytest.approx(max(0.05, min(THESIS_RIG.omega_max, st.omega_impact,
                                                     st.omega_centrifugal)))


# --- CLI ------------------------------------------------------------------------------

def test_cli_compile_and_show(tmp_path, capsys):
    out = tmp_path / "house.bin"
    code = main([str(ROOT / "parts/house.json"), "--model", "thesis", "-o", str(out)])
    assert code == 0 and out.stat().st_size <= 448
    capsys.readouterr()
    assert main(["show", str(out)]) == 0
    assert "TILT_CW" in capsys.readouterr().out


def test_cli_unreachable_goal_exits_3_with_a_reason(capsys):
    code = main([str(ROOT / "parts/house.json"), "--model", "thesis", "--goal", "d:left"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 3 and len(err) == 1 and "frictionally unstable" in err[0]


def test_cli_bad_goal_exits_2_before_any_calibration(tmp_path, monkeypatch, capsys):
    """The default model calibrates for minutes on an empty cache: a bad --goal
    or --start must be refused first."""
    from plancc.calibration import cache as calibration_cache

    def no_calibration(*a, **kw):
        raise AssertionError("calibrated before checking the arguments")

    monkeypatch.setenv("PLANCC_CACHE_DIR", str(tmp_path / "empty-cache"))
    monkeypatch.setattr(calibration_cache, "build_table", no_calibration)
    assert main([str(ROOT / "parts/house.json"), "--goal", "z:left"]) == 2
    assert main([str(ROOT / "parts/house.json"), "--start", "a:up"]) == 2
    assert main([str(ROOT / "parts/triangle.json"), "--start", "0:left", "--model", "thesis"]) in (0, 3)
    err = capsys.readouterr().err
    assert "--goal" in err and "--start" in err


def test_cli_all_goals_report(tmp_path, capsys):
    rep = tmp_path / "r.json"
    assert main([str(ROOT / "parts/house.json"), "--model", "thesis", "--all-goals", "--report", str(rep)]) == 0
    doc = json.loads(rep.read_text())
    assert doc["reachable"] == 4 and doc["total"] == 10
    for g in doc["goals"]:
        if g["reachable"]:
            assert g["plan_bytes"] <= 448 and g["cycle_time_s"] > 0 and g["margin_min_deg"] > 0
        else:
            assert g["reason"]


@pytest.mark.parametrize("vector, part", [("house-homing-a-left", "house"),
                                          ("bracket-homing-c-left", "bracket-L"),
                                          ("rectangle-homing-a-left", "rectangle-3x2")])
def test_show_with_part_expects_the_goal(vector, part, capsys):
    assert main(["show", str(ROOT / f"tests/vectors/{vector}.bin"), "--part",
                 str(ROOT / f"parts/{part}.json"), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    goal = doc["goal"]
    last = doc["steps"][-1]["expected"]
    names = load_part(ROOT / f"parts/{part}.json").geometry.edge_names
    goal_label = f"{names[int(goal.split(':')[0])]}:{goal.split(':')[1]}"
    assert doc["goal_name"] == goal_label   # the part is known: its edge names
    assert goal_label in last and "?" not in last
    assert len(last) == (2 if part == "rectangle-3x2" else 1)  # modulo symmetry for the rectangle
    assert all(r["margin_deg"] is None or r["margin_deg"] > 0 for r in doc["steps"])


def test_show_with_the_wrong_part_exits_2(capsys):
    code = main(["show", str(ROOT / "tests/vectors/house-homing-a-left.bin"), "--part",
                 str(ROOT / "parts/triangle.json")])
    assert code == 2 and "another part or rig" in capsys.readouterr().err


def test_settle_holds_the_loading_pose_first_for_homing_plans_only():
    from plancc.plan.trajectory import path_at

    base = planner(opts=PlanOptions.thesis())
    settled = planner(opts=replace(PlanOptions.thesis(), settle=2.0))
    goal = State(0, LEFT)
    a, b = base.plan(goal).plan, settled.plan(goal).plan
    assert b.steps[0].kind == "MOVE" and b.steps[0].dwell == 2.0
    assert (b.steps[0].phi, b.steps[0].beta) == (b.load_phi, b.load_beta)
    assert b.steps[1:] == a.steps
    # the cone stands still for the settle, then the plan runs as before, 2 s later
    ts = np.linspace(0.0, 1.99, 20)
    phi, beta = path_at(b, ts)
    assert np.allclose(phi, b.load_phi) and np.allclose(beta, b.load_beta)
    t2 = np.linspace(0.0, 30.0, 61)
    assert np.allclose(np.column_stack(path_at(b, t2 + 2.0)), np.column_stack(path_at(a, t2)))
    # it survives the plan file; known-start plans do not get it
    assert decode_plan(encode_plan(b)).steps[0].kind == "MOVE"
    known = settled.plan(State(4, LEFT), start=State(0, LEFT))
    assert known.reachable and known.plan.steps[0].kind != "MOVE"


def test_cli_settle_default_depends_on_the_model(tmp_path, capsys):
    out = tmp_path / "p.bin"
    assert main([str(ROOT / "parts/house.json"), "--model", "thesis", "-o", str(out)]) == 0
    assert decode_plan(out.read_bytes()).steps[0].kind != "MOVE"
    assert main([str(ROOT / "parts/house.json"), "--model", "thesis", "--settle", "1.5", "-o", str(out)]) == 0
    first = decode_plan(out.read_bytes()).steps[0]
    assert first.kind == "MOVE" and abs(first.dwell - 1.5) < 0.02
    capsys.readouterr()
