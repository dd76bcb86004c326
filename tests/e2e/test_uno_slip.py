"""The slip test (`slip`, docs/console.md) on the real AVR firmware in
simavr (uno_support): a key stops the tilt where the pulse on pin 9 is,
the angle reported is that pulse's angle, the other palm's pulse does not
move, and with no key it ends at 60 deg. No timing is asserted: the key
comes when it comes."""

from __future__ import annotations

import re
import time

import pytest

import uno_support
from plancc.device.host import Console
from uno_support import PIN_LEFT, PIN_RIGHT, UnoDevice


@pytest.fixture(scope="module")
def uno_built():
    why = uno_support.build_uno()
    if why or not uno_support.UNO_ELF.exists() or not uno_support.UNO_SIM.exists():
        pytest.skip(f"no Uno build or simavr harness: {why}")
    return uno_support.UNO_ELF, uno_support.UNO_SIM


@pytest.fixture
def uno(uno_built, tmp_path):
    dev = UnoDevice(tmp_path, elf=uno_built[0], sim=uno_built[1])
    yield dev
    dev.stop()


def _level(c):
    assert c.cmd("home") == ["ok"]
    c.wait_message("[home done]", timeout=20)
    assert c.cmd("jog phi 180 beta 0") == ["ok"]
    c.wait_message("[jog done]", timeout=20)


def test_slip_on_the_uno(uno):
    c = Console(uno.port)
    c.sync()
    try:
        _level(c)
        assert c.cmd("slip left 0.02") == ["ok"]
        time.sleep(1.0)
        c.send("x")
        msg = c.wait_message("[slip left", timeout=20)
        theta = float(re.fullmatch(r"\[slip left theta:([\d.]+)\]", msg).group(1))
        assert theta > 0
        status = c.cmd("status")[0]
        assert "|right:0.00,1025.0|" in status, status
        # with no key: the end, at the cap
        assert c.cmd("jog phi 180 beta 0") == ["ok"]
        c.wait_message("[jog done]", timeout=20)
        assert c.cmd("slip right 0.1") == ["ok"]
        assert c.wait_message("[slip right", timeout=60) == "[slip right end theta:60.00]"
    finally:
        c.close()
    log = uno.read_log()
    left = [p.width for p in log.pulses[PIN_LEFT]]
    right = [p.width for p in log.pulses[PIN_RIGHT]]
    # the left palm's stop: its smallest pulse once it was level (2250 us,
    # nominal table; the tilt lowers it, the home pose before was lower still)
    first_level = next(i for i, w in enumerate(left) if abs(w - 2250.0) <= 0.3)
    stop = min(left[first_level:])
    assert abs((180.0 - (90.0 + (stop - 1450.0) * 90.0 / 800.0)) - theta) <= 0.07, (stop, theta)
    # the right palm's end: 60 deg
    assert abs(max(right) - (1025.0 + 60.0 * 800.0 / 90.0)) <= 0.6
