"""End to end: the host build of the firmware on a pseudo-terminal, driven
as a user would (console, calibration, `plancc flash`, run), its servo log
compared with `plancc trajectory` through the same calibration: every
pulse within +-1 us."""

from __future__ import annotations

import csv
import json
import math
import os
import re
import struct
import threading
import time
import zlib
from pathlib import Path

import pytest

import planbin
from plancc.device.host import ROOT, Console, HostDevice

from plancc.device import flash, framing  # noqa: E402
from plancc.errors import DeviceError, PlanccError  # noqa: E402

from plancc.formats import planfile  # noqa: E402
from plancc.plan import trajectory  # noqa: E402

VECTORS = sorted((ROOT / "tests" / "vectors").glob("*.bin"))

# The calibration the tests put on the device (the thesis' method: pulses
# found by hand at two palm angles per servo), in degrees and microseconds.
TEST_CAL = {"left": ((90.0, 1460.0), (180.0, 2262.5)), "right": ((0.0, 1015.0), (90.0, 1830.0))}


def sample_plan(omega_scale: float = 1.0) -> bytes:
    """The tests' own plan (every step kind, trapezoids, a triangle, a
    zero-length step, dwells), encoded by plancc.formats.planfile."""
    from plancc.model.states import State

    steps = [
        ("MOVE", 10472, 0, 500, 10), ("TILT_CW", 10472, -10472, 500, 25),
        ("TILT_CCW", 10472, 10472, 400, 25), ("SQUEEZE_HOLD_LEFT", 8000, 11708, 300, 5),
        ("SQUEEZE_HOLD_RIGHT", 7000, 11208, 300, 0), ("MOVE", 7000, 11208, 300, 3),
        ("MOVE", 7100, 11150, 1000, 0), ("MOVE", 15708, 0, 1000, 0),
    ]
    plan = planfile.Plan(
        steps=tuple(planfile.Step(k, p * 1e-4, b * 1e-4, w * 1e-3 * omega_scale, d * 0.02)
                    for k, p, b, w, d in steps),
        load_phi=1.5708, load_beta=0.0, accel=2.0, start=State(0, "left"), goal=State(2, "right"),
        edge_count=5, mu_max=0.2, restitution=0.5, fingerprint=0x12345678, margin_min_deg=1.5)
    data = planfile.encode_plan(plan)
    assert planfile.decode_plan(data)
    return data


def reference_rows(plan_bytes: bytes, rate: int):
    """plancc trajectory's rows (t, phi, beta, psi_left, psi_right) for the plan."""
    return trajectory.sample(planfile.decode_plan(plan_bytes), rate).tolist()


def vector_rows(csv_path: Path):
    with open(csv_path, newline="") as f:
        r = csv.reader(f)
        head = [h.strip() for h in next(r)]
        idx = [next(i for i, h in enumerate(head) if h == name or h.startswith(name + "_"))
               for name in ("t", "phi", "beta", "psi_left", "psi_right")]
        return [[float(row[i]) for i in idx] for row in r if row]


def calibrate(con: Console, cal=TEST_CAL):
    """The thesis' two-point method: the outputs on (`home`: they are off
    after a reset), each palm driven to an angle by a raw pulse (which
    ramps at the jog speed), that pulse recorded as the angle."""
    assert con.cmd("home")[-1] == "ok"
    wait_idle(con)
    for palm in ("left", "right"):
        for angle, us in cal[palm]:
            assert con.cmd(f"pulse {palm} {us:g}")[-1] == "ok"
            wait_idle(con)
            assert con.cmd(f"cal {palm} {angle:g}")[-1] == "ok"
    assert con.cmd("cal save")[-1] == "ok"
    assert con.cmd("home")[-1] == "ok"
    wait_idle(con)


