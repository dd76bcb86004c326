#!/usr/bin/env python3
"""How many solver iterations the trial needs (docs/simulation.md, "Solver
iterations"): the calibration's own cells (squeeze, tilt, release; the
trials of plancc.calibration.trials at the default uncertainty) for every
rest state of a part at openings every --step degrees, run by the native
engine at each iteration count of --iterations, one core, CPU time of this
process. Each count is compared with the first (the reference): per trial,
the same outcome; per cell, the distance of the outcome shares (half the sum
of their absolute differences) and whether the cell is "certain" (all its
trials one outcome) in both with the same outcome.

    .venv/bin/python tools/bench/iterations_study.py [--part parts/house.json]
        [--iterations 40,20,10] [--step 4] [--json OUT]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from collections import Counter
from pathlib import Path

from plancc.api import load_part_and_rig, make_uncertainty
from plancc.errors import PlanccError
from plancc.calibration.trials import SAMPLE_RATE_HZ, outcome_key, trial_physics, trial_plan
from plancc.mechanics.transitions import rest_states
from plancc.model.states import tilt_direction_from
from plancc.plan.trajectory import sample
from plancc.sim import native

ROOT = Path(__file__).resolve().parents[2]


def cells(geom, rig, step_deg):
    unc = make_uncertainty(0.2)
    out = []
    for s in sorted(rest_states(geom)):
        d = tilt_direction_from(s.palm)
        for j, deg in enumerate(range(30, 171, int(step_deg))):
            phi = math.radians(deg)
            out.append(((s, deg), sample(trial_plan(phi, s, unc, rig), SAMPLE_RATE_HZ),
                        [(s, p) for p in trial_physics(unc, s, d, j)]))
    return out


def run(geom, rig, work, iterations):
    keys = {}
    steps = 0
    c0 = time.process_time()
    for name, rows, trials in work:
        trials = [(s, dataclasses.replace(p, iterations=iterations)) for s, p in trials]
        outs = native.simulate.batch(geom, rig, rows, trials)
        ks = []
        for o in outs:
            ks.append("no_fit" if isinstance(o, ValueError) else outcome_key(o))
        keys[name] = ks
    return time.process_time() - c0, keys


def tv(a, b):
    ca, cb = Counter(a), Counter(b)
    return 0.5 * sum(abs(ca[k] - cb[k]) for k in set(ca) | set(cb)) / len(a)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", default=str(ROOT / "parts/house.json"))
    ap.add_argument("--iterations", default="40,20,10")
    ap.add_argument("--step", type=int, default=4)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    if not native.available():
        print(f"iterations_study: the native engine is not built ({native.MISSING})", file=sys.stderr)
        return 2
    try:
        part, rig = load_part_and_rig(Path(a.part))
    except PlanccError as e:
        print(f"iterations_study: {e}", file=sys.stderr)
        return 2
    geom = part.geometry
    work = cells(geom, rig, a.step)
    counts = [int(x) for x in a.iterations.split(",")]
    n = sum(len(t) for _, _, t in work)
    print(f"{Path(a.part).name}: {len(work)} cells, {n} trials per iteration count", flush=True)
    results = {}
    for it in counts:
        cpu, keys = run(geom, rig, work, it)
        results[it] = (cpu, keys)
        print(f"  {it} iterations: {cpu:.1f} s CPU, {n / cpu:.1f} trials/s", flush=True)
    ref_cpu, ref = results[counts[0]]
    print(f"| iterations | trials/s | vs {counts[0]} | trials alike | cells with distance > 0 | "
          f"largest distance | certain cells alike | certain in one only |")
    print("|---|---|---|---|---|---|---|---|")
    rows = []
    for it in counts:
        cpu, keys = results[it]
        same = sum(x == y for c in ref for x, y in zip(ref[c], keys[c]))
        dists = {c: tv(ref[c], keys[c]) for c in ref}
        moved = sum(d > 0 for d in dists.values())
        cert_ref = {c for c in ref if len(set(ref[c])) == 1}
        cert_it = {c for c in keys if len(set(keys[c])) == 1}
        both = sum(ref[c][0] == keys[c][0] for c in cert_ref & cert_it)
        one = len(cert_ref ^ cert_it) + sum(ref[c][0] != keys[c][0] for c in cert_ref & cert_it)
        print(f"| {it} | {n / cpu:.1f} | {ref_cpu / cpu:.2f}x | {same}/{n} ({same / n:.1%}) | {moved}/{len(ref)} | "
              f"{max(dists.values()):.2f} | {both} | {one} |")
        rows.append({"iterations": it, "cpu_s": cpu, "same": same, "trials": n, "moved_cells": moved,
                     "max_distance": max(dists.values()), "certain_alike": both, "certain_one_only": one})
    if a.json:
        Path(a.json).write_text(json.dumps({"rows": rows, "cells": {
            f"{c[0].label(geom.edge_names)} {c[1]}": {str(it): results[it][1][c] for it in counts}
            for c in ref}}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
