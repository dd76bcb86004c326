"""`plancc PART.json -o plan.bin` (also `plancc compile ...`): compile a plan
(docs/cli.md, docs/planning.md)."""

from __future__ import annotations

import argparse
import json
import math

from plancc import api
from plancc.cli.args import add_engine_option, int_type, nonnegative_number, positive_number, range_type
from plancc.cli.certification import (add_certification_options, certificate_text, certify_of,
                                      not_certified_reason, wants_certificate, with_header_certificate)
from plancc.cli.output import write_file
from plancc.cli.progress import calibration_progress
from plancc.errors import ArgumentError, UnreachableGoal
from plancc.planning.models import MODELS


def add_calibration_options(c) -> None:
    """The options of the calibrated model (docs/calibration.md)."""
    g = c.add_argument_group("calibrated model (docs/calibration.md)")
    g.add_argument("--mu-range", type=range_type(), default=None, metavar="LO..HI",
                   help="friction the machine may have (default: the rig file's measured mu_range, "
                        "else tan(calib error) rounded up to 0.05 .. mu_max, e.g. 0.1..0.2)")
    g.add_argument("--restitution-range", type=range_type(1.0), default=None, metavar="LO..HI",
                   help="restitution the machine may have (default: the rig file's restitution_range, "
                        "else 0..0.3)")
    g.add_argument("--calib-error", type=nonnegative_number, default=None, metavar="DEG",
                   help="each servo's constant angle error, up to +-DEG (default: the rig file's "
                        "calib_error_deg, else 5)")
    g.add_argument("--calib-trials", type=int_type(1, 100000, "--calib-trials"), default=None, metavar="N",
                   help="simulated tilts per sampled opening (default: 12)")
    g.add_argument("--calib-step", type=nonnegative_number, default=None, metavar="DEG",
                   help="finest spacing of the sampled openings (default: 1)")
    g.add_argument("--calib-coarse", type=nonnegative_number, default=None, metavar="DEG",
                   help="first grid of openings, refined near changes (default: 4)")
    g.add_argument("--calib-speed", type=positive_number, default=None, metavar="RAD_S",
                   help="palm speed of the calibrated tilts, squeezes and releases, which the plan uses "
                        f"(default: {api.DEFAULT_CALIB_SPEED:g} on the thesis rig, scaled to the rig's gravity "
                        "and palm length, at most its omega_max_rad_s; docs/calibration.md, \"Speeds\")")
    g.add_argument("--calib-accel", type=positive_number, default=None, metavar="RAD_S2",
                   help=f"palm acceleration of the calibration and the plan (default: {api.DEFAULT_CALIB_ACCEL:g} "
                        "on the thesis rig, scaled likewise)")
    g.add_argument("--calib-squeeze", type=nonnegative_number, default=None, metavar="RAD_S",
                   help="a palm speed of its own for the squeeze before each tilt and the release after it "
                        "(default: 0, the tilt's)")
    g.add_argument("--calib-slow", type=nonnegative_number, default=0.0, metavar="RAD_S",
                   help="also calibrate the tilt at this slower palm speed where the calibration speed "
                        "is not certain, and let the plan use it there (default: 0, off; its second pass "
                        "takes half to once as long as the first, docs/calibration.md)")
    g.add_argument("--calib-seed", type=int, default=0, metavar="S", help="seed of the calibration trials")
    g.add_argument("--jobs", type=int_type(1, 1024, "--jobs"), default=None, metavar="J",
                   help="processes for the calibration (default: one per core)")
    g.add_argument("--scheduler", metavar="tcp://HOST:8786", default=None,
                   help="run the calibration's trials on this Dask cluster (docs/calibration.md, "
                        "\"On a cluster\"; default: --jobs local processes)")
    g.add_argument("--no-cache", action="store_true",
                   help="rebuild the calibration even if a cached one fits (and do not store it)")
    add_engine_option(g)


def uncertainty_of(args, mu_max: float, rig):
    """The calibration's Uncertainty from the command line; what it does not
    give, from the rig file's measured keys (plancc rig calibrate,
    docs/rig-setup.md), else the defaults; its speeds at most the rig's
    omega_max and scaled to it (plancc.api.calibration_speeds)."""
    speeds = api.calibration_speeds(rig, args.calib_speed, args.calib_slow, args.calib_accel,
                                    args.calib_squeeze)
    measured = api.measured_of(args.rig) if args.rig else {}
    mu_range = args.mu_range or measured.get("mu_range")
    restitution_range = args.restitution_range or measured.get("restitution_range") or (0.0, 0.3)
    calib = args.calib_error if args.calib_error is not None else measured.get("calib_error_deg", 5.0)
    return api.make_uncertainty(mu_max, mu_range=mu_range, restitution_range=restitution_range,
                                calib_error_deg=calib, trials=args.calib_trials,
                                fine_deg=args.calib_step, coarse_deg=args.calib_coarse,
                                seed=args.calib_seed, **speeds)


