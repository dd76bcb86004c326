"""The guided rig measurement on the device (`plancc rig calibrate`,
docs/rig-setup.md): the servos' two-point calibration walked through step
by step, then the slip test on each palm, whose angles give the friction
range (mu = tan theta).

The person at the rig is reached through a `ui` object the command line
gives (plancc.cli.rig): ``ask(prompt) -> str`` (one answer line; it raises
when the input has ended), ``key_pressed() -> bool`` (an answer line has
arrived, without waiting), ``say(text)`` (a line) and ``show(text)``
(progress, redrawn in place). The device is a plancc.device.flash.Device.
"""

from __future__ import annotations

import math
import re
import time

from plancc.device.flash import Device
from plancc.device.framing import take_message
from plancc.errors import DeviceError

# The two reference angles of each servo (docs/console.md, "Calibrating"),
# with how a person finds them.
CAL_POINTS = (
    ("left", 90.0, "vertical (use a square or a level)"),
    ("left", 180.0, "horizontal, pointing left (a level)"),
    ("right", 0.0, "horizontal, pointing right (a level)"),
    ("right", 90.0, "vertical (a square or a level)"),
)
PULSE_US = (500.0, 2500.0)   # what the firmware puts out (`pulse`)
STEP_US = 5.0                # `+` / `-` alone move the pulse by this much
MOVE_TIMEOUT_S = 30.0        # a jog, a raw pulse's ramp, home
POLL_S = 0.25                # the slip test's status requests
SLIP_PALMS = ("left", "right")

_CAL_LINE = re.compile(r"cal (left|right): (-?[\d.]+) deg = ([\d.]+) us, (-?[\d.]+) deg = ([\d.]+) us")
_SLIP_MSG = re.compile(r"\[slip (left|right)( end)? theta:(-?[\d.]+)\]")
_STATUS_PALMS = re.compile(r"<(\w+)\|.*\|left:(-?[\d.?]+),[\d.]+\|right:(-?[\d.?]+),[\d.]+\|")


def wait_message(dev: Device, prefix: str, timeout: float = MOVE_TIMEOUT_S) -> str:
    """The next asynchronous message starting with prefix (one already
    seen on the way first)."""
    line = take_message(dev.messages, dev.read_line, prefix, timeout)
    if line is None:
        raise DeviceError(dev.port, f"no {prefix}...] from the device within {timeout:g} s")
    return line


def move(dev: Device, line: str) -> None:
    """A jog or a raw pulse, and its end ([jog done])."""
    dev.command(line)
    wait_message(dev, "[jog done]")


def start(dev: Device, ui) -> None:
    """Outputs on (`home`), or the alarm that stops it all."""
    status = dev.command("status")
    if status and status[0].startswith("<Alarm|"):
        raise DeviceError(dev.port, "the device is in an alarm (its console says why): check the rig, type "
                                    "'unlock' in a terminal, then run this again")
    ui.say("The palms move to the home pose (phi 90 deg, beta 0).")
    dev.command("home")
    wait_message(dev, "[home done]")


def cal_points(dev: Device) -> dict[str, tuple[tuple[float, float], tuple[float, float]]]:
    """Each servo's two calibration points from `cal show`: palm ->
    ((angle, pulse), (angle, pulse))."""
    out = {}
    for line in dev.command("cal show"):
        m = _CAL_LINE.match(line)
        if m:
            out[m.group(1)] = ((float(m.group(2)), float(m.group(3))), (float(m.group(4)), float(m.group(5))))
    if set(out) != {"left", "right"}:
        raise DeviceError(dev.port, "unexpected reply to 'cal show'")
    return out


def pulse_for(points, angle: float) -> float:
    """The pulse the calibration line gives for an angle, to 0.5 us."""
    (a0, p0), (a1, p1) = points
    return round(2 * (p0 + (angle - a0) * (p1 - p0) / (a1 - a0))) / 2


def _new_pulse(answer: str, pulse: float) -> float | None:
    """An answer as a new pulse: `1462.5`, `+10`, `-2.5`, `+`, `-`; None if it is none."""
    a = answer.strip()
    try:
        if a in ("+", "-"):
            return pulse + (STEP_US if a == "+" else -STEP_US)
        if a[:1] in "+-":
            return pulse + float(a)
        return float(a)
    except ValueError:
        return None


