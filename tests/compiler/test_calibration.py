"""The physics-calibrated transition table (compiler/plancc/calibration.py).

Most tests run the table machinery on a small stand-in simulator with known
outcomes (so refinement, determinism, certainty and the plan search on the
table can be checked exactly); one runs the real simulated rig on the
rectangle with a coarse setting."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest

from plancc.calibration.build import build_table, cell_signature
from plancc.calibration.cache import cache_key, cached_table
from plancc.calibration.motions import CalibratedAnalysis, calibrated_motions
from plancc.calibration.table import CalibrationTable, Cell, FORMAT, load_table
from plancc.calibration.trials import SAMPLE_RATE_HZ, cell_seed, outcome_label, release_phi, trial_physics, trial_plan
from plancc.calibration.uncertainty import Uncertainty
from plancc.formats.partfile import load_part
from plancc.planning.planner import Planner, PlanOptions
from plancc.model.rig import THESIS_RIG
from plancc.model.states import CW, LEFT, RIGHT, State, other_palm, tilt_direction_from
from plancc.mechanics.transitions import rest_states

ROOT = Path(__file__).resolve().parents[2]
HOUSE = load_part(ROOT / "parts/house.json")
RIG = THESIS_RIG.in_units(HOUSE.units)


class FakeOutcome(NamedTuple):
    kind: str
    state: State | None
    t_end: float = 0.0
    trace: object = None


B1 = math.radians(90.5)     # the destination changes here (between grid points)
B2 = math.radians(120.0)    # around here the outcome depends on friction


def fake_simulate(geom, rig, rows, start, physics, **kw):
    """Destination edge +1 below B1 and +2 above, on the other palm; within
    2 deg + 10 deg * mu of B2 the part 'keeps moving'; at high mu below 60 deg
    it may stay where it was (an uncertain, failure-free cell)."""
    phi = float(rows[:, 1].min())   # the tilt's opening (the trial squeezes to it, then releases)
    if abs(phi - B2) < math.radians(2.0 + 10.0 * physics.mu):
        return FakeOutcome("moving", None)
    if phi < math.radians(60.0) and physics.mu > 0.15:
        return FakeOutcome("rest", start)
    step = 1 if phi < B1 else 2
    return FakeOutcome("rest", State((start.edge + step) % geom.n, other_palm(start.palm)))


_TILTERS: dict = {}


def geometric_simulate(geom, rig, rows, start, physics, **kw):
    """The frictionless quasistatic tilt outcome (plancc.mechanics.tilting), except within
    3 deg + 20 deg * mu above each of the state's breakpoints, where friction
    may hold the part ('moving' stands for that failure)."""
    from plancc.mechanics.tilting import Tilter

    t = _TILTERS.setdefault(id(geom), Tilter(geom))
    phi = float(rows[:, 1].min())   # the tilt's opening (the trial squeezes to it, then releases)
    res = t.outcome(start, phi)
    near = t.outcome(start, phi - math.radians(3.0 + 20.0 * physics.mu))
    if near.state != res.state:
        return FakeOutcome("moving", None)
    return FakeOutcome("rest", res.state)


def small_unc(**kw) -> Uncertainty:
    base = dict(trials=6, coarse_deg=8.0, fine_deg=1.0, mu=(0.02, 0.2))
    base.update(kw)
    return Uncertainty(**base)


REST = [State(0, LEFT), State(2, LEFT), State(1, RIGHT)]


@pytest.fixture(scope="module")
def table():
    return build_table(HOUSE.geometry, RIG, REST, small_unc(), simulate=fake_simulate, jobs=1)


def test_cell_action_certain_uncertain_failure():
    a, b = "1:right", "2:right"
    assert Cell(1.0, {a: 200}).action() == {State(1, RIGHT)}
    assert Cell(1.0, {a: 200}).certain()
    # 199 of 200 is 99.5 %: certain; 198 of 200 is not
    assert Cell(1.0, {a: 199, b: 1}).action() == {State(1, RIGHT)}
    assert Cell(1.0, {a: 198, b: 2}).action() == {State(1, RIGHT), State(2, RIGHT)}
    assert not Cell(1.0, {a: 198, b: 2}).certain()
    assert Cell(1.0, {a: 198, "jammed": 2}).action() is None
    assert Cell(1.0, {"fell_off": 5}).action() is None


def test_uncertainty_problems():
    assert Uncertainty().problem() is None
    assert "mu" in Uncertainty(mu=(0.3, 0.1)).problem()
    assert "restitution" in Uncertainty(restitution=(0.0, 1.5)).problem()
    assert "trials" in Uncertainty(trials=0).problem()
    assert "fine" in Uncertainty(fine_deg=5.0, coarse_deg=2.0).problem()


def test_trial_physics_is_a_latin_hypercube_and_reproducible():
    unc = small_unc(trials=10, calib_error_deg=5.0, mu=(0.0, 1.0))
    p1 = trial_physics(unc, State(0, LEFT), CW, 17)
    p2 = trial_physics(unc, State(0, LEFT), CW, 17)
    assert p1 == p2
    # one trial in each tenth of the mu range and of the start positions
    assert sorted(int(p.mu * 10) for p in p1) == list(range(10))
    assert sorted(int(p.start_pos * 40) for p in p1) == list(range(10))  # in 0..0.25
    assert all(abs(p.calib_error[0]) <= math.radians(5.0) for p in p1)
    assert trial_physics(unc, State(0, LEFT), CW, 18) != p1
    assert trial_physics(replace(unc, seed=1), State(0, LEFT), CW, 17) != p1


def test_trial_plan_squeezes_tilts_and_releases_within_the_rig():
    from plancc.plan.trajectory import palm_extremes, sample, segments

    for s in (State(0, LEFT), State(1, RIGHT)):
        for deg in (31.0, 90.0, 170.0):
            phi = math.radians(deg)
            unc = Uncertainty()
            plan = trial_plan(phi, s, unc, RIG)
            tilt = "TILT_CW" if s.palm == LEFT else "TILT_CCW"
            hold_start, hold_land = (("SQUEEZE_HOLD_LEFT", "SQUEEZE_HOLD_RIGHT") if s.palm == LEFT
                                     else ("SQUEEZE_HOLD_RIGHT", "SQUEEZE_HOLD_LEFT"))
            assert [st.kind for st in plan.steps] == [hold_start, tilt, hold_land]
            top = release_phi(phi, unc.squeeze_deg)
            assert top == pytest.approx(min(phi + math.radians(20.0), math.pi - 1e-3))
            assert plan.load_phi == top and plan.steps[-1].phi == top
            assert [st.phi for st in plan.steps[:2]] == [phi, phi]
            ext = palm_extremes(plan)
            assert RIG.left_range[0] - 1e-9 <= ext["psi_left"][0] and ext["psi_left"][1] <= math.pi + 1e-9
            assert -1e-9 <= ext["psi_right"][0] and ext["psi_right"][1] <= RIG.right_range[1] + 1e-9
            # the release keeps the landing palm level: psi_R = 0 after a cw tilt, psi_L = pi after ccw
            rows = sample(plan, 100.0)
            t_tilt_end = sum(seg.duration + seg.dwell for seg in segments(plan)[:2])
            after = rows[rows[:, 0] >= t_tilt_end - 1e-9]
            col, level = (4, 0.0) if s.palm == LEFT else (3, math.pi)
            assert len(after) and np.allclose(after[:, col], level, atol=1e-6)
            assert rows[-1, 1] == pytest.approx(top)


def test_refinement_finds_the_change_to_a_fine_step(table):
    s = State(0, LEFT)
    cells = table.cells[(s, CW)]
    js = sorted(cells)
    # where the destination changes, the sampled points end one fine step apart
    for a, b in zip(js, js[1:]):
        if cell_signature(cells[a]) != cell_signature(cells[b]):
            assert b - a == 1
    below = [j for j in js if table.phi(j) < B1]
    above = [j for j in js if table.phi(j) > B1]
    assert table.action(s, CW, max(below)) == {State(1, RIGHT)}
    assert table.action(s, CW, min(above)) == {State(2, RIGHT)}
    assert abs(0.5 * (table.phi(max(below)) + table.phi(min(above))) - B1) <= table.step
    # far from any change the coarse grid was enough
    coarse = round(8.0 / 1.0)
    assert len(js) < table.count / 2
    for j in js:
        if j % coarse and j != table.count - 1:
            near_change = min(abs(table.phi(j) - x) for x in (B1, B2)) < math.radians(coarse)
            assert near_change or table.phi(j) < math.radians(60.0 + coarse), math.degrees(table.phi(j))
    # the uncertain band (stays or moves on, below 60 deg) is sampled at every fine step
    assert all(j in cells for j in range(int(round((math.radians(59.0) - table.phi_lo) / table.step))))


def test_failures_and_uncertain_cells(table):
    s = State(0, LEFT)
    j = int(round((B2 - table.phi_lo) / table.step))
    assert table.action(s, CW, j) is None          # "moving" seen: unusable
    freqs = table.outcome_frequencies(s, CW, B2)
    assert freqs.get("moving", 0.0) > 0.5
    j50 = int(round((math.radians(50.0) - table.phi_lo) / table.step))
    a = table.action(s, CW, j50)
    assert a == {State(0, LEFT), State(1, RIGHT)}  # stays or moves on: uncertain
    assert 0.0 < table.certain_share() < 1.0


def test_table_does_not_depend_on_jobs_and_survives_json(table):
    t2 = build_table(HOUSE.geometry, RIG, REST, small_unc(), simulate=fake_simulate, jobs=2)
    assert json.dumps(t2.as_json(), sort_keys=True) == json.dumps(table.as_json(), sort_keys=True)
    back = CalibrationTable.from_json(json.loads(json.dumps(table.as_json())))
    assert back.as_json() == table.as_json()
    with pytest.raises(ValueError):
        CalibrationTable.from_json({**table.as_json(), "format": 99})


def test_cache_is_reused_and_a_broken_one_rebuilt(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("PLANCC_CACHE_DIR", str(tmp_path))
    calls = []

    def counting(*a, **k):
        calls.append(1)
        return fake_simulate(*a, **k)

    unc = small_unc(coarse_deg=30.0)
    t1, hit1 = cached_table(HOUSE.geometry, RIG, REST[:1], unc, jobs=1, simulate=counting)
    n = len(calls)
    t2, hit2 = cached_table(HOUSE.geometry, RIG, REST[:1], unc, jobs=1, simulate=counting)
    assert (hit1, hit2) == (False, True) and len(calls) == n
    assert t2.as_json() == t1.as_json()
    files = list(tmp_path.glob("calib-*.json"))
    assert len(files) == 1
    files[0].write_text("{not json")
    t3, hit3 = cached_table(HOUSE.geometry, RIG, REST[:1], unc, jobs=1, simulate=counting)
    assert not hit3 and len(calls) == 2 * n and t3.as_json() == t1.as_json()
    assert "unreadable calibration cache" in capsys.readouterr().err
    # another uncertainty is another table
    cached_table(HOUSE.geometry, RIG, REST[:1], small_unc(coarse_deg=30.0, seed=3), jobs=1,
                     simulate=counting)
    assert len(list(tmp_path.glob("calib-*.json"))) == 2


def test_motions_cover_the_grid_and_follow_the_table(table):
    motions = calibrated_motions(table, REST)
    for d in ("cw", "ccw"):
        ms = sorted((m for m in motions if m.direction == d), key=lambda m: m.phi_lo)
        for a, b in zip(ms, ms[1:]):
            assert a.phi_hi <= b.phi_lo + 1e-12
            assert a.action != b.action or b.phi_lo - a.phi_hi > 1e-12
        for m in ms:
            for s, outs in m.action.items():
                assert tilt_direction_from(s.palm) == d
                for j in range(table.count):
                    if m.phi_lo < table.phi(j) < m.phi_hi:
                        assert table.action(s, d, j) == outs


def replay(table, plan_steps, starts):
    """Carry every start state through the table's outcome sets, each tilt
    at the speed its window holds at (a slower window through
    `slow_cells_along`)."""
    cur = set(starts)
    for info in plan_steps:
        w = info.window
        j = int(round((w.phi - table.phi_lo) / table.step))
        nxt = set()
        for s in cur:
            if tilt_direction_from(s.palm) != w.direction:
                nxt.add(s)
                continue
            c = (table.slow_cells_along if w.omega is not None else table.cells_along)(s, w.direction)[j]
            assert c is not None and c.action() is not None, (s, w)
            nxt |= c.action()
        cur = nxt
    return cur


def assert_released(plan, tilt_phis, squeeze_deg):
    """A calibrated plan does around each tilt what its calibration trials did:
    every tilt is followed by a release (the landing palm held level, the cone
    squeeze_deg wider than this tilt's and the next one's opening, short of
    pi) and the next tilt's squeeze comes from there; the file is valid."""
    from plancc.formats.planfile import decode_plan, encode_plan

    steps = list(plan.steps)
    if steps[0].kind == "MOVE":
        steps = steps[1:]
    tilts = [k for k, st in enumerate(steps) if st.kind.startswith("TILT")]
    assert [steps[k].phi for k in tilts] == pytest.approx(tilt_phis)
    assert len(steps) <= 3 * len(tilts) and tilts[0] == 0
    for n, k in enumerate(tilts):
        rel = steps[k + 1]
        assert rel.kind == ("SQUEEZE_HOLD_RIGHT" if steps[k].kind == "TILT_CW" else "SQUEEZE_HOLD_LEFT")
        nxt = tilt_phis[n + 1] if n + 1 < len(tilts) else tilt_phis[n]
        want = min(max(steps[k].phi, nxt) + math.radians(squeeze_deg), math.pi - 1e-3)
        assert rel.phi == pytest.approx(want)
        between = steps[k + 1:tilts[n + 1]] if n + 1 < len(tilts) else steps[k + 1:]
        assert all(st.kind == rel.kind for st in between) and len(between) <= 2
    assert steps[-1].kind.startswith("SQUEEZE")
    back = decode_plan(encode_plan(plan))   # raises if the file's own checks fail
    assert [st.kind for st in back.steps] == [st.kind for st in plan.steps]


