"""Building a calibration table: the adaptive sampling of the openings, its
work spread over one process pool (docs/calibration.md, "Sampling")."""

from __future__ import annotations

import os
from dataclasses import replace
from typing import Callable, Iterable

from plancc.calibration.table import CalibrationTable, Cell, grid
from plancc.calibration.trials import CellContext, run_cell
from plancc.calibration.uncertainty import Uncertainty
from plancc.model.rig import Rig
from plancc.model.states import State, tilt_direction_from
from plancc.sim.pool import trial_pool

# progress(done, total, phase): openings done of this phase's total (a
# phase's total never changes: the adaptive refinement is one phase per round)
Progress = Callable[[int, int, str], None]


def cell_signature(cell: Cell):
    a = cell.action()
    return ("x",) if a is None else (tuple(sorted(a)), cell.certain())


def _to_refine(cells: dict) -> list[int]:
    """Grid points half-way between sampled neighbours whose results differ
    or are uncertain."""
    js = sorted(cells)
    out = []
    for a, b in zip(js, js[1:]):
        if b - a > 1 and (cell_signature(cells[a]) != cell_signature(cells[b]) or not cells[a].certain()):
            out.append((a + b) // 2)
    return out


def slow_tasks(table: CalibrationTable) -> list:
    """The slower speed's work: every grid point the first speed left uncertain or unusable."""
    return [(s, d, j, table.phi(j), True) for (s, d) in sorted(table.cells)
            for j, c in enumerate(table.cells_along(s, d)) if c is not None and not c.certain()]


def build_table(geom, rig: Rig, rests: Iterable[State], unc: Uncertainty, *,
                simulate: Callable | None = None, jobs: int | None = None,
                progress: Progress | None = None, base: CalibrationTable | None = None,
                scheduler=None) -> CalibrationTable:
    """Calibrate every rest state's tilt (adaptive sampling, see the module text),
    on `jobs` local processes, or on the Dask cluster at `scheduler`
    (plancc.sim.pool.DaskPool): the same table either way.

    `base`: a table of the same inputs without the slower speed; its cells
    are taken as they are (they are what this build would sample) and only
    the slower speed is sampled."""
    if simulate is None:
        from plancc.sim import simulate
    why = unc.problem()
    if why:
        raise ValueError(why)
    lo, step, count = grid(rig, unc)
    table = CalibrationTable(lo, step, count, unc)
    rests = sorted(rests)
    if base is not None:
        if (replace(base.uncertainty, slow_omega=unc.slow_omega) != unc or base.slow
                or (base.phi_lo, base.step, base.count) != (lo, step, count)
                or sorted(base.cells) != [(s, tilt_direction_from(s.palm)) for s in rests]):
            raise ValueError("the base table was built for other inputs")
        table.cells = {k: dict(v) for k, v in base.cells.items()}
        table.simulations = base.simulations
    ratio = max(1, int(round(unc.coarse_deg / unc.fine_deg)))
    first = sorted(set(range(0, count, ratio)) | {count - 1})
    todo = []
    for s in rests if base is None else []:
        d = tilt_direction_from(s.palm)
        table.cells[(s, d)] = {}
        todo += [(s, d, j, table.phi(j), False) for j in first]
    jobs = max(1, jobs or os.cpu_count() or 1)
    slow_done = not unc.slow_omega
    phase = "coarse grid"
    rounds = 0
    if not todo and not slow_done:
        todo, slow_done, phase = slow_tasks(table), True, "slower speed"
    with trial_pool(run_cell, CellContext(geom, rig, unc, simulate), jobs, scheduler) as pool:
        while todo:
            total = len(todo)
            for done, (s, d, j, slow, counts) in enumerate(pool.map(todo), 1):
                (table.slow.setdefault((s, d), {}) if slow else table.cells[(s, d)])[j] = \
                    Cell(table.phi(j), counts)
                table.simulations += sum(counts.values())
                if progress:
                    progress(done, total, phase)
            todo = [(s, d, j, table.phi(j), False) for (s, d), cells in sorted(table.cells.items())
                    for j in _to_refine(cells)]
            rounds += 1
            phase = f"refining {rounds}"
            if not todo and not slow_done:
                todo, slow_done, phase = slow_tasks(table), True, "slower speed"
    return table


def run_cells(geom, rig: Rig, unc: Uncertainty, tasks: Iterable, *, jobs: int | None = None,
              simulate: Callable | None = None, scheduler=None) -> list:
    """The trials of the given cells (tasks (state, direction, j, phi, slow)),
    outside any table: run_cell's results in task order."""
    if simulate is None:
        from plancc.sim import simulate
    with trial_pool(run_cell, CellContext(geom, rig, unc, simulate), jobs, scheduler) as pool:
        return list(pool.map(list(tasks)))
