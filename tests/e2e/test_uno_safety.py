"""End to end on the real AVR firmware in simavr (tools/simavr/uno_sim.c):
what the firmware's safety rules ask of the Uno. A watchdog reset (the firmware's kicks
taken away, simavr's watchdog model resets it) and a DTR-style external
reset mid-run raise an alarm and leave pins 9/10 without pulses; with the
EEPROM's real write time modelled (3.4 ms a byte) a run goes on frame by
frame within +-1 us of plancc trajectory while `save` and `set` are
typed, and while long replies fill the transmit ring; the start input on
D2 starts a run and the ready/fault outputs on D4/D5 follow."""

from __future__ import annotations

import time

import pytest

import planbin
import uno_support
from plancc.device import flash
from plancc.device.host import Console
from plancc.formats import planfile
from plancc.plan import trajectory
from test_host_e2e import TEST_CAL, calibrate, sample_plan, wait_idle
from test_uno_simavr import run_and_measure, uno_built  # noqa: F401 - the session fixture
from uno_support import F_CPU, PIN_FAULT, PIN_LEFT, PIN_READY, PIN_RIGHT, UnoDevice


def read_until(c: Console, prefix: str, timeout=10.0) -> list[str]:
    return c.read_until(prefix, timeout)


@pytest.fixture
def dev_factory(uno_built, tmp_path):  # noqa: F811
    made = []

    def make(**kw):
        d = UnoDevice(tmp_path, elf=uno_built[0], sim=uno_built[1], **kw)
        made.append(d)
        return d

    yield make
    for d in made:
        d.stop()


def pulses_after(log, cycle):
    return [p for pin in (PIN_LEFT, PIN_RIGHT) for p in log.pulses[pin] if p.rise > cycle]


def test_watchdog_reset_while_jogging(dev_factory):
    dev = dev_factory()
    c = Console(dev.port)
    try:
        c.sync()
        assert c.cmd("home") == ["ok"]
        wait_idle(c)
        assert c.cmd("set jog_omega 0.1") == ["jog_omega 0.100 rad/s", "ok"]
        assert c.cmd("jog left 175") == ["ok"]
        time.sleep(0.2)
        dev.stop_kicking()  # a stuck core, as the watchdog sees it
        lines = read_until(c, "palmorient ", timeout=10)
        time.sleep(0.5)
        log = dev.read_log()
        assert [k for _, k in log.resets] == ["watchdog"]
        assert pulses_after(log, log.resets[0][0]) == []  # limp, not the home pose in one frame
        lines += read_until(c, "[alarm:", timeout=10)
        assert any(ln.startswith("palmorient 0.2.0 ['help' for help] reset:watchdog") for ln in lines), lines
        # the marker in RAM says it was moving: that alarm first
        assert lines[-1] == "[alarm:1 reset while moving: the palms may be anywhere; 'unlock' to go on]"
        assert c.cmd("status")[0].startswith("<Alarm|phi:?|")
        assert c.cmd("home")[0].startswith("error:13 ")
        assert c.cmd("unlock") == ["ok"]
        assert c.cmd("home") == ["ok"]  # the outputs come on only now
        c.wait_message("[home done]", timeout=10)
    finally:
        c.close()


def test_dtr_reset_mid_run(dev_factory):
    dev = dev_factory()
    c = Console(dev.port)
    try:
        c.sync()
        calibrate(c, planbin.THESIS_CAL)
        flash.flash(sample_plan(), "uno-sim", ser=c.ser)
        assert c.cmd("run 0") == ["ok"]
        c.wait_message("[run start", timeout=20)
        time.sleep(0.3)
        dev.external_reset()  # what the USB bridge's DTR does when a terminal opens the port
        lines = read_until(c, "[alarm:", timeout=10)
        assert any(ln.startswith("palmorient 0.2.0 ['help' for help] reset:external") for ln in lines), lines
        assert lines[-1] == "[alarm:1 reset while moving: the palms may be anywhere; 'unlock' to go on]"
        time.sleep(0.5)
        log = dev.read_log()
        reset_at = log.resets[-1][0]
        assert log.resets[-1][1] == "external"
        assert pulses_after(log, reset_at) == []
        assert c.cmd("run")[0].startswith("error:13 ")
        assert c.cmd("unlock") == ["ok"]
        assert c.cmd("run") == ["ok"]  # from the outputs off: the loading pose at once, settle, run
        c.wait_message("[run start", timeout=20)
        time.sleep(0.2)
        log = dev.read_log()
        first = pulses_after(log, reset_at)
        assert first, "no pulses after run"
        left = [p for p in log.pulses[PIN_LEFT] if p.rise > reset_at]
        assert abs(left[0].width - planbin.pulse_us(3 * 3.14159265 / 4, planbin.THESIS_CAL["left"])) < 1.0
        assert c.cmd("stop") == ["ok"]
    finally:
        c.close()


SLOW_EEPROM = ["--eeprom-write-us", "3400"]  # the ATmega328P's write time (simavr 1.6: none)


