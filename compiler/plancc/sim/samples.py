"""Sampled commanded trajectories for single motions (docs/simulation.md)."""

from __future__ import annotations

import math

import numpy as np

from plancc.formats.planfile import Plan, Step
from plancc.model.rig import Rig
from plancc.model.states import CCW, CW, State
from plancc.plan.trajectory import sample


def tilt_samples(rig: Rig, phi: float, direction: str, omega: float = 0.5, accel: float = 1.0,
                 rate_hz: float = 200.0, dwell: float = 0.5) -> np.ndarray:
    """Rows (t, phi, beta, psi_left, psi_right) for one pure tilt at opening
    phi from one palm level to the other ("cw": left palm level -> right palm
    level, beta from +(pi-phi)/2 to -(pi-phi)/2; "ccw": the reverse),
    trapezoidal profile of the faster palm (plancc.plan.trajectory, the firmware's
    profile), then `dwell` s standing still. `rig` is accepted for the
    interface (the tilt does not depend on it)."""
    if direction not in (CW, CCW):
        raise ValueError(f"direction must be {CW!r} or {CCW!r}, not {direction!r}")
    bmax = (math.pi - float(phi)) / 2.0
    b0, b1 = (bmax, -bmax) if direction == CW else (-bmax, bmax)
    kind = "TILT_CW" if direction == CW else "TILT_CCW"
    plan = Plan(steps=(Step(kind, float(phi), b1, float(omega), float(dwell)),),
                load_phi=float(phi), load_beta=b0, accel=float(accel), start=None,
                goal=State(0, "left"), edge_count=3, mu_max=0.0, restitution=0.0,
                fingerprint=0, margin_min_deg=0.0)
    return sample(plan, rate_hz)


def hold_samples(psi_left: float, psi_right: float, duration: float) -> np.ndarray:
    """Rows for palms standing still at (psi_left, psi_right) for `duration` s
    (beyond the interface of docs/simulation.md: for tests, pre-tilted palms)."""
    phi = psi_left - psi_right
    beta = 0.5 * (psi_left + psi_right) - 0.5 * math.pi
    return np.array([[0.0, phi, beta, psi_left, psi_right],
                     [float(duration), phi, beta, psi_left, psi_right]])
