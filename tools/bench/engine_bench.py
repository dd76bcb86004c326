#!/usr/bin/env python3
"""Benchmark of the trial engines side by side (docs/performance.md, "Trial
engines"): trials per second on one core, native (plancc.sim.native),
pymunk (plancc.sim.runner) and, when installed, Box2D
(plancc.sim.box2d_engine), in one run, rounds interleaved, best of
--repeat; with --compile also calibrated compiles (`plancc compile PART
--all-goals --engine E`) of each of --parts (default the house) with each of
--engines: cold (an empty PLANCC_CACHE_DIR; wall time and the CPU time of
plancc and its workers) and then warm (the same command again, with the
table the cold one cached); `--goal` compiles that goal instead, certified
(the default of `plancc compile`), so cold includes the certification and
warm reuses the cached certificate.

Trials: those of tools/bench/sim_bench.py (the house from each of its 5
edges on the left palm, clockwise tilts at 40, 60, 80, 100, 120 degrees,
0.5 rad/s, 0.5 s dwell, up to 3 s settle, mu 0.2, e 0.1, start_pos 0.5),
and the 12 trials of one calibration cell (squeeze, tilt, release: the
calibration's own trials, plancc.calibration.trials) for each of the 10 rest
states at 90 degrees. Times are CPU time of this process (the machine is
shared; wall time is printed beside it).

    .venv/bin/python tools/bench/engine_bench.py [--repeat 3] [--no-trials]
        [--compile [--parts PART.json ...] [--engines native,pymunk]
         [--goal EDGE:PALM] [--rig RIG.json]]
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from plancc.api import load_part_and_rig, make_uncertainty
from plancc.calibration.trials import SAMPLE_RATE_HZ, trial_physics, trial_plan
from plancc.mechanics.transitions import rest_states
from plancc.model.states import LEFT, State, tilt_direction_from
from plancc.plan.trajectory import sample
from plancc.sim import Physics, box2d_engine, native, simulate, tilt_samples

ROOT = Path(__file__).resolve().parents[2]
PHIS = (40, 60, 80, 100, 120)


def workloads(geom, rig):
    """name -> list of (samples, [(start, physics), ...]) batches."""
    ph = Physics(mu=0.2, restitution=0.1, start_pos=0.5)
    tilts = [(tilt_samples(rig, math.radians(p), "cw", omega=0.5, accel=1.0, dwell=0.5),
              [(State(e, LEFT), ph) for e in range(geom.n)]) for p in PHIS]
    unc = make_uncertainty(0.2)
    phi = math.radians(90.0)
    cells = [(sample(trial_plan(phi, s, unc, rig), SAMPLE_RATE_HZ),
              [(s, p) for p in trial_physics(unc, s, tilt_direction_from(s.palm), 0)])
             for s in sorted(rest_states(geom))]
    return {"single tilts (sim_bench)": tilts, "calibration cells (90 deg)": cells}


def run(kind, geom, rig, batches):
    """(cpu s, wall s, trials, simulated s, steps) of one round."""
    n = steps = 0
    sim_s = 0.0
    c0, w0 = time.process_time(), time.perf_counter()
    for samples, trials in batches:
        if kind == "native, one batch per cell":
            res = native.run_batch(native.batch_text(geom, rig, samples, trials))
            steps += sum(r["steps"] for r in res)
            sim_s += sum(r["t_end"] for r in res)
        else:
            sim = {"native, one call per trial": native.simulate, "box2d": box2d_engine.simulate}.get(kind, simulate)
            for st, ph in trials:
                try:
                    o = sim(geom, rig, samples, st, ph)
                except ValueError:
                    continue
                sim_s += o.t_end
                steps += round((o.t_end - samples[0, 0]) / ph.dt)
        n += len(trials)
    return time.process_time() - c0, time.perf_counter() - w0, n, sim_s, steps


def bench(geom, rig, repeat):
    kinds = ["pymunk", "native, one call per trial", "native, one batch per cell"]
    kinds += ["box2d"] if box2d_engine.available() else []
    for name, batches in workloads(geom, rig).items():
        best = {}
        for _ in range(repeat):
            for k in kinds:
                r = run(k, geom, rig, batches)
                if k not in best or r[0] < best[k][0]:
                    best[k] = r
        ref = best["pymunk"][0]
        print(f"\n{name}: {best['pymunk'][2]} trials, best of {repeat} rounds (CPU time)")
        print("| engine | trials/s (one core) | us per 1 ms step | real-time factor | wall s | vs pymunk |")
        print("|---|---|---|---|---|---|")
        for k in kinds:
            cpu, wall, n, sim_s, steps = best[k]
            print(f"| {k} | {n / cpu:.1f} | {cpu / steps * 1e6:.2f} | {sim_s / cpu:.0f}x | {wall:.2f} "
                  f"| {ref / cpu:.2f}x |")


def timed(argv, env) -> tuple[float, float, str]:
    """(wall s, CPU s of the command and its workers, first line of stdout)."""
    import resource

    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(argv, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode:
        raise SystemExit(f"{' '.join(argv[2:])} failed: {p.stderr.strip()}")
    cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
    return wall, cpu, p.stdout.splitlines()[0]


def compile_times(part: Path, engine: str, goal: str | None = None,
                  rig: Path | None = None) -> tuple[float, float, float, str]:
    """(cold wall, cold CPU, warm wall, result) of `plancc compile PART
    --all-goals --engine E` (with `goal`: `--goal GOAL -o plan.bin`, the
    plan certified): cold with an empty PLANCC_CACHE_DIR, warm again with
    the table (and certificate) it left there."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, PLANCC_CACHE_DIR=cache)
        which = ["--goal", goal, "-o", os.path.join(cache, "plan.bin")] if goal else ["--all-goals"]
        argv = ([sys.executable, "-m", "plancc", "compile", str(part)] + which + ["--engine", engine]
                + (["--rig", str(rig)] if rig else []))
        wall, cpu, line = timed(argv, env)
        warm, _, _ = timed(argv, env)
    return wall, cpu, warm, line


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--compile", action="store_true",
                    help="also time cold and warm calibrated compiles (of --parts, default the house)")
    ap.add_argument("--parts", nargs="*", type=Path, default=None, metavar="PART.json")
    ap.add_argument("--engines", default="native,pymunk", help="the engines of --compile (default native,pymunk)")
    ap.add_argument("--no-trials", action="store_true", help="skip the trials-per-second tables")
    ap.add_argument("--goal", default=None, metavar="EDGE:PALM",
                    help="--compile one goal, certified (as plancc compile does by default), not --all-goals")
    ap.add_argument("--rig", type=Path, default=None, metavar="RIG.json", help="the rig of --compile")
    args = ap.parse_args()
    if not native.available():
        raise SystemExit(f"the native engine is not built ({native.MISSING}): run tools/setup.sh")
    part, rig = load_part_and_rig(ROOT / "parts/house.json")
    print(f"native engine: {native.engine_id()}, Chipmunk {native.build_info()}; CPU count {os.cpu_count()}")
    if not args.no_trials:
        bench(part.geometry, rig, args.repeat)
    if args.compile:
        what = f"--goal {args.goal}, certified" if args.goal else "--all-goals"
        print(f"\ncalibrated compiles ({what}, default --jobs{', --rig ' + str(args.rig) if args.rig else ''}; "
              "cold: empty PLANCC_CACHE_DIR, warm: again with its table):")
        print("| part | engine | cold wall s | cold CPU s | warm wall s | result |")
        print("|---|---|---|---|---|---|")
        for part in args.parts or [ROOT / "parts/house.json"]:
            for engine in args.engines.split(","):
                wall, cpu, warm, line = compile_times(Path(part), engine, args.goal, args.rig)
                print(f"| {Path(part).stem} | {engine} | {wall:.0f} | {cpu:.0f} | {warm:.1f} | {line} |",
                      flush=True)

if __name__ == "__main__":
    main()
