"""What a failed certification teaches the calibration table (docs/planning.md,
"Certification"): the (state, direction, opening) cells that the failed
trials passed when they left the plan, and a copy of the table in which
those cells also count what was seen there, so that they are no longer
certain and the planner avoids them; and the loading V openings in which
dropped parts failed before they came to rest on a palm, which the planner
does not open a homing plan at again.

A calibrated plan's motion is a squeeze, a tilt and a release
(plancc.planning.build), which is one calibration trial
(plancc.calibration.trials.trial_plan): the state the part was in before the
squeeze, the tilt's direction and opening, and the state after the release
are one cell and one outcome of the table.
"""

from __future__ import annotations

import copy
from typing import NamedTuple

from plancc.calibration.table import CalibrationTable, Cell
from plancc.model.states import State
from plancc.planning.search import start_palm
from plancc.verify.statistics import SUCCESS, first_divergence, trial_class
from plancc.verify.trials import expected_for

TILTS = {"TILT_CW": "cw", "TILT_CCW": "ccw"}
SQUEEZES = ("SQUEEZE_HOLD_LEFT", "SQUEEZE_HOLD_RIGHT")


class Mark(NamedTuple):
    """One outcome seen where the table promised another: from `state`, the
    tilt `direction` at grid point `j` ended in `outcome` (a table outcome
    key: 'EDGE:PALM' by index, or a failure kind). `state` None: a part
    dropped into the loading V (a homing plan's start, which no table cell
    starts from) failed there or in the first tilt, the loading V being the
    opening of that tilt (`loading_avoid`)."""

    state: State | None
    direction: str
    j: int
    outcome: str


def tilt_of_step(kinds, k: int) -> int | None:
    """The index of the tilt whose motion step k belongs to (its squeeze,
    itself, or its release), or None (a MOVE of the loading pose)."""
    if kinds[k] in TILTS:
        return k
    if k + 1 < len(kinds) and kinds[k] in SQUEEZES and kinds[k + 1] in TILTS:
        return k + 1
    if k >= 1 and kinds[k - 1] in TILTS and kinds[k] in SQUEEZES:
        return k - 1
    return None


def _key(x) -> str | None:
    if isinstance(x, State):
        return f"{x.edge}:{x.palm}"
    return x if x in ("fell_off", "jammed", "moving") else None


def failure_marks(plan, setup, params, results, table: CalibrationTable) -> list[Mark]:
    """The Marks of the failed trials: for each, the motion in which it first
    left the plan's expected states, the state it was in before that
    motion's squeeze (its start for the first motion; a drop or a part not
    flat on a palm there is not counted), and what it was after the
    release. Only moves of the part the tilt acts on are marked (it lies on
    the tilt's start palm)."""
    kinds = setup.step_kinds
    first_tilt = next((i for i, k in enumerate(kinds) if k in TILTS), None)
    marks = []
    for p, r in zip(params, results):
        if trial_class(r, setup.goal_set) == SUCCESS:
            continue
        k = first_divergence(r.observed, expected_for(setup, p.start))
        if k is None:
            k = len(kinds) - 1
        t = tilt_of_step(kinds, k)
        if t is None and first_tilt is not None and k < first_tilt:
            t = first_tilt      # the settle at the loading V: the first tilt's opening
        if t is None:
            continue
        first = t - 1 if t >= 1 and kinds[t - 1] in SQUEEZES else t
        before = r.observed[first - 1] if first >= 1 else p.start
        after_i = t + 1 if t + 1 < len(kinds) and kinds[t + 1] in SQUEEZES else t
        after = _key(r.observed[after_i])
        d = TILTS[kinds[t]]
        if t == first_tilt and not isinstance(p.start, State) and not isinstance(before, State):
            # a drop that never came to rest on a palm before the first tilt ended
            marks.append(Mark(None, d, table.index(plan.steps[t].phi), after or "jammed"))
            continue
        if not isinstance(before, State) or after is None or before.palm != start_palm(d):
            continue
        marks.append(Mark(before, d, table.index(plan.steps[t].phi), after))
    return marks


def loading_avoid(marks, table: CalibrationTable) -> frozenset:
    """(direction, phi) of each loading V that dropped parts failed in (the
    marks with no state): the search is not to open a homing plan there
    again (plancc.planning.search.SetSearch.search, `avoid_first`)."""
    return frozenset((m.direction, table.phi(m.j)) for m in marks if m.state is None)


def marked_table(table: CalibrationTable, marks) -> CalibrationTable:
    """A copy of `table` in which each mark's cell also counts its outcome
    once (a cell that was only interpolated becomes a sampled one, with its
    neighbour's counts). The original is not changed."""
    out = copy.copy(table)
    out.cells = {k: dict(v) for k, v in table.cells.items()}
    for m in marks:
        if m.state is None:
            continue    # a loading V: no cell (loading_avoid)
        got = out.cells.setdefault((m.state, m.direction), {})
        base = got.get(m.j) or table.cell_at(m.state, m.direction, m.j)
        counts = dict(base.counts) if base is not None else {}
        counts[m.outcome] = counts.get(m.outcome, 0) + 1
        got[m.j] = Cell(table.phi(m.j), counts)
    return out


def marks_json(marks) -> list:
    return [[None if m.state is None else m.state.edge, None if m.state is None else m.state.palm,
             m.direction, m.j, m.outcome] for m in marks]


def marks_from_json(rows) -> list[Mark]:
    return [Mark(None if e is None else State(int(e), str(p)), str(d), int(j), str(o)) for e, p, d, j, o in rows]
