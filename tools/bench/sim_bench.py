#!/usr/bin/env python3
"""Benchmark of the simulated rig (docs/simulation.md, "Speed"): single-tilt
trials per second on one core and the real-time factor (simulated seconds
per wall second).

Trials: the house (parts/house.json) on the thesis rig, from each of its 5
edges on the left palm, clockwise tilts at openings 40, 60, 80, 100, 120
degrees, 0.5 rad/s, accel 1 rad/s^2, 0.5 s dwell, up to 3 s settle
(Physics defaults: dt 1 ms, 10 iterations), mu 0.2, e 0.1, start_pos 0.5.
A trial stops once the part has been at rest for 0.2 s after the
trajectory, or as soon as it falls off.

    PYTHONPATH=compiler .venv/bin/python tools/bench/sim_bench.py [--repeat 3]
"""

import argparse
import math
import time
from collections import Counter
from pathlib import Path

from plancc.formats.partfile import load_part
from plancc.model.rig import THESIS_RIG
from plancc.sim import Physics, simulate, tilt_samples
from plancc.model.states import LEFT, State

ROOT = Path(__file__).resolve().parents[2]
PHIS = (40, 60, 80, 100, 120)


def one_round(geom, rig, physics):
    kinds, sim_s, wall, plan_s = Counter(), 0.0, 0.0, 0.0
    for phi in PHIS:
        samples = tilt_samples(rig, math.radians(phi), "cw", omega=0.5, accel=1.0, dwell=0.5)
        for edge in range(geom.n):
            t0 = time.perf_counter()
            out = simulate(geom, rig, samples, State(edge, LEFT), physics)
            wall += time.perf_counter() - t0
            sim_s += out.t_end
            plan_s += samples[-1, 0] + physics.settle_time
            kinds[out.kind] += 1
    return len(PHIS) * geom.n, sim_s, wall, plan_s, kinds


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    part = load_part(ROOT / "parts/house.json")
    geom, rig = part.geometry, THESIS_RIG.in_units(part.units)
    physics = Physics(mu=0.2, restitution=0.1, start_pos=0.5)
    best = None
    for _ in range(args.repeat):
        r = one_round(geom, rig, physics)
        if best is None or r[2] < best[2]:
            best = r
    n, sim_s, wall, plan_s, kinds = best
    steps = sim_s / physics.dt
    print(f"trials: {n} (best of {args.repeat} rounds); outcomes: {dict(kinds)}")
    print(f"trials per second (one core): {n / wall:.1f}")
    print(f"mean simulated time per trial: {sim_s / n:.2f} s "
          f"(of at most {plan_s / n:.2f} s without early stop)")
    print(f"real-time factor: {sim_s / wall:.0f}x simulated seconds per wall second")
    print(f"physics steps per second: {steps / wall:,.0f} ({wall / steps * 1e6:.1f} us per step)")


if __name__ == "__main__":
    main()
