"""End to end on the host build (a pty): the firmware cannot hurt the rig
(the firmware's safety rules, docs/firmware.md). Raw pulses inside the limits and ramped, the rig's floors,
no settings writes while moving, no pulses after a reset until `home` or
`run`, the reset cause and the alarms, lost settings said in words, a v1
record migrated, late ticks stopping the motion, the move-done messages,
`version`, the banner reaching a terminal that opens the port late, and
the line I/O (start input, ready and fault outputs)."""

from __future__ import annotations

import os
import re
import signal
import struct
import time
import zlib

import pytest

from plancc.device.host import Console, HostDevice
from test_host_e2e import calibrate, do_flash, sample_plan, wait_idle


def log_rows(dev: HostDevice):
    with open(dev.log) as f:
        lines = f.read().splitlines()
    return [tuple(map(float, ln.split(","))) for ln in lines[1:] if ln.count(",") == 2 and not ln.endswith(",")]


def wait_for(pred, timeout=10.0, what="condition"):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        v = pred()
        if v:
            return v
        time.sleep(0.05)
    raise AssertionError(f"no {what} within {timeout} s")


def read_until(c: Console, prefix: str, timeout=5.0) -> list[str]:
    return c.read_until(prefix, timeout)


# ------------------------------------------------------------ the banner

def test_banner_reaches_a_terminal_that_opens_late(host_binary, tmp_path):
    """The host build printed its banner before any terminal had the pty
    open, and pyserial's open flushed it: now it is sent again when a
    terminal flushes its input (as an Uno prints it after its DTR reset)."""
    dev = HostDevice(host_binary, tmp_path)
    try:
        time.sleep(0.5)
        c = Console(dev.port)
        try:
            line = c.read_line(3.0)
            assert line is not None and line.startswith("palmorient 0.2.0 ['help' for help] reset:power-on"), line
        finally:
            c.close()
    finally:
        dev.stop()


# ------------------------------------------------------------ raw pulses and limits

def test_raw_pulses_inside_the_limits_and_ramped(device, console):
    c = console
    assert c.cmd("home") == ["ok"]
    wait_idle(c)
    # the measurements: both were answered ok
    assert c.cmd("pulse left 600")[0].startswith("error:6 ")   # -8.6 deg against a right palm at 45
    assert c.cmd("jog left 167.5") == ["ok"]
    wait_idle(c)
    assert c.cmd("jog right 112.5") == ["ok"]
    wait_idle(c)
    assert c.cmd("pulse left 1450")[0].startswith("error:6 ")  # the left palm below the right one
    assert c.cmd("set phi_min 0.01")[0].startswith("error:12 ")
    assert c.cmd("jog phi 0.01")[0].startswith("error:6 ")
    assert c.cmd("home") == ["ok"]
    wait_idle(c)
    # a raw pulse ramps at the jog speed (1 rad/s: 10.2 us a tick at 50 Hz here)
    t0 = log_rows(device)[-1][0]
    assert c.cmd("pulse left 2100") == ["ok"]
    wait_idle(c)
    time.sleep(0.3)
    rows = [r for r in log_rows(device) if r[0] > t0]
    steps = [abs(b[1] - a[1]) for a, b in zip(rows, rows[1:])]
    assert max(steps) <= 10.5, max(steps)
    assert rows[-1][1] == 2100.0 and all(r[2] == 1425.0 for r in rows)
    assert c.cmd("status")[0].startswith("<Raw|")
    # force: in one frame
    assert c.cmd("pulse left 1900 force") == ["ok"]
    assert c.cmd("status")[0].startswith("<Raw|")


def test_settings_writes_refused_while_moving(device, console):
    c = console
    calibrate(c)
    do_flash(c, sample_plan())
    assert c.cmd("run 0") == ["ok"]
    c.wait_message("[run start")
    for line in ("save", "cal save", "set left_max 170", "plan info"):
        assert c.cmd(line)[0].startswith("error:5 "), line
    assert c.cmd("stop") == ["ok"]
    wait_idle(c)
    assert c.cmd("save") == ["ok"]


# ------------------------------------------------------------ power-up, resets, alarms

