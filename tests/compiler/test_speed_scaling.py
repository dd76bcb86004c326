"""The calibration's speeds scale with the rig by dynamic similarity
(plancc.calibration.speeds): checked against the physics engine itself.

On a rig with ten times the gravity, calibration cells run with the scaled
speed, acceleration and dwell end as they do on the thesis rig (the same
outcome counts, cell by cell, but for the odd trial near a breakpoint); run
with the thesis rig's own numbers they do not.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import pytest

from plancc.api import calibration_speeds, load_part_and_rig, make_uncertainty, time_scale
from plancc.calibration.trials import CellContext, run_cell
from plancc.mechanics.transitions import rest_states
from plancc.model.states import tilt_direction_from
from plancc.sim.engine import calibration_engine

ROOT = Path(__file__).resolve().parents[2]


def test_time_scale_is_the_square_root_of_length_over_gravity():
    part, rig = load_part_and_rig(ROOT / "parts/house.json")
    assert time_scale(rig) == 1.0
    assert time_scale(replace(rig, gravity=4 * rig.gravity)) == pytest.approx(0.5)
    assert time_scale(replace(rig, palm_length=4 * rig.palm_length)) == pytest.approx(2.0)
    # the same physical rig in other units
    assert time_scale(rig.in_units("mm")) == pytest.approx(1.0)


def test_scaled_calibration_cells_end_as_on_the_thesis_rig():
    part, rig = load_part_and_rig(ROOT / "parts/house.json")
    vertical = replace(rig, gravity=10 * rig.gravity, omega_max=3.0)
    simulate = calibration_engine(None).simulate

    def unc(r, **over):
        return make_uncertainty(0.2, mu_range=(0.1, 0.2), **dict(calibration_speeds(r), **over))

    thesis = CellContext(part.geometry, rig, unc(rig), simulate)
    scaled = CellContext(part.geometry, vertical, unc(vertical), simulate)
    unscaled = CellContext(part.geometry, vertical, unc(vertical, omega=0.5, accel=1.0, dwell=0.5), simulate)
    assert scaled.unc.omega == pytest.approx(0.5 * math.sqrt(10), abs=1e-3)
    same = same_unscaled = n = 0
    for s in rest_states(part.geometry):
        for deg in (50, 90, 130):
            task = (s, tilt_direction_from(s.palm), deg, math.radians(deg), False)
            want = run_cell(thesis, task)[4]
            same += run_cell(scaled, task)[4] == want
            same_unscaled += run_cell(unscaled, task)[4] == want
            n += 1
    assert same >= 0.9 * n
    assert same > same_unscaled
