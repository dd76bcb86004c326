"""`plancc flash` asks the device what it can run (`version`) and refuses
a plan it could not run before sending any of it (compiler/plancc/device/
flash.py: Capabilities, check_fits). The check is the firmware's own
(plan_check_limits), in the same integers: for every limit it is compared
with what the device answers when the plan is sent anyway."""

from __future__ import annotations

import pytest

from plancc.device import flash
from plancc.device.flash import Capabilities, Device, check_fits
from plancc.errors import DeviceError
from test_host_e2e import _cli, sample_plan

DEFAULT_LINE = ("version 0.2.0 board:host plan:2 steps:52 bytes:448 settings:2 phi_min:0.5000 "
                "left:0.5236..3.1416 right:0.0000..2.6180 omega_max:3.000 accel_max:50.000 tick_hz:50 "
                "rig_phi_min:0.3491")


def test_the_version_line_parses_to_the_firmware_units():
    caps = Capabilities.parse(DEFAULT_LINE)
    assert caps == Capabilities("0.2.0", "host", 2, 52, 448, 5000, (5236, 31416), (0, 26180), 3000, 50000, 50)
    assert Capabilities.parse("palmorient 0.1.0 ['help' for help]") is None


def test_check_fits_finds_what_the_firmware_would_refuse():
    plan = sample_plan()  # phi 0.7 .. 1.5708 rad, omega up to 1 rad/s, accel 2 rad/s^2
    caps = Capabilities.parse(DEFAULT_LINE)
    assert check_fits(plan, caps) is None
    assert check_fits(plan, caps.__class__(**{**caps.__dict__, "phi_min": 7500}))[0] == 40
    assert check_fits(plan, caps.__class__(**{**caps.__dict__, "left": (5236, 25000)}))[0] == 41
    assert check_fits(plan, caps.__class__(**{**caps.__dict__, "omega_max": 900}))[0] == 42
    assert check_fits(plan, caps.__class__(**{**caps.__dict__, "accel_max": 1999}))[0] == 43
    # a device reads its plan format and the older ones: a v2 plan is refused by a v1-only firmware
    from dataclasses import replace

    from plancc.formats.planfile import decode_plan, encode_plan

    v1, v2 = (encode_plan(replace(decode_plan(plan), version=v)) for v in (1, 2))
    assert caps.plan_version == 2 and check_fits(v2, caps) is None and check_fits(v1, caps) is None
    assert check_fits(v2, caps.__class__(**{**caps.__dict__, "plan_version": 1}))[0] == 22
    assert check_fits(v1, caps.__class__(**{**caps.__dict__, "plan_version": 1})) is None
    # the steps are read where each version has them
    assert check_fits(v1, caps.__class__(**{**caps.__dict__, "omega_max": 900}))[1].startswith("step 7:")
    assert check_fits(plan, caps.__class__(**{**caps.__dict__, "max_steps": 7}))[0] == 23
    code, why = check_fits(plan, caps.__class__(**{**caps.__dict__, "omega_max": 900}))
    assert why == "step 7: omega 1.000 rad/s > the device's omega_max 0.900"


@pytest.mark.parametrize("setting,want", [
    (None, 0), ("phi_min 42", 40), ("left_min 80", 41), ("right_max 40", 41), ("omega_max 0.9", 42),
    ("accel_max 1.9", 43), ("phi_min 40.1", 0), ("omega_max 1", 0),
])
def test_check_fits_agrees_with_the_device(console, setting, want):
    """The same plan sent anyway (the upload without plancc's check): the
    device's END answers the code check_fits predicted."""
    if setting:
        assert console.cmd(f"set {setting}")[-1] == "ok"
    dev = Device(console.ser, "host-pty")
    dev.sync()
    caps = dev.capabilities()
    plan = sample_plan()
    predicted = check_fits(plan, caps)
    assert (predicted[0] if predicted else 0) == want
    if want:
        with pytest.raises(DeviceError) as e:
            dev.upload(plan)
        assert e.value.code == want and "refused the plan" in str(e.value)
    else:
        assert dev.upload(plan) is not None


def test_flash_refuses_before_sending(device, console):
    assert console.cmd("set omega_max 0.5")[-1] == "ok"
    before = device.storage.read_bytes()
    with pytest.raises(DeviceError) as e:
        flash.flash(sample_plan(), "host-pty", ser=console.ser)
    assert e.value.code == 42 and e.value.exit_code == 4
    assert "cannot run this plan, not sent" in str(e.value)
    assert device.storage.read_bytes() == before  # not a byte of it reached the device
    assert console.cmd("plan info") == ["plan: none", "ok"]


def test_flash_cli_says_why_and_exits_4(device, console, tmp_path, capsys):
    assert console.cmd("set phi_min 50")[-1] == "ok"
    f = tmp_path / "plan.bin"
    f.write_bytes(sample_plan())
    assert _cli(["flash", str(f), "--port", device.port]) == 4
    out = capsys.readouterr().out
    assert "cannot run this plan, not sent: error:40 plan: phi below phi_min" in out
    assert "phi_min 0.8727" in out


class _OldConsole:
    """A serial port with a 0.1 firmware behind it: no `version`."""

    def __init__(self):
        self._out = b""
        self.in_waiting = 0

    def write(self, data):
        for line in data.split(b"\n")[:-1]:
            self._out += b"ok\r\n" if not line.strip() else (
                b"plan: none\r\nok\r\n" if line == b"plan info" else b"error:1 unknown command\r\n")
        self.in_waiting = len(self._out)

    def flush(self):
        pass

    def reset_input_buffer(self):
        self._out = b""

    def read(self, n=1):
        d, self._out = self._out[:n], self._out[n:]
        self.in_waiting = len(self._out)
        return d


def test_a_firmware_without_version_is_not_checked_here():
    dev = Device(_OldConsole(), "old", sync_timeout=1.0)
    dev.sync()
    assert dev.capabilities() is None
