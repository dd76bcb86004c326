"""The public data types of the simulated rig (docs/simulation.md, "Interface")."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from plancc.model.states import State

# Part of every calibration cache key: raise it when a change of the model
# changes what a trial does, so that no cached table of the old model is used.
MODEL_VERSION = 1   # 1: 10 solver iterations (docs/simulation.md, "Solver iterations"); 0: 40

OUTCOME_KINDS = ("rest", "fell_off", "jammed", "moving")


@dataclass(frozen=True)
class Physics:
    """Physical parameters and engine settings of one trial.

    mu, restitution: the part's friction coefficient and elasticity e; the
    palms have 1.0 for both, and Chipmunk multiplies the two shapes' values,
    so the contact has exactly mu and e.
    calib_error: rad, constant error added to the commanded (psi_left,
    psi_right): the servo miscalibration.
    start_pos: where the part starts on its palm, 0 = as near the hinge as
    it fits, 1 = as far out as it fits.
    dt: physics step (s); iterations: solver iterations; settle_time: at
    most this many simulated seconds after the trajectory ends for the part
    to come to rest; seed: for anything random inside (nothing so far).
    """

    mu: float
    restitution: float
    calib_error: tuple[float, float] = (0.0, 0.0)
    start_pos: float = 0.5
    dt: float = 1e-3
    iterations: int = 10
    settle_time: float = 3.0
    seed: int = 0


class Drop(NamedTuple):
    """A start that is no rest state: the part let go at rest above the
    loading V (docs/simulation.md, "Start"), at rotation `theta` (rad, of the
    part file's frame), its CG `lift` part sizes above the lowest place it
    fits touching both palms, and at fraction `across` of the width the V
    leaves it at that height (0 nearest the left palm, 1 the right one).
    plancc.sim.placement.drop_pose turns it into a pose."""

    across: float
    theta: float
    lift: float


class Outcome(NamedTuple):
    """Result of one trial.

    kind: one of OUTCOME_KINDS. state: plancc.model.states.State for "rest", else
    None. t_end: simulated seconds. trace (record=True): rows (t, psi_left,
    psi_right, x, y, theta) with the ACTUAL palm angles (commanded +
    calib_error), (x, y) the part's CG in the world frame and theta its
    rotation: a point p of the part file's frame is at
    R(theta) @ (p - geom.cg) + (x, y).
    """

    kind: str
    state: State | None
    t_end: float
    trace: np.ndarray | None
