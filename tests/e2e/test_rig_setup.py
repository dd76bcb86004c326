"""The guided rig measurement on the host build (docs/rig-setup.md):
`plancc rig calibrate` run as a person would run it, its answers and key
presses scripted on its standard input; and `plancc flash --rig`, which
sets the device's limits from the rig file once. No timing is asserted:
the key comes when it comes, and what is checked is that the angle
reported is the tilt the servo had at that moment (the servo log) and
that rig.json gets mu = tan(theta)."""

from __future__ import annotations

import csv
import json
import math
import re
import subprocess
import sys
import threading
import time

import pytest

from plancc.cli.main import main as plancc_main
from plancc.device.host import Console
from test_host_e2e import sample_plan

SLIP_SPEED = 0.1   # rad/s: the fastest the firmware takes, so that a run lasts a second or two in real time


class Person:
    """Answers the prompts of `plancc rig calibrate` from its standard error:
    the calibration's answers in order, Enter for the part placed, and the
    key about a second after the tilt starts."""

    def __init__(self, proc, cal_answers, other_answers, checks=()):
        self.proc = proc
        self.cal = list(cal_answers)
        self.checks = list(checks)
        self.tilt_answers = ["0", "90"]   # a horizontal table is refused, then a vertical rig
        self.other = dict(other_answers)
        self.err: list[str] = []
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _answer(self, text):
        self.proc.stdin.write(text + "\n")
        self.proc.stdin.flush()

    def _run(self):
        for line in self.proc.stderr:
            self.err.append(line)
            try:
                if "? now " in line and "us. Enter: yes" in line:
                    self._answer(self.cal.pop(0) if self.cal else "")
                elif line.startswith("Measure the"):
                    self._answer(self.checks.pop(0) if self.checks else "")
                elif line.startswith("Tilt of the palms' plane"):
                    self._answer(self.tilt_answers.pop(0))
                elif line.startswith("Put the part on the"):
                    self._answer("")
                elif "press Enter the moment the part starts to slide" in line:
                    time.sleep(1.0)
                    self._answer("")
                else:
                    for key, answer in self.other.items():
                        if line.startswith(key):
                            self._answer(answer)
            except (BrokenPipeError, ValueError):
                return


def _log_rows(path):
    with open(path) as f:
        return [(float(r["t_ms"]), float(r["pulse_left_us"]), float(r["pulse_right_us"])) for r in csv.DictReader(f)]


def _turning_points(values, lowest):
    """The values at which the series turns (a local minimum when lowest, else maximum), flat runs merged."""
    merged = [v for i, v in enumerate(values) if i == 0 or v != values[i - 1]]
    out = []
    for a, b, c in zip(merged, merged[1:], merged[2:]):
        if (lowest and b < a and b < c) or (not lowest and b > a and b > c):
            out.append(b)
    return out


def _cal_lines(port):
    c = Console(port)
    c.sync()
    lines = c.cmd("cal show")
    c.close()
    cal = {}
    for line in lines:
        m = re.match(r"cal (left|right): ([\d.]+) deg = ([\d.]+) us, ([\d.]+) deg = ([\d.]+) us", line)
        if m:
            cal[m.group(1)] = tuple(float(x) for x in m.groups()[1:])
    return cal


def _pulse(cal, angle):
    a0, p0, a1, p1 = cal
    return p0 + (angle - a0) * (p1 - p0) / (a1 - a0)


