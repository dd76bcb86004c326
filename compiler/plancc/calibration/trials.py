"""The trials of one calibration cell: their physics (a Latin hypercube over
the uncertainty), the commanded motion (squeeze, tilt, release) and the
count of outcomes (docs/calibration.md, "Trials")."""

from __future__ import annotations

import math
from typing import Callable, NamedTuple

import numpy as np

from plancc.calibration.uncertainty import Uncertainty
from plancc.formats.planfile import Plan, Step as PlanStep
from plancc.mechanics.regions import beta_max
from plancc.model.rig import Rig
from plancc.model.states import CW, LEFT, State
from plancc.plan.trajectory import sample

FAILURES = ("fell_off", "jammed", "moving", "no_fit")  # no_fit: the part cannot sit there
SAMPLE_RATE_HZ = 100.0   # the commanded trajectory handed to the simulator
SQUEEZE_DWELL = 0.1      # s after the squeeze to phi (the release and the tilt dwell Uncertainty.dwell)


def cell_seed(seed: int, state: State, direction: str, phi_index: int,
              slow: bool = False) -> np.random.SeedSequence:
    return np.random.SeedSequence([int(seed), 7919, state.edge, 0 if state.palm == LEFT else 1,
                                   0 if direction == CW else 1, int(phi_index)] + ([1] if slow else []))


def trial_physics(unc: Uncertainty, state: State, direction: str, phi_index: int, slow: bool = False):
    """The trials of one cell: a Latin hypercube over (mu, e, servo errors,
    start position), each dimension cut into `trials` strata. A cell at the
    slower speed has trials of its own."""
    from plancc.sim import Physics

    k = unc.trials
    rng = np.random.default_rng(cell_seed(unc.seed, state, direction, phi_index, slow))
    u = (np.stack([rng.permutation(k) for _ in range(5)], axis=1) + rng.random((k, 5))) / k
    mu = unc.mu[0] + u[:, 0] * (unc.mu[1] - unc.mu[0])
    e = unc.restitution[0] + u[:, 1] * (unc.restitution[1] - unc.restitution[0])
    err = math.radians(unc.calib_error_deg) * (2.0 * u[:, 2:4] - 1.0)
    pos = unc.start_pos[0] + u[:, 4] * (unc.start_pos[1] - unc.start_pos[0])
    return [Physics(mu=float(mu[i]), restitution=float(e[i]),
                    calib_error=(float(err[i, 0]), float(err[i, 1])), start_pos=float(pos[i]),
                    seed=int(unc.seed))
            for i in range(k)]


def release_phi(phi: float, squeeze_deg: float) -> float:
    """The opening a release after a tilt at phi goes to (and a squeeze to phi
    starts from): squeeze_deg wider, short of pi."""
    return max(min(phi + math.radians(squeeze_deg), math.pi - 1e-3), phi)


def trial_plan(phi: float, state: State, unc: Uncertainty, rig: Rig, slow: bool = False) -> Plan:
    """The commanded motion of one calibration trial, what a calibrated plan
    does around each tilt (plancc.planning.build): the start palm level at a cone
    squeeze_deg wider, the squeeze to phi holding that palm, the tilt, and the
    release: the cone opens squeeze_deg again, holding the palm the part
    landed on level, which lets a part that ended wedged against the upper
    palm fall onto the lower one. The trial is classified after the release.
    `slow`: the tilt runs at unc.slow_omega. The squeeze and the release
    run at unc.squeeze_speed."""
    on_left = state.palm == LEFT
    tilt_omega = unc.slow_omega if slow else unc.omega
    phi0 = release_phi(phi, unc.squeeze_deg)

    def level(p, left):
        return beta_max(p) if left else -beta_max(p)

    steps = []
    if phi0 - phi > 1e-6:
        steps.append(PlanStep("SQUEEZE_HOLD_LEFT" if on_left else "SQUEEZE_HOLD_RIGHT", phi,
                              level(phi, on_left), unc.squeeze_speed, SQUEEZE_DWELL))
    steps.append(PlanStep("TILT_CW" if on_left else "TILT_CCW", phi, level(phi, not on_left),
                          tilt_omega, unc.dwell))
    if phi0 - phi > 1e-6:
        steps.append(PlanStep("SQUEEZE_HOLD_RIGHT" if on_left else "SQUEEZE_HOLD_LEFT", phi0,
                              level(phi0, not on_left), unc.squeeze_speed, unc.dwell))
    return Plan(steps=tuple(steps), load_phi=phi0, load_beta=level(phi0, on_left), accel=unc.accel,
                start=state, goal=state, edge_count=1, mu_max=unc.mu[1], restitution=unc.restitution[1],
                fingerprint=0, margin_min_deg=0.0)


def outcome_key(outcome) -> str:
    """'EDGE:PALM' (edge index) for a rest, else the failure kind."""
    if outcome.kind == "rest":
        return f"{outcome.state.edge}:{outcome.state.palm}"
    return outcome.kind


def key_state(key: str) -> State | None:
    if key in FAILURES:
        return None
    e, p = key.split(":")
    return State(int(e), p)


def outcome_label(key: str, names) -> str:
    """An outcome key for people: 'EDGE:PALM' by edge name, or the failure kind."""
    s = key_state(key)
    return s.label(names) if s is not None else key


class CellContext(NamedTuple):
    """What every cell of one calibration shares (handed once to each worker)."""

    geom: object
    rig: Rig
    unc: Uncertainty
    simulate: Callable


def run_cell(context: CellContext, task) -> tuple:
    """The trials of one cell: task (state, direction, j, phi, slow) ->
    (state, direction, j, slow, {outcome key: count}). A worker of
    plancc.sim.pool.TrialPool."""
    state, direction, j, phi, slow = task
    geom, rig, unc, simulate = context
    rows = sample(trial_plan(phi, state, unc, rig, slow), SAMPLE_RATE_HZ)
    physics = trial_physics(unc, state, direction, j, slow)
    # an engine that runs a batch in one call (the native one: simulate.batch)
    # gets the cell's trials at once; its results come as outcomes or exceptions
    batch = getattr(simulate, "batch", None)
    outs = batch(geom, rig, rows, [(state, p) for p in physics]) if batch is not None else None
    counts: dict[str, int] = {}
    for i, phys in enumerate(physics):
        try:
            if outs is None:
                o = simulate(geom, rig, rows, state, phys)
            elif isinstance(outs[i], Exception):
                raise outs[i]
            else:
                o = outs[i]
            k = outcome_key(o)
        except ValueError:  # the start pose does not fit on the palm (plancc.sim.placement)
            k = "no_fit"
        counts[k] = counts.get(k, 0) + 1
    return state, direction, j, slow, counts
