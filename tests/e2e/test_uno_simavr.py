"""End to end on the real AVR firmware: boards/uno built with avr-gcc
(build/palmorient-uno.elf) running in simavr (tools/simavr/uno_sim.c), its
UART on a pty. The console, calibration, `plancc flash` through the real
framing (also over a link that corrupts frames), a run whose measured pulse
train on OC1A/OC1B (every edge timed in CPU cycles) equals plancc
trajectory within +-1 us per frame, the plan and calibration across a
simulated reset (the EEPROM image kept), and !/~/Ctrl-X mid-motion."""

from __future__ import annotations

import os
import re
import time
import pytest

import planbin
import uno_support
from plancc.device.host import ROOT, Console
from uno_support import PIN_LEFT, PIN_RIGHT, UnoDevice

from plancc.device import flash, framing  # noqa: E402
from plancc.errors import DeviceError  # noqa: E402
from test_host_e2e import (TEST_CAL, NoisyLink, calibrate, sample_plan,  # noqa: E402
                           vector_rows)

from plancc.formats import planfile  # noqa: E402
from plancc.plan import trajectory  # noqa: E402

VECTORS = sorted((ROOT / "tests" / "vectors").glob("*.bin"))


@pytest.fixture(scope="session")
def uno_built():
    """(Re)build the ELF and the harness (incremental), unless given by
    PALM_UNO_ELF / PALM_UNO_SIM."""
    if not (os.environ.get("PALM_UNO_ELF") and os.environ.get("PALM_UNO_SIM")):
        why = uno_support.build_uno()
        if why or not uno_support.UNO_ELF.exists() or not uno_support.UNO_SIM.exists():
            pytest.fail(f"the Uno firmware or uno_sim is missing and could not be built ({why})", pytrace=False)
    return uno_support.UNO_ELF, uno_support.UNO_SIM


@pytest.fixture
def uno(uno_built, tmp_path):
    dev = UnoDevice(tmp_path, elf=uno_built[0], sim=uno_built[1])
    yield dev
    dev.stop()


@pytest.fixture
def uno_console(uno):
    c = Console(uno.port)
    c.sync()
    yield c
    c.close()


def run_and_measure(con: Console, dev: UnoDevice, ref, cal, rate=50, timeout=120.0):
    """Run the stored plan; compare the pulses measured on pins 9/10, frame
    by frame from the run start, with the reference rows. Returns the
    worst error in us."""
    assert con.cmd("run")[-1] == "ok"
    con.wait_message("[run start")
    con.wait_message("[run done", timeout=timeout)
    time.sleep(0.5)  # the frames after the last tick, and the harness's log flush
    log = dev.read_log()
    c0 = log.text_cycle(b"[run start")
    left, right = log.frames_after(PIN_LEFT, c0), log.frames_after(PIN_RIGHT, c0)
    n = len(ref)
    assert len(left) >= n and len(right) >= n, f"{len(left)}/{len(right)} frames after the run start, {n} wanted"
    worst = 0.0
    for k in range(n):
        # the frame period is exactly 20 ms = 320 000 cycles
        if k:
            assert left[k].rise - left[k - 1].rise == 320_000
        _t, _phi, _beta, psi_l, psi_r = ref[k]
        el = abs(left[k].width - planbin.pulse_us(psi_l, cal["left"]))
        er = abs(right[k].width - planbin.pulse_us(psi_r, cal["right"]))
        worst = max(worst, el, er)
        assert el <= 1.0 and er <= 1.0, (f"frame {k} (t = {k / rate:.2f} s): {left[k].width:.3f}, "
                                         f"{right[k].width:.3f} us; errors {el:.3f}, {er:.3f} us")
    return worst


def test_console_answers(uno_console):
    c = uno_console
    # with the 28 KB budget the Uno has the whole console: the usage text,
    # the error texts, `limits` and the whole `plan info` (docs/boards/uno.md)
    help_lines = c.cmd("help")
    assert help_lines[0] == "commands (one per line; replies ok or error:<code> <text>):"
    assert help_lines[-2] == "real-time: ? status, ! hold, ~ resume, Ctrl-X stop" and help_lines[-1] == "ok"
    assert c.cmd("limits")[0].startswith("limits: phi >= 28.65 deg, left 30.00..180.00 deg, right 0.00..150.00 deg")
    assert c.cmd("plan info") == ["plan: none", "ok"]
    assert c.cmd("version")[0].startswith("version 0.2.0 board:uno plan:2 steps:52 bytes:448 ")
    # after a reset the outputs are off until home or run
    assert c.cmd("status")[0].startswith("<Off|phi:?|beta:?|left:?,0.0|right:?,0.0|")
    assert c.cmd("home") == ["ok"]
    c.wait_message("[home done]", timeout=10)
    assert c.cmd("status")[0].startswith("<Idle|phi:90.00|beta:0.00|left:135.00,1850.0|right:45.00,1425.0|")
    assert c.cmd("bogus") == ["error:1 unknown command"]
    assert c.cmd("x" * 100) == ["error:3 line too long"]
    assert c.cmd("set phi_min 10") == ["error:12 beyond the rig's hard limits"]
    c.send("?")
    assert c.read_line().startswith("<Idle|")