def test_rig_calibrate_measures_mu_and_keeps_the_rig_file(realtime_device, tmp_path):
    rig = tmp_path / "rig.json"
    rig.write_text(json.dumps({"units": "mm", "palm_length": 300, "description": "my rig"}))
    proc = subprocess.Popen(
        [sys.executable, "-m", "plancc", "rig", "calibrate", "--port", realtime_device.port, "--rig", str(rig),
         "--runs", "2", "--slip-speed", str(SLIP_SPEED)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # the left palm's 90 deg point 10 us higher, then a refused pulse and a word, then accepted
    # the servo check: measured 45.5, 44.2, 20.3 and a word then 19.6 deg: the largest difference 0.8
    person = Person(proc, ["+10", "9999", "ninety", ""], {"Restitution of the part": "0.05..0.2"},
                    checks=["45.5", "44.2", "20.3", "level", "19.6"])
    got = []
    reader = threading.Thread(target=lambda: got.append(proc.stdout.read()), daemon=True)
    reader.start()
    try:
        proc.wait(timeout=240)
    finally:
        if proc.poll() is None:
            proc.kill()
    reader.join(5)
    person.thread.join(5)
    out = "".join(got)
    err = "".join(person.err)
    assert proc.returncode == 0, err + out
    assert "9999.0 us is outside 500 ... 2500 us" in err and "not a pulse: 'ninety'" in err
    assert "calibration saved on the device" in err

    written = json.loads(rig.read_text())
    # nothing lost: the file's own keys as they were
    assert written["units"] == "mm" and written["palm_length"] == 300 and written["description"] == "my rig"
    slips = written["slip_deg"]
    assert len(slips["left"]) == 2 and len(slips["right"]) == 2
    angles = slips["left"] + slips["right"]
    assert all(0 < a < 60 for a in angles)
    mus = [math.tan(math.radians(a)) for a in angles]
    assert written["mu_range"] == pytest.approx([max(0, min(mus) - 0.02), max(mus) + 0.02], abs=2e-4)
    assert written["restitution_range"] == [0.05, 0.2]
    assert "not a number of degrees: 'level'" in err
    assert written["calib_error_deg"] == 2.0   # 0.8 + 1 deg of play, rounded up to 0.5
    assert "a horizontal table has no gravity along it" in err
    assert written["gravity"] == pytest.approx(9806.65)   # vertical, in mm/s^2
    assert f"mu_range {written['mu_range'][0]:.4f} .. {written['mu_range'][1]:.4f}" in out

    # each reported angle is the servo's tilt when the key stopped it: a turning
    # point of that servo's pulse in the log (read before the restart below
    # starts a new one), through the calibration the tool saved
    rows = _log_rows(realtime_device.log)
    realtime_device.restart()   # a power cycle: the calibration was saved, with the 90 deg point as answered
    cal = _cal_lines(realtime_device.port)
    assert cal["left"][:2] == (90.0, 1460.0)
    assert f"cal left: 90.00 deg = 1460.0 us" in err
    left_stops = _turning_points([r[1] for r in rows], lowest=cal["left"][3] > cal["left"][1])
    right_stops = _turning_points([r[2] for r in rows], lowest=cal["right"][3] < cal["right"][1])
    for theta in slips["left"]:
        want = _pulse(cal["left"], 180.0 - theta)
        assert min(abs(p - want) for p in left_stops) <= 0.6, (theta, want, left_stops)
    for theta in slips["right"]:
        want = _pulse(cal["right"], theta)
        assert min(abs(p - want) for p in right_stops) <= 0.6, (theta, want, right_stops)


def test_rig_calibrate_without_answers_is_one_line(realtime_device, tmp_path):
    rig = tmp_path / "rig.json"
    proc = subprocess.run(
        [sys.executable, "-m", "plancc", "rig", "calibrate", "--port", realtime_device.port, "-o", str(rig)],
        stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("plancc: error: standard input: ended while waiting for: left palm at 90 deg")
    assert "Traceback" not in proc.stderr
    assert not rig.exists()


def test_rig_calibrate_bad_files(tmp_path, capsys):
    bad = tmp_path / "rig.json"
    bad.write_text('{"mu_range": [0.3, 0.1]}')
    assert plancc_main(["rig", "calibrate", "--port", "/dev/null", "--rig", str(bad)]) == 2
    assert capsys.readouterr().err.strip() == (f"plancc: error: {bad}: mu_range: must be a [low, high] pair "
                                               f"with 0 <= low <= high, got [0.3, 0.1]")
    other = tmp_path / "other.json"
    other.write_text("{}")
    bad.write_text("{}")
    assert plancc_main(["rig", "calibrate", "--port", "/dev/null", "--rig", str(bad), "-o", str(other)]) == 2
    assert "exists already and is not the --rig file" in capsys.readouterr().err
    assert plancc_main(["rig", "calibrate", "--port", "/dev/null"]) == 2
    assert "give --rig RIG.json" in capsys.readouterr().err


def test_flash_rig_sets_and_saves_the_limits(device, console, tmp_path, capsys):
    plan = tmp_path / "plan.bin"
    plan.write_bytes(sample_plan())   # phi 0.7 .. 1.5708 rad, omega up to 1 rad/s
    rig = tmp_path / "rig.json"
    rig.write_text(json.dumps({"phi_min_rad": 0.6, "left_palm_deg": [35, 180], "right_palm_deg": [0, 145],
                               "omega_max_rad_s": 1.5}))
    console.close()
    assert plancc_main(["flash", str(plan), "--port", device.port, "--rig", str(rig)]) == 0
    err = capsys.readouterr().err
    assert "set phi_min 34.38" in err and "save (the limits of" in err
    device.restart()   # a power cycle: they were saved
    c = Console(device.port)
    c.sync()
    try:
        s = c.cmd("set")
        for want in ("phi_min 34.38 deg", "left_min 35.00 deg", "left_max 180.00 deg", "right_min 0.00 deg",
                     "right_max 145.00 deg", "omega_max 1.500 rad/s"):
            assert want in s, s
        # the console keeps to them
        assert c.cmd("home")[-1] == "ok"
        c.wait_message("[home done]", 10)
        assert c.cmd("jog phi 33")[0].startswith("error:6 ")     # below phi_min 34.38
        assert c.cmd("jog left 34")[0].startswith("error:6 ")    # below left_min 35
        assert c.cmd("jog right 146")[0].startswith("error:6 ")  # above right_max 145
        assert c.cmd("jog phi 35")[-1] == "ok"
        c.wait_message("[jog done]", 10)
        assert "fits yes" in " ".join(c.cmd("plan info"))
        assert c.cmd("run")[-1] == "ok"
        c.wait_message("[run done", 60)
    finally:
        c.close()


def test_flash_rig_with_the_thesis_rig_takes_a_thesis_plan(device, console, tmp_path):
    """An empty rig file is the thesis rig (omega_max 0.5 rad/s, phi_min 0.5 rad, the thesis' travel):
    the house's homing vector, made for it, is flashed and fits."""
    from plancc.device.host import ROOT

    rig = tmp_path / "rig.json"
    rig.write_text("{}")
    console.close()
    plan = ROOT / "tests" / "vectors" / "house-homing-a-left.bin"
    assert plancc_main(["flash", str(plan), "--port", device.port, "--rig", str(rig), "--quiet"]) == 0
    c = Console(device.port)
    c.sync()
    try:
        s = c.cmd("set")
        assert "omega_max 0.500 rad/s" in s and "phi_min 28.65 deg" in s and "right_max 150.00 deg" in s
        assert "fits yes" in " ".join(c.cmd("plan info"))
    finally:
        c.close()


def test_flash_rig_refuses_a_plan_that_needs_more(device, console, tmp_path, capsys):
    plan = tmp_path / "plan.bin"
    plan.write_bytes(sample_plan())
    rig = tmp_path / "rig.json"
    rig.write_text(json.dumps({"omega_max_rad_s": 0.5}))   # the plan has a step at 1 rad/s
    before = console.cmd("set")
    storage = device.storage.read_bytes()
    assert plancc_main(["flash", str(plan), "--port", device.port, "--rig", str(rig)]) == 4
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith(f"plancc: error: {device.port}: the plan needs more than {rig} allows, not sent "
                             f"(the device is unchanged): error:42 plan: omega above the firmware's top speed "
                             f"(step 7: omega 1.000 rad/s > {rig}'s omega_max 0.500)")
    assert console.cmd("set") == before
    assert device.storage.read_bytes() == storage
    assert console.cmd("plan info") == ["plan: none", "ok"]


def test_flash_rig_past_the_hard_limits_puts_the_settings_back(device, console, tmp_path, capsys):
    plan = tmp_path / "plan.bin"
    plan.write_bytes(sample_plan())
    rig = tmp_path / "rig.json"
    # phi_min 0.6 rad is fine, a left palm down to 15 deg is past the rig's hard limit (20 deg)
    rig.write_text(json.dumps({"phi_min_rad": 0.6, "left_palm_deg": [15, 180], "omega_max_rad_s": 1.5}))
    before = console.cmd("set")
    storage = device.storage.read_bytes()
    console.close()
    assert plancc_main(["flash", str(plan), "--port", device.port, "--rig", str(rig)]) == 4
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err == (f"plancc: error: {device.port}: {rig}: left_palm_deg[0]: 15.00 is refused by the device: "
                   f"error:12 beyond the rig's hard limits; its settings are as they were, nothing sent")
    c = Console(device.port)
    c.sync()
    try:
        assert c.cmd("set") == before
        assert c.cmd("plan info") == ["plan: none", "ok"]
    finally:
        c.close()
    assert device.storage.read_bytes() == storage


def test_flash_rig_bad_rig_file(device, tmp_path, capsys):
    plan = tmp_path / "plan.bin"
    plan.write_bytes(sample_plan())
    rig = tmp_path / "rig.json"
    rig.write_text('{"left_palm_deg": [30]}')
    assert plancc_main(["flash", str(plan), "--port", device.port, "--rig", str(rig)]) == 2
    assert capsys.readouterr().err.strip() == (f"plancc: error: {rig}: left_palm_deg: must be a [low, high] pair "
                                               f"in degrees: exactly 2 items, got 1")


def test_rig_calibrate_palms_that_cannot_go_level(device, console, tmp_path):
    """A travel that keeps the left palm off horizontal: the slip test cannot
    start, and says why in one line (exit 4); nothing is written."""
    assert console.cmd("set left_max 170")[-1] == "ok"
    console.close()
    rig = tmp_path / "rig.json"
    proc = subprocess.run(
        [sys.executable, "-m", "plancc", "rig", "calibrate", "--port", device.port, "-o", str(rig),
         "--skip-servos", "--calib-error", "2"],
        stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 4, proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == (
        f"plancc: error: {device.port}: the palms cannot both go horizontal (jog phi 180 beta 0: error:6): "
        f"the slip test needs left_max 180 and right_min 0 ('set', docs/console.md)")
    assert not rig.exists()
