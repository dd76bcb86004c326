#!/usr/bin/env python3
"""Re-simulate every tilt of a calibrated homing plan with more trials than
its calibration used, and show per step and moving state what the table saw
at the chosen opening against what the check sees (docs/results.md).

    .venv/bin/python tools/check_steps.py parts/house.json e:left [--trials 60] [--seed 99] [--jobs 2]

The plan is compiled with the calibrated model's defaults (the cached table:
`plancc compile` builds it first if needed). The check trials are a Latin
hypercube over the same uncertainty as the calibration's, from another seed,
through the same single-tilt simulation (plancc.calibration: a squeeze from
a cone 20 deg wider, then the tilt, the start palm level). Exit 0; 2 on bad
arguments.
"""

from __future__ import annotations

import argparse
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "compiler"))

from plancc import calibration as cal  # noqa: E402
from plancc.cli_compile import default_mu_floor  # noqa: E402
from plancc.homing import start_palm  # noqa: E402
from plancc.partfile import load_part, parse_state  # noqa: E402
from plancc.planner import Planner, PlanOptions  # noqa: E402
from plancc.rig import THESIS_RIG  # noqa: E402
from plancc.transitions import rest_states  # noqa: E402


def show(counts: dict, names) -> str:
    def label(k: str) -> str:
        if k in cal.FAILURES:
            return k
        s = cal.key_state(k)
        return s.label(names)

    return ", ".join(f"{label(k)} {v}" for k, v in sorted(counts.items(), key=lambda kv: -kv[1]))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("part")
    ap.add_argument("goal", metavar="EDGE:PALM")
    ap.add_argument("--trials", type=int, default=60)
    ap.add_argument("--seed", type=int, default=99)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    if args.trials < 1 or args.jobs < 1:
        ap.error("--trials and --jobs must be at least 1")
    try:
        part = load_part(args.part)
    except Exception as exc:  # noqa: BLE001 - one line, whatever the part file's problem
        print(f"check_steps: {exc}", file=sys.stderr)
        return 2
    geom = part.geometry
    rig = THESIS_RIG.in_units(part.units)
    mu_max = part.mu_max if getattr(part, "mu_max", None) is not None else 0.2
    try:
        goal = parse_state(geom, args.goal, "argument", "goal")
    except Exception as exc:  # noqa: BLE001 - a PartError with its one-line message
        print(f"check_steps: {exc}", file=sys.stderr)
        return 2
    unc = cal.Uncertainty(mu=(default_mu_floor(5.0, mu_max), mu_max))
    rests = rest_states(geom)
    table, _ = cal.cached_table(geom, rig, rests, unc, jobs=args.jobs)
    planner = Planner(geom, rig, mu_max, 0.1, PlanOptions(model="calibrated", settle=2.0), calibration=table)
    res = planner.plan(goal)
    if not res.reachable:
        print(f"check_steps: {args.goal}: no plan ({res.reason})", file=sys.stderr)
        return 2
    names = geom.edge_names
    check = replace(unc, trials=args.trials, seed=args.seed)
    tasks, where = [], []
    for k, st in enumerate(res.steps, 1):
        w = st.window
        j = int(round((w.phi - table.phi_lo) / table.step))
        for s in sorted(st.before):
            if s.palm == start_palm(w.direction):
                tasks.append((s, w.direction, j, table.phi(j)))
                where.append((k, w, s, j))
    with ProcessPoolExecutor(args.jobs, initializer=cal._init_worker,
                             initargs=(geom, rig, check, _sim())) as pool:
        results = list(pool.map(cal._run_cell, tasks, chunksize=1))
    bad = 0
    print(f"{part.name} to {goal.label(names)}: {len(res.steps)} tilts; check: {args.trials} trials "
          f"per moving state at the chosen opening (seed {args.seed}; the table: {unc.trials}, seed {unc.seed})")
    for (k, w, s, j), (_, _, _, counts) in zip(where, results):
        c = table.cell_at(s, w.direction, j)
        top = max(counts.values())
        ok = top == sum(counts.values()) and not any(x in cal.FAILURES for x in counts)
        bad += not ok
        print(f"  tilt {k:2d} {w.direction:3s} phi {math.degrees(w.phi):6.2f} margin {w.margin_deg:4.1f}  "
              f"{s.label(names):8s} table: {show(c.counts, names):28s} check: {show(counts, names)}"
              + ("" if ok else "   <-"))
    print(f"{bad} of {len(where)} checked (step, state) pairs saw more than one outcome or a failure")
    return 0


def _sim():
    from plancc.sim import simulate

    return simulate


if __name__ == "__main__":
    sys.exit(main())
