#!/usr/bin/env python3
"""Re-simulate every tilt of a calibrated homing plan with more trials than
its calibration used, and show per step and moving state what the table saw
at the chosen opening against what the check sees (docs/results.md).

    .venv/bin/python tools/check_steps.py parts/house.json e:left [--trials 60] [--seed 99]
        [plancc compile options, e.g. --jobs 2 --calib-error 3]

The plan is the one `plancc compile PART --goal GOAL [options]` makes (its
cached table: built first if needed). The check trials are a Latin
hypercube over the same uncertainty as the calibration's, from another seed,
through the same trial (plancc.calibration.trials.trial_plan: the start palm level,
a squeeze from a cone 20 deg wider, the tilt, the release). Exit 0; 2 on bad
arguments.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace

from plancc import api
from plancc.calibration.build import run_cells
from plancc.calibration.trials import FAILURES, outcome_label
from plancc.cli.compile import add_compile_parser, planner_of
from plancc.errors import PlanccError
from plancc.planning.search import start_palm


def show(counts: dict, names) -> str:
    return ", ".join(f"{outcome_label(k, names)} {v}"
                     for k, v in sorted(counts.items(), key=lambda kv: -kv[1]))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 epilog="Any other option is a `plancc compile` option (the same plan).")
    ap.add_argument("part")
    ap.add_argument("goal", metavar="EDGE:PALM")
    ap.add_argument("--trials", type=int, default=60)
    ap.add_argument("--seed", type=int, default=99)
    args, rest = ap.parse_known_args()
    if args.trials < 1:
        ap.error("--trials must be at least 1")
    sub = argparse.ArgumentParser(prog="check_steps").add_subparsers(dest="cmd")
    compile_args = add_compile_parser(sub).parse_args([args.part, "--goal", args.goal] + rest)
    try:
        # the plan `plancc compile` makes, on its calibration table
        part, planner = planner_of(compile_args)
        goal = api.parse_state(part, args.goal, "--goal")
    except PlanccError as exc:
        print(f"check_steps: {exc}", file=sys.stderr)
        return 2
    if planner.calibration is None:
        print("check_steps: only a calibrated plan can be checked (--model calibrated)", file=sys.stderr)
        return 2
    geom, rig, table = part.geometry, planner.rig, planner.calibration
    unc = table.uncertainty
    res = planner.plan(goal)
    if not res.reachable:
        print(f"check_steps: {args.goal}: no plan ({res.reason})", file=sys.stderr)
        return 2
    names = geom.edge_names
    check = replace(unc, trials=args.trials, seed=args.seed)
    tasks, where = [], []
    for k, st in enumerate(res.steps, 1):
        w = st.window
        j = table.index(w.phi)
        for s in sorted(st.before):
            if s.palm == start_palm(w.direction):
                tasks.append((s, w.direction, j, table.phi(j), False))
                where.append((k, w, s, j))
    results = run_cells(geom, rig, check, tasks, jobs=compile_args.jobs)
    bad = 0
    print(f"{part.name} to {goal.label(names)}: {len(res.steps)} tilts; check: {args.trials} trials "
          f"per moving state at the chosen opening (seed {args.seed}; the table: {unc.trials}, seed {unc.seed})")
    for (k, w, s, j), (_, _, _, _, counts) in zip(where, results):
        c = table.cell_at(s, w.direction, j)
        ok = len(counts) == 1 and next(iter(counts)) not in FAILURES
        bad += not ok
        print(f"  tilt {k:2d} {w.direction:3s} phi {math.degrees(w.phi):6.2f} margin {w.margin_deg:4.1f}  "
              f"{s.label(names):8s} table: {show(c.counts, names):28s} check: {show(counts, names)}"
              + ("" if ok else "   <-"))
    print(f"{bad} of {len(where)} checked (step, state) pairs saw more than one outcome or a failure")
    return 0


if __name__ == "__main__":
    sys.exit(main())
