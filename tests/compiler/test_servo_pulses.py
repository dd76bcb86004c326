"""`plancc trajectory --csv --pulses`: the servo pulses the firmware sends,
from the same calibration table as the firmware's default
(firmware/settings.c), checked against an independent computation."""

from __future__ import annotations

import csv
import io
import math
import re
from pathlib import Path

import pytest

from plancc.cli.main import main
from plancc.device.servo import NOMINAL_CAL

ROOT = Path(__file__).resolve().parents[2]
VECTOR = ROOT / "tests/vectors/house-known-a-to-e.bin"


def firmware_default_cal() -> dict:
    """The defaults of firmware/settings.c: per servo {angle0, angle1 (1e-4
    rad), pulse0, pulse1 (half microseconds), travel lo, hi}."""
    text = (ROOT / "firmware/settings.c").read_text()
    rows = re.findall(r"\{(-?\d+), (-?\d+), (\d+), (\d+), (-?\d+), (-?\d+)\}", text)
    assert len(rows) >= 2
    out = {}
    for palm, r in zip(("left", "right"), rows):
        a0, a1, p0, p1 = (int(x) for x in r[:4])
        out[palm] = ((round(math.degrees(a0 / 1e4), 3), p0 / 2), (round(math.degrees(a1 / 1e4), 3), p1 / 2))
    return out


def test_the_nominal_table_is_the_firmwares_default():
    fw = firmware_default_cal()
    for palm in ("left", "right"):
        for (a, p), (b, q) in zip(NOMINAL_CAL[palm], fw[palm]):
            assert a == pytest.approx(b, abs=0.01) and p == q


def rows_of(capsys, *extra):
    assert main(["trajectory", str(VECTOR), "--csv", "--rate", "10", *extra]) == 0
    return list(csv.DictReader(io.StringIO(capsys.readouterr().out)))


def test_pulse_columns_follow_the_two_point_lines(capsys):
    rows = rows_of(capsys, "--pulses", "--cal-right", "0:1000,90:1900")
    assert list(rows[0]) == ["t", "phi", "beta", "psi_left", "psi_right", "pulse_left_us", "pulse_right_us"]
    for r in rows:
        left = 1450 + (math.degrees(float(r["psi_left"])) - 90) * 800 / 90
        right = 1000 + math.degrees(float(r["psi_right"])) * 900 / 90
        assert float(r["pulse_left_us"]) == pytest.approx(left, abs=1e-3)
        assert float(r["pulse_right_us"]) == pytest.approx(right, abs=1e-3)


def test_without_pulses_the_columns_are_the_vectors(capsys):
    assert list(rows_of(capsys)[0]) == ["t", "phi", "beta", "psi_left", "psi_right"]


def test_a_bad_calibration_point_is_one_line(capsys):
    assert main(["trajectory", str(VECTOR), "--csv", "--pulses", "--cal-left", "90:1450"]) == 2
    assert capsys.readouterr().err.count("\n") == 1