def add_compile_parser(sub) -> argparse.ArgumentParser:
    c = sub.add_parser("compile", help="compile a plan (also: plancc PART.json -o plan.bin)",
                       description="Compile a plan that takes the part to its goal state.")
    c.add_argument("part", metavar="PART.json")
    c.add_argument("-o", "--output", metavar="PLAN.bin", default=None, help="write the plan here")
    c.add_argument("--goal", metavar="EDGE:PALM", default=None,
                   help="goal state (default: the part's goal, else the reachable state with the deepest well)")
    c.add_argument("--start", metavar="EDGE:PALM|unknown", default="unknown",
                   help="start state, or 'unknown' (any rest state, as after a drop; the default)")
    c.add_argument("--mu-max", type=nonnegative_number, default=None, help="friction bound (default: the part's, else 0.2)")
    c.add_argument("--restitution", type=nonnegative_number, default=None,
                   help="coefficient of restitution for the speed limits (default: the part's, else 0.1)")
    c.add_argument("--rig", metavar="RIG.json", default=None, help="rig parameters (default: the thesis rig)")
    c.add_argument("--model", choices=tuple(sorted(MODELS)), default=api.DEFAULT_MODEL,
                   help="'calibrated' (default): transitions measured in the simulated rig; "
                        "'robust': the quasistatic geometric model with safety margins; "
                        "'thesis': the thesis' purely geometric model")
    c.add_argument("--settle", type=nonnegative_number, default=None, metavar="S",
                   help="homing plans: hold the loading pose S seconds before the first motion, for the "
                        f"dropped part to slide down to the hinge (default: {api.DEFAULT_SETTLE:g} with the "
                        "calibrated model on the thesis rig, scaled to the rig as --calib-speed; else 0)")
    c.add_argument("--exact-orientation", action="store_true",
                   help="for a symmetric part, ask for exactly the goal state, not any state that looks the "
                        "same (by default a symmetric part is oriented modulo its rotations)")
    c.add_argument("--modulo-symmetry", action="store_true",
                   help="accept any state that looks the same as the goal (the default)")
    c.add_argument("--force-size", action="store_true",
                   help="plan even for a part larger than half a palm or smaller than five hinge gaps")
    c.add_argument("--all-goals", action="store_true", help="plan for every goal and report each")
    c.add_argument("--report", metavar="REPORT.json", default=None, help="with --all-goals: write the JSON report here")
    c.add_argument("--json", action="store_true", help="print the result as JSON")
    c.add_argument("-q", "--quiet", action="store_true", help="no progress on standard error")
    add_calibration_options(c)
    add_certification_options(c)
    c.set_defaults(run=run_compile)
    return c


def planner_of(args):
    """(part, planner) from the compile options (plancc.api.make_planner)."""
    part, rig, mu_max = api.load_inputs(args.part, args.rig, args.mu_max)
    if args.exact_orientation and args.modulo_symmetry:
        raise ArgumentError("plancc compile", "--exact-orientation", "and --modulo-symmetry exclude each other")
    api.check_size(part, rig, force=args.force_size)
    api.check_states(part, args.goal, args.start)   # before a calibration of minutes, not after
    api.restitution_of(part, args.restitution)
    unc = uncertainty_of(args, mu_max, rig) if MODELS[args.model].uses_calibration else None
    planner = api.make_planner(part, rig, mu_max, args.model, restitution=args.restitution,
                               settle=args.settle, modulo_symmetry=not args.exact_orientation,
                               uncertainty=unc, jobs=args.jobs,
                               progress=calibration_progress(f"{part.name}: calibrating", enabled=not args.quiet,
                                                             trials_per_opening=unc.trials if unc else None),
                               use_cache=not args.no_cache, scheduler=args.scheduler, engine=args.engine)
    return part, planner


def result_json(part, planner, res) -> dict:
    from plancc.formats.planfile import encode_plan, plan_id

    names = part.geometry.edge_names
    d = {
        "goal": res.goal.as_json(names),
        "goal_set": [s.as_json(names) for s in sorted(res.goal_set)],
        "start": "unknown" if len(res.start) > 1 else next(iter(res.start)).as_json(names),
        "reachable": res.reachable,
    }
    if planner.calibration_file:
        d["calibration_file"] = planner.calibration_file
    if not res.reachable:
        d["reason"] = res.reason
        return d
    data = encode_plan(res.plan)
    d.update({
        "motions": len(res.steps),
        "plan_steps": len(res.plan.steps),
        "plan_bytes": len(data),
        "plan_id": f"0x{plan_id(data):08X}",
        "cycle_time_s": round(res.cycle_time, 3),
        "margin_min_deg": round(res.margin_min_deg, 2),
        "steps": [{
            "direction": s.window.direction,
            "phi": round(s.window.phi, 6),
            "phi_interval": [round(s.window.phi_lo, 6), round(s.window.phi_hi, 6)],
            "margin_deg": round(s.window.margin_deg, 2),
            "omega": round(s.omega, 4),
            "omega_impact": None if math.isinf(s.omega_impact) else round(s.omega_impact, 4),
            "omega_centrifugal": round(s.omega_centrifugal, 4),
            "before": [x.as_json(names) for x in sorted(s.before)],
            "after": [x.as_json(names) for x in sorted(s.after)],
            **calibrated_outcomes(planner, s, names),
        } for s in res.steps],
    })
    return d


