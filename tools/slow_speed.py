#!/usr/bin/env python3
"""What the slower calibrated speed (`plancc compile --calib-slow`) buys, per
part: how many of the grid points the calibration speed leaves uncertain or
unusable it makes certain, and how many goals the calibrated model reaches
with and without it (docs/calibration.md "A slower speed").

    .venv/bin/python tools/slow_speed.py [--slow 0.25] [--jobs 2] [PART.json ...]

The calibration is the default one of `plancc compile` (mu tan(5 deg)
rounded up to 0.05 .. the part's mu_max, e 0..0.3, +-5 deg servo error,
12 trials per opening); a cached table without the slower speed is reused
for the first pass. Symmetric parts are planned modulo symmetry, as in
docs/results.md. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import glob
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "compiler"))

from plancc.calibration import Uncertainty, cached_table, stderr_progress  # noqa: E402
from plancc.cli_compile import DEFAULT_SETTLE, default_mu_floor  # noqa: E402
from plancc.partfile import load_part  # noqa: E402
from plancc.planner import Planner, PlanOptions  # noqa: E402
from plancc.rig import THESIS_RIG  # noqa: E402
from plancc.symmetry import rotational_symmetries  # noqa: E402
from plancc.transitions import rest_states  # noqa: E402


def goals(part, rig, mu_max, e, table) -> tuple[int, int, int]:
    """(goals reached, of them plans with a slower step, total goals)."""
    sym = len(rotational_symmetries(part.geometry)) > 1
    p = Planner(part.geometry, rig, mu_max, e, PlanOptions(model="calibrated", modulo_symmetry=sym,
                                                           settle=DEFAULT_SETTLE), calibration=table)
    reached = slow = 0
    for g in p.rests:
        res = p.plan(g)
        if res.reachable:
            reached += 1
            slow += any(s.window.omega is not None for s in res.steps)
    return reached, slow, len(p.rests)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("parts", nargs="*", default=sorted(glob.glob(str(ROOT / "parts/*.json"))))
    ap.add_argument("--slow", type=float, default=0.25, help="the slower speed (rad/s, default 0.25)")
    ap.add_argument("--jobs", type=int, default=None)
    args = ap.parse_args()
    print(f"| part | points sampled slower | uncertain → certain | unusable → certain "
          f"| goals, 0.5 rad/s only | goals with {args.slow:g} rad/s (plans using it) | time (s) |")
    print("|---|---|---|---|---|---|---|")
    for path in args.parts:
        part = load_part(path)
        rig = THESIS_RIG.in_units(part.units)
        mu_max = part.mu_max if part.mu_max is not None else 0.2
        e = part.restitution if part.restitution is not None else 0.1
        unc = Uncertainty(mu=(default_mu_floor(5.0, mu_max), mu_max))
        rests = rest_states(part.geometry)
        t0 = time.time()
        fast, _ = cached_table(part.geometry, rig, rests, unc, jobs=args.jobs,
                               progress=stderr_progress(f"{part.name}: calibrating"))
        slow, _ = cached_table(part.geometry, rig, rests, replace(unc, slow_omega=args.slow), jobs=args.jobs,
                               progress=stderr_progress(f"{part.name}: calibrating slower"))
        took = time.time() - t0
        sm = slow.slow_summary()
        g0, _, n = goals(part, rig, mu_max, e, fast)
        g1, used, _ = goals(part, rig, mu_max, e, slow)
        print(f"| {part.name} | {sm['points']} | {sm['uncertain_to_certain']} of {sm['uncertain']} "
              f"| {sm['unusable_to_certain']} of {sm['unusable']} | {g0}/{n} | {g1}/{n} ({used}) "
              f"| {took:.0f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
