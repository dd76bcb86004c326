#!/usr/bin/env python3
"""Benchmark of `plancc analyze` compute time (docs/performance.md).

Times analyze() + the JSON report in-process (no interpreter start-up) for
the house and for polygons of 4, 16, 64 and 256 hull vertices (a regular
N-gon with an off-centre CG, the worst case: every edge stable), best of
several runs; then the start-up of the `plancc` command by itself.

    .venv/bin/python tools/bench/analyze_bench.py [--repeat 7]
"""

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time

import numpy as np

from plancc.mechanics.analysis import analysis_json, analyze
from plancc.model.geometry import part_geometry
from plancc.model.rig import THESIS_RIG


def polygon(n):
    t = 2 * math.pi * np.arange(n) / n
    return part_geometry(np.c_[np.cos(t), np.sin(t)] * 3.0, center_of_mass=[0.05, 0.02])


def house():
    return part_geometry(np.array([(-2, 0), (2, 0), (2, 4), (0, 6), (-2, 4)], float))


def time_analyze(geom, repeat, model):
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        a = analyze(geom, THESIS_RIG, 0.2, model=model)
        json.dumps(analysis_json(a, "bench", "cm", "-"))
        runs.append(time.perf_counter() - t0)
    return min(runs), statistics.median(runs), a


def time_command(args, repeat):
    exe = os.path.join(os.path.dirname(sys.executable), "plancc")
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run([exe, *args], check=True, capture_output=True)
        runs.append(time.perf_counter() - t0)
    return min(runs)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--max-quasistatic", type=int, default=64,
                    help="largest N-gon to time with the quasistatic model (the 256-gon takes over 20 min)")
    args = ap.parse_args()
    print(f"# {platform.processor() or platform.machine()}, Python {platform.python_version()}, "
          f"numpy {np.__version__}, {os.cpu_count()} cores")
    print("| model | part | hull vertices | transitions | best (ms) | median (ms) |")
    print("|---|---|---|---|---|---|")
    cases = [("house", house())] + [(f"{n}-gon, offset CG", polygon(n)) for n in (4, 16, 64, 256)]
    for model in ("lemma9", "quasistatic"):
        for name, g in cases:
            if model == "quasistatic" and g.n > args.max_quasistatic:
                print(f"| {model} | {name} | {g.n} | - | not run (--max-quasistatic {args.max_quasistatic}) | |")
                continue
            repeat = args.repeat if model == "lemma9" or g.n <= 16 else 1
            best, med, a = time_analyze(g, repeat, model)
            print(f"| {model} | {name} | {g.n} | {len(a.transitions)} | {best * 1e3:.1f} | {med * 1e3:.1f} |",
                  flush=True)
    house_file = os.path.join(os.path.dirname(__file__), "..", "..", "parts", "house.json")
    print(f"\nWhole commands, wall time, best of {args.repeat}:")
    print(f"- `plancc --version` (interpreter only): {time_command(['--version'], args.repeat) * 1e3:.0f} ms")
    print(f"- `plancc analyze parts/house.json --json` (interpreter, imports of numpy, networkx, "
          f"jsonschema, shapely, and the work): {time_command(['analyze', house_file, '--json'], args.repeat) * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
