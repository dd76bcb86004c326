"""`plancc flash PLAN.bin --port PORT`: upload a plan to the firmware
(docs/protocol.md). plancc.cli.main wires it in with add_flash_parser(subparsers)."""

from __future__ import annotations

import argparse
import math

from plancc.cli.progress import Progress


def _positive(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(x) or x <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive number: {text!r}")
    return x


def _count(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if n < 0 or n > 100:
        raise argparse.ArgumentTypeError(f"must be 0 ... 100: {text!r}")
    return n


def _cmd_flash(args) -> int:
    from plancc.device import flash
    from plancc.formats import planfile

    data = planfile.read_plan_bytes(args.plan)
    progress = Progress(enabled=not args.quiet, label="uploading", unit="bytes", percent=True, plain="final")
    try:
        pid = flash.flash(data, args.port, source=args.plan, baud=args.baud, reply_timeout=args.timeout,
                          retries=args.retries, progress=progress)
    finally:
        progress.finish()
    print(f"flashed {args.plan} ({len(data)} bytes) to {args.port}: the device runs plan {pid:08X}")
    return 0


def add_flash_parser(subparsers):
    """Add `flash PLAN.bin --port PORT [--baud N] [--timeout S] [--retries N] [--quiet]`;
    returns the new parser."""
    p = subparsers.add_parser(
        "flash", help="upload a plan to the firmware over a serial port",
        description="Upload a compiled plan to the palmorient firmware over a serial port "
                    "(docs/protocol.md), retransmitting corrupt or lost frames, and confirm "
                    "the plan id on the device. The device's limits (its `version` line) are "
                    "checked first: a plan it could not run is not sent. Exit code 4 when the "
                    "device is missing, silent or refuses the plan.")
    p.add_argument("plan", metavar="PLAN.bin")
    p.add_argument("--port", required=True, metavar="PORT",
                   help="serial port, e.g. /dev/ttyACM0 (or the pty the host build prints)")
    p.add_argument("--baud", type=int, default=115200, help="baud rate (default 115200)")
    p.add_argument("--timeout", type=_positive, default=1.0, metavar="S",
                   help="seconds to wait for each frame's acknowledgement (default 1)")
    p.add_argument("--retries", type=_count, default=10, metavar="N",
                   help="retransmissions per frame before giving up (default 10)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=_cmd_flash)
    return p