def calibrate_point(dev: Device, ui, palm: str, angle: float, how: str) -> float:
    """Jog one servo by raw pulses until the person says the palm is at
    `angle`, then record it (`cal <palm> <angle>`); the pulse recorded."""
    pulse = pulse_for(cal_points(dev)[palm], angle)
    move(dev, f"pulse {palm} {pulse:.1f}")
    while True:
        answer = ui.ask(f"{palm} palm at {angle:g} deg, {how}? now {pulse:.1f} us. Enter: yes, record it; "
                        f"or a pulse (e.g. {pulse + 10:.1f}), +N / -N us, + / - ({STEP_US:g} us): ")
        if not answer.strip():
            dev.command(f"cal {palm} {angle:g}")
            ui.say(f"recorded: {palm} {angle:g} deg = {pulse:.1f} us")
            return pulse
        new = _new_pulse(answer, pulse)
        if new is None:
            ui.say(f"not a pulse: {answer.strip()!r} (a number of us, +N, -N, + or -)")
            continue
        if not PULSE_US[0] <= new <= PULSE_US[1]:
            ui.say(f"{new:.1f} us is outside {PULSE_US[0]:g} ... {PULSE_US[1]:g} us, what a servo takes")
            continue
        try:
            move(dev, f"pulse {palm} {new:.1f}")
        except DeviceError as e:
            if e.code != 6:
                raise
            ui.say(f"{new:.1f} us is refused (error:6): past that palm's travel (+- 2 deg) or too close to "
                   f"the other palm; try a value nearer {pulse:.1f}")
            continue
        pulse = new


def calibrate_servos(dev: Device, ui) -> list[str]:
    """The two-point calibration of both servos, saved (`cal save`); the
    `cal show` lines after it."""
    ui.say("Servo calibration (two points per servo): move each palm with raw pulses until it is exactly at "
           "the angle asked, then press Enter.")
    for palm, angle, how in CAL_POINTS:
        calibrate_point(dev, ui, palm, angle, how)
    shown = dev.command("cal show")
    dev.command("cal save")
    for line in shown:
        ui.say(line)
    ui.say("calibration saved on the device (cal save)")
    return shown


# The servo check after calibration: (jog line, palm, tilt from horizontal expected).
CHECK_POSES = (
    ("jog left 135", "left", 45.0),
    ("jog right 45", "right", 45.0),
    ("jog left 160", "left", 20.0),
    ("jog right 20", "right", 20.0),
)
PLAY_DEG = 1.0      # added to the largest difference: a hobby servo's dead band (~5 us: 0.5 deg) and gear play


def servo_error(dev: Device, ui) -> float | None:
    """The servo check: each palm jogged to known angles, the person
    measures each with an inclinometer; the largest difference plus
    PLAY_DEG, rounded up to 0.5 deg. None when the person skips it (Enter
    at the first pose)."""
    worst = None
    for line, palm, want in CHECK_POSES:
        try:
            move(dev, line)
        except DeviceError as e:
            if e.code != 6:
                raise
            ui.say(f"'{line}' is outside this rig's limits: that pose is left out")
            continue
        while True:
            a = ui.ask(f"Measure the {palm} palm's tilt from horizontal with an inclinometer (the firmware says "
                       f"{want:g} deg); type it in degrees (Enter: {'skip the check' if worst is None else 'skip this pose'}): ")
            if not a.strip():
                break
            try:
                got = float(a)
            except ValueError:
                ui.say(f"not a number of degrees: {a.strip()!r}")
                continue
            if not (math.isfinite(got) and 0 <= got <= 90):
                ui.say(f"a tilt from horizontal is 0 ... 90 deg, not {got:g}")
                continue
            worst = max(worst or 0.0, abs(got - want))
            break
        if worst is None:
            return None
    if worst is None:
        return None
    return math.ceil((worst + PLAY_DEG) * 2) / 2


def parse_slip(message: str) -> tuple[str, bool, float]:
    """`[slip left theta:12.34]` -> ('left', False, 12.34); `end` -> True."""
    m = _SLIP_MSG.fullmatch(message)
    if not m:
        raise ValueError(f"not a slip test result: {message!r}")
    return m.group(1), bool(m.group(2)), float(m.group(3))