def wait_idle(con: Console, timeout=30.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        st = con.cmd("status")[0]
        if st.startswith("<Idle") or st.startswith("<Raw"):
            return st
        time.sleep(0.05)
    raise AssertionError(f"still moving: {st}")


def read_log(path: Path, t0_ms: float, rows_wanted: int, timeout=10.0):
    """The servo log's rows from t0 on, once at least rows_wanted are written."""
    deadline = time.monotonic() + timeout
    while True:
        with open(path) as f:
            lines = f.read().splitlines()
        assert lines[0] == "t_ms,pulse_left_us,pulse_right_us"
        rows = [tuple(map(float, ln.split(","))) for ln in lines[1:] if ln]
        rows = [r for r in rows if r[0] >= t0_ms - 1e-6]
        if len(rows) >= rows_wanted or time.monotonic() > deadline:
            return rows
        time.sleep(0.05)


def run_and_compare(con: Console, dev, ref, rate: int, cal=TEST_CAL, time_scale=1.0, run_cmd="run"):
    """Run the plan on the device; compare its log with the reference rows
    (plan time t = k / rate * time_scale at tick k). Returns the worst error (us)."""
    assert con.cmd(run_cmd)[-1] == "ok"
    start = con.wait_message("[run start")
    done = con.wait_message("[run done", timeout=120)
    t0 = float(re.search(r"t_ms:([0-9.]+)", start).group(1))
    t1 = float(re.search(r"t_ms:([0-9.]+)", done).group(1))
    n = len(ref) if time_scale == 1.0 else math.ceil((ref[-1][0]) * rate / time_scale - 1e-6) + 1
    log = read_log(dev.log, t0, n)
    assert len(log) >= n, f"the log has {len(log)} rows from the run start, {n} expected"
    # the run ends on the tick the reference's last row is on
    assert abs((t1 - t0) - (n - 1) * 1000.0 / rate) < 1.5 * 1000.0 / rate
    worst = 0.0
    for k in range(n):
        t_ms, pl, pr = log[k]
        assert abs(t_ms - (t0 + k * 1000.0 / rate)) < 1e-3, f"row {k}: t_ms {t_ms}"
        t = k / rate * time_scale
        if time_scale == 1.0:
            _t, _phi, _beta, psi_l, psi_r = ref[k]
        else:
            phi, beta = planbin.point(dev.plan_bytes, t)
            psi_l, psi_r = (math.pi + phi) / 2 + beta, (math.pi - phi) / 2 + beta
        el = abs(pl - planbin.pulse_us(psi_l, cal["left"]))
        er = abs(pr - planbin.pulse_us(psi_r, cal["right"]))
        worst = max(worst, el, er)
        assert el <= 1.0 and er <= 1.0, f"row {k} (t = {t:.3f} s): {pl}, {pr} us; errors {el:.3f}, {er:.3f} us"
    return worst


def do_flash(con: Console, data: bytes, **kw) -> int:
    return flash.flash(data, "host-pty", ser=con.ser, **kw)


# ---------------------------------------------------------------- console

def test_console_session(console):
    c = console
    assert any("jog" in ln for ln in c.cmd("help"))
    # after a reset the outputs are off (no pulses) until home or run
    assert c.cmd("status")[0] == "<Off|phi:?|beta:?|left:?,0.0|right:?,0.0|plan:none|step:0/0|run:0/0|speed:100>"
    assert c.cmd("jog left 120")[0].startswith("error:10 ")
    assert c.cmd("home") == ["ok"]
    c.wait_message("[home done]", timeout=10)
    st = c.cmd("status")
    assert st[0] == "<Idle|phi:90.00|beta:0.00|left:135.00,1850.0|right:45.00,1425.0|plan:none|step:0/0|run:0/0|speed:100>"
    assert c.cmd("jog left 120") == ["ok"]
    assert wait_idle(c).startswith("<Idle|phi:75.00|beta:-7.50|left:120.00")
    assert c.cmd("jog rel phi 5 beta 2")[-1] == "ok"
    assert "phi:80.00|beta:-5.50" in wait_idle(c)
    assert c.cmd("jog left 10")[0].startswith("error:6 ")
    assert c.cmd("x" * 100)[0] == "error:3 line too long"
    assert c.cmd("bogus")[0] == "error:1 unknown command"
    assert c.cmd("limits")[0].startswith("limits: phi >= 28.65 deg, left 30.00..180.00 deg, right 0.00..150.00 deg")
    assert c.cmd("speed 40") == ["speed 40%", "ok"]
    assert c.cmd("plan info") == ["plan: none", "ok"]
    # real-time status: no ok after it
    c.send("?")
    assert c.read_line().startswith("<Idle|")


def test_realtime_hold_resume_and_ctrl_x(realtime_device):
    c = Console(realtime_device.port)
    c.sync()
    assert c.cmd("home")[-1] == "ok"
    wait_idle(c)
    assert c.cmd("set jog_omega 0.2")[-1] == "ok"
    assert c.cmd("jog left 175") == ["ok"]
    c.send("!")
    time.sleep(0.3)
    assert c.cmd("status")[0].startswith("<Hold|")
    c.send("~")
    assert c.cmd("status")[0].startswith("<Jog|")
    c.send("\x18")
    assert c.read_line().startswith("palmorient ")
    assert c.cmd("status")[0].startswith("<Idle|")
    c.close()


# ------------------------------------------------- calibrate, flash, run, compare

def test_calibrate_upload_run_matches_plancc_trajectory(device, console):
    data = sample_plan()
    ref = reference_rows(data, 50)
    calibrate(console)
    pid = do_flash(console, data)
    assert pid == planfile.plan_id(data)
    info = console.cmd("plan info")
    assert info[0].startswith(f"plan: id {pid:08X} slot 0 gen 1 bytes {len(data)} steps 8")
    assert "fits yes" in info[1]
    worst = run_and_compare(console, device, ref, 50)
    print(f"worst pulse error {worst:.3f} us over {len(ref)} ticks at 50 Hz")


def test_500hz_tick_and_speed_override(device, console):
    data = sample_plan()
    device.plan_bytes = data
    ref = reference_rows(data, 500)
    calibrate(console)
    do_flash(console, data)
    assert console.cmd("set tick_hz 500")[-1] == "ok"
    run_and_compare(console, device, ref, 500)
    # 50 %: the same path at half the speed (checked against the model of the doc)
    assert console.cmd("speed 50")[-1] == "ok"
    run_and_compare(console, device, ref, 500, time_scale=0.5)


@pytest.mark.parametrize("vector", VECTORS or [None], ids=[v.name for v in VECTORS] or ["no-vectors"])
def test_vectors_run_on_the_host_build(device, console, vector):
    if vector is None:
        pytest.skip("no tests/vectors/*.bin yet (they come with the plan format's Python side)")
    csv_path = vector.with_suffix(".csv")
    json_path = vector.with_suffix(".json")
    data = vector.read_bytes()
    if json_path.exists() and '"error"' in json_path.read_text():
        with pytest.raises(PlanccError):
            do_flash(console, data)
        return
    if not csv_path.exists():
        pytest.skip(f"{vector.name} has no .csv trajectory")
    ref = vector_rows(csv_path)
    rate = round(1.0 / (ref[1][0] - ref[0][0]))
    calibrate(console, planbin.THESIS_CAL)
    pid = do_flash(console, data)
    if json_path.exists():
        want = json.loads(json_path.read_text()).get("plan_id")
        if want is not None:
            assert pid == int(str(want), 16), f"plan id {pid:08X}, the vector's JSON says {want}"
    if rate != 50:
        assert console.cmd(f"set tick_hz {rate}")[-1] == "ok"
    run_and_compare(console, device, ref, rate, cal=planbin.THESIS_CAL)


def test_plan_and_calibration_survive_a_power_cycle(device, console):
    data = sample_plan()
    calibrate(console)
    pid = do_flash(console, data)
    console.close()
    device.restart()
    c = Console(device.port)
    c.sync()
    try:
        assert c.cmd("plan info")[0].startswith(f"plan: id {pid:08X}")
        cal = c.cmd("cal show")
        assert cal[0] == "cal left: 90.00 deg = 1460.0 us, 180.00 deg = 2262.5 us, travel 30.00..180.00 deg (925.0..2262.5 us)"
        assert cal[1].startswith("cal right: 0.00 deg = 1015.0 us, 90.00 deg = 1830.0 us")
        # it powers up with the outputs off; home goes to the plan's loading pose
        assert c.cmd("status")[0].startswith("<Off|")
        assert c.cmd("home")[-1] == "ok"
        c.wait_message("[home done]", timeout=10)
        assert c.cmd("status")[0].startswith("<Idle|phi:90.00|beta:0.00|")
    finally:
        c.close()


# ------------------------------------------------------------- plancc flash

def _cli(argv):
    from plancc.cli.main import Parser
    from plancc.cli.flash import add_flash_parser

    p = Parser(prog="plancc")
    sub = p.add_subparsers(dest="command", parser_class=Parser)
    add_flash_parser(sub)
    args = p.parse_args(argv)
    try:
        return args.run(args)
    except PlanccError as e:
        print(f"plancc: error: {e}")
        return e.exit_code


def test_flash_cli_progress_and_confirmation(device, tmp_path, capsys):
    data = sample_plan()
    f = tmp_path / "plan.bin"
    f.write_bytes(data)
    assert _cli(["flash", str(f), "--port", device.port]) == 0
    out, err = capsys.readouterr()
    pid = planfile.plan_id(data)
    assert f"the device runs plan {pid:08X}" in out
    assert f"100.0%  {len(data)}/{len(data)} bytes" in err


def test_flash_missing_port(tmp_path, capsys):
    data = sample_plan()
    f = tmp_path / "plan.bin"
    f.write_bytes(data)
    assert _cli(["flash", str(f), "--port", str(tmp_path / "ttyNONE")]) == 4
    assert "no such serial port" in capsys.readouterr().out


def test_flash_bad_plan_file_is_bad_input(tmp_path, capsys):
    f = tmp_path / "plan.bin"
    f.write_bytes(b"PALM" + bytes(40))
    assert _cli(["flash", str(f), "--port", "/dev/null"]) == 2
    assert _cli(["flash", str(tmp_path / "missing.bin"), "--port", "/dev/null"]) == 2


def test_flash_silent_device():
    master, slave = os.openpty()  # a port with nothing behind it
    try:
        with pytest.raises(DeviceError) as e:
            flash.flash(sample_plan(), os.ttyname(slave), sync_timeout=1.0)
        assert "no reply from the device" in str(e.value)
        assert e.value.exit_code == 4
    finally:
        os.close(master)
        os.close(slave)


def test_flash_rejected_plan_keeps_the_old_one(device, console):
    good = sample_plan()
    pid = do_flash(console, good)
    too_fast = sample_plan(omega_scale=8.0)  # 8 rad/s > the firmware's 3 rad/s
    with pytest.raises(DeviceError) as e:
        do_flash(console, too_fast)
    assert e.value.code == 42
    # refused by plancc from the device's `version` limits, before sending it
    # (the device's own refusal at END: tests/e2e/test_flash_capabilities.py)
    assert "cannot run this plan, not sent: error:42 plan: omega above the firmware's top speed" in str(e.value)
    assert console.cmd("plan info")[0].startswith(f"plan: id {pid:08X}")


def test_flash_refused_while_running(device, console):
    data = sample_plan()
    do_flash(console, data)
    assert console.cmd("run 0")[-1] == "ok"
    with pytest.raises(DeviceError) as e:
        do_flash(console, data)
    assert e.value.code == 5
    console.send("\x18")


class NoisyLink:
    """A pty between the flash client and the device that corrupts the
    client's bytes: bit flips, dropped, duplicated and garbage bytes, and
    whole frames sent twice or swapped with the next one."""

    def __init__(self, device_port: str, seed: int, rate: float):
        import random

        import serial

        self.rng = random.Random(seed)
        self.rate = rate
        self.dev = serial.Serial(device_port, 115200, timeout=0.01)
        self.master, self.slave = os.openpty()
        import tty

        tty.setraw(self.slave)
        self.port = os.ttyname(self.slave)
        self.stop = False
        self.mangled = 0
        self.binary = False
        self.held = None
        self.threads = [threading.Thread(target=self._up, daemon=True),
                        threading.Thread(target=self._down, daemon=True)]
        for t in self.threads:
            t.start()

    def _mangle(self, data: bytes) -> bytes:
        r = self.rng
        if not self.binary:  # leave the console lines alone until upload mode
            if b"upload\n" in data:
                self.binary = True
            return data
        out = bytearray()
        for b in data:
            x = r.random()
            if x < self.rate:
                self.mangled += 1
                kind = r.randrange(4)
                if kind == 0:
                    out.append(b ^ (1 << r.randrange(8)))
                elif kind == 1:
                    continue  # dropped
                elif kind == 2:
                    out += bytes([b, b])
                else:
                    out += bytes([b]) + bytes(r.randrange(256) for _ in range(r.randrange(1, 6)))
            else:
                out.append(b)
        if len(out) > 5 and r.random() < self.rate * 20:
            self.mangled += 1
            if r.random() < 0.5:
                out = out + out  # the frame twice
            elif self.held is None:
                self.held, out = bytes(out), bytearray()  # held back: arrives after the next one
                return b""
        if self.held is not None and out:
            out, self.held = out + self.held, None
        return bytes(out)

    def _up(self):
        import select

        while not self.stop:
            try:
                ready, _, _ = select.select([self.master], [], [], 0.05)
                if not ready:
                    continue
                data = os.read(self.master, 256)
            except (OSError, ValueError):
                return
            self.dev.write(self._mangle(data))

    def _down(self):
        while not self.stop:
            data = self.dev.read(256)
            if data:
                try:
                    os.write(self.master, data)
                except OSError:
                    return

    def close(self):
        self.stop = True
        for t in self.threads:
            t.join(2)
        os.close(self.slave)
        os.close(self.master)
        self.dev.close()


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_noisy_link_never_leaves_a_wrong_plan(device, seed):
    old, new = sample_plan(), sample_plan(omega_scale=0.9)
    flash.flash(old, device.port)
    link = NoisyLink(device.port, seed, rate=0.004)
    try:
        try:
            pid = flash.flash(new, link.port, reply_timeout=0.3, retries=30)
            assert pid == planfile.plan_id(new)
            ok = True
        except DeviceError:
            ok = False  # a link this bad may defeat the retries: then the old plan must stay
    finally:
        link.close()
    time.sleep(framing.UPLOAD_TIMEOUT_S + 0.5)
    c = Console(device.port)
    c.sync()
    try:
        info = c.cmd("plan info")[0]
    finally:
        c.close()
    want = planfile.plan_id(new) if ok else None
    ids = {planfile.plan_id(old), planfile.plan_id(new)}
    got = int(re.match(r"plan: id ([0-9A-F]{8})", info).group(1), 16)
    assert got in ids
    if want is not None:
        assert got == want
    assert link.mangled > 0


@pytest.mark.parametrize("cut", [0, 5, 47, 95, 101, 107, 300])
def test_power_cut_during_upload(host_binary, tmp_path, cut):
    old, new = sample_plan(), sample_plan(omega_scale=0.9)
    dev = HostDevice(host_binary, tmp_path)
    try:
        flash.flash(old, dev.port)
        dev.stop()
        # count the storage writes of this upload from now on
        dev.start(["--power-cut-after", str(cut), "--power-cut-garbage"])
        try:
            flash.flash(new, dev.port, reply_timeout=0.5, retries=2, sync_timeout=2.0)
            died = False
        except DeviceError:
            died = True
        if died:
            assert dev.wait_exit() == 75
        dev.restart([])
        c = Console(dev.port)
        c.sync()
        try:
            info = c.cmd("plan info")[0]
        finally:
            c.close()
        got = int(re.match(r"plan: id ([0-9A-F]{8})", info).group(1), 16)
        assert got == (planfile.plan_id(old) if died else planfile.plan_id(new))
    finally:
        dev.stop()


# ------------------------------------------------------------- consistency

def test_error_codes_match_the_firmware_header():
    text = (ROOT / "firmware" / "errors.h").read_text()
    codes = {int(c): t for c, t in re.findall(r'X\(E_\w+, (\d+), "([^"]*)"\)', text)}
    assert codes == framing.FIRMWARE_ERRORS
    alarms = {int(c): t for c, t in re.findall(r'X\(A_\w+, (\d+), "([^"]*)"\)', text)}
    assert alarms == framing.FIRMWARE_ALARMS


def test_framing_matches_the_firmware():
    frame = framing.encode_frame(3, b"Q")
    assert frame[0] == 6 and frame[1] == 3 and frame[-1] == 0x7E
    assert framing.crc16(b"123456789") == 0x29B1
    dec = framing.FrameDecoder()
    assert dec.feed(b"\x01\x02garbage~" + frame) == [(3, b"Q")]  # garbage is skipped
    # a truncated frame costs itself and the frame after it (resync on its sync byte), then
    # decoding goes on: the same rule as firmware/frame.c; the host retransmits
    assert dec.feed(frame[:3] + b"~" + frame + frame) == [(3, b"Q")]


def test_own_model_agrees_with_plancc_trajectory():
    """tests/e2e/planbin.py (this folder's reading of the doc) and
    plancc.plan.trajectory agree: two independent implementations of the profile."""
    data = sample_plan()
    ref = reference_rows(data, 50)
    own = planbin.trajectory(data, 50)
    assert len(own) == len(ref)
    for a, b in zip(own, ref):
        assert all(abs(x - y) < 1e-9 for x, y in zip(a, b))
    assert struct.unpack_from("<I", data, len(data) - 4)[0] == zlib.crc32(data[:-4])
    # and the same steps as this folder's encoder writes (header fields differ)
    assert data[4] == 2 and planbin.sample_plan()[28:-4] == data[56:-4]   # v1 steps at 28, v2 at 56
