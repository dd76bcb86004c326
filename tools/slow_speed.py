#!/usr/bin/env python3
"""What the slower calibrated speed (`plancc compile --calib-slow`) buys, per
part: how many of the grid points the calibration speed leaves uncertain or
unusable it makes certain, and how many goals the calibrated model reaches
with and without it (docs/calibration.md "A slower speed").

    .venv/bin/python tools/slow_speed.py [--slow 0.25] [--jobs 2] [--control]
        [--verify N --out DIR] [PART.json ...]

The calibration is the default one of `plancc compile` (mu tan(5 deg)
rounded up to 0.05 .. the part's mu_max, e 0..0.3, +-5 deg servo error,
12 trials per opening); a cached table without the slower speed is reused
for the first pass. Symmetric parts are planned modulo symmetry, as in
docs/results.md. Prints a Markdown table. `--control` also re-samples
the same grid points at the calibration speed with other trials (seed + 1):
how many of them become certain by the luck of the draw alone. With --verify N, every plan
that uses the slower speed is compiled with `plancc compile --calib-slow`
and measured with `plancc verify --calibration` over N trials (seed 1, mu
as calibrated, +-5 deg), beside the plan of the same goal without it; a
second table follows.
"""

from __future__ import annotations

import argparse
import glob
import json
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

from plancc.api import DEFAULT_SETTLE, default_mu_floor  # noqa: E402
from plancc.calibration.cache import cached_table  # noqa: E402
from plancc.calibration.uncertainty import Uncertainty  # noqa: E402
from plancc.cli.progress import calibration_progress  # noqa: E402
from plancc.formats.partfile import load_part  # noqa: E402
from plancc.planning.planner import Planner, PlanOptions  # noqa: E402
from plancc.model.rig import THESIS_RIG  # noqa: E402
from plancc.model.symmetry import rotational_symmetries  # noqa: E402
from plancc.mechanics.transitions import rest_states  # noqa: E402


def goals(part, rig, mu_max, e, table) -> tuple[int, list, int]:
    """(goals reached, the goals whose plan has a slower step, total goals)."""
    sym = len(rotational_symmetries(part.geometry)) > 1
    p = Planner(part.geometry, rig, mu_max, e, PlanOptions(model="calibrated", modulo_symmetry=sym,
                                                           settle=DEFAULT_SETTLE), calibration=table)
    reached, slow = 0, []
    for g in p.rests:
        res = p.plan(g)
        if res.reachable:
            reached += 1
            if any(s.window.omega is not None for s in res.steps):
                slow.append(g)
    return reached, slow, len(p.rests)


def control(part, rig, table, jobs) -> int:
    """Grid points of `table` left not certain by the calibration speed that
    another set of trials at that same speed (seed + 1) finds certain."""
    from plancc.calibration.build import run_cells, slow_tasks
    from plancc.calibration.table import Cell

    unc = table.uncertainty
    tasks = [(s, d, j, phi, False) for s, d, j, phi, _ in slow_tasks(table)]
    other = replace(unc, seed=unc.seed + 1)
    got = run_cells(part.geometry, rig, other, tasks, jobs=jobs)
    return sum(Cell(phi, counts).certain() for (_, _, _, phi, _), (*_, counts) in zip(tasks, got))


def plancc(*argv) -> subprocess.CompletedProcess:
    r = subprocess.run([sys.executable, "-m", "plancc", *argv], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"slow_speed: plancc {' '.join(argv)}: {r.stderr.strip()}")
    return r