def test_slow_eeprom_save_mid_run_holds_no_frame(dev_factory):
    """With the chip's EEPROM write time, a `save` mid-run held the pulses
    for 8 frames and then stepped 40 us (the issue). Now settings writes
    are refused while anything moves, and the run stays on its trajectory
    frame by frame."""
    dev = dev_factory(extra=SLOW_EEPROM)
    c = Console(dev.port)
    try:
        c.sync()
        calibrate(c)  # its saves take the modelled time
        t0 = time.monotonic()
        data = sample_plan()
        flash.flash(data, "uno-sim", ser=c.ser)
        log = dev.read_log()
        assert len(log.eeprom_writes) > len(data)  # the plan and its meta went through the slow writes
        ref = trajectory.sample(planfile.decode_plan(data), 50).tolist()
        assert c.cmd("run")[-1] == "ok"
        c.wait_message("[run start", timeout=20)
        time.sleep(0.5)
        writes_before = len(dev.read_log().eeprom_writes)
        replies = {}
        for line in ("set jog_omega 0.9", "save", "cal save", "set left_max 175", "save"):
            replies[line] = c.cmd(line)[0]
            time.sleep(0.1)
        writes_mid_run = len(dev.read_log().eeprom_writes) - writes_before
        c.wait_message("[run done", timeout=120)
        time.sleep(0.5)
        log = dev.read_log()
        c0 = log.text_cycle(b"[run start")
        left, right = log.frames_after(PIN_LEFT, c0), log.frames_after(PIN_RIGHT, c0)
        for k in range(len(ref)):
            if k:  # 20 ms apart: none held (+-4 cycles: simavr moves an edge to the end of the instruction under way while the core is busy)
                assert abs(left[k].rise - left[k - 1].rise - 320_000) <= 4, k
            _t, _phi, _beta, psi_l, psi_r = ref[k]
            assert abs(left[k].width - planbin.pulse_us(psi_l, TEST_CAL["left"])) <= 1.0, k
            assert abs(right[k].width - planbin.pulse_us(psi_r, TEST_CAL["right"])) <= 1.0, k
        assert all(r.startswith("error:5 ") for r in replies.values()), replies
        assert writes_mid_run == 0
        # idle, a save takes the modelled time and writes
        assert c.cmd("set jog_omega 0.9")[-1] == "ok"
        assert c.cmd("save") == ["ok"]
        assert len(dev.read_log().eeprom_writes) > writes_before
        print(f"flash + run with the slow EEPROM: {time.monotonic() - t0:.1f} s")
    finally:
        c.close()


def test_long_replies_mid_run_hold_no_frame(dev_factory):
    """A reply longer than the 128-byte transmit ring made hal_serial_write
    wait in the main loop, where the ticks run: now the board runs the due
    ticks while it waits."""
    dev = dev_factory()
    c = Console(dev.port)
    try:
        c.sync()
        calibrate(c)
        data = sample_plan()
        flash.flash(data, "uno-sim", ser=c.ser)
        ref = trajectory.sample(planfile.decode_plan(data), 50).tolist()
        assert c.cmd("run")[-1] == "ok"
        c.wait_message("[run start", timeout=20)
        for _ in range(3):
            time.sleep(0.4)
            c.send("help\nset\ncal show\nlimits\n")  # ~1.5 KB of replies at 11.5 KB/s
        worst = run_and_measure_started(c, dev, ref, TEST_CAL)
        print(f"worst pulse error with long replies mid-run: {worst:.3f} us")
        assert c.cmd("status")[0].startswith("<Idle|")  # no late-tick alarm
    finally:
        c.close()


def run_and_measure_started(con, dev, ref, cal, timeout=120.0):
    """run_and_measure (test_uno_simavr) for a run already started."""
    con.wait_message("[run done", timeout=timeout)
    time.sleep(0.5)
    log = dev.read_log()
    c0 = log.text_cycle(b"[run start")
    left, right = log.frames_after(PIN_LEFT, c0), log.frames_after(PIN_RIGHT, c0)
    worst = 0.0
    for k in range(len(ref)):
        if k:  # +-4 cycles: simavr puts an edge at the end of the instruction under way while the core is busy
            assert abs(left[k].rise - left[k - 1].rise - 320_000) <= 4, k
        _t, _phi, _beta, psi_l, psi_r = ref[k]
        el = abs(left[k].width - planbin.pulse_us(psi_l, cal["left"]))
        er = abs(right[k].width - planbin.pulse_us(psi_r, cal["right"]))
        worst = max(worst, el, er)
        assert el <= 1.0 and er <= 1.0, f"frame {k}: errors {el:.3f}, {er:.3f} us"
    return worst


def test_start_pin_and_the_ready_and_fault_outputs(dev_factory, tmp_path):
    start = tmp_path / "start-pin"
    start.write_text("1")  # idle high (the pull-up), a button pulls it low
    dev = dev_factory(extra=["--start-pin", str(start)])
    c = Console(dev.port)
    try:
        c.sync()
        flash.flash(sample_plan(), "uno-sim", ser=c.ser)
        assert c.cmd("set start_edge 2") == ["start_edge 2", "ok"]  # the falling edge: a press
        time.sleep(0.3)
        log = dev.read_log()
        assert log.edges[PIN_READY] and log.edges[PIN_READY][-1][1] == 1  # ready: idle with a plan
        start.write_text("0")  # pressed
        c.wait_message("[run start", timeout=20)
        start.write_text("1")
        c.wait_message("[run done", timeout=120)
        time.sleep(0.3)
        log = dev.read_log()
        ready = log.edges[PIN_READY]
        t_start = log.text_cycle(b"[run start")
        low = [cyc for cyc, lvl in ready if lvl == 0]
        assert low and low[-1] < t_start  # not ready from the press on
        assert ready[-1][1] == 1  # ready again after the run
        assert all(lvl == 0 for _, lvl in log.edges[PIN_FAULT])
        # in an alarm: the fault output
        dev.stop_kicking()
        read_until(c, "[alarm:", timeout=10)
        time.sleep(0.3)
        log = dev.read_log()
        assert log.edges[PIN_FAULT][-1][1] == 1
        assert log.edges[PIN_READY][-1][1] == 0
    finally:
        c.close()
