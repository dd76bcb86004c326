"""What a failed certification marks in the calibration table
(plancc.certification.marks), on hand-made tables and trials."""

from __future__ import annotations

from types import SimpleNamespace

from plancc.calibration.table import CalibrationTable, Cell
from plancc.calibration.uncertainty import Uncertainty
from plancc.certification.marks import (Mark, failure_marks, loading_avoid, marked_table, marks_from_json,
                                        marks_json, tilt_of_step)
from plancc.formats.planfile import Step
from plancc.model.states import State
from plancc.plan.replay import UNMODELLED
from plancc.sim import Drop
from plancc.verify.trials import TrialParams, TrialResult

A_L, B_R, C_L, D_R = State(0, "left"), State(1, "right"), State(2, "left"), State(3, "right")


def table():
    t = CalibrationTable(phi_lo=0.5, step=0.1, count=10, uncertainty=Uncertainty())
    t.cells[(A_L, "cw")] = {0: Cell(0.5, {"1:right": 12}), 4: Cell(0.9, {"1:right": 12})}
    return t


def test_marking_a_cell_makes_it_uncertain_and_leaves_the_original():
    t = table()
    assert t.action(A_L, "cw", 2) == frozenset([B_R])          # interpolated, certain
    m = marked_table(t, [Mark(A_L, "cw", 2, "3:right")])
    assert m.action(A_L, "cw", 2) == frozenset([B_R, D_R])     # both outcomes now
    assert t.action(A_L, "cw", 2) == frozenset([B_R]) and 2 not in t.cells[(A_L, "cw")]
    m2 = marked_table(t, [Mark(A_L, "cw", 4, "jammed")])
    assert m2.action(A_L, "cw", 4) is None                      # a failure seen: unusable
    assert m2.cells[(A_L, "cw")][4].counts == {"1:right": 12, "jammed": 1}
    assert t.cells[(A_L, "cw")][4].counts == {"1:right": 12}


KINDS = ("MOVE", "SQUEEZE_HOLD_LEFT", "TILT_CW", "SQUEEZE_HOLD_RIGHT",
         "SQUEEZE_HOLD_RIGHT", "TILT_CCW", "SQUEEZE_HOLD_LEFT")


def test_tilt_of_step():
    assert [tilt_of_step(KINDS, k) for k in range(len(KINDS))] == [None, 2, 2, 2, 5, 5, 5]


def plan_and_setup():
    steps = tuple(Step(k, 0.9 if i < 4 else 0.7, 0.0, 0.5, 0.1) for i, k in enumerate(KINDS))
    plan = SimpleNamespace(steps=steps)
    any_ = frozenset([UNMODELLED])   # the loading pose, and a tilt judged after its release
    expected = {A_L: (any_, frozenset([A_L]), any_, frozenset([B_R]), frozenset([B_R]), any_,
                      frozenset([C_L]))}
    setup = SimpleNamespace(step_kinds=KINDS, goal_set=frozenset([C_L]), expected=expected)
    return plan, setup


def trial(i, observed, state):
    p = TrialParams(i, A_L, 0.5, 0.15, 0.1, (0.0, 0.0), 0)
    r = TrialResult(i, "rest" if state else "fell_off", state, 1.0, observed)
    return p, r


def test_failure_marks_name_the_motion_the_trial_left_the_plan_in():
    plan, setup = plan_and_setup()
    ok = trial(0, (A_L, A_L, A_L, B_R, B_R, B_R, C_L), C_L)
    # left the plan in the first motion: from a:left (its start) the cw tilt at 0.9 ended in d:right
    bad1 = trial(1, (A_L, A_L, A_L, D_R, D_R, D_R, D_R), D_R)
    # left it in the second motion's release: from b:right the ccw tilt at 0.7 fell off
    bad2 = trial(2, (A_L, A_L, A_L, B_R, B_R, B_R, "fell_off"), None)
    t = table()
    marks = failure_marks(plan, setup, [p for p, _ in (ok, bad1, bad2)], [r for _, r in (ok, bad1, bad2)], t)
    assert marks == [Mark(A_L, "cw", 4, "3:right"), Mark(B_R, "ccw", 2, "fell_off")]
    assert marks_from_json(marks_json(marks)) == marks


def test_a_drop_that_fails_in_the_loading_v_marks_the_loading_opening():
    """A dropped part jammed from the settle on, or one that never lay flat
    before the first tilt ended, is a mark of the loading V (no state), which
    marks no cell; a drop that came to rest on a palm marks its cell."""
    plan, setup = plan_and_setup()
    drop = Drop(0.5, 1.0, 0.5)

    def dropped(i, observed, state):
        p, r = trial(i, observed, state)
        return p._replace(start=drop) if hasattr(p, "_replace") else TrialParams(
            p.index, drop, p.start_pos, p.mu, p.restitution, p.calib_error, p.seed), r

    jam = dropped(4, ("jammed", "jammed", "jammed", "jammed", "jammed", "jammed", "jammed"), None)
    flat = dropped(5, (A_L, A_L, A_L, D_R, D_R, D_R, D_R), D_R)
    t = table()
    marks = failure_marks(plan, setup, [jam[0], flat[0]], [jam[1], flat[1]], t)
    assert marks == [Mark(None, "cw", 4, "jammed"), Mark(A_L, "cw", 4, "3:right")]
    assert marks_from_json(marks_json(marks)) == marks
    assert loading_avoid(marks, t) == {("cw", t.phi(4))}
    m = marked_table(t, marks[:1])
    assert m.cells == t.cells


