"""`plancc draw part|plan|graph|shadows ... -o FILE.svg|FILE.png`: pictures of
a part, a plan, the transition graph and the equivalence-region shadows
(docs/cli.md, docs/pictures.md).

`add_draw_parser(subparsers)` adds the sub-command; each picture sets `run=`
to a handler that returns the exit code. The output format comes from the
extension of -o (checked before anything is computed); bad files raise
PartError / RigError / PlanError, bad arguments ArgumentError (exit code 2);
the caller prints them.
"""

from __future__ import annotations

import math

from plancc import api
from plancc.cli.args import int_type, nonnegative_number
from plancc.planning.models import model_named

PICTURES = ("part", "plan", "graph", "shadows")


def _plan(path):
    return api.load_plan(path)[0]


def _cmd_part(args) -> int:
    from plancc.draw.common import picture_format, save_figure
    from plancc.draw.part import part_figure
    from plancc.formats.partfile import load_part

    picture_format(args.output)
    part = load_part(args.part)
    save_figure(part_figure(part.geometry, part.vertices, part.name, part.units, part.holes), args.output)
    return 0


def _cmd_plan(args) -> int:
    from plancc.draw.common import picture_format, save_figure
    from plancc.draw.plan import plan_title, strip_figure

    picture_format(args.output)
    part, rig = api.load_part_and_rig(args.part, args.rig)
    plan = _plan(args.plan)
    analysis, model, _where = api.plan_model(plan, part.geometry, rig, args.plan, args.calibration)
    fig = strip_figure(plan, part.geometry, rig, part.vertices,
                       plan_title(plan, part.name, part.geometry.edge_names, model), args.plan, args.columns,
                       analysis)
    save_figure(fig, args.output)
    return 0


def _cmd_graph(args) -> int:
    from plancc.mechanics.analysis import analyze
    from plancc.draw.common import picture_format, save_figure
    from plancc.draw.graph import graph_figure

    picture_format(args.output)
    part, rig, mu_max = api.load_inputs(args.part, args.rig, args.mu_max)
    a = analyze(part.geometry, rig, mu_max, model=model_named(args.model).transitions)
    title = (f"{part.name}: transition graph ({args.model} model, μ_max {mu_max:g}, "
             f"tilts at φ ≥ {math.degrees(rig.tilt_phi_range()[0]):.1f}°)")
    save_figure(graph_figure(a, title), args.output)
    return 0


def _cmd_shadows(args) -> int:
    from plancc.draw.common import picture_format, save_figure
    from plancc.draw.shadows import shadows_figure
    from plancc.errors import ArgumentError
    from plancc.plan.replay import expected_states
    from plancc.plan.trajectory import waypoints
    from plancc.mechanics.transitions import rest_states

    picture_format(args.output)
    part, rig = api.load_part_and_rig(args.part, args.rig)
    geom = part.geometry
    rests = rest_states(geom)
    if args.state:
        states = []
        for text in args.state:
            s = api.parse_state(part, text, "--state")
            if s not in rests:
                raise ArgumentError("plancc", "--state", f"{text}: not a rest state (the edge is unstable)")
            if s not in states:
                states.append(s)
    else:
        states = rests
    way = exp = None
    title = f"{part.name}: equivalence-region shadows"
    if args.plan is not None:
        plan = _plan(args.plan)
        analysis, _model, _where = api.plan_model(plan, geom, rig, args.plan, args.calibration)
        start = set(rests) if plan.start is None else {plan.start}
        exp = [start] + [set(e["states"]) for e in expected_states(plan, geom, rig, args.plan, analysis)]
        way = waypoints(plan)
        title += f" and the plan's path (0 = loading pose, {len(plan.steps)} steps)"
    save_figure(shadows_figure(geom, states, rig.tilt_phi_range()[0], title, way, exp), args.output)
    return 0


def add_draw_parser(subparsers):
    """Add `draw part|plan|graph|shadows`; returns the new parser."""
    d = subparsers.add_parser("draw", help="draw a part, a plan, the transition graph or the shadows (SVG/PNG)",
                              description="Pictures as SVG or PNG, by the extension of -o "
                                          "(docs/pictures.md).")
    sub = d.add_subparsers(dest="picture", metavar="PICTURE", required=True,
                           parser_class=type(d))
    out_help = "the picture to write: FILE.svg or FILE.png"

    p = sub.add_parser("part", help="the part: outline, hull, edge names, CG, stable edges, vertex indices",
                       description="The part's outline and hull, edges by name, CG, stable edges, vertex indices.")
    p.add_argument("part", metavar="PART.json")
    p.add_argument("-o", "--output", metavar="FILE", required=True, help=out_help)
    p.set_defaults(run=_cmd_part)

    p = sub.add_parser("plan", help="a strip of cone snapshots: the loading pose and every step's end",
                       description="One panel per pose: the palms and the part in its expected state(s).")
    p.add_argument("part", metavar="PART.json")
    p.add_argument("plan", metavar="PLAN.bin")
    p.add_argument("-o", "--output", metavar="FILE", required=True, help=out_help)
    p.add_argument("--rig", metavar="RIG.json", default=None,
                   help="the rig the plan was made for (default: the thesis rig)")
    p.add_argument("--columns", type=int_type(1, 50, "--columns"), default=5, metavar="N", help="panels per row (default 5)")
    p.add_argument("--calibration", metavar="TABLE.json", default=None,
                   help="a calibrated plan's table (default: found in the calibration cache from the header)")
    p.set_defaults(run=_cmd_plan)

    p = sub.add_parser("graph", help="the transition graph (states, tilt arcs with their phi intervals)",
                       description="The transition graph of the analysis (thesis Figure 3.8).")
    p.add_argument("part", metavar="PART.json")
    p.add_argument("-o", "--output", metavar="FILE", required=True, help=out_help)
    p.add_argument("--mu-max", type=nonnegative_number, default=None,
                   help="friction bound (default: the part's mu_max, else 0.2)")
    p.add_argument("--rig", metavar="RIG.json", default=None, help="rig parameters (default: the thesis rig)")
    p.add_argument("--model", choices=("robust", "thesis"), default="robust",
                   help="transition model, as for analyze (default: robust)")
    p.set_defaults(run=_cmd_graph)

    p = sub.add_parser("shadows", help="the equivalence-region shadows in the (phi, beta) plane, with a plan's path",
                       description="The shadows of the rest states (thesis Figures 3.6/3.7); with a plan, its "
                                   "(phi, beta) path on them.")
    p.add_argument("part", metavar="PART.json")
    p.add_argument("plan", metavar="PLAN.bin", nargs="?", default=None)
    p.add_argument("-o", "--output", metavar="FILE", required=True, help=out_help)
    p.add_argument("--rig", metavar="RIG.json", default=None, help="rig parameters (default: the thesis rig)")
    p.add_argument("--state", metavar="EDGE:PALM", action="append", default=None,
                   help="draw only this rest state (repeatable; default: every rest state)")
    p.add_argument("--calibration", metavar="TABLE.json", default=None,
                   help="with a calibrated plan: its table (default: found in the calibration cache)")
    p.set_defaults(run=_cmd_shadows)
    return d