def test_power_cycle_mid_run_leaves_the_outputs_off(device, console):
    """The issue measured 1196 -> 2250 us in one frame after a restart
    mid-run: the old firmware drove the home pose at once. Now there are no
    pulses until `home` or `run`."""
    calibrate(console)
    do_flash(console, sample_plan())
    assert console.cmd("run 0") == ["ok"]
    console.wait_message("[run start")
    console.close()
    device.restart()  # a power cycle: a new process, the storage kept
    time.sleep(1.0)
    rows = wait_for(lambda: log_rows(device), what="log rows")
    assert len(rows) >= 20
    assert all(r[1] == 0.0 and r[2] == 0.0 for r in rows), rows[:3]
    c = Console(device.port)
    c.sync()
    try:
        assert c.cmd("status")[0].startswith("<Off|")
        assert c.cmd("run") == ["ok"]  # from the outputs off: the loading pose at once, then settle
        c.wait_message("[run start", timeout=10)
        assert c.cmd("stop") == ["ok"]
    finally:
        c.close()


def test_external_reset_mid_run_raises_an_alarm(device, console):
    c = console
    calibrate(c)
    do_flash(c, sample_plan())
    assert c.cmd("run 0") == ["ok"]
    c.wait_message("[run start")
    time.sleep(0.2)
    os.kill(device.proc.pid, signal.SIGUSR1)  # the reset pin (DTR)
    lines = read_until(c, "[alarm:")
    assert any(ln.startswith("palmorient 0.2.0 ['help' for help] reset:external") for ln in lines), lines
    assert lines[-1] == "[alarm:1 reset while moving: the palms may be anywhere; 'unlock' to go on]"
    time.sleep(0.3)
    assert c.cmd("status")[0].startswith("<Alarm|phi:?|beta:?|left:?,0.0|right:?,0.0|")
    rows = log_rows(device)
    assert rows[-1][1:] == (0.0, 0.0)  # no pulses: not the home pose in one frame
    for line in ("run", "home", "jog left 100", "pulse left 1500"):
        assert c.cmd(line)[0].startswith("error:13 "), line
    assert c.cmd("unlock") == ["ok"]
    assert c.cmd("run") == ["ok"]
    c.wait_message("[run start", timeout=10)
    assert c.cmd("stop") == ["ok"]


def _corrupt(path, offsets):
    data = bytearray(path.read_bytes())
    for o in offsets:
        data[o] ^= 0x01
    path.write_bytes(bytes(data))


def test_lost_settings_are_said_in_words_and_stop_the_rig(device, console):
    calibrate(console)  # saves both calibrations (copy A)
    assert console.cmd("save") == ["ok"]  # and copy B
    console.close()
    device.stop()
    _corrupt(device.storage, [920 + 10, 968 + 10])  # a bit in each settings copy (docs/firmware.md, "Storage")
    device.start()
    c = Console(device.port)
    try:
        lines = read_until(c, "[alarm:", timeout=5)
        assert "[settings: lost (bad CRC): the nominal table]" in lines, lines
        assert lines[-1] == "[alarm:4 settings lost: the nominal table is in use; 'unlock' to go on]"
        c.sync()
        assert c.cmd("status")[0].startswith("<Alarm|")
        assert c.cmd("run")[0].startswith("error:13 ")
        assert c.cmd("cal show")[0].startswith("cal left: 90.00 deg = 1450.0 us")  # the nominal table
    finally:
        c.close()


def _v1_record(seq: int) -> bytes:
    """A settings record as the v1 firmware wrote it (docs/firmware.md, "Storage")."""
    words = [15708, 2920, 31416, 4525, 5236, 31416,   # left: a0, p0, a1, p1, lo, hi
             0, 2030, 15708, 3660, 0, 26180,          # right
             100, 3000, 50000, 1000, 4000, 50]        # phi_min 0.01 rad (v1 had no floor), ...
    body = struct.pack("<BBH18H4x", 0x5E, 1, seq, *words)
    return body + struct.pack("<I", zlib.crc32(body))


def test_a_v1_settings_record_keeps_its_calibration(host_binary, tmp_path):
    storage = bytearray(b"\xff" * 1024)
    storage[920:968] = _v1_record(3)
    (tmp_path / "eeprom.bin").write_bytes(bytes(storage))
    dev = HostDevice(host_binary, tmp_path)
    c = Console(dev.port)
    try:
        lines = read_until(c, "[settings:", timeout=5)
        assert lines[-1] == "[settings: v1 record migrated ('save' stores it as v2)]"
        c.sync()
        cal = c.cmd("cal show")
        assert cal[0].startswith("cal left: 90.00 deg = 1460.0 us, 180.00 deg = 2262.5 us")
        assert cal[1].startswith("cal right: 0.00 deg = 1015.0 us, 90.00 deg = 1830.0 us")
        assert "phi_min 20.00 deg" in c.cmd("set")  # raised to the rig's floor
        assert c.cmd("status")[0].startswith("<Off|")  # no alarm
        assert c.cmd("save") == ["ok"]
    finally:
        c.close()
        dev.stop()
    assert (tmp_path / "eeprom.bin").read_bytes()[968 + 1] == 2  # stored as v2 in the other copy


