"""What a failed certification marks in the calibration table
(plancc.certification.marks), on hand-made tables and trials."""

from __future__ import annotations

from types import SimpleNamespace

from plancc.calibration.table import CalibrationTable, Cell
from plancc.calibration.uncertainty import Uncertainty
from plancc.certification.marks import (Mark, failure_marks, marked_table, marks_from_json, marks_json,
                                        tilt_of_step)
from plancc.formats.planfile import Step
from plancc.model.states import State
from plancc.plan.replay import UNMODELLED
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


def test_a_part_on_the_other_palm_is_not_marked():
    plan, setup = plan_and_setup()
    # before the cw tilt the part already lay on the right palm: the tilt does not move it
    p, r = trial(3, (B_R, B_R, B_R, D_R, D_R, D_R, D_R), D_R)
    assert failure_marks(plan, setup, [p], [r], table()) == []
    # the same trial from a:left is marked
    p, r = trial(3, (A_L, A_L, A_L, D_R, D_R, D_R, D_R), D_R)
    assert failure_marks(plan, setup, [p], [r], table()) == [Mark(A_L, "cw", 4, "3:right")]
