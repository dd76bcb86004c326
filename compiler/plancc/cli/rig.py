"""`plancc rig calibrate --port PORT`: the guided rig measurement
(docs/rig-setup.md): servo calibration and its check (the servo error),
the slip test on both palms, then restitution and gravity asked (or given
as options), written into a rig file. The steps on the device are plancc.device.rigsetup; here
the questions and answers (standard input, one line each: scripted in
tests and CI) and the file."""

from __future__ import annotations

import argparse
import json
import math
import os
import queue
import sys
import threading

from plancc.cli.args import degrees_type, int_type, nonnegative_number, positive_number, range_type
from plancc.errors import ArgumentError

G_M_S2 = 9.80665
DEFAULT_RESTITUTION = (0.0, 0.3)   # the planner's default range (plancc compile --restitution-range)
DEFAULT_CALIB_ERROR = 5.0          # the planner's default (--calib-error)
_UNIT_M = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254}


class LineUI:
    """Questions on standard error, answers from a stream (standard input),
    read by a thread so that the slip test can watch for a key (a line)
    while it reads the device."""

    def __init__(self, answers=None, out=None):
        self.out = sys.stderr if out is None else out
        self.lines: queue.Queue = queue.Queue()
        self.tty = bool(getattr(self.out, "isatty", lambda: False)())
        self._shown = 0.0
        src = sys.stdin if answers is None else answers
        threading.Thread(target=self._read, args=(src,), daemon=True).start()

    def _read(self, src) -> None:
        try:
            for line in src:
                self.lines.put(line.rstrip("\r\n"))
        except (OSError, ValueError):
            pass
        self.lines.put(None)   # the end of the answers

    def _next(self, what: str) -> str:
        got = self.lines.get()
        if got is None:
            self.lines.put(None)
            raise ArgumentError("standard input", "", f"ended while waiting for: {what.strip()} "
                                                      f"(run it at a terminal, or give the answers one a line)")
        return got

    def say(self, text: str) -> None:
        self._end_show()
        print(text, file=self.out, flush=True)

    def ask(self, prompt: str) -> str:
        self._end_show()
        print(prompt, file=self.out, end="" if self.tty else "\n", flush=True)
        return self._next(prompt)

    def key_pressed(self) -> bool:
        if self.lines.empty():
            return False
        got = self.lines.get()
        if got is None:
            self.lines.put(None)
            raise ArgumentError("standard input", "", "ended during the slip test (the key is a line: Enter)")
        return True

    def show(self, text: str) -> None:
        import time

        if self.tty:
            print("\r" + text, file=self.out, end="", flush=True)
            self._shown = 1.0
        elif time.monotonic() - self._shown >= 2.0:   # a plain line every 2 s
            print(text, file=self.out, flush=True)
            self._shown = time.monotonic()

    def _end_show(self) -> None:
        if self.tty and self._shown:
            print(file=self.out)
            self._shown = 0.0


def _ask_value(ui, prompt: str, parse, default):
    """Ask until the answer parses (Enter: the default)."""
    while True:
        a = ui.ask(prompt).strip()
        if not a:
            return default
        try:
            return parse(a)
        except Exception as e:  # noqa: BLE001 - argparse types raise ArgumentTypeError, ValueError
            ui.say(f"not usable: {e}")


def _paths(args):
    """(the rig file read, or None; the file written)."""
    src, out = args.rig, args.output
    if out is None and src is None:
        raise ArgumentError("plancc rig calibrate", "", "give --rig RIG.json (updated in place) or "
                                                         "-o OUT.json (written)")
    if out is None:
        return src, src
    if src is None:
        return (out if os.path.exists(out) else None), out
    if os.path.exists(out) and os.path.abspath(out) != os.path.abspath(src):
        raise ArgumentError(out, "", "exists already and is not the --rig file: nothing is overwritten "
                                     "(--rig it to update it, or another -o)")
    return src, out


def _tilt(text: str) -> float:
    """argparse type: the palms' plane's tilt, 0 < DEG <= 90."""
    x = degrees_type(90.0)(text)
    if x <= 0:
        raise argparse.ArgumentTypeError("a horizontal table has no gravity along it: the tilt must be > 0 deg")
    return x


def _gravity(ui, args, units: str, current: float | None):
    """g along the palms' plane in the rig's units, from the plane's tilt."""
    if args.gravity is not None:
        return args.gravity
    tilt = args.table_tilt
    if tilt is None:
        keep = f"keep {current:g} {units}/s^2" if current is not None else "90 (a vertical rig)"
        tilt = _ask_value(ui, f"Tilt of the palms' plane from horizontal, degrees (90: a vertical rig; "
                              f"Enter: {keep}): ", _tilt, None)
        if tilt is None:
            if current is not None:
                return current
            tilt = 90.0
    return round(G_M_S2 * math.sin(math.radians(tilt)) / _UNIT_M[units], 4)