def test_no_pulses_until_home_then_the_home_pose(uno, uno_console):
    """After a reset pins 9/10 carry no pulses (hobby servos go limp), until
    `home`; then the outputs carry the home pose: 1850 us / 1425 us every 20 ms."""
    time.sleep(0.3)
    log = uno.read_log()
    assert log.pulses[PIN_LEFT] == [] and log.pulses[PIN_RIGHT] == []
    assert uno_console.cmd("home") == ["ok"]
    uno_console.wait_message("[home done]", timeout=10)
    time.sleep(0.3)
    log = uno.read_log()
    left, right = log.pulses[PIN_LEFT][2:], log.pulses[PIN_RIGHT][2:]
    assert len(left) > 5
    for a, b in zip(left, left[1:]):
        assert b.rise - a.rise == 320_000
    assert all(abs(p.width - 1850.0) <= 0.1 for p in left), {round(p.width, 2) for p in left}
    assert all(abs(p.width - 1425.0) <= 0.1 for p in right), {round(p.width, 2) for p in right}


def test_calibrate_upload_run_matches_plancc_trajectory(uno, uno_console):
    data = sample_plan()
    ref = trajectory.sample(planfile.decode_plan(data), 50).tolist()
    calibrate(uno_console)
    pid = flash.flash(data, "uno-sim", ser=uno_console.ser)
    assert pid == planfile.plan_id(data)
    # the whole `plan info` (FW_CONSOLE_EXTRAS, on the Uno too since the 28 KB budget)
    info = uno_console.cmd("plan info")
    assert re.match(f"plan: id {pid:08X} slot [01] gen [0-9]+ bytes {len(data)} steps 8 ", info[0])
    assert info[1].endswith("fits yes")
    worst = run_and_measure(uno_console, uno, ref, TEST_CAL)
    print(f"worst pulse error {worst:.3f} us over {len(ref)} frames")


@pytest.mark.parametrize("vector", VECTORS or [None], ids=[v.name for v in VECTORS] or ["no-vectors"])
def test_vector_plan_runs_on_the_avr(uno, uno_console, vector):
    if vector is None or not vector.with_suffix(".csv").exists():
        pytest.skip("no tests/vectors/*.bin with a .csv trajectory")
    ref = vector_rows(vector.with_suffix(".csv"))
    if round(1.0 / (ref[1][0] - ref[0][0])) != 50:
        pytest.skip(f"{vector.name}: not a 50 Hz trajectory (the frames are 50 Hz)")
    calibrate(uno_console, planbin.THESIS_CAL)
    flash.flash(vector.read_bytes(), "uno-sim", ser=uno_console.ser)
    worst = run_and_measure(uno_console, uno, ref, planbin.THESIS_CAL, timeout=max(120.0, 3 * len(ref) / 50))
    print(f"{vector.name}: worst pulse error {worst:.3f} us over {len(ref)} frames")


@pytest.mark.parametrize("seed", [1, 2])
def test_upload_over_a_corrupting_link(uno, seed):
    old, new = sample_plan(), sample_plan(omega_scale=0.9)
    flash.flash(old, uno.port)
    link = NoisyLink(uno.port, seed, rate=0.004)
    try:
        try:
            pid = flash.flash(new, link.port, reply_timeout=0.5, retries=30)
            ok = pid == planfile.plan_id(new)
        except DeviceError:
            ok = False  # the old plan must then stay
    finally:
        link.close()
    assert link.mangled > 0
    time.sleep(framing.UPLOAD_TIMEOUT_S / uno.speed + 0.5)
    c = Console(uno.port)
    c.sync()
    try:
        got = int(re.match(r"plan: id ([0-9A-F]{8})", c.cmd("plan info")[0]).group(1), 16)
    finally:
        c.close()
    assert got in {planfile.plan_id(old), planfile.plan_id(new)}
    if ok:
        assert got == planfile.plan_id(new)


def test_plan_and_calibration_survive_a_reset(uno, uno_console):
    data = sample_plan()
    calibrate(uno_console)
    pid = flash.flash(data, "uno-sim", ser=uno_console.ser)
    uno_console.close()
    uno.restart()  # a new simavr run from the kept EEPROM image: a power cycle
    c = Console(uno.port)
    c.sync()
    try:
        assert c.cmd("plan info")[0].startswith(f"plan: id {pid:08X}")
        cal = c.cmd("cal show")
        assert cal[0].startswith("cal left: 90.00 deg = 1460.0 us, 180.00 deg = 2262.5 us")
        assert cal[1].startswith("cal right: 0.00 deg = 1015.0 us, 90.00 deg = 1830.0 us")
        assert c.cmd("status")[0].startswith("<Off|")
        assert c.cmd("home") == ["ok"]
        c.wait_message("[home done]", timeout=10)
        assert c.cmd("status")[0].startswith("<Idle|phi:90.00|beta:0.00|")
    finally:
        c.close()


def test_realtime_hold_resume_and_ctrl_x_mid_motion(uno_built, tmp_path):
    dev = UnoDevice(tmp_path, speed=1.0, elf=uno_built[0], sim=uno_built[1])
    c = Console(dev.port)
    try:
        c.sync()
        assert c.cmd("home") == ["ok"]
        c.wait_message("[home done]", timeout=10)
        assert c.cmd("set jog_omega 0.2")[-1] == "ok"
        assert c.cmd("jog left 175") == ["ok"]
        time.sleep(0.3)
        assert c.cmd("status")[0].startswith("<Jog|")
        c.send("!")
        time.sleep(0.5)
        held = c.cmd("status")[0]
        assert held.startswith("<Hold|")
        time.sleep(0.3)
        assert c.cmd("status")[0] == held  # it stays where it stopped
        c.send("~")
        assert c.cmd("status")[0].startswith("<Jog|")
        c.send("\x18")
        assert c.read_line().startswith("palmorient ")
        assert c.cmd("status")[0].startswith("<Idle|")
        # the pulses on pin 9 moved during the jog and stopped changing
        time.sleep(0.2)
        widths = [p.width for p in dev.read_log().pulses[PIN_LEFT]]
        assert max(widths) - min(widths) > 20
    finally:
        c.close()
        dev.stop()
