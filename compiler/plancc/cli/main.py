"""The `plancc` command line (docs/cli.md).

Every PlanccError is caught here, once, and printed as one line
``plancc: error: ...``; the exit code says what kind of failure it was.
"""

from __future__ import annotations

import argparse
import json
import sys

from plancc import __version__
from plancc.cli.compile import add_compile_parser, nonnegative_number
from plancc.cli.draw import add_draw_parser
from plancc.cli.flash import add_flash_parser
from plancc.cli.show import add_show_parser, add_trajectory_parser
from plancc.cli.verify import add_verify_parser
from plancc.errors import EXIT_BAD_INPUT, ArgumentError, PlanccError

DEFAULT_MU_MAX = 0.2  # the thesis' air table (§5.2.1)
# planning model name -> transition model (plancc.mechanics.transitions.MODELS)
TRANSITION_MODEL = {"robust": "quasistatic", "thesis": "lemma9"}
COMMANDS = ("analyze", "compile", "show", "trajectory", "flash", "draw", "verify")


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage mistake as one line, exit code 2."""

    def error(self, message):  # noqa: D401 - argparse API
        raise ArgumentError("plancc", self.prog, message)


def _build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="plancc", description="Plan compiler for a two-palm parts orienter.")
    p.add_argument("--version", action="version", version=f"plancc {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    a = sub.add_parser("analyze", help="mechanical analysis of a part (stable edges, friction, tilt transitions)",
                       description="Stable edges, friction, tilt transitions, symmetry and orientability of a part.")
    a.add_argument("part", metavar="PART.json")
    a.add_argument("--mu-max", type=nonnegative_number, default=None,
                   help=f"upper bound on the friction coefficient (default: the part's mu_max, else {DEFAULT_MU_MAX})")
    a.add_argument("--rig", metavar="RIG.json", default=None,
                   help="rig parameters (default: the thesis rig, docs/rig-format.md)")
    a.add_argument("--json", action="store_true", help="print the JSON report (docs/analysis-report.md)")
    a.add_argument("--shadows", action="store_true",
                   help="with --json: include the equivalence-region shadows, sampled every degree")
    a.add_argument("--model", choices=("robust", "thesis"), default="robust",
                   help="transition model: 'robust' follows each tilt to its end (quasistatic), "
                        "'thesis' applies Lemma 9 once (default: robust)")
    a.add_argument("-o", "--output", metavar="FILE", default=None, help="write the report to FILE instead of stdout")
    a.set_defaults(run=_cmd_analyze)
    add_compile_parser(sub)
    add_show_parser(sub)
    add_trajectory_parser(sub)
    add_flash_parser(sub)
    add_draw_parser(sub)
    add_verify_parser(sub)
    return p


def _load_inputs(args):
    from plancc.formats.partfile import load_part
    from plancc.model.rig import THESIS_RIG
    from plancc.formats.rigfile import load_rig

    part = load_part(args.part)
    rig = THESIS_RIG if args.rig is None else load_rig(args.rig)
    rig = rig.in_units(part.units)
    mu_max = args.mu_max
    if mu_max is None:
        mu_max = part.mu_max if part.mu_max is not None else DEFAULT_MU_MAX
    return part, rig, mu_max


def _emit(text: str, output: str | None) -> None:
    if output is None:
        sys.stdout.write(text)
        return
    try:
        with open(output, "w", encoding="utf-8") as f:
            f.write(text)
    except OSError as e:
        raise ArgumentError(output, "", f"cannot write: {e.strerror}") from None


def _cmd_analyze(args) -> int:
    from plancc.mechanics.analysis import analysis_json, analyze
    from plancc.mechanics.report import analysis_table

    part, rig, mu_max = _load_inputs(args)
    result = analyze(part.geometry, rig, mu_max, model=TRANSITION_MODEL[args.model])
    if args.json:
        doc = analysis_json(result, part.name, part.units, part.source, shadows=args.shadows)
        text = json.dumps(doc, indent=1) + "\n"
    else:
        text = analysis_table(result, part.name, part.units)
    _emit(text, args.output)
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = _build_parser()
    try:
        if argv and not argv[0].startswith("-") and argv[0] not in COMMANDS:
            argv = ["compile", *argv]  # plancc PART.json -o plan.bin
        args = parser.parse_args(argv)
        if not getattr(args, "command", None):
            parser.print_help()
            return EXIT_BAD_INPUT
        return args.run(args)
    except PlanccError as e:
        print(f"plancc: error: {e}", file=sys.stderr)
        return e.exit_code
    except KeyboardInterrupt:
        print("plancc: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader went away (plancc ... | head): stop quietly, as other tools do
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    raise SystemExit(main())
