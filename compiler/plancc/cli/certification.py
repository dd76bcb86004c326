"""The certification part of `plancc compile` (docs/planning.md,
"Certification"): its options, the loop with its progress and messages,
the certificate into the plan header, the reason when there is none."""

from __future__ import annotations

import sys

from plancc.cli.args import int_type
from plancc.errors import ArgumentError
from plancc.planning.models import MODELS


def add_certification_options(c) -> None:
    """The options of whole-plan certification (docs/planning.md, "Certification")."""
    from plancc.verify.certify import MAX_TRIALS

    g = c.add_argument_group("certification (docs/planning.md, \"Certification\")")
    g.add_argument("--uncertified", action="store_true",
                   help="write the plan without certifying it (a calibrated plan is certified by default)")
    g.add_argument("--certify", action="store_true",
                   help="certify a plan of the thesis or robust model too; with --all-goals, every plan")
    g.add_argument("--certify-trials", type=int_type(1, 1_000_000, "--certify-trials"), default=MAX_TRIALS,
                   metavar="N", help=f"the most trials a certification runs (default {MAX_TRIALS})")
    g.add_argument("--certify-seed", type=int_type(0, 2**63 - 1, "--certify-seed"), default=0, metavar="S",
                   help="seed of the certification's trials (default 0)")


def wants_certificate(args) -> bool:
    if args.uncertified and args.certify:
        raise ArgumentError("plancc compile", "--uncertified", "and --certify exclude each other")
    if args.uncertified:
        return False
    return args.certify or (MODELS[args.model].uses_calibration and not args.all_goals)


def certify_of(args, part, planner, res, start):
    """(planner, result, certificate, rounds) of the certification loop
    (plancc.certification.run.certify_goal) of the plan of `res`, with
    progress and a line per round that plans again; result None when no
    plan is left."""
    from plancc.certification.run import MAX_ROUNDS, certify_goal
    from plancc.cli.progress import Progress
    from plancc.sim.engine import engine_named

    names = part.geometry.edge_names
    label = f"{part.name}: certifying {res.goal.label(names)}"
    bars = []

    def progress_of(i):
        bars.append(Progress(args.certify_trials, enabled=not args.quiet,
                             label=label if i == 0 else f"{label} (plan {i + 1})"))
        return bars[-1]

    def on_round(r):
        if bars:
            bars[-1].finish()
            if getattr(bars[-1], "tty", False) and bars[-1].last is not None:
                sys.stderr.write("\n")   # below the bar, not over it
        if not args.quiet and not r.certificate.certified:
            what = (f"{len(r.marks)} failed trials mark the cells they passed; planning again (at most "
                    f"{MAX_ROUNDS} times)" if r.marks else "no failed trial can be put on a cell")
            sys.stderr.write(f"plancc: {part.name}: {res.goal.label(names)}: not certified "
                             f"({r.certificate.successes}/{r.certificate.trials}); {what}\n")

    planner2, rounds = certify_goal(part, planner.rig, planner, res, engine_named(args.engine), start=start,
                                    progress_of=progress_of, on_round=on_round, seed=args.certify_seed,
                                    jobs=args.jobs, scheduler=args.scheduler, max_trials=args.certify_trials,
                                    use_cache=not args.no_cache)
    last = rounds[-1]
    if last.result is None:
        return planner2, None, rounds[-2].certificate, rounds
    return planner2, last.result, last.certificate, rounds


def with_header_certificate(res, cert):
    """`res` whose plan carries `cert` in its header (plan.bin version 2,
    docs/plan-format.md); the certificate was measured on the plan without it."""
    import dataclasses

    from plancc.formats.planfile import with_certificate
    from plancc.formats.planmeta import Certificate

    if res.plan.version != 2:
        return res
    stored = Certificate(cert.trials, cert.successes, cert.lower, cert.engine, cert.seed)
    return dataclasses.replace(res, plan=with_certificate(res.plan, stored))


def not_certified_reason(args, part, goal, cert, rounds) -> str:
    tries = sum(r.result is not None for r in rounds)
    again = (f" (after {tries} plans, each planned again without the cells its failed trials passed)"
             if tries > 1 else "")
    left = "; then no plan was left" if rounds[-1].result is None else ""
    return (f"{args.part}: the plan to {goal.label(part.geometry.edge_names)} is not certified: "
            f"{certificate_text(cert)}{again}{left}; --uncertified writes the first plan without certifying")


def certificate_text(c) -> str:
    return (f"{c.successes}/{c.trials} successes, Wilson 95% lower bound {100 * c.lower:.1f}% "
            f"{'>=' if c.certified else '<'} {100 * c.target:.0f}% (mu {c.mu[0]:g}..{c.mu[1]:g}, "
            f"e {c.restitution[0]:g}..{c.restitution[1]:g}, +-{c.calib_error_deg:g} deg per servo, "
            f"starts {c.starts}, {c.engine} engine, seed {c.seed})")
