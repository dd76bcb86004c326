"""`plancc show` and `plancc trajectory`: look at a compiled plan.bin
(docs/plan-format.md).

`add_show_parser(subparsers)` and `add_trajectory_parser(subparsers)` add the
sub-commands to an argparse sub-parsers object; each sets `run=` to a
handler that returns the exit code. Bad files raise PlanError, bad
arguments ArgumentError (plancc.errors); the caller prints them.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from plancc.errors import ArgumentError
from plancc.formats.planfile import (FLAG_SLIDING_TRANSFER, FLAG_THESIS_MODEL, FLAG_UNKNOWN_START, VERSION, Plan,
                             decode_plan, plan_id, read_plan_bytes)
from plancc.plan import trajectory as tr

DEFAULT_RATE = 50.0
MAX_RATE = 10_000.0
# --csv refuses to write more rows than this (about 0.5 GB of text).
MAX_CSV_ROWS = 10_000_000
_CHUNK = 65_536

STATE_NOTE = ("states are EDGE:PALM with EDGE the hull edge index; edge names are not "
              "stored in the plan file and the part is not known here")


def state_label(state) -> str | None:
    """'EDGE:PALM' with the edge index, or None for an unknown start."""
    return None if state is None else f"{state.edge}:{state.palm}"


def _deg(x: float) -> float:
    return math.degrees(x)


def show_rows(plan: Plan) -> list[dict]:
    """One dict per step, in order: step (from 1), kind, the end point (phi,
    beta in rad and deg), both palm angles at the end (deg), omega (rad/s),
    dwell (s), the motion's length (deg of the faster palm) and duration (s),
    and when the step starts (s)."""
    rows = []
    for i, (s, seg) in enumerate(zip(plan.steps, tr.segments(plan)), 1):
        psi_l, psi_r = tr.palm_angles(s.phi, s.beta)
        rows.append({
            "step": i,
            "kind": s.kind,
            "phi": s.phi,
            "beta": s.beta,
            "phi_deg": _deg(s.phi),
            "beta_deg": _deg(s.beta),
            "psi_left_deg": _deg(psi_l),
            "psi_right_deg": _deg(psi_r),
            "omega": s.omega,
            "dwell": s.dwell,
            "length_deg": _deg(seg.length),
            "duration": seg.duration,
            "t_start": seg.t_start,
        })
    return rows


def show_json(plan: Plan, pid: int) -> dict:
    """What `plancc show --json` prints."""
    flags = ((FLAG_UNKNOWN_START if plan.start is None else 0)
             | (FLAG_THESIS_MODEL if plan.thesis_model else 0)
             | (FLAG_SLIDING_TRANSFER if plan.sliding_transfer else 0))
    psi_l, psi_r = tr.palm_angles(plan.load_phi, plan.load_beta)
    return {
        "version": VERSION,
        "flags": {"value": flags, "unknown_start": plan.start is None,
                  "thesis_model": plan.thesis_model, "sliding_transfer": plan.sliding_transfer},
        "state_note": STATE_NOTE,
        "start": state_label(plan.start),
        "goal": state_label(plan.goal),
        "edge_count": plan.edge_count,
        "mu_max": plan.mu_max,
        "restitution": plan.restitution,
        "loading_pose": {"phi": plan.load_phi, "beta": plan.load_beta,
                         "phi_deg": _deg(plan.load_phi), "beta_deg": _deg(plan.load_beta),
                         "psi_left_deg": _deg(psi_l), "psi_right_deg": _deg(psi_r)},
        "accel": plan.accel,
        "fingerprint": f"0x{plan.fingerprint:08X}",
        "plan_id": f"0x{pid:08X}",
        "margin_min_deg": plan.margin_min_deg,
        "steps": show_rows(plan),
        "cycle_time": tr.duration(plan),
    }


def show_text(plan: Plan, pid: int) -> str:
    """What `plancc show` prints: the header, then one line per step."""
    d = show_json(plan, pid)
    flags = [name for name in ("unknown_start", "thesis_model", "sliding_transfer") if d["flags"][name]]
    lp = d["loading_pose"]
    lines = [
        f"plan.bin version {d['version']}, plan id {d['plan_id']}, {len(plan.steps)} steps",
        f"flags 0x{d['flags']['value']:02X}" + (f" ({', '.join(flags)})" if flags else ""),
        f"start {d['start'] or 'unknown (homing plan)'}, goal {d['goal']}; "
        f"part with {plan.edge_count} hull edges, fingerprint {d['fingerprint']}",
        f"  ({STATE_NOTE})",
        f"mu_max {plan.mu_max:g}, restitution e {plan.restitution:g}, accel {plan.accel:g} rad/s^2, "
        f"smallest phi margin {plan.margin_min_deg:.2f} deg",
        f"loading pose: phi {lp['phi_deg']:.2f} deg, beta {lp['beta_deg']:.2f} deg "
        f"(psi_L {lp['psi_left_deg']:.2f}, psi_R {lp['psi_right_deg']:.2f} deg)",
        "",
        f"{'step':>4} {'kind':<18} {'phi deg':>8} {'beta deg':>8} {'psi_L deg':>9} {'psi_R deg':>9} "
        f"{'omega':>7} {'dwell s':>7} {'move s':>7}",
    ]
    for r in d["steps"]:
        lines.append(f"{r['step']:>4} {r['kind']:<18} {r['phi_deg']:8.2f} {r['beta_deg']:8.2f} "
                     f"{r['psi_left_deg']:9.2f} {r['psi_right_deg']:9.2f} {r['omega']:7.3f} "
                     f"{r['dwell']:7.2f} {r['duration']:7.3f}")
    lines += ["", f"cycle time {d['cycle_time']:.3f} s (omega in rad/s; 'move s' is the motion, "
                  f"without the dwell)"]
    return "\n".join(lines) + "\n"


def _load(path: str) -> tuple[Plan, int]:
    data = read_plan_bytes(path)
    plan = decode_plan(data, path)
    return plan, plan_id(data)


class _Output:
    """stdout, or the file given with -o (write errors become ArgumentError)."""

    def __init__(self, path: str | None):
        self.path = path
        self.f = None

    def __enter__(self):
        if self.path is None:
            self.f = sys.stdout
        else:
            try:
                self.f = open(self.path, "w", encoding="utf-8", newline="\n")
            except OSError as e:
                raise ArgumentError(self.path, "", f"cannot write: {e.strerror or e}") from None
        return self

    def write(self, text: str) -> None:
        try:
            self.f.write(text)
        except OSError as e:
            raise ArgumentError(self.path or "stdout", "", f"cannot write: {e.strerror or e}") from None

    def __exit__(self, *exc):
        if self.path is not None and self.f is not None:
            try:
                self.f.close()
            except OSError as e:
                if exc[0] is None:
                    raise ArgumentError(self.path, "", f"cannot write: {e.strerror or e}") from None
        return False


def _with_part(plan: Plan, args, doc: dict) -> dict:
    """Add the expected states and margins (show --part)."""
    from plancc.plan.replay import expected_states
    from plancc.formats.partfile import load_part
    from plancc.model.rig import THESIS_RIG
    from plancc.formats.rigfile import load_rig

    part = load_part(args.part)
    rig = (THESIS_RIG if args.rig is None else load_rig(args.rig)).in_units(part.units)
    names = part.geometry.edge_names
    for row, exp in zip(doc["steps"], expected_states(plan, part.geometry, rig, args.plan)):
        row["expected"] = [s.label(names) if s.edge >= 0 else "?" for s in exp["states"]]
        row["margin_deg"] = exp["margin_deg"]
    doc["part"] = part.name
    return doc


def _cmd_show(args) -> int:
    plan, pid = _load(args.plan)
    doc = show_json(plan, pid)
    if getattr(args, "part", None):
        doc = _with_part(plan, args, doc)
    if args.json:
        text = json.dumps(doc, indent=1) + "\n"
    else:
        text = show_text(plan, pid)
        if "part" in doc:
            text += f"\nexpected states after each step (part {doc['part']}; margin: to the nearest opening where one of the moving states would end elsewhere):\n"
            for r in doc["steps"]:
                m = "" if r["margin_deg"] is None else f"  margin {r['margin_deg']:.1f} deg"
                text += f"{r['step']:>4} {r['kind']:<18} -> {{{', '.join(r['expected'])}}}{m}\n"
    with _Output(getattr(args, "output", None)) as out:
        out.write(text)
    return 0


def _rate(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(x) or x <= 0 or x > MAX_RATE:
        raise argparse.ArgumentTypeError(f"rate must be a positive finite number <= {MAX_RATE:g} Hz: {text!r}")
    return x


def _csv_lines(rows) -> str:
    return "".join(",".join(f"{x:.9g}" for x in r) + "\n" for r in rows.tolist())


def _cmd_trajectory(args) -> int:
    plan, _pid = _load(args.plan)
    rate = args.rate
    n = tr.sample_count(plan, rate)
    segs = tr.segments(plan)
    with _Output(args.output) as out:
        if args.csv:
            if n > MAX_CSV_ROWS:
                raise ArgumentError("plancc", "--rate",
                                    f"{n} samples at {rate:g} Hz is over the limit of {MAX_CSV_ROWS}; "
                                    f"lower the rate")
            out.write(",".join(tr.COLUMNS) + "\n")
            for k0 in range(0, n, _CHUNK):
                out.write(_csv_lines(tr.sample_rows(plan, rate, k0, min(n, k0 + _CHUNK), segs)))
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
    p.set_defaults(run=_cmd_show)
    return p


def add_trajectory_parser(subparsers):
    """Add `trajectory PLAN.bin [--rate HZ] [--csv] [-o FILE]`; returns the new parser."""
    p = subparsers.add_parser("trajectory", help="sample the palm motion of a plan",
                              description="Sample the motion profile of a plan.bin file "
                                          "(docs/plan-format.md, 'Motion profile').")
    p.add_argument("plan", metavar="PLAN.bin")
    p.add_argument("--rate", type=_rate, default=DEFAULT_RATE, metavar="HZ",
                   help=f"samples per second, > 0 and <= {MAX_RATE:g} (default {DEFAULT_RATE:g})")
    p.add_argument("--csv", action="store_true",
                   help="print the samples as CSV t,phi,beta,psi_left,psi_right (s, rad)")
    p.add_argument("-o", "--output", metavar="FILE", default=None, help="write to FILE instead of stdout")
    p.set_defaults(run=_cmd_trajectory)
    return p