def _cmd_calibrate(args) -> int:
    from plancc.device import rigsetup
    from plancc.device.flash import Device, open_port
    from plancc.formats.rigfile import read_rig_dict, updated_rig_text
    from plancc.cli.output import write_file

    src, out = _paths(args)
    data = read_rig_dict(src) if src is not None else {}
    units = data.get("units", args.units)
    ui = LineUI()
    ser = open_port(args.port, args.baud)
    try:
        dev = Device(ser, args.port)
        dev.sync()
        rigsetup.start(dev, ui)
        if not args.skip_servos:
            rigsetup.calibrate_servos(dev, ui)
        calib = args.calib_error
        if calib is None:
            calib = rigsetup.servo_error(dev, ui)
            if calib is not None:
                ui.say(f"servo error: {calib:g} deg (the largest difference + {rigsetup.PLAY_DEG:g} deg)")
        angles = rigsetup.slip_test(dev, ui, args.runs, args.slip_speed)
    finally:
        ser.close()
    every = angles["left"] + angles["right"]
    if not every:
        raise ArgumentError(args.port, "", "no slip test run counted (the part never slid): nothing written")
    lo, hi = rigsetup.mu_range(every, args.mu_margin)
    restitution = args.restitution_range or _ask_value(
        ui, f"Restitution of the part on the palms, LO..HI (docs/rig-setup.md has a table; Enter: "
            f"{DEFAULT_RESTITUTION[0]:g}..{DEFAULT_RESTITUTION[1]:g}): ", range_type(1.0), DEFAULT_RESTITUTION)
    if calib is None:   # the check skipped
        calib = _ask_value(ui, f"Largest servo error left after calibration, degrees (docs/rig-setup.md; "
                               f"Enter: {DEFAULT_CALIB_ERROR:g}): ", degrees_type(45.0), DEFAULT_CALIB_ERROR)
    gravity = _gravity(ui, args, units, data.get("gravity"))
    changes = {"mu_range": [round(lo, 4), round(hi, 4)], "restitution_range": list(restitution),
               "calib_error_deg": calib, "gravity": gravity,
               "slip_deg": {p: [round(a, 2) for a in v] for p, v in angles.items()}}
    if "units" not in data:
        changes = {"units": units, **changes}
    text = updated_rig_text(data, changes, out)
    # the results first: a file that cannot be written loses nothing
    print(f"slip angles: left {angles['left']}, right {angles['right']} deg")
    print(f"mu = tan(theta): {min(math.tan(math.radians(a)) for a in every):.4f} .. "
          f"{max(math.tan(math.radians(a)) for a in every):.4f}; with the margin {args.mu_margin:g}: "
          f"mu_range {lo:.4f} .. {hi:.4f}")
    print("measured: " + json.dumps(changes))
    write_file(out, text)
    print(f"wrote {out}: mu_range, restitution_range, calib_error_deg, gravity {gravity:g} {units}/s^2, slip_deg")
    print(f"compile with: plancc PART.json --rig {out}   (its mu_range, restitution_range and "
          f"calib_error_deg are the uncertainty the plan is made and certified for)")
    return 0


def add_rig_parser(subparsers):
    """Add `rig calibrate --port PORT ...`; returns the new parser."""
    p = subparsers.add_parser("rig", help="measure the rig: servo calibration, friction, restitution, gravity",
                              description="Measure what the planner needs from your rig (docs/rig-setup.md).")
    sub = p.add_subparsers(dest="rig_command", metavar="SUBCOMMAND", parser_class=type(p))
    c = sub.add_parser("calibrate", help="guided servo calibration and slip test on the device",
                       description="Walk through the servos' two-point calibration on the device (saved on "
                                   "it), run the slip test on both palms (mu = tan theta), ask restitution, "
                                   "gravity and servo error, and write them into a rig file. Answers are "
                                   "lines on standard input. Exit code 4 for a device problem, 2 for a bad "
                                   "file, option or the answers ending early.")
    c.add_argument("--port", required=True, metavar="PORT", help="serial port (or the host build's pty)")
    c.add_argument("--rig", metavar="RIG.json", default=None, help="the rig file to update (its other keys kept)")
    c.add_argument("-o", "--output", metavar="OUT.json", default=None,
                   help="write here instead (a new file, or the --rig file; default: the --rig file)")
    c.add_argument("--units", choices=sorted(_UNIT_M), default="cm",
                   help="length unit of a new rig file (gravity is written in it; default cm)")
    c.add_argument("--runs", type=int_type(1, 20, "--runs"), default=3, metavar="N",
                   help="slip tests on each palm (default 3)")
    c.add_argument("--slip-speed", type=positive_number, default=None, metavar="RAD_S",
                   help="the slip test's tilt speed, at most 0.1 (default: the firmware's, 0.02 rad/s)")
    c.add_argument("--mu-margin", type=nonnegative_number, default=0.02, metavar="M",
                   help="mu_range is [min - M, max + M] of the runs' tan(theta) (default 0.02)")
    c.add_argument("--skip-servos", action="store_true", help="keep the device's servo calibration")
    c.add_argument("--restitution-range", type=range_type(1.0), default=None, metavar="LO..HI",
                   help="do not ask: this restitution range")
    c.add_argument("--calib-error", type=degrees_type(45.0), default=None, metavar="DEG",
                   help="do not check: this servo error")
    g = c.add_mutually_exclusive_group()
    g.add_argument("--table-tilt", type=_tilt, default=None, metavar="DEG",
                   help="do not ask: the palms' plane is tilted DEG from horizontal (90: vertical); "
                        "gravity = 9.80665 m/s^2 sin(DEG) in the rig's units")
    g.add_argument("--gravity", type=positive_number, default=None, metavar="G",
                   help="do not ask: gravity along the palms' plane, in the rig's units/s^2")
    c.add_argument("--baud", type=int, default=115200, help="baud rate (default 115200)")
    c.set_defaults(run=_cmd_calibrate)
    p.set_defaults(run=lambda args: (p.print_help(), 2)[1])
    return p
