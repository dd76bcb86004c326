"""`plancc verify PART.json PLAN.bin`: Monte-Carlo verification of a plan on
the simulated rig (docs/cli.md, plancc.verify.core).

`add_verify_parser(subparsers)` adds the sub-command; its handler returns
the exit code. Bad arguments and files raise ArgumentError / PartError /
RigError / PlanError (exit 2); a missing simulator or animation module
raises MissingComponent (exit 1). The simulator is found by
`load_backend()` (plancc.sim); the tests replace it with a fake.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys

from plancc.errors import EXIT_INTERNAL, ArgumentError, PlanccError, PlanError
from plancc.verify import core as vf

MAX_CALIB_DEG = 45.0
REPORT_FORMAT = "plancc-verify-report"
REPORT_VERSION = 1


class MissingComponent(PlanccError):
    """A module this build lacks (plancc.sim, plancc.draw). Exit code 1."""

    exit_code = EXIT_INTERNAL


def load_backend():
    """The simulator: the plancc.sim module (interface:
    /work/shared-notes/sim-interface.md)."""
    try:
        import plancc.sim as sim
    except ModuleNotFoundError as e:
        if e.name not in ("plancc.sim", "pymunk"):
            raise
        raise MissingComponent(f"plancc verify: the simulator is not available "
                               f"(cannot import {e.name}); this build has no plancc.sim") from None
    return sim


def load_gif_writer():
    """plancc.draw.animation.write_gif(geom, rig, trace, path)."""
    try:
        from plancc.draw.animation import write_gif
    except ModuleNotFoundError as e:
        if not (e.name or "").startswith(("plancc.draw", "matplotlib", "PIL")):
            raise
        raise MissingComponent(f"plancc verify: --gif needs plancc.draw.animation "
                               f"(cannot import {e.name})") from None
    except ImportError as e:  # the module is there but has no write_gif
        raise MissingComponent(f"plancc verify: --gif needs plancc.draw.animation.write_gif ({e})") from None
    return write_gif


# ---------------------------------------------------------------- argument types

def _range_type(hi_max=None):
    def parse(text):
        try:
            return vf.parse_range(text, hi_max)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
    return parse


def _int_type(lo, hi, what):
    def parse(text):
        try:
            x = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if not lo <= x <= hi:
            raise argparse.ArgumentTypeError(f"{what} must be {lo} … {hi}: {text!r}")
        return x
    return parse


def _calib_type(text):
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(x) or x < 0 or x > MAX_CALIB_DEG:
        raise argparse.ArgumentTypeError(f"must be a number of degrees 0 … {MAX_CALIB_DEG:g}: {text!r}")
    return x


# ---------------------------------------------------------------- progress

class Progress:
    """Trials done, on standard error: a bar redrawn in place on a terminal,
    otherwise one line at each further 10 %."""

    def __init__(self, total: int, stream=None, enabled: bool = True, label: str = "verify"):
        self.total = max(1, total)
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.label = label
        try:
            self.tty = bool(self.stream.isatty())
        except (AttributeError, ValueError):
            self.tty = False
        self.base = 0
        self.decile = 0

    def __call__(self, done_in_run: int) -> None:
        if not self.enabled:
            return
        done = self.base + done_in_run
        if self.tty:
            width = 30
            k = width * done // self.total
            self.stream.write(f"\r{self.label} [{'#' * k}{'.' * (width - k)}] {done}/{self.total} trials")
            if done >= self.total:
                self.stream.write("\n")
            self.stream.flush()
        else:
            d = 10 * done // self.total
            if d > self.decile:
                self.decile = d
                self.stream.write(f"{self.label}: {10 * d}% ({done}/{self.total} trials)\n")
                self.stream.flush()

    def next_run(self, done: int) -> None:
        self.base += done


# ---------------------------------------------------------------- the command

def _pct(x: float) -> str:
    return f"{100.0 * x:.1f}%"


def _range_text(r) -> str:
    return f"{r[0]:g}" if r[0] == r[1] else f"{r[0]:g}..{r[1]:g}"


def _run_line(run: dict) -> list[str]:
    o = run["outcomes"]
    lo, hi = run["wilson95"]
    wrong = ", ".join(f"{k} {v}" for k, v in run["wrong_states"].items())
    return [
        f"success {run['success']}/{run['trials']} = {_pct(run['success_rate'])}  "
        f"(Wilson 95%: {_pct(lo)} .. {_pct(hi)})",
        f"  wrong state {o['wrong_state']}" + (f" ({wrong})" if wrong else "")
        + f", fell off {o['fell_off']}, jammed {o['jammed']}, still moving {o['moving']}",
    ]


def _divergence_lines(run: dict) -> list[str]:
    lines = []
    for s in run["steps"]:
        if not s["first_divergences"]:
            continue
        tr = "; ".join(f"{t['from']} -> {t['to']} {t['count']} (expected {', '.join(t['expected'])})"
                       for t in s["transitions"][:4])
        more = "; …" if len(s["transitions"]) > 4 else ""
        lines.append(f"  step {s['step']:>2} {s['kind']:<18} {s['first_divergences']:>5} trials: {tr}{more}")
    if not lines:
        return ["every trial stayed in the expected states at every step"]
    head = "first step at which the part left the expected states (state before -> after):"
    tail = []
    if run["diverged_but_succeeded"]:
        tail = [f"  ({run['diverged_but_succeeded']} of these trials still ended in the goal)"]
    return [head] + lines + tail


def text_report(doc: dict) -> str:
    s = doc["settings"]
    cal = ("swept: " + ", ".join(f"{m:g}" for m in vf.SWEEP_DEG) + " deg per servo, random sign"
           if s["calib_sweep"] else f"±{s['calib_error_deg']:g} deg per servo (uniform)")
    lines = [
        f"{doc['part']} ({doc['plan_file']}, plan id {doc['plan_id']}): {s['trials']} trials"
        + (" per row" if s["calib_sweep"] else "")
        + f", start {doc['start']}, goal {', '.join(doc['goal_set'])}"
        + (f" (modulo symmetry: {doc['goal_set_source']})" if len(doc["goal_set"]) > 1 else ""),
        f"  mu {_range_text(s['mu'])}, e {_range_text(s['restitution'])}, calibration error {cal}, "
        f"start position 0..1, seed {s['seed']}, {s['jobs']} job{'s' if s['jobs'] != 1 else ''}",
    ]
    if not s["calib_sweep"]:
        run = doc["runs"][0]
        lines += _run_line(run)
        if len(run["by_start"]) > 1:
            lines.append("  by start state: " + ", ".join(f"{k} {v['success']}/{v['trials']}"
                                                         for k, v in sorted(run["by_start"].items())))
        lines += _divergence_lines(run)
    else:
        lines += ["", "calibration error per servo (±, random sign) against success "
                      "(thesis Tables 3.1 and 5.2):",
                  f"{'error':>7} {'success':>9} {'ratio':>7} {'Wilson 95%':>16} {'wrong':>6} "
                  f"{'fell off':>8} {'jammed':>6} {'moving':>6} {'1st div step':>12}"]
        for run in doc["runs"]:
            o = run["outcomes"]
            lo, hi = run["wilson95"]
            fd = "-" if run["first_divergence_step"] is None else str(run["first_divergence_step"])
            lines.append(f"{run['calib_error_deg']:>5g}° {run['success']:>4}/{run['trials']:<4} "
                         f"{_pct(run['success_rate']):>7} {_pct(lo) + '..' + _pct(hi):>16} "
                         f"{o['wrong_state']:>6} {o['fell_off']:>8} {o['jammed']:>6} {o['moving']:>6} "
                         f"{fd:>12}")
    return "\n".join(lines) + "\n"


GIF_FPS = 25.0


def gif_rows(trace, fps: float = GIF_FPS):
    """The trace rows nearest to every 1/fps s of simulated time, and the last
    one: played at fps, the animation runs in real time."""
    import numpy as np

    t = np.asarray(trace)[:, 0]
    idx = np.searchsorted(t, np.arange(0.0, t[-1], 1.0 / fps) - 1e-9)
    idx = np.unique(np.append(np.clip(idx, 0, len(t) - 1), len(t) - 1))
    return np.asarray(trace)[idx]


def _write_animation(write_gif, part, rig, trace, path, title):
    """write_gif(geom, rig, trace, path) as agreed; fps, outline and title too
    if this write_gif takes them."""
    import inspect

    try:
        accepted = inspect.signature(write_gif).parameters
    except (TypeError, ValueError):
        accepted = {}
    extra = {k: v for k, v in (("fps", GIF_FPS), ("outline", part.vertices), ("title", title))
             if k in accepted}
    rows = gif_rows(trace) if "fps" in extra else trace
    write_gif(part.geometry, rig, rows, path, **extra)


def run_verify(args) -> int:
    from plancc.cli.show import _Output, _load
    from plancc.plan.replay import check_fingerprint, plan_analysis, propagate, start_set
    from plancc.formats.partfile import load_part
    from plancc.model.rig import THESIS_RIG
    from plancc.formats.rigfile import load_rig

    if args.calib_sweep and args.calib_error is not None:
        raise ArgumentError("plancc", "--calib-sweep",
                            "sets the calibration error itself (0, 2, 5, 8, 11 deg); leave out --calib-error")
    part = load_part(args.part)
    rig = (THESIS_RIG if args.rig is None else load_rig(args.rig)).in_units(part.units)
    plan, pid = _load(args.plan)
    if plan.edge_count != part.geometry.n:
        raise PlanError(args.plan, "header", f"the plan is for a part with {plan.edge_count} hull edges, "
                            f"{args.part} has {part.geometry.n}: not the part it was made for")
    check_fingerprint(plan, part.geometry, rig, args.plan)
    write_gif = load_gif_writer() if args.gif else None
    backend = load_backend()
    geom = part.geometry
    names = geom.edge_names

    mu = args.mu if args.mu is not None else (min(vf.DEFAULT_MU_LO, plan.mu_max), plan.mu_max)
    e = args.restitution if args.restitution is not None else vf.DEFAULT_RESTITUTION
    calib = vf.DEFAULT_CALIB_DEG if args.calib_error is None else args.calib_error
    jobs = args.jobs or os.cpu_count() or 1

    model = "thesis" if plan.thesis_model else "robust"
    if args.calibration is not None:
        from plancc.calibration.core import CalibratedAnalysis, load_table
        from plancc.mechanics.transitions import rest_states

        try:
            table = load_table(args.calibration)
        except ValueError as ex:
            raise ArgumentError(args.calibration, "", str(ex)) from None
        analysis, model = CalibratedAnalysis(table, rest_states(geom)), "calibrated"
    else:
        analysis = plan_analysis(plan, geom, rig)
    starts = start_set(plan, geom)
    final = propagate(plan, analysis, starts)[-1]["states"]
    goal_set, goal_src = vf.goal_set_of(plan, geom, final, args.modulo_symmetry)
    setup = vf.make_setup(plan, geom, rig, args.rate, goal_set, analysis=analysis)

    u = vf.draw_uniforms(args.seed, args.trials)
    rows = [(m, "sign") for m in vf.SWEEP_DEG] if args.calib_sweep else [(calib, "uniform")]
    progress = Progress(args.trials * len(rows), enabled=not args.quiet)
    runs = []
    first_trace = None
    for m, mode in rows:
        params = vf.trial_params(u, starts, mu, e, m, mode)
        results = vf.run_trials(setup, params, backend, jobs, progress,
                                keep_first_trace=write_gif is not None and first_trace is None)
        progress.next_run(len(results))
        if write_gif is not None and first_trace is None:
            first_trace = results[0].trace
        run = {"calib_error_deg": m, "calib_mode": mode}
        run.update(vf.summarize(setup, params, results, trial_list=args.json))
        runs.append(run)

    doc = {
        "format": REPORT_FORMAT,
        "version": REPORT_VERSION,
        "part": part.name,
        "part_file": str(args.part),
        "plan_file": str(args.plan),
        "plan_id": f"0x{pid:08X}",
        "units": part.units,
        "model": model,
        "start": "unknown" if plan.start is None else plan.start.label(names),
        "start_set": [s.label(names) for s in starts],
        "goal": plan.goal.label(names),
        "goal_set": [s.label(names) for s in sorted(goal_set)],
        "goal_set_source": goal_src,
        "settings": {
            "trials": args.trials, "seed": args.seed, "jobs": jobs, "rate_hz": args.rate,
            "mu": list(mu), "restitution": list(e), "start_pos": [0.0, 1.0],
            "calib_error_deg": None if args.calib_sweep else calib,
            "calib_mode": "sign" if args.calib_sweep else "uniform",
            "calib_sweep": bool(args.calib_sweep),
            "physics": {"dt": setup.physics.dt, "iterations": setup.physics.iterations,
                        "settle_time": setup.physics.settle_time},
            "record_every": setup.record_every,
        },
        "runs": runs,
    }
    text = json.dumps(doc, indent=1) + "\n" if args.json else text_report(doc)
    if write_gif is not None:
        if first_trace is None:
            raise MissingComponent("plancc verify: --gif: the simulator returned no trace for the first trial")
        try:
            _write_animation(write_gif, part, rig, first_trace, args.gif,
                             f"{part.name}, trial 0")
        except OSError as ex:
            raise ArgumentError(args.gif, "", f"cannot write: {ex.strerror or ex}") from None
    with _Output(args.output) as out:
        out.write(text)
    return 0


def add_verify_parser(subparsers):
    """Add `verify PART.json PLAN.bin [options]`; returns the new parser."""
    from plancc.cli.show import _rate

    p = subparsers.add_parser(
        "verify", help="Monte-Carlo test of a plan on the simulated rig",
        description="Run the plan's trajectory on the simulated rig many times (random start state, "
                    "start position, friction, restitution and servo calibration error) and report "
                    "the success rate, the failure modes and where the part left the expected states.")
    p.add_argument("part", metavar="PART.json", help="the part the plan was made for")
    p.add_argument("plan", metavar="PLAN.bin")
    p.add_argument("--rig", metavar="RIG.json", default=None, help="rig parameters (default: the thesis rig)")
    p.add_argument("--trials", type=_int_type(1, vf.MAX_TRIALS, "--trials"), default=vf.DEFAULT_TRIALS,
                   help=f"Monte-Carlo trials (per row with --calib-sweep; default {vf.DEFAULT_TRIALS})")
    p.add_argument("--mu", type=_range_type(), default=None, metavar="LO..HI",
                   help=f"friction coefficient range, uniform (default {vf.DEFAULT_MU_LO:g}..the plan's mu_max)")
    p.add_argument("--restitution", type=_range_type(1.0), default=None, metavar="LO..HI",
                   help="restitution range, uniform, within 0..1 (default %g..%g)" % vf.DEFAULT_RESTITUTION)
    p.add_argument("--calib-error", type=_calib_type, default=None, metavar="DEG",
                   help=f"per-servo constant angle error, uniform in ±DEG, each servo independently "
                        f"(default {vf.DEFAULT_CALIB_DEG:g})")
    p.add_argument("--calib-sweep", action="store_true",
                   help="success against calibration error: a run at each of 0, 2, 5, 8, 11 deg per servo "
                        "(each servo exactly ±DEG, random sign)")
    p.add_argument("--calibration", metavar="TABLE.json", default=None,
                   help="compare each step with this calibration table's outcomes (a calibrated "
                        "plan: `plancc compile --json` names its table) instead of the geometric model")
    p.add_argument("--modulo-symmetry", action="store_true",
                   help="count every state that looks the same as the goal as success "
                        "(inferred from the plan when it was compiled so)")
    p.add_argument("--seed", type=_int_type(0, 2**63 - 1, "--seed"), default=0,
                   help="random seed; the result does not depend on --jobs (default 0)")
    p.add_argument("--jobs", type=_int_type(1, 1024, "--jobs"), default=None,
                   help="worker processes (default: the number of CPUs)")
    p.add_argument("--rate", type=_rate, default=vf.DEFAULT_RATE_HZ, metavar="HZ",
                   help=f"trajectory samples per second given to the simulator (default {vf.DEFAULT_RATE_HZ:g})")
    p.add_argument("--json", action="store_true", help="print the JSON report (docs/cli.md) instead of text")
    p.add_argument("--gif", metavar="FILE", default=None,
                   help="also write an animation of the first trial (needs plancc.draw)")
    p.add_argument("--quiet", action="store_true", help="no progress on standard error")
    p.add_argument("-o", "--output", metavar="FILE", default=None, help="write the report to FILE instead of stdout")
    p.set_defaults(run=run_verify)
    return p
