"""One trial: the palms follow the sampled trajectory, the part responds
(docs/simulation.md, "Running a trial")."""

from __future__ import annotations

import math

import numpy as np

from plancc.model.geometry import PartGeometry
from plancc.model.rig import Rig
from plancc.model.states import LEFT, State
from plancc.sim.classify import RestClock, RestMeter, closed_trace, fell_off, rest_state
from plancc.sim.model import Drop, Outcome, Physics
from plancc.sim.placement import drop_pose, start_pose
from plancc.sim.world import build_world

# The part's state is checked every CHECK_EVERY steps (10 ms at dt = 1 ms).
CHECK_EVERY = 10


def palm_schedule(samples: np.ndarray, physics: Physics) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Step start times and the actual palm angles at them, (K+1,) and (K+1, 2):
    the commanded psi linearly interpolated between sample rows, plus
    calib_error. Step k runs from times[k] to times[k+1] with angular velocity
    (psi[k+1] - psi[k]) / dt, so the palms pass through every interpolated
    angle exactly; the last time is the trajectory's end, rounded up to a step."""
    t = samples[:, 0]
    dt = float(physics.dt)
    k = max(0, int(math.ceil((t[-1] - t[0]) / dt - 1e-9)))
    times = t[0] + dt * np.arange(k + 1)
    psi = np.column_stack([np.interp(times, t, samples[:, 3]), np.interp(times, t, samples[:, 4])])
    return times, psi + np.asarray(physics.calib_error, dtype=float)


def simulate(geom: PartGeometry, rig: Rig, samples: np.ndarray, start: State | Drop,
             physics: Physics, *, record: bool = False, record_every: float = 0.02) -> Outcome:
    """Run one trial. `samples`: the commanded trajectory as rows (t, phi,
    beta, psi_left, psi_right), exactly what plancc.plan.trajectory.sample(plan,
    rate_hz) returns; the palms follow it, linearly interpolated between
    rows, with matching angular velocities. At t = 0 the part rests on edge
    start.edge on palm start.palm at the pose of the first row, at
    physics.start_pos along that palm; a Drop start is let go at rest at
    plancc.sim.placement.drop_pose (physics.start_pos unused). `rig` is in the part's units
    (rig.in_units(part units)). Pure: same inputs -> same Outcome.

    The trial ends early when the part falls off, or when, after the
    trajectory's end, it has been at rest for REST_HOLD s; else after
    settle_time s past the trajectory's end ("moving")."""
    samples = np.asarray(samples, dtype=float)
    if samples.ndim != 2 or samples.shape[1] < 5 or len(samples) < 1:
        raise ValueError("samples must be rows (t, phi, beta, psi_left, psi_right)")
    dt = float(physics.dt)
    times, psi = palm_schedule(samples, physics)
    world = build_world(geom, rig, physics)
    space, body = world.space, world.part
    n_traj = len(times) - 1
    w = np.diff(psi, axis=0) / dt if n_traj else np.zeros((0, 2))
    if isinstance(start, Drop):
        x0, y0, th0 = drop_pose(geom, rig, start, psi[0, 0], psi[0, 1])
        w0 = 0.0
    else:
        x0, y0, th0 = start_pose(geom, rig, start, psi[0, 0], psi[0, 1], physics.start_pos)
        # The part starts moving with its palm (it rests on it).
        w0 = w[0, 0 if start.palm == LEFT else 1] if n_traj else 0.0
    body.position = (x0, y0)
    body.angle = th0
    body.velocity = (-w0 * y0, w0 * x0)
    body.angular_velocity = w0
    world.set_palms(psi[0, 0], psi[0, 1])
    space.reindex_shapes_for_body(body)
    n_settle = int(math.ceil(float(physics.settle_time) / dt - 1e-9))
    clock = RestClock(dt)
    meter = RestMeter(geom, rig)
    t0 = float(times[0])
    rows = []
    next_rec = t0
    psi_l, psi_r = float(psi[0, 0]), float(psi[0, 1])

    def row(t):
        p = body.position
        return (t, psi_l, psi_r, p.x, p.y, body.angle)

    if record:
        rows.append(row(t0))
        next_rec += record_every
    kind, state = "moving", None
    step_fn = space.step
    left, right = world.palms["left"], world.palms["right"]
    k = 0
    n_total = n_traj + n_settle
    while k < n_total:
        if k < n_traj:
            left.angle = psi[k, 0]
            left.angular_velocity = w[k, 0]
            right.angle = psi[k, 1]
            right.angular_velocity = w[k, 1]
        elif k == n_traj:
            world.set_palms(psi[-1, 0], psi[-1, 1])
        step_fn(dt)
        k += 1
        t = t0 + k * dt
        if k <= n_traj:
            psi_l, psi_r = float(psi[k, 0]), float(psi[k, 1])
        if record and t >= next_rec - 0.5 * dt:
            rows.append(row(t))
            next_rec += record_every
        if k % CHECK_EVERY and k != n_total:
            continue
        p = body.position
        if fell_off(geom, rig, p.x, p.y, psi_l, psi_r):
            kind = "fell_off"
            break
        if k < n_traj:
            continue
        if clock.held(k, meter.still(body.velocity, body.angular_velocity)):
            s = rest_state(geom, rig, world.normals, p.x, p.y, body.angle, psi_l, psi_r,
                           world.palm_loads(dt))
            kind, state = ("rest", s) if s is not None else ("jammed", None)
            break
    t_end = t0 + k * dt
    trace = closed_trace(rows, row, t_end, dt) if record else None
    return Outcome(kind, state, t_end, trace)
