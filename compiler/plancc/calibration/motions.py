"""A calibration table as the planner and `plancc verify` use it: motions for
the set search, and the expected outcomes of a calibrated plan's tilts."""

from __future__ import annotations

import math
from typing import Iterable, NamedTuple

from plancc.calibration.table import CalibrationTable
from plancc.mechanics.transitions import Motion
from plancc.model.states import CCW, CW, State, tilt_direction_from


def calibrated_motions(table: CalibrationTable, rests: Iterable[State]) -> list[Motion]:
    """Motions for plancc.planning.search.SetSearch: per direction, the grid point j
    stands for openings (phi_j - step/2, phi_j + step/2); consecutive points
    with the same action on every state are one motion. A state missing from a
    motion's action cannot make it (a failure was seen there). With a slower
    speed in the table, its motions follow (Motion.omega = that speed), from
    `CalibrationTable.slow_cells_along`."""
    rests = sorted(rests)
    motions = []
    speeds = [(None, table.cells_along)]
    if table.slow:
        speeds.append((table.uncertainty.slow_omega, table.slow_cells_along))
    for omega, along_of in speeds:
        for d in (CW, CCW):
            states = [s for s in rests if tilt_direction_from(s.palm) == d and (s, d) in table.cells]
            if not states:
                continue
            along = {s: [None if c is None else c.action() for c in along_of(s, d)] for s in states}
            prev = None
            start_j = 0
            for j in range(table.count + 1):
                act = None
                if j < table.count:
                    act = {s: along[s][j] for s in states if along[s][j] is not None}
                if j == table.count or act != prev:
                    if prev:
                        lo = max(table.phi(start_j) - table.step / 2, table.phi_lo)
                        hi = min(table.phi(j - 1) + table.step / 2, math.pi)
                        motions.append(Motion(d, lo, hi, prev, omega))
                    prev, start_j = act, j
    return motions


class CalibratedTransition(NamedTuple):
    """A run of openings with one calibrated outcome set for one state (the
    fields plancc.plan.replay.propagate reads of a plancc.mechanics.transitions.Transition)."""

    start: State
    direction: str
    phi_lo: float
    phi_hi: float
    to: frozenset


class CalibratedAnalysis:
    """The expected outcomes of a calibration table in the shape plancc.plan.replay
    propagates (`.transitions`, and `transitions_at(omega)` for a tilt at a
    given palm speed): what `plancc verify --calibration` compares a
    calibrated plan's trials with."""

    def __init__(self, table: "CalibrationTable", rests: Iterable[State]):
        self.slow_omega = table.uncertainty.slow_omega if table.slow else 0.0
        self.transitions, self.slow_transitions = [], []
        for m in calibrated_motions(table, rests):
            runs = self.transitions if m.omega is None else self.slow_transitions
            for s, outs in m.action.items():
                t = runs[-1] if runs else None
                if t is not None and t.start == s and t.direction == m.direction \
                        and t.to == outs and abs(t.phi_hi - m.phi_lo) < 1e-12:
                    runs[-1] = t._replace(phi_hi=m.phi_hi)
                else:
                    runs.append(CalibratedTransition(s, m.direction, m.phi_lo, m.phi_hi, outs))

    def transitions_at(self, omega: float) -> list:
        """The runs that hold for a tilt at palm speed omega: the slower
        speed's at or below it (to the plan file's 1e-3 rad/s), else the
        calibration speed's."""
        if self.slow_omega and omega <= self.slow_omega + 0.5e-3 + 1e-9:
            return self.slow_transitions
        return self.transitions