def test_a_plan_on_the_table_replays_through_it():
    geom = HOUSE.geometry
    p0 = Planner(geom, RIG, 0.2, 0.1, PlanOptions(model="robust"))
    unc = small_unc()
    table = build_table(geom, RIG, p0.rests, unc, simulate=geometric_simulate, jobs=1)
    p = Planner(geom, RIG, 0.2, 0.1, PlanOptions(model="calibrated"), calibration=table)
    reached = 0
    for goal in p.rests:
        res = p.plan(goal)
        if not res.reachable:
            assert "calibrated" in res.reason
            continue
        reached += 1
        assert replay(table, res.steps, p.rests) == {goal}
        for info in res.steps:
            assert info.omega <= unc.omega + 1e-12
        assert_released(res.plan, [i.window.phi for i in res.steps], unc.squeeze_deg)
    assert reached > 0
    with pytest.raises(ValueError):
        Planner(geom, RIG, 0.2, 0.1, PlanOptions(model="calibrated"))


def failing_simulate(geom, rig, rows, start, physics, **kw):
    """Every tilt jams: a table with no usable opening."""
    return FakeOutcome("jammed", None)


def test_no_plan_reason_compares_with_the_thesis_model_on_the_same_goal_set():
    """Modulo symmetry the thesis' model orients the rectangle (docs/results.md);
    the reason of a calibrated failure must compare with that, not with the
    exact goal the thesis' model cannot reach either."""
    part = load_part(ROOT / "parts/rectangle-3x2.json")
    rig = THESIS_RIG.in_units(part.units)
    unc = small_unc(trials=2, coarse_deg=30.0)
    rests = rest_states(part.geometry)
    table = build_table(part.geometry, rig, rests, unc, simulate=failing_simulate, jobs=1)
    goal = State(0, LEFT)
    sym = Planner(part.geometry, rig, 0.2, 0.1, PlanOptions(model="calibrated", modulo_symmetry=True),
                  calibration=table).plan(goal)
    assert not sym.reachable
    # modulo symmetry is the default: the suggestion needs no flag of its own
    assert sym.reason.endswith("the thesis' model has a plan (--model thesis)")
    assert Planner(part.geometry, rig, 0.2, 0.1, PlanOptions.thesis()).plan(goal).reachable is False
    exact = Planner(part.geometry, rig, 0.2, 0.1, PlanOptions(model="calibrated"), calibration=table).plan(goal)
    assert exact.reason.startswith("symmetry:")   # the exact goal: symmetry is the first reason


