"""`plancc flash PLAN.bin --port PORT`: upload a plan to the firmware
(docs/protocol.md). plancc.cli.main wires it in with add_flash_parser(subparsers)."""

from __future__ import annotations

import sys

from plancc.cli.args import int_type, positive_number
from plancc.cli.progress import Progress


def _cmd_flash(args) -> int:
    from plancc.device import flash
    from plancc.formats import planfile

    data = planfile.read_plan_bytes(args.plan)
    prepare = None
    if args.rig:
        from plancc.device import limits
        from plancc.formats.rigfile import load_rig

        rig = load_rig(args.rig)
        flash.check_plan_bytes(data, args.plan)
        limits.check_plan_against_rig(data, rig, args.rig, args.port)

        def prepare(dev):
            for line in limits.apply_rig_limits(dev, rig, args.rig):
                if not args.quiet:
                    print(f"{args.port}: {line}", file=sys.stderr)
            if not args.quiet:
                print(f"{args.port}: save (the limits of {args.rig})", file=sys.stderr)
    progress = Progress(enabled=not args.quiet, label="uploading", unit="bytes", percent=True, plain="final")
    try:
        pid = flash.flash(data, args.port, source=args.plan, baud=args.baud, reply_timeout=args.timeout,
                          retries=args.retries, progress=progress, prepare=prepare)
    finally:
        progress.finish()
    print(f"flashed {args.plan} ({len(data)} bytes) to {args.port}: the device runs plan {pid:08X}")
    return 0


def add_flash_parser(subparsers):
    """Add `flash PLAN.bin --port PORT [--rig RIG.json] [--baud N] [--timeout S] [--retries N] [--quiet]`;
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
    p.add_argument("--rig", metavar="RIG.json", default=None,
                   help="first set and save the device's limits from this rig file (phi_min, the palms' "
                        "travel, omega_max: docs/rig-setup.md); a plan that needs more than the rig allows "
                        "is refused before the device is touched")
    p.add_argument("--baud", type=int, default=115200, help="baud rate (default 115200)")
    p.add_argument("--timeout", type=positive_number, default=1.0, metavar="S",
                   help="seconds to wait for each frame's acknowledgement (default 1)")
    p.add_argument("--retries", type=int_type(0, 100, "--retries"), default=10, metavar="N",
                   help="retransmissions per frame before giving up (default 10)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=_cmd_flash)
    return p

