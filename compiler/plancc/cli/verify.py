"""`plancc verify PART.json PLAN.bin`: Monte-Carlo verification of a plan on
the simulated rig (docs/cli.md, plancc.verify).

`add_verify_parser(subparsers)` adds the sub-command; its handler returns
the exit code. Bad arguments and files raise ArgumentError / PartError /
RigError / PlanError (exit 2). The simulator is found by `load_backend()`
(plancc.sim); the tests replace it with a fake.
"""

from __future__ import annotations

import json
import os

from plancc import api
from plancc.cli.args import add_engine_option, degrees_type, int_type, range_type, rate_type
from plancc.cli.output import Output, cannot_write
from plancc.cli.progress import Progress
from plancc.errors import ArgumentError, PlanccError, PlanError
from plancc.verify import trials as vf
from plancc.verify.statistics import summarize
from plancc.verify.report import REPORT_FORMAT, REPORT_VERSION, text_report

MAX_CALIB_DEG = 45.0


def load_backend(engine: str | None = None):
    """The simulator: the trial engine `engine` ("native", "pymunk", "box2d";
    None: the native one if built, plancc.sim.engine); the tests replace it
    with a fake. An engine that cannot run here is an ArgumentError."""
    from plancc.sim.engine import engine_named

    try:
        return engine_named(engine)
    except ValueError as ex:
        raise ArgumentError("plancc verify", f"--engine {engine}", str(ex)) from None