def calibrated_outcomes(planner, step, names) -> dict:
    """With the calibrated model: per moving state, the outcome shares seen in
    the calibration at the step's opening and speed (outcome: 'EDGE:PALM' by
    name or a failure kind), and that speed (rad/s)."""
    table = planner.calibration
    if table is None:
        return {}
    from plancc.calibration.trials import outcome_label
    from plancc.planning.search import start_palm

    w = step.window
    out = {}
    for s in sorted(step.before):
        if s.palm != start_palm(w.direction):
            continue
        freqs = table.outcome_frequencies(s, w.direction, w.phi, slow=w.omega is not None)
        out[s.label(names)] = {outcome_label(k, names): round(v, 4) for k, v in freqs.items()}
    return {"calibrated_outcomes": out,
            "calibrated_speed": w.omega if w.omega is not None else table.uncertainty.omega}


def _summary_line(part, res) -> str:
    names = part.geometry.edge_names
    if not res.reachable:
        return f"{res.goal.label(names):<12} no plan: {res.reason}"
    return (f"{res.goal.label(names):<12} {len(res.steps):>2} motions, {len(res.plan.steps):>2} steps, "
            f"cycle {res.cycle_time:6.1f} s, min margin {res.margin_min_deg:5.1f} deg")


def run_compile(args) -> int:
    from plancc.formats.planfile import encode_plan, plan_id

    part, planner = planner_of(args)
    start = None if args.start == "unknown" else api.parse_state(part, args.start, "--start")

    if args.all_goals:
        certify = wants_certificate(args)
        results = [planner.plan(g, start) for g in planner.rests]
        certs = {}
        for i, r in enumerate(results):
            if certify and r.reachable:
                _p, got, c, _rounds = certify_of(args, part, planner, r, start)
                certs[r.goal] = c
                if got is not None and c.certified:
                    results[i] = with_header_certificate(got, c)
        goals = []
        for r in results:
            d = result_json(part, planner, r)
            if r.reachable:
                d["certificate"] = certs[r.goal].as_json() if r.goal in certs else None
            goals.append(d)
        doc = {"part": part.name, "model": args.model, "mu_max": planner.mu_max,
               "restitution": planner.e, "goals": goals,
               "reachable": sum(r.reachable for r in results), "total": len(results)}
        if args.report:
            write_file(args.report, json.dumps(doc, indent=1) + "\n")
        if args.json:
            print(json.dumps(doc, indent=1))
        else:
            print(f"{part.name}: plans for {doc['reachable']} of {doc['total']} goals "
                  f"(model {args.model}, mu_max {planner.mu_max:g}, e {planner.e:g})")
            for r in results:
                line = _summary_line(part, r)
                if r.goal in certs:
                    c = certs[r.goal]
                    line += (f"; {'certified' if c.certified else 'NOT certified'} "
                             f"{c.successes}/{c.trials} (lower bound {100 * c.lower:.1f}%)")
                print("  " + line)
            if not certify:
                print("  (candidates, not certified: --certify certifies each, or compile one goal)")
        return 0

    certify = wants_certificate(args)
    res = api.plan_goal(planner, part, args.goal, start)
    cert = None
    if certify:
        planner, got, cert, rounds = certify_of(args, part, planner, res, start)
        if got is None or not cert.certified:
            raise UnreachableGoal(not_certified_reason(args, part, res.goal, cert, rounds))
        res = with_header_certificate(got, cert)
    data = encode_plan(res.plan)
    if args.output:
        write_file(args.output, data, "wb")
    if args.json:
        doc = result_json(part, planner, res)
        doc["certificate"] = cert.as_json() if cert is not None else None
        print(json.dumps(doc, indent=1))
    else:
        where = f" -> {args.output}" if args.output else " (not written: no -o)"
        print(f"{part.name}: {_summary_line(part, res).strip()}; {len(data)} bytes, "
              f"id 0x{plan_id(data):08X}{where}")
        if cert is not None:
            print(f"  certified: {certificate_text(cert)}")
        elif args.uncertified:
            print("  not certified (--uncertified)")
        else:
            print(f"  not certified: a plan of the {args.model} model is certified only with --certify")
    return 0