def verify_pair(path: str, part, goal, mu, slow: float, trials: int, out: Path) -> str:
    """A Markdown row: the goal's plan with and without the slower speed, each verified."""
    label = f"{goal.label(part.geometry.edge_names)}"
    name = f"{goal.edge}:{goal.palm}"
    sym = ["--modulo-symmetry"] if len(rotational_symmetries(part.geometry)) > 1 else []
    cells = []
    for tag, extra in (("fast", []), ("slow", ["--calib-slow", str(slow)])):
        plan = out / f"{Path(path).stem}-{goal.edge}{goal.palm}-{tag}.bin"
        info = json.loads(plancc("compile", path, "--goal", name, "-o", str(plan), "--json", "--uncertified", *sym, *extra).stdout)
        rep = out / f"{plan.stem}-verify.json"
        plancc("verify", path, str(plan), "--calibration", info["calibration_file"], "--trials", str(trials),
               "--seed", "1", "--mu", f"{mu[0]:g}..{mu[1]:g}", "--calib-error", "5", "--json", "--quiet",
               "-o", str(rep))
        run = json.loads(rep.read_text())["runs"][0]
        nslow = sum(st["calibrated_speed"] < 0.5 for st in info["steps"])
        cells.append(f"{info['motions']} ({nslow}) | {info['cycle_time_s']:.1f} | {info['margin_min_deg']:.1f} | "
                     f"{run['success']}/{run['trials']}")
    return f"| {part.name} | {label} | " + " | ".join(cells) + " |"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("parts", nargs="*", default=sorted(glob.glob(str(ROOT / "parts/*.json"))))
    ap.add_argument("--slow", type=float, default=0.25, help="the slower speed (rad/s, default 0.25)")
    ap.add_argument("--jobs", type=int, default=None)
    ap.add_argument("--control", action="store_true",
                    help="re-sample the same points at the calibration speed with other trials")
    ap.add_argument("--verify", type=int, default=0, metavar="N",
                    help="verify each plan that uses the slower speed over N trials (default: no)")
    ap.add_argument("--out", default=str(ROOT / "out/slow"), help="plans and verify reports (with --verify)")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    pairs = []
    print(f"| part | points sampled slower | uncertain → certain | unusable → certain "
          + ("| control: certain at 0.5 rad/s, other trials " if args.control else "")
          + f"| goals, 0.5 rad/s only | goals with {args.slow:g} rad/s (plans using it) |")
    print("|---|---|---|---|---|---|" + ("---|" if args.control else ""))
    for path in args.parts:
        part = load_part(path)
        rig = THESIS_RIG.in_units(part.units)
        mu_max = part.mu_max if part.mu_max is not None else 0.2
        e = part.restitution if part.restitution is not None else 0.1
        unc = Uncertainty(mu=(default_mu_floor(5.0, mu_max), mu_max))
        rests = rest_states(part.geometry)
        t0 = time.time()
        fast, _ = cached_table(part.geometry, rig, rests, unc, jobs=args.jobs,
                               progress=calibration_progress(f"{part.name}: calibrating"))
        slow, _ = cached_table(part.geometry, rig, rests, replace(unc, slow_omega=args.slow), jobs=args.jobs,
                               progress=calibration_progress(f"{part.name}: calibrating slower"))
        took = time.time() - t0
        sm = slow.slow_summary()
        ctl = f"| {control(part, rig, fast, args.jobs)} of {sm['points']} " if args.control else ""
        g0, _, n = goals(part, rig, mu_max, e, fast)
        g1, used, _ = goals(part, rig, mu_max, e, slow)
        print(f"| {part.name} | {sm['points']} | {sm['uncertain_to_certain']} of {sm['uncertain']} "
              f"| {sm['unusable_to_certain']} of {sm['unusable']} {ctl}| {g0}/{n} | {g1}/{n} ({len(used)}) |",
              flush=True)
        if took > 1:
            sys.stderr.write(f"{part.name}: calibration {took:.0f} s\n")
        pairs += [(path, part, g, unc.mu) for g in used]
    if args.verify and pairs:
        print()
        print(f"| part | goal | motions (slower), 0.5 only | cycle (s) | min margin (deg) | success "
              f"| motions (slower), with {args.slow:g} | cycle (s) | min margin (deg) | success |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for path, part, g, mu in pairs:
            print(verify_pair(path, part, g, mu, args.slow, args.verify, out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