def load_gif_writer():
    """plancc.draw.animation.write_gif(geom, rig, trace, path, ...)."""
    from plancc.draw.animation import write_gif

    return write_gif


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
    """write_gif(geom, rig, trace, path); fps, outline and title too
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


CERTIFY_TRIALS = 1000   # plancc.verify.certify.MAX_TRIALS


def check_start_mode(args, plan, names) -> str:
    """--starts, checked against the plan and --certify / --calib-sweep."""
    mode = args.starts
    if mode != "rests" and plan.start is not None:
        raise ArgumentError("plancc", "--starts", f"drops into the loading V are the start of a homing "
                            f"plan; this plan starts from {plan.start.label(names)}: use --starts rests")
    if args.certify and args.calib_sweep:
        raise ArgumentError("plancc", "--certify", "certifies at the declared servo error; "
                            "leave out --calib-sweep (or run it apart)")
    return mode


def run_verify(args) -> int:
    from plancc.plan.replay import propagate, start_set
    from plancc.verify.ranges import verify_ranges

    if args.calib_sweep and args.calib_error is not None:
        raise ArgumentError("plancc", "--calib-sweep",
                            "sets the calibration error itself (0, 2, 5, 8, 11 deg); leave out --calib-error")
    part, rig = api.load_part_and_rig(args.part, args.rig)
    plan, pid = api.load_plan(args.plan)
    if plan.edge_count != part.geometry.n:
        raise PlanError(args.plan, "header", f"the plan is for a part with {plan.edge_count} hull edges, "
                            f"{args.part} has {part.geometry.n}: not the part it was made for")
    analysis, model, model_source = api.plan_model(plan, part.geometry, rig, args.plan, args.calibration)
    write_gif = load_gif_writer() if args.gif else None
    backend = load_backend(args.engine)
    geom = part.geometry
    names = geom.edge_names

    ranges = verify_ranges(plan, args.mu, args.restitution, args.calib_error, args.calib_sweep)
    mu, e, calib = ranges.mu, ranges.restitution, ranges.calib_error_deg
    jobs = args.jobs or os.cpu_count() or 1
    starts = start_set(plan, geom)
    final = propagate(plan, analysis, starts)[-1]["states"]
    goal_set, goal_src = vf.goal_set_of(plan, geom, final, args.modulo_symmetry)
    setup = vf.make_setup(plan, geom, rig, args.rate, goal_set, analysis=analysis)

    start_mode = check_start_mode(args, plan, names)
    if args.trials is None:
        args.trials = CERTIFY_TRIALS if args.certify else vf.DEFAULT_TRIALS
    u = vf.draw_uniforms(args.seed, args.trials)
    drops = vf.draw_drop_uniforms(args.seed, args.trials) if start_mode != "rests" else None
    rows = [(m, "sign") for m in vf.SWEEP_DEG] if args.calib_sweep else [(calib, "uniform")]
    progress = Progress(args.trials * len(rows), enabled=not args.quiet)
    runs = []
    first_trace = None
    certificate = None
    for m, mode in rows:
        if args.certify:
            from plancc.verify.certify import certify

            certificate, params, results = certify(
                setup, starts, mu, e, m, backend, seed=args.seed, jobs=jobs, progress=progress,
                scheduler=args.scheduler, max_trials=args.trials, start_mode=start_mode)
        else:
            params = vf.trial_params(u, starts, mu, e, m, mode, drops=drops, start_mode=start_mode)
            results = vf.run_trials(setup, params, backend, jobs, progress,
                                    keep_first_trace=write_gif is not None and first_trace is None,
                                    scheduler=args.scheduler)
        progress.next_run(len(results))
        if write_gif is not None and first_trace is None:
            first_trace = results[0].trace
        run = {"calib_error_deg": m, "calib_mode": mode}
        run.update(summarize(setup, params, results, trial_list=args.json))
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
            "starts": start_mode,
            "ranges_from": ranges.sources, "expected_from": model_source,
            "physics": {"dt": setup.physics.dt, "iterations": setup.physics.iterations,
                        "settle_time": setup.physics.settle_time},
            "record_every": setup.record_every,
        },
        "runs": runs,
    }
    if certificate is not None:
        doc["certificate"] = certificate.as_json()
        doc["settings"]["trials"] = certificate.trials
    text = json.dumps(doc, indent=1) + "\n" if args.json else text_report(doc)
    if write_gif is not None:
        if first_trace is None:
            raise PlanccError("plancc verify: --gif: the simulator returned no trace for the first trial")
        try:
            _write_animation(write_gif, part, rig, first_trace, args.gif,
                             f"{part.name}, trial 0")
        except OSError as ex:
            raise cannot_write(args.gif, ex) from None
    with Output(args.output) as out:
        out.write(text)
    return 0


def add_verify_parser(subparsers):
    """Add `verify PART.json PLAN.bin [options]`; returns the new parser."""
    p = subparsers.add_parser(
        "verify", help="Monte-Carlo test of a plan on the simulated rig",
        description="Run the plan's trajectory on the simulated rig many times (random start state, "
                    "start position, friction, restitution and servo calibration error) and report "
                    "the success rate, the failure modes and where the part left the expected states.")
    p.add_argument("part", metavar="PART.json", help="the part the plan was made for")
    p.add_argument("plan", metavar="PLAN.bin")
    p.add_argument("--rig", metavar="RIG.json", default=None, help="rig parameters (default: the thesis rig)")
    p.add_argument("--trials", type=int_type(1, vf.MAX_TRIALS, "--trials"), default=None,
                   help=f"Monte-Carlo trials (per row with --calib-sweep; default {vf.DEFAULT_TRIALS}; "
                        f"with --certify the most it may run, default {CERTIFY_TRIALS})")
    p.add_argument("--mu", type=range_type(), default=None, metavar="LO..HI",
                   help=f"friction coefficient range, uniform (default: the plan's own, from its header; "
                        f"a version 1 plan: {vf.DEFAULT_MU_LO:g}..its mu_max)")
    p.add_argument("--restitution", type=range_type(1.0), default=None, metavar="LO..HI",
                   help="restitution range, uniform, within 0..1 (default: the plan's own; a version 1 "
                        "plan: %g..%g)" % vf.DEFAULT_RESTITUTION)
    p.add_argument("--calib-error", type=degrees_type(MAX_CALIB_DEG), default=None, metavar="DEG",
                   help=f"per-servo constant angle error, uniform in ±DEG, each servo independently "
                        f"(default: the plan's own; a version 1 plan: {vf.DEFAULT_CALIB_DEG:g})")
    p.add_argument("--starts", choices=vf.START_MODES, default="rests",
                   help="where the trials start: 'rests' (every start state, positions along the whole "
                        "palm; the default), 'drops' (a homing plan's real start: the part dropped into "
                        "the loading V at any rotation) or 'both' (every other trial a drop)")
    p.add_argument("--certify", action="store_true",
                   help="certify: run the trials in rounds of 100 until the Wilson 95%% lower bound "
                        "reaches 99%% or can no longer reach it within --trials (then default 1000)")
    p.add_argument("--calib-sweep", action="store_true",
                   help="success against calibration error: a run at each of 0, 2, 5, 8, 11 deg per servo "
                        "(each servo exactly ±DEG, random sign)")
    p.add_argument("--calibration", metavar="TABLE.json", default=None,
                   help="compare each step with this calibration table's outcomes instead of the plan's "
                        "own model (default for a calibrated plan: its table, found in the calibration "
                        "cache from the plan's header)")
    p.add_argument("--modulo-symmetry", action="store_true",
                   help="count every state that looks the same as the goal as success "
                        "(inferred from the plan when it was compiled so)")
    p.add_argument("--seed", type=int_type(0, 2**63 - 1, "--seed"), default=0,
                   help="random seed; the result does not depend on --jobs (default 0)")
    p.add_argument("--jobs", type=int_type(1, 1024, "--jobs"), default=None,
                   help="worker processes (default: the number of CPUs)")
    p.add_argument("--scheduler", metavar="tcp://HOST:8786", default=None,
                   help="run the trials on this Dask cluster (docs/calibration.md, \"On a cluster\")")
    p.add_argument("--rate", type=rate_type, default=vf.DEFAULT_RATE_HZ, metavar="HZ",
                   help=f"trajectory samples per second given to the simulator (default {vf.DEFAULT_RATE_HZ:g})")
    add_engine_option(p)
    p.add_argument("--json", action="store_true", help="print the JSON report (docs/cli.md) instead of text")
    p.add_argument("--gif", metavar="FILE", default=None,
                   help="also write an animation of the first trial (needs plancc.draw)")
    p.add_argument("--quiet", action="store_true", help="no progress on standard error")
    p.add_argument("-o", "--output", metavar="FILE", default=None, help="write the report to FILE instead of stdout")
    p.set_defaults(run=run_verify)
    return p
