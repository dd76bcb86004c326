"""The `plancc` command line (docs/cli.md).

Every PlanccError is caught here, once, and printed as one line
``plancc: error: ...``; the exit code says what kind of failure it was.
"""

from __future__ import annotations

import argparse
import signal
import sys

from plancc import __version__
from plancc.cli.analyze import add_analyze_parser
from plancc.cli.compile import add_compile_parser
from plancc.cli.draw import add_draw_parser
from plancc.cli.flash import add_flash_parser
from plancc.cli.part import add_part_parser
from plancc.cli.rig import add_rig_parser
from plancc.cli.show import add_show_parser, add_trajectory_parser
from plancc.cli.verify import add_verify_parser
from plancc.errors import EXIT_BAD_INPUT, ArgumentError, PlanccError

COMMANDS = ("analyze", "compile", "show", "trajectory", "flash", "draw", "verify", "part", "rig")


class Parser(argparse.ArgumentParser):
    """argparse that reports a usage mistake as one line, exit code 2."""

    def error(self, message):  # noqa: D401 - argparse API
        raise ArgumentError(self.prog, "", message)


def _unknown_command(word: str) -> ArgumentError | None:
    """`plancc WORD ...` where WORD is neither a command nor a part file:
    the error that says so (with the nearest command), else None."""
    import difflib
    import os

    if word.endswith(".json") or os.path.exists(word):
        return None   # plancc PART.json -o plan.bin
    near = difflib.get_close_matches(word, COMMANDS, n=1)
    hint = f"; did you mean '{near[0]}'?" if near else ""
    return ArgumentError("plancc", "", f"unknown command '{word}' (commands: {', '.join(COMMANDS)}; "
                                       f"or plancc PART.json -o PLAN.bin){hint}")


def _build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="plancc", description="Plan compiler for a two-palm parts orienter.")
    p.add_argument("--version", action="version", version=f"plancc {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=Parser, metavar="COMMAND")
    add_analyze_parser(sub)
    add_compile_parser(sub)
    add_show_parser(sub)
    add_trajectory_parser(sub)
    add_flash_parser(sub)
    add_draw_parser(sub)
    add_verify_parser(sub)
    add_part_parser(sub)
    add_rig_parser(sub)
    return p


class Terminated(Exception):
    """SIGTERM arrived: unwind (which ends the worker processes), then exit 143."""


def _on_sigterm(signum, frame):
    raise Terminated()


def main(argv: list[str] | None = None) -> int:
    try:
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:   # not the main thread: no handler of our own
        return _main(argv)
    try:
        return _main(argv)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _main(argv: list[str] | None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = _build_parser()
    try:
        if argv and not argv[0].startswith("-") and argv[0] not in COMMANDS:
            unknown = _unknown_command(argv[0])
            if unknown is not None:
                raise unknown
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
    except Terminated:
        print("plancc: terminated", file=sys.stderr)
        return 143
    except BrokenPipeError:
        # the reader went away (plancc ... | head): stop quietly, as other tools do
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    raise SystemExit(main())
