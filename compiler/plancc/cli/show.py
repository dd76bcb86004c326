"""`plancc show` and `plancc trajectory`: look at a compiled plan.bin
(docs/plan-format.md).

`add_show_parser(subparsers)` and `add_trajectory_parser(subparsers)` add the
sub-commands to an argparse sub-parsers object; each sets `run=` to a
handler that returns the exit code. Bad files raise PlanError, bad
arguments ArgumentError (plancc.errors); the caller prints them.
"""

from __future__ import annotations

import json
import math

from plancc import api
from plancc.cli.args import MAX_RATE, rate_type
from plancc.cli.output import Output
from plancc.errors import ArgumentError
from plancc.formats.planfile import Plan
from plancc.plan import trajectory as tr
from plancc.plan.describe import show_json, show_text

DEFAULT_RATE = 50.0
# --csv refuses to write more rows than this (about 0.5 GB of text).
MAX_CSV_ROWS = 10_000_000
_CHUNK = 65_536

def _with_part(plan: Plan, pid: int, args):
    """(doc, part): show_json with the part's edge names, the expected states
    and margins in the plan's own model (show --part)."""
    from plancc.plan.replay import expected_states

    part, rig = api.load_part_and_rig(args.part, args.rig)
    names = part.geometry.edge_names
    analysis, model, where = api.plan_model(plan, part.geometry, rig, args.plan, getattr(args, "calibration", None))
    doc = show_json(plan, pid, names)
    for row, exp in zip(doc["steps"], expected_states(plan, part.geometry, rig, args.plan, analysis)):
        row["expected"] = [s.label(names) if s.edge >= 0 else "?" for s in exp["states"]]
        row["margin_deg"] = exp["margin_deg"]
    doc["part"] = part.name
    doc["replay"] = {"model": model, "source": where}
    return doc, names


def _cmd_show(args) -> int:
    if getattr(args, "calibration", None) is not None and not getattr(args, "part", None):
        raise ArgumentError("plancc show", "--calibration", "replays the plan, so it needs --part PART.json")
    plan, pid = api.load_plan(args.plan)
    names = None
    if getattr(args, "part", None):
        doc, names = _with_part(plan, pid, args)
    else:
        doc = show_json(plan, pid)
    if args.json:
        text = json.dumps(doc, indent=1) + "\n"
    else:
        text = show_text(plan, pid, names)
        if "part" in doc:
            text += (f"\nexpected states after each step (part {doc['part']}, replayed with "
                     f"{doc['replay']['source']}; margin: to the nearest opening where one of the moving "
                     f"states would end elsewhere):\n")
            for r in doc["steps"]:
                m = "" if r["margin_deg"] is None else f"  margin {r['margin_deg']:.1f} deg"
                text += f"{r['step']:>4} {r['kind']:<18} -> {{{', '.join(r['expected'])}}}{m}\n"
    with Output(getattr(args, "output", None)) as out:
        out.write(text)
    return 0


def _csv_lines(rows) -> str:
    return "".join(",".join(f"{x:.9g}" for x in r) + "\n" for r in rows.tolist())


def _servo_cal(args) -> dict:
    """The servo table of --cal-left / --cal-right (default: the firmware's)."""
    from plancc.device.servo import NOMINAL_CAL, parse_points

    cal = dict(NOMINAL_CAL)
    for palm, text in (("left", args.cal_left), ("right", args.cal_right)):
        if text is not None:
            try:
                cal[palm] = parse_points(text)
            except ValueError as e:
                raise ArgumentError("plancc trajectory", f"--cal-{palm}", str(e)) from None
    return cal


def _with_pulses(rows, cal):
    """The rows with the two servo pulses (us) appended, as the firmware computes them."""
    import numpy as np

    from plancc.device.servo import pulse_us

    rows = np.asarray(rows, dtype=float)
    left = [pulse_us(p, "left", cal) for p in rows[:, 3]]
    right = [pulse_us(p, "right", cal) for p in rows[:, 4]]
    return np.column_stack([rows, left, right])