# --- the real simulated rig -------------------------------------------------

RECT = ROOT / "parts/rectangle-3x2.json"
COARSE = ["--calib-trials", "3", "--calib-coarse", "20", "--calib-step", "5", "--calib-error", "2",
          "--mu-range", "0.15..0.2"]


def test_real_calibration_is_deterministic_for_a_seed():
    part = load_part(RECT)
    rig = THESIS_RIG.in_units(part.units)
    unc = Uncertainty(mu=(0.15, 0.2), trials=2, coarse_deg=30.0, fine_deg=10.0)
    states = [State(0, LEFT), State(1, RIGHT)]
    t1 = build_table(part.geometry, rig, states, unc, jobs=1)
    t2 = build_table(part.geometry, rig, states, unc, jobs=2)
    assert t1.as_json() == t2.as_json()
    assert t1.simulations >= 2 * len(states) * 2
    t3 = build_table(part.geometry, rig, states, replace(unc, seed=5), jobs=2)
    assert t3.uncertainty.seed == 5   # another seed is another set of trials (outcomes may agree)


def test_compile_calibrated_rectangle_then_from_cache(tmp_path, monkeypatch, capsys):
    from plancc.cli.main import main

    monkeypatch.setenv("PLANCC_CACHE_DIR", str(tmp_path / "cache"))
    rep = tmp_path / "goals.json"
    argv = ["compile", str(RECT), "--model", "calibrated", "--modulo-symmetry", "--all-goals",
            "--report", str(rep)] + COARSE
    assert main(argv) == 0
    doc = json.loads(rep.read_text())
    assert doc["model"] == "calibrated" and doc["total"] == 8
    files = list((tmp_path / "cache").glob("calib-*.json"))
    assert len(files) == 1
    stamp = files[0].stat().st_mtime_ns
    # a plan of it: every step reports the outcome shares it was chosen on
    for g in doc["goals"]:
        if g["reachable"]:
            for st in g["steps"]:
                assert st["calibrated_speed"] == 0.5 and st["omega"] <= 0.5
                shares = st["calibrated_outcomes"]
                assert shares and all(abs(sum(v.values()) - 1.0) < 1e-3 for v in shares.values())
    capsys.readouterr()
    # the second compile reads the cache and rebuilds nothing
    assert main(argv) == 0
    assert files[0].stat().st_mtime_ns == stamp
    assert json.loads(rep.read_text()) == doc
    # a calibrated plan, verified against its own table's expectations
    goal = next(f"{g['goal']['name']}:{g['goal']['palm']}" for g in doc["goals"] if g["reachable"])
    plan = tmp_path / "r.bin"
    capsys.readouterr()
    assert main(["compile", str(RECT), "--model", "calibrated", "--modulo-symmetry", "--goal", goal,
                 "-o", str(plan), "--json", "--uncertified"] + COARSE) == 0
    info = json.loads(capsys.readouterr().out)
    assert Path(info["calibration_file"]) == files[0]
    vrep = tmp_path / "v.json"
    assert main(["verify", str(RECT), str(plan), "--calibration", info["calibration_file"], "--trials", "2",
                 "--jobs", "1", "--json", "--quiet", "-o", str(vrep)]) == 0
    v = json.loads(vrep.read_text())
    assert v["model"] == "calibrated" and v["runs"][0]["trials"] == 2
    assert main(["verify", str(RECT), str(plan), "--calibration", str(tmp_path / "none.json")]) == 2
    capsys.readouterr()
    # bad calibration options: one line, exit 2
    assert main(["compile", str(RECT), "--calib-step", "0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "fine step" in err
    for bad in ("0.6", "0.01"):
        assert main(["compile", str(RECT), "--calib-slow", bad]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "slower calibration speed" in err
    # the slower speed on the real rig: a second pass on top of the cached first one
    assert main(argv + ["--calib-slow", "0.25"]) == 0
    capsys.readouterr()
    slow_files = set((tmp_path / "cache").glob("calib-*.json")) - set(files)
    assert len(slow_files) == 1 and files[0].stat().st_mtime_ns == stamp
    slow = load_table(next(iter(slow_files)))
    first = load_table(files[0])
    assert slow.cells == first.cells and slow.slow and slow.uncertainty.slow_omega == 0.25
    doc2 = json.loads(rep.read_text())
    assert sum(g["reachable"] for g in doc2["goals"]) >= sum(g["reachable"] for g in doc["goals"])


def test_default_friction_floor_follows_the_servo_error():
    from plancc.api import default_mu_floor

    # below tan(error) a part slides off a palm that should be level
    for err in (0.0, 1.0, 2.0, 5.0, 8.0):
        lo = default_mu_floor(err, 0.5)
        assert lo >= math.tan(math.radians(err)) and lo >= 0.02
        assert lo - math.tan(math.radians(err)) <= 0.05 + 1e-12 or lo == 0.02
    assert default_mu_floor(5.0, 0.2) == pytest.approx(0.1)
    assert default_mu_floor(11.0, 0.2) == 0.2      # never above mu_max


def test_calibrated_analysis_follows_the_table(table, tmp_path):
    from plancc.plan.replay import propagate

    ana = CalibratedAnalysis(table, REST)
    s = State(0, LEFT)
    for t in ana.transitions:
        for j in range(table.count):
            if t.phi_lo < table.phi(j) < t.phi_hi:
                assert table.action(t.start, t.direction, j) == t.to
    # merged: one run per state and outcome set, not one per grid point
    runs = [t for t in ana.transitions if t.start == s]
    assert len(runs) < 12
    # a one-tilt plan propagates to the table's outcome
    from plancc.formats.planfile import Plan, Step
    from plancc.mechanics.regions import beta_max
    phi = math.radians(100.0)
    plan = Plan(steps=(Step("TILT_CW", phi, -beta_max(phi), 0.5, 0.5),), load_phi=phi,
                load_beta=beta_max(phi), accel=1.0, start=s, goal=State(2, RIGHT), edge_count=5,
                mu_max=0.2, restitution=0.1, fingerprint=0, margin_min_deg=0.0)
    assert propagate(plan, ana, [s])[-1]["states"] == [State(2, RIGHT)]
    # the file form loads; a broken one is a one-line ValueError
    f = tmp_path / "t.json"
    f.write_text(json.dumps(table.as_json()))
    assert load_table(f).as_json() == table.as_json()
    f.write_text("[1, 2")
    with pytest.raises(ValueError, match="not JSON"):
        load_table(f)
    f.write_text(json.dumps({"format": FORMAT}))
    with pytest.raises(ValueError, match="not a calibration table"):
        load_table(f)


def test_cells_along_is_cell_at_everywhere(table):
    for (s, d) in table.cells:
        along = table.cells_along(s, d)
        assert len(along) == table.count
        assert all(along[j] is table.cell_at(s, d, j) for j in range(table.count))


def test_summary_counts_every_grid_point_once(table):
    sm = table.summary()
    assert sm["points"] == sum(table.count for _ in table.cells)
    assert sm["unsampled"] + sm["certain"] + sm["uncertain"] + sm["unusable"] == sm["points"]
    assert sm["certain"] > 0 and sm["unusable"] > 0          # fake_simulate has both
    assert set(sm["failures"]) == {"moving"}
    assert table.certain_share() == sm["certain"] / sm["points"]
    # the grid point of an opening, clamped to the grid
    assert table.index(table.phi(3) + 0.4 * table.step) == 3
    assert table.index(-1.0) == 0 and table.index(10.0) == table.count - 1


def test_outcome_label_names_edges_and_failures():
    names = HOUSE.geometry.edge_names
    assert outcome_label("0:left", names) == State(0, LEFT).label(names)
    assert outcome_label("jammed", names) == "jammed"


# --- the slower speed (Uncertainty.slow_omega) --------------------------------

def tilt_speed(rows) -> float:
    """The peak palm speed (|d beta / dt|) while the cone is at the tilt's opening."""
    phi = rows[:, 1].min()
    at = np.abs(rows[:, 1] - phi) < 1e-9
    v = np.abs(np.diff(rows[:, 2])) / np.diff(rows[:, 0])
    return float(v[at[1:] & at[:-1]].max())


def speed_simulate(geom, rig, rows, start, physics, **kw):
    """geometric_simulate, except that a tilt faster than 0.3 rad/s may
    overshoot (at high friction) one state further: uncertain at the
    calibration speed, certain at the slower one."""
    got = geometric_simulate(geom, rig, rows, start, physics, **kw)
    if got.kind == "rest" and tilt_speed(rows) > 0.3 and physics.mu > 0.15:
        return FakeOutcome("rest", State((got.state.edge + 1) % geom.n, got.state.palm))
    return got


def test_the_slower_speed_is_sampled_where_the_first_is_not_certain():
    unc = small_unc(slow_omega=0.2)
    t = build_table(HOUSE.geometry, RIG, REST, unc, simulate=speed_simulate, jobs=1)
    assert t.slow
    for (s, d) in t.cells:
        base = t.cells_along(s, d)
        slow = t.slow.get((s, d), {})
        # exactly the grid points the calibration speed left uncertain or unusable
        assert set(slow) == {j for j, c in enumerate(base) if c is not None and not c.certain()}
        along = t.slow_cells_along(s, d)
        assert all(along[j] is (slow[j] if j in slow else base[j]) for j in range(t.count))
    sm = t.slow_summary()
    assert sm["points"] == sum(len(v) for v in t.slow.values()) == sm["uncertain"] + sm["unusable"]
    # the overshoot is gone at the slower speed: most uncertain points become certain
    assert sm["uncertain_to_certain"] > sm["uncertain"] / 2
    # its trials are its own (another seed sequence), and it survives JSON and jobs
    # (the calibration speed's seeds are what they were before the slower speed existed)
    assert cell_seed(0, REST[0], CW, 5).entropy == [0, 7919, 0, 0, 0, 5]
    assert cell_seed(0, REST[0], CW, 5, True).entropy != cell_seed(0, REST[0], CW, 5).entropy
    assert trial_physics(unc, REST[0], CW, 5, True) != trial_physics(unc, REST[0], CW, 5)
    back = CalibrationTable.from_json(json.loads(json.dumps(t.as_json())))
    assert back.as_json() == t.as_json() and back.slow_summary() == sm
    t2 = build_table(HOUSE.geometry, RIG, REST, unc, simulate=speed_simulate, jobs=2)
    assert t2.as_json() == t.as_json()
    # without a slower speed nothing changes: no slow cells, the same cache key as before it existed
    t0 = build_table(HOUSE.geometry, RIG, REST, small_unc(), simulate=speed_simulate, jobs=1)
    assert not t0.slow and "slow" not in json.dumps(t0.as_json())
    assert "slow_omega" not in Uncertainty().as_json()
    assert cache_key(HOUSE.geometry, RIG, REST, small_unc()) != cache_key(HOUSE.geometry, RIG, REST, unc)
    assert "slower calibration speed" in Uncertainty(slow_omega=0.6).problem()
    assert "slower calibration speed" in Uncertainty(slow_omega=0.01).problem()


def test_the_slow_trial_tilts_at_the_slower_speed():
    from plancc.plan.trajectory import sample

    unc = Uncertainty(slow_omega=0.2)
    phi = math.radians(90.0)
    fast = trial_plan(phi, State(0, LEFT), unc, RIG)
    slow = trial_plan(phi, State(0, LEFT), unc, RIG, slow=True)
    assert [st.omega for st in fast.steps] == [0.5, 0.5, 0.5]
    assert [st.omega for st in slow.steps] == [0.5, 0.2, 0.5]
    assert tilt_speed(sample(slow, SAMPLE_RATE_HZ)) == pytest.approx(0.2, abs=0.01)
    assert tilt_speed(sample(fast, SAMPLE_RATE_HZ)) == pytest.approx(0.5, abs=0.01)


def test_plans_use_the_slower_speed_where_it_helps():
    """On a stand-in rig where fast tilts overshoot at high friction, the
    slower calibrated speed reaches more goals; its steps run no faster than
    it, replay through its cells, and verify's expectations follow it."""
    from plancc.plan.replay import propagate

    geom = HOUSE.geometry
    rests = Planner(geom, RIG, 0.2, 0.1, PlanOptions(model="robust")).rests
    unc = small_unc(trials=4, slow_omega=0.2)
    with_slow = build_table(geom, RIG, rests, unc, simulate=speed_simulate, jobs=2)
    without = build_table(geom, RIG, rests, replace(unc, slow_omega=0.0), simulate=speed_simulate, jobs=2)
    reached = {}
    for name, table in (("slow", with_slow), ("fast", without)):
        p = Planner(geom, RIG, 0.2, 0.1, PlanOptions(model="calibrated"), calibration=table)
        ana = CalibratedAnalysis(table, p.rests)
        reached[name] = 0
        for goal in p.rests:
            res = p.plan(goal)
            if not res.reachable:
                continue
            reached[name] += 1
            assert replay(table, res.steps, p.rests) == {goal}
            tilts = [st for st in res.plan.steps if st.kind.startswith("TILT")]
            for info, st in zip(res.steps, tilts):
                if info.window.omega is not None:
                    assert name == "slow" and info.omega <= 0.2 + 1e-12 and st.omega <= 0.2 + 1e-12
                else:
                    assert info.omega <= unc.omega + 1e-12
            assert propagate(res.plan, ana, p.rests)[-1]["states"] == [goal]
    assert reached["slow"] > reached["fast"]


def test_the_slower_speed_reuses_the_cached_first_pass(tmp_path, monkeypatch):
    monkeypatch.setenv("PLANCC_CACHE_DIR", str(tmp_path))
    calls = []

    def counting(geom, rig, rows, *a, **k):
        calls.append(tilt_speed(rows) < 0.3)
        return speed_simulate(geom, rig, rows, *a, **k)

    unc = small_unc(coarse_deg=30.0)
    cached_table(HOUSE.geometry, RIG, REST, unc, jobs=1, simulate=counting)
    first = len(calls)
    slow, hit = cached_table(HOUSE.geometry, RIG, REST, replace(unc, slow_omega=0.2), jobs=1,
                                 simulate=counting)
    assert not hit and calls[first:] and all(calls[first:])   # only slower tilts were simulated
    fresh = build_table(HOUSE.geometry, RIG, REST, replace(unc, slow_omega=0.2), simulate=speed_simulate,
                            jobs=1)
    assert slow.as_json() == fresh.as_json()
    with pytest.raises(ValueError, match="other inputs"):
        build_table(HOUSE.geometry, RIG, REST, replace(unc, slow_omega=0.2, seed=4),
                        simulate=speed_simulate, jobs=1, base=fresh)


def test_a_calibrated_plan_moves_as_its_trials():
    """The plan's acceleration, squeeze speed and dwells are its
    calibration's (trial_plan), on a rig faster than the calibration: the
    tilts at the calibration speed at most, the squeezes and releases at the
    squeeze speed, not at the rig's top speed."""
    from dataclasses import replace

    geom = HOUSE.geometry
    rig = replace(RIG, omega_max=3.0)
    unc = small_unc(omega=1.2, accel=6.0, squeeze_omega=0.7, dwell=0.2)
    fast = trial_plan(math.radians(90.0), State(0, LEFT), unc, rig)
    assert [(st.kind[:4], st.omega) for st in fast.steps] == [("SQUE", 0.7), ("TILT", 1.2), ("SQUE", 0.7)]
    assert [st.dwell for st in fast.steps] == [0.1, 0.2, 0.2] and fast.accel == 6.0
    p0 = Planner(geom, rig, 0.2, 0.1, PlanOptions(model="robust"))
    table = build_table(geom, rig, p0.rests, unc, simulate=geometric_simulate, jobs=1)
    p = Planner(geom, rig, 0.2, 0.1, PlanOptions(model="calibrated"), calibration=table)
    plans = [r.plan for r in (p.plan(g) for g in p.rests) if r.reachable]
    assert plans
    for plan in plans:
        assert plan.accel == 6.0
        for st in plan.steps:
            if st.kind.startswith("SQUEEZE"):
                assert st.omega == 0.7 and st.dwell in (0.1, 0.2)
            elif st.kind.startswith("TILT"):
                assert st.omega <= 1.2 + 1e-12 and st.dwell == 0.2