def test_the_search_opens_no_plan_at_an_avoided_loading_v():
    """SetSearch.search(avoid_first=...): no plan starts with a window of
    that direction holding that opening; others may."""
    import math

    from plancc.mechanics.transitions import Motion
    from plancc.planning.search import SetSearch, middle_opening

    a, b = State(0, "left"), State(1, "right")
    deg = math.radians
    # cw tilts: both 30..60 and 90..120 deg take a:left to b:right
    motions = [Motion("cw", deg(30), deg(60), {a: frozenset([b])}),
               Motion("cw", deg(60), deg(90), {}),
               Motion("cw", deg(90), deg(120), {a: frozenset([b])})]
    s = SetSearch([a, b], motions, middle_opening, deg(30))
    first = s.search(frozenset([a, b]), frozenset([b]))
    assert len(first) == 1
    avoid = {("cw", first[0].window.phi)}
    other = s.search(frozenset([a, b]), frozenset([b]), avoid_first=avoid)
    assert len(other) == 1 and not (other[0].window.phi_lo <= first[0].window.phi <= other[0].window.phi_hi)
    # a ccw loading V is not avoided by a cw mark; avoiding both windows leaves no plan
    both = avoid | {("cw", other[0].window.phi)}
    assert s.search(frozenset([a, b]), frozenset([b]), avoid_first=both) is None
    assert s.search(frozenset([a, b]), frozenset([b]), avoid_first={("ccw", first[0].window.phi)}) == first


def test_a_part_on_the_other_palm_is_not_marked():
    plan, setup = plan_and_setup()
    # before the cw tilt the part already lay on the right palm: the tilt does not move it
    p, r = trial(3, (B_R, B_R, B_R, D_R, D_R, D_R, D_R), D_R)
    assert failure_marks(plan, setup, [p], [r], table()) == []
    # the same trial from a:left is marked
    p, r = trial(3, (A_L, A_L, A_L, D_R, D_R, D_R, D_R), D_R)
    assert failure_marks(plan, setup, [p], [r], table()) == [Mark(A_L, "cw", 4, "3:right")]


# ---------------------------------------------------------------- the loop (certify_goal), scripted

def test_certify_goal_plans_again_on_the_marked_table(monkeypatch):
    """Round 1 is not certified and marks the first motion's cell of the
    plan; the goal is planned again on a table with that cell marked, and
    round 2's plan, certified, is the answer."""
    from pathlib import Path

    from plancc import api
    from plancc.certification import run
    from plancc.verify.certify import certificate

    root = Path(__file__).resolve().parents[2]
    part, rig, mu_max = api.load_inputs(root / "parts/rectangle-3x2.json")
    unc = api.make_uncertainty(mu_max, calib_error_deg=2.0, trials=3, coarse_deg=20.0, fine_deg=5.0)
    planner = api.make_planner(part, rig, mu_max, "calibrated", uncertainty=unc, jobs=1, use_cache=False)
    res = next(r for r in (planner.plan(g) for g in planner.rests) if r.reachable)
    first = res.steps[0]
    s0 = min(x for x in first.before if x.palm == ("left" if first.window.direction == "cw" else "right"))
    mark = Mark(s0, first.window.direction, planner.calibration.index(first.window.phi), "fell_off")
    seen = []

    def fake(part_, rig_, pl, r, backend, **kw):
        seen.append((pl, r))
        ok = len(seen) > 1
        c = certificate(400 if ok else 90, 400 if ok else 100, mu=(0.1, 0.2), restitution=(0, 0.3),
                        calib_error_deg=2.0, starts="both", engine="fake", seed=0)
        return c, ([] if ok else [mark]), False

    monkeypatch.setattr(run, "certify_result", fake)
    final_planner, rounds = run.certify_goal(part, rig, planner, res, backend=None)
    assert len(rounds) == 2 and not rounds[0].certificate.certified and rounds[1].certificate.certified
    assert rounds[0].result is res and rounds[0].marks == [mark]
    # round 2 planned on a table with the mark, the original table untouched
    assert final_planner is seen[1][0] and final_planner is not planner
    cell = final_planner.calibration.cells[(s0, mark.direction)][mark.j]
    assert cell.counts.get("fell_off") == 1 and final_planner.calibration.action(s0, mark.direction, mark.j) is None
    assert planner.calibration.action(s0, mark.direction, mark.j) is not None
    new = rounds[1].result
    assert new.reachable and new.goal == res.goal
    # the new plan does not make the marked motion from s0 at that opening
    for st in new.steps:
        w = st.window
        if s0 in st.before and w.direction == mark.direction:
            assert final_planner.calibration.index(w.phi) != mark.j
