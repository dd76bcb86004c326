"""`plancc analyze PART.json`: the mechanical analysis of a part (docs/cli.md,
docs/analysis-report.md)."""

from __future__ import annotations

import json

from plancc import api
from plancc.cli.args import nonnegative_number
from plancc.cli.output import Output


def add_analyze_parser(sub):
    a = sub.add_parser("analyze", help="mechanical analysis of a part (stable edges, friction, tilt transitions)",
                       description="Stable edges, friction, tilt transitions, symmetry and orientability of a part.")
    a.add_argument("part", metavar="PART.json")
    a.add_argument("--mu-max", type=nonnegative_number, default=None,
                   help=f"upper bound on the friction coefficient (default: the part's mu_max, else {api.DEFAULT_MU_MAX})")
    a.add_argument("--rig", metavar="RIG.json", default=None,
                   help="rig parameters (default: the thesis rig, docs/rig-format.md)")
    a.add_argument("--json", action="store_true", help="print the JSON report (docs/analysis-report.md)")
    a.add_argument("--shadows", action="store_true",
                   help="with --json: include the equivalence-region shadows, sampled every degree")
    a.add_argument("--model", choices=("robust", "thesis"), default="robust",
                   help="transition model: 'robust' follows each tilt to its end (quasistatic), "
                        "'thesis' applies Lemma 9 once (default: robust)")
    a.add_argument("-o", "--output", metavar="FILE", default=None, help="write the report to FILE instead of stdout")
    a.set_defaults(run=run_analyze)
    return a


def run_analyze(args) -> int:
    from plancc.mechanics.analysis import analysis_json, analyze
    from plancc.mechanics.report import analysis_table
    from plancc.planning.models import model_named

    part, rig, mu_max = api.load_inputs(args.part, args.rig, args.mu_max)
    result = analyze(part.geometry, rig, mu_max, model=model_named(args.model).transitions)
    if args.json:
        doc = analysis_json(result, part.name, part.units, part.source, shadows=args.shadows)
        text = json.dumps(doc, indent=1) + "\n"
    else:
        text = analysis_table(result, part.name, part.units)
    with Output(args.output) as out:
        out.write(text)
    return 0