def _cmd_trajectory(args) -> int:
    plan, _pid = api.load_plan(args.plan)
    rate = args.rate
    n = tr.sample_count(plan, rate)
    segs = tr.segments(plan)
    with Output(args.output) as out:
        if args.csv:
            if n > MAX_CSV_ROWS:
                raise ArgumentError("plancc", "--rate",
                                    f"{n} samples at {rate:g} Hz is over the limit of {MAX_CSV_ROWS}; "
                                    f"lower the rate")
            cal = _servo_cal(args) if args.pulses else None
            out.write(",".join(tr.COLUMNS + (("pulse_left_us", "pulse_right_us") if cal else ())) + "\n")
            for k0 in range(0, n, _CHUNK):
                rows = tr.sample_rows(plan, rate, k0, min(n, k0 + _CHUNK), segs)
                if cal:
                    rows = _with_pulses(rows, cal)
                out.write(_csv_lines(rows))
        else:
            ext = tr.palm_extremes(plan)
            total = tr.duration(plan)
            lines = [f"cycle time {total:.3f} s, {len(plan.steps)} steps; "
                     f"{n} samples at {rate:g} Hz (t = 0 … {(n - 1) / rate:.3f} s)"]
            for name, label in (("psi_left", "left palm "), ("psi_right", "right palm")):
                lo, hi = ext[name]
                lines.append(f"{label} psi {math.degrees(lo):8.2f} … {math.degrees(hi):8.2f} deg "
                             f"({lo:.4f} … {hi:.4f} rad)")
            lines.append("(use --csv for the samples: t,phi,beta,psi_left,psi_right)")
            out.write("\n".join(lines) + "\n")
    return 0


def add_show_parser(subparsers):
    """Add `show PLAN.bin [--json] [-o FILE]`; returns the new parser."""
    p = subparsers.add_parser("show", help="print a compiled plan (header and steps)",
                              description="Print the header and the steps of a plan.bin file "
                                          "(docs/plan-format.md).")
    p.add_argument("plan", metavar="PLAN.bin")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("-o", "--output", metavar="FILE", default=None, help="write to FILE instead of stdout")
    p.add_argument("--part", metavar="PART.json", default=None,
                   help="the part the plan was made for: adds the expected states and margins")
    p.add_argument("--rig", metavar="RIG.json", default=None, help="with --part: the rig (default: the thesis rig)")
    p.add_argument("--calibration", metavar="TABLE.json", default=None,
                   help="with --part: a calibrated plan's table (default: found in the calibration cache "
                        "from the plan's header)")
    p.set_defaults(run=_cmd_show)
    return p


def add_trajectory_parser(subparsers):
    """Add `trajectory PLAN.bin [--rate HZ] [--csv] [-o FILE]`; returns the new parser."""
    p = subparsers.add_parser("trajectory", help="sample the palm motion of a plan",
                              description="Sample the motion profile of a plan.bin file "
                                          "(docs/plan-format.md, 'Motion profile').")
    p.add_argument("plan", metavar="PLAN.bin")
    p.add_argument("--rate", type=rate_type, default=DEFAULT_RATE, metavar="HZ",
                   help=f"samples per second, > 0 and <= {MAX_RATE:g} (default {DEFAULT_RATE:g})")
    p.add_argument("--csv", action="store_true",
                   help="print the samples as CSV t,phi,beta,psi_left,psi_right (s, rad)")
    p.add_argument("--pulses", action="store_true",
                   help="with --csv: add the servo pulses pulse_left_us,pulse_right_us the firmware "
                        "sends for each sample (its default calibration, or --cal-left/--cal-right)")
    p.add_argument("--cal-left", metavar="DEG:US,DEG:US", default=None,
                   help="with --pulses: the left servo's two calibration points (default 90:1450,180:2250)")
    p.add_argument("--cal-right", metavar="DEG:US,DEG:US", default=None,
                   help="with --pulses: the right servo's two calibration points (default 0:1025,90:1825)")
    p.add_argument("-o", "--output", metavar="FILE", default=None, help="write to FILE instead of stdout")
    p.set_defaults(run=_cmd_trajectory)
    return p