def tilt_of_status(line: str, palm: str) -> float | None:
    """The palm's tilt from horizontal in a status line, or None."""
    m = _STATUS_PALMS.match(line)
    if not m or "?" in (m.group(2), m.group(3)):
        return None
    return 180.0 - float(m.group(2)) if palm == "left" else float(m.group(3))


def level(dev: Device) -> None:
    """Both palms horizontal, where a slip test starts."""
    try:
        move(dev, "jog phi 180 beta 0")
    except DeviceError as e:
        if e.code != 6:
            raise
        raise DeviceError(dev.port, "the palms cannot both go horizontal (jog phi 180 beta 0: error:6): the "
                                    "slip test needs left_max 180 and right_min 0 ('set', docs/console.md)",
                          6) from None


def slip_once(dev: Device, ui, palm: str, speed: float | None) -> tuple[bool, float]:
    """One slip test: both palms level, the part put on the palm, the tilt
    until the person's key (or its end). (ended with no key, theta in deg)."""
    level(dev)
    ui.ask(f"Put the part on the {palm} palm, on the edge it should rest on, half way along it; "
           f"Enter to start the tilt: ")
    try:
        dev.command(f"slip {palm}" + ("" if speed is None else f" {speed:.3f}"))
    except DeviceError as e:
        if e.code == 1:
            raise DeviceError(dev.port, "this firmware has no slip test ('slip' is an unknown command): "
                                        "flash the firmware of this version (README)", 1) from None
        if e.code == 6:
            raise DeviceError(dev.port, f"the {palm} palm has no room to tilt (error:6: its travel, or "
                                        f"phi_min against the other palm; docs/console.md, 'slip')", 6) from None
        raise
    ui.say("tilting slowly: press Enter the moment the part starts to slide")
    try:
        return _watch_slip(dev, ui, palm)
    except KeyboardInterrupt:
        dev.send(b" ")  # Ctrl-C: the tilt stops where it is before the tool ends
        raise


def _watch_slip(dev: Device, ui, palm: str) -> tuple[bool, float]:
    """The tilt under way: its angle shown, the key passed on, the result."""
    next_poll = 0.0
    while True:
        for i, m in enumerate(dev.messages):
            if m.startswith("[slip"):
                dev.messages.pop(i)
                _p, end, theta = parse_slip(m)
                return end, theta
        if ui.key_pressed():
            dev.send(b" ")  # any byte stops it
            _p, end, theta = parse_slip(wait_message(dev, "[slip", 5.0))
            return end, theta
        now = time.monotonic()
        if now >= next_poll:
            dev.send(b"?")
            next_poll = now + POLL_S
        line = dev.read_line(0.05)
        if line is None:
            continue
        if line.startswith("["):
            dev.messages.append(line)
        elif line.startswith("<"):
            tilt = tilt_of_status(line, palm)
            if tilt is not None:
                ui.show(f"{palm} palm tilted {tilt:5.2f} deg (mu = tan = {math.tan(math.radians(tilt)):.3f}); "
                        f"Enter when the part slides")


def slip_test(dev: Device, ui, runs: int, speed: float | None) -> dict[str, list[float]]:
    """`runs` slip tests on each palm: palm -> the angles (deg) at which
    the part slid (a run that reached the end with no key is not counted)."""
    out: dict[str, list[float]] = {p: [] for p in SLIP_PALMS}
    for palm in SLIP_PALMS:
        for k in range(1, runs + 1):
            ui.say(f"slip test, {palm} palm, run {k} of {runs}")
            end, theta = slip_once(dev, ui, palm, speed)
            if theta <= 0.0:
                ui.say("the key came before the palm had tilted: this run is not counted")
                continue
            if end:
                ui.say(f"the part did not slide up to {theta:.2f} deg (mu above {math.tan(math.radians(theta)):.2f}): "
                       f"this run is not counted")
                continue
            out[palm].append(theta)
            ui.say(f"{palm} run {k}: slid at theta = {theta:.2f} deg, mu = tan(theta) = "
                   f"{math.tan(math.radians(theta)):.4f}")
    level(dev)
    return out


def mu_range(angles_deg: list[float], margin: float) -> tuple[float, float]:
    """The friction range of the slip angles: [min - margin, max + margin]
    of mu = tan(theta) over every run, the low end not below 0."""
    mus = [math.tan(math.radians(a)) for a in angles_deg]
    return max(0.0, min(mus) - margin), max(mus) + margin