def test_late_ticks_stop_the_motion_with_an_alarm(host_binary, tmp_path):
    dev = HostDevice(host_binary, tmp_path, extra=["--late-ticks"], fast=False)
    c = Console(dev.port)
    try:
        c.sync()
        assert c.cmd("home") == ["ok"]
        c.wait_message("[home done]", timeout=10)
        assert c.cmd("set jog_omega 0.2") == ["jog_omega 0.200 rad/s", "ok"]
        assert c.cmd("jog left 175") == ["ok"]
        time.sleep(0.3)
        os.kill(dev.proc.pid, signal.SIGSTOP)  # the main loop held up for 0.3 s: 15 frames
        time.sleep(0.3)
        os.kill(dev.proc.pid, signal.SIGCONT)
        assert c.wait_message("[alarm:", timeout=5) == "[alarm:5 ticks ran late: motion stopped; 'unlock' to go on]"
        st = c.cmd("status")[0]
        assert st.startswith("<Alarm|")
        time.sleep(0.2)
        assert c.cmd("status")[0] == st  # stopped
        assert c.cmd("jog left 100")[0].startswith("error:13 ")
    finally:
        c.close()
        dev.stop()


# ------------------------------------------------------------ messages and queries

def test_jog_and_home_say_when_they_are_done(console):
    c = console
    assert c.cmd("home") == ["ok"]
    assert c.wait_message("[home done]", timeout=10) == "[home done]"
    assert c.cmd("jog left 120") == ["ok"]
    assert c.wait_message("[jog done]", timeout=10) == "[jog done]"
    assert c.cmd("status")[0].startswith("<Idle|phi:75.00|")


def test_version_gives_the_firmware_board_plan_format_and_limits(console):
    v = console.cmd("version")
    assert v[-1] == "ok"
    assert re.fullmatch(r"version 0\.2\.0 board:host plan:2 steps:52 bytes:448 settings:2 phi_min:0\.5000 "
                        r"left:0\.5236\.\.3\.1416 right:0\.0000\.\.2\.6180 omega_max:3\.000 accel_max:50\.000 "
                        r"tick_hz:50 rig_phi_min:0\.3491", v[0]), v[0]


# ------------------------------------------------------------ line I/O

def test_start_input_runs_the_plan_and_the_outputs_follow(host_binary, tmp_path):
    start = tmp_path / "start"
    start.write_text("0")
    outputs = tmp_path / "line.csv"
    dev = HostDevice(host_binary, tmp_path, extra=["--line-in", str(start), "--line-log", str(outputs)])
    c = Console(dev.port)
    try:
        c.sync()
        do_flash(c, sample_plan())
        assert c.cmd("set start_edge 1") == ["start_edge 1", "ok"]  # a rising edge starts a run
        assert c.cmd("save") == ["ok"]
        assert c.cmd("save") == ["ok"]  # both copies
        start.write_text("1")
        c.wait_message("[run start", timeout=10)
        c.wait_message("[run done", timeout=60)
        time.sleep(0.3)
        rows = [ln.split(",") for ln in outputs.read_text().splitlines()[1:]]
        states = [(r[1], r[2]) for r in rows]
        assert states[0] == ("0", "0")  # no plan yet
        assert ("1", "0") in states      # ready with the plan
        i = states.index(("1", "0"))
        assert ("0", "0") in states[i:] and states[-1] == ("1", "0")  # busy during the run, ready after
        # a fault output in an alarm
        os.kill(dev.proc.pid, signal.SIGUSR1)  # idle: no alarm
        time.sleep(0.3)
        dev.stop()
        _corrupt(dev.storage, [920 + 10, 968 + 10])
        dev.start(["--line-in", str(start), "--line-log", str(outputs)])
        time.sleep(0.5)
        rows = [ln.split(",") for ln in outputs.read_text().splitlines()[1:]]
        assert (rows[-1][1], rows[-1][2]) == ("0", "1")
    finally:
        c.close()
        dev.stop()
