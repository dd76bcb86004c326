#!/usr/bin/env python3
"""Benchmark of plan compilation (docs/performance.md): `--all-goals` compute
time (in-process, no interpreter start-up) and plan sizes, for the house and
the 24-gon offset disc, in both planning models; best of several runs.

    .venv/bin/python tools/bench/plan_bench.py [--repeat 3]
"""

import argparse
import time
from pathlib import Path

from plancc.formats.partfile import load_part
from plancc.formats.planfile import encode_plan
from plancc.planning.planner import Planner, PlanOptions
from plancc.model.rig import THESIS_RIG

ROOT = Path(__file__).resolve().parents[2]


def all_goals(part, opts):
    p = Planner(part.geometry, THESIS_RIG.in_units(part.units), part.mu_max or 0.2,
                part.restitution if part.restitution is not None else 0.1, opts)
    return [p.plan(g) for g in p.rests]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print("| part | hull edges | model | goals reached | best (ms) | plan sizes (bytes) |")
    print("|---|---|---|---|---|---|")
    for f in ("house", "disc-offset"):
        part = load_part(ROOT / f"parts/{f}.json")
        for model, opts in (("thesis", PlanOptions.thesis()), ("robust", PlanOptions())):
            best = float("inf")
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                res = all_goals(part, opts)
                best = min(best, time.perf_counter() - t0)
            sizes = sorted(len(encode_plan(r.plan)) for r in res if r.reachable)
            print(f"| {part.name} | {part.geometry.n} | {model} | {sum(r.reachable for r in res)}/{len(res)} "
                  f"| {best * 1e3:.0f} | {', '.join(map(str, sizes)) or '-'} |", flush=True)


if __name__ == "__main__":
    main()
