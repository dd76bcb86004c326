"""The Box2D trial engine (`plancc verify --engine box2d`, docs/simulation.md,
"The Box2D engine"): the trial of plancc.sim.runner.simulate, with the same
interface, Physics and Outcome, on Box2D (pybox2d) instead of Chipmunk. An
independent engine, so that a plan calibrated on Chipmunk can be checked
against another engine's artefacts; the plans were never tuned on it.

    from plancc.sim import box2d_engine
    out = box2d_engine.simulate(geom, rig, samples, State(0, "left"), Physics(mu=0.2, restitution=0.1))

The same as the pymunk runner: the palm schedule (runner.palm_schedule:
angle and angular velocity per step), the start pose (plancc.sim.placement),
CHECK_EVERY, the early stop, the rest meter, fell_off and the AT_REST
classification with the palm-load test (plancc.sim.classify), the trace rows
in the part's units. Box2D's own: the world (plancc.sim.box2d_world: scale,
skin, friction and restitution mixing, fixtures), the step dt =
physics.dt with physics.iterations velocity iterations and
POSITION_ITERATIONS position iterations.

Bad input (NaN, an empty trajectory, a degenerate part, ...) is a
ValueError with one line naming the field, checked before Box2D sees it.
"""

from __future__ import annotations

import math

import numpy as np

from plancc.model.geometry import PartGeometry
from plancc.model.rig import Rig
from plancc.model.states import LEFT, PALMS, RIGHT, State
from plancc.sim import box2d_world as bw
from plancc.sim.classify import RestClock, RestMeter, closed_trace, fell_off, rest_state
from plancc.sim.model import Drop, Outcome, Physics
from plancc.sim.placement import drop_pose, start_pose
from plancc.sim.runner import CHECK_EVERY, palm_schedule

# Box2D's position (pseudo-velocity) iterations per step: they remove
# penetration; 10 where Box2D's examples use 3, since a part resting on a
# steep palm must not creep by the position correction.
POSITION_ITERATIONS = 10
MAX_STEPS = 10**8
NAME = "box2d"

available = bw.available     # imports Box2D on the first call
missing = bw.missing         # why it cannot be imported, or None


def engine_id() -> str | None:
    """The engine and its build (Box2D's version), for reports."""
    B = bw.box2d()
    return None if B is None else f"box2d {B.__version__}"


def _bad(field: str, why: str):
    raise ValueError(f"plancc box2d engine: {field}: {why}")


def _finite(field: str, x, lo: float | None = None, hi: float | None = None,
            lo_open: bool = False) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        _bad(field, f"not a number: {x!r}")
    if not math.isfinite(v):
        _bad(field, f"not a finite number: {v!r}")
    if lo is not None and (v <= lo if lo_open else v < lo):
        _bad(field, f"must be {'>' if lo_open else '>='} {lo:g}: {v!r}")
    if hi is not None and v > hi:
        _bad(field, f"must be <= {hi:g}: {v!r}")
    return v


def check_part(geom: PartGeometry) -> None:
    """The hull: at least 3 finite vertices, none repeated, counterclockwise
    and strictly convex; rho finite and above 1e-6 of its size."""
    hull = np.asarray(geom.hull, dtype=float)
    if hull.ndim != 2 or hull.shape[1] != 2 or len(hull) < 3:
        _bad("part.hull", f"too short: needs at least 3 vertices (x, y), got shape {hull.shape}")
    if not np.isfinite(hull).all() or not np.isfinite(np.asarray(geom.cg, dtype=float)).all():
        _bad("part.hull", "a vertex or the CG is not finite")
    span = float(np.ptp(hull, axis=0).max())
    if span <= 0 or bw.min_edge(hull) <= 1e-9 * span:
        _bad("part.hull", "two consecutive vertices coincide")
    if not bw.is_convex_ccw(hull, 1e-12 * span * span):
        _bad("part.hull", "not a counterclockwise strictly convex polygon (degenerate part)")
    _finite("part.rho", geom.rho, 1e-6 * geom.size, lo_open=True)


def check_inputs(geom: PartGeometry, rig: Rig, samples: np.ndarray, start: State,
                 physics: Physics, record: bool, record_every: float) -> None:
    """Every input of a trial, or a ValueError naming the field."""
    if samples.ndim != 2 or samples.shape[1] < 5:
        _bad("samples", "must be rows (t, phi, beta, psi_left, psi_right)")
    if len(samples) == 0:
        _bad("samples", "empty trajectory")
    if not np.isfinite(samples).all():
        _bad("samples", "not finite (NaN or infinity)")
    if np.any(np.diff(samples[:, 0]) < 0):
        _bad("samples", "time goes back")
    check_part(geom)
    palm_length = _finite("rig.palm_length", rig.palm_length, 0.0, lo_open=True)
    _finite("rig.hinge_gap", rig.hinge_gap, 0.0, palm_length)
    _finite("rig.gravity", rig.gravity, 0.0, lo_open=True)
    if isinstance(start, Drop):
        for name, v in zip(Drop._fields, start):
            _finite(f"start.{name}", v)
    else:
        if start.palm not in PALMS:
            _bad("start.palm", f"must be left or right: {start.palm!r}")
        if not 0 <= int(start.edge) < geom.n:
            _bad("start.edge", f"no edge {start.edge} (the hull has {geom.n})")
    _finite("physics.mu", physics.mu, 0.0)
    _finite("physics.restitution", physics.restitution, 0.0, 1.0)
    if len(physics.calib_error) != 2:
        _bad("physics.calib_error", "must be (left, right)")
    for side, v in zip(("left", "right"), physics.calib_error):
        _finite(f"physics.calib_error ({side})", v)
    _finite("physics.start_pos", physics.start_pos)
    dt = _finite("physics.dt", physics.dt, 0.0, 1.0, lo_open=True)
    if isinstance(physics.iterations, bool) or int(physics.iterations) != physics.iterations \
            or physics.iterations < 1:
        _bad("physics.iterations", f"must be an integer >= 1: {physics.iterations!r}")
    settle = _finite("physics.settle_time", physics.settle_time, 0.0)
    if (samples[-1, 0] - samples[0, 0] + settle) / dt > MAX_STEPS:
        _bad("physics.dt", f"the trial would take more than {MAX_STEPS:g} steps")
    if record:
        _finite("record_every", record_every, 0.0, lo_open=True)


def simulate(geom: PartGeometry, rig: Rig, samples, start: State | Drop, physics: Physics, *,
             record: bool = False, record_every: float = 0.02) -> Outcome:
    """plancc.sim.runner.simulate on Box2D: the same arguments, the same
    Outcome (kind, state, t_end, trace rows in the part's units)."""
    samples = np.asarray(samples, dtype=float)
    check_inputs(geom, rig, samples, start, physics, record, record_every)
    dt = float(physics.dt)
    times, psi = palm_schedule(samples, physics)
    if isinstance(start, Drop):   # let go at rest above the loading V (docs/simulation.md, "Start")
        x0, y0, th0 = drop_pose(geom, rig, start, psi[0, 0], psi[0, 1])
    else:
        x0, y0, th0 = start_pose(geom, rig, start, psi[0, 0], psi[0, 1], physics.start_pos)
    w2 = bw.build_world(geom, rig, float(physics.mu), float(physics.restitution))
    world, body, k = w2.world, w2.part, w2.scale
    left, right = w2.palms[LEFT], w2.palms[RIGHT]
    n_traj = len(times) - 1
    w = np.diff(psi, axis=0) / dt if n_traj else np.zeros((0, 2))
    w0 = w[0, 0 if start.palm == LEFT else 1] if n_traj and not isinstance(start, Drop) else 0.0
    # the part starts resting on its palm, moving with it (a drop: at rest)
    body.transform = ((k * x0, k * y0), th0)
    body.linearVelocity = (-w0 * k * y0, w0 * k * x0)
    body.angularVelocity = w0
    origin = (0.0, 0.0)
    left.transform = (origin, float(psi[0, 0]))
    right.transform = (origin, float(psi[0, 1]))
    n_settle = int(math.ceil(float(physics.settle_time) / dt - 1e-9))
    clock = RestClock(dt)
    meter = RestMeter(geom, rig)
    t0 = float(times[0])
    rows = []
    next_rec = t0
    psi_l, psi_r = float(psi[0, 0]), float(psi[0, 1])
    inv = 1.0 / k

    def row(t):
        p = body.position
        return (t, psi_l, psi_r, p[0] * inv, p[1] * inv, body.angle)

    if record:
        rows.append(row(t0))
        next_rec += record_every
    kind, state = "moving", None
    step = world.Step
    vel_it, pos_it = int(physics.iterations), POSITION_ITERATIONS
    psi_list, w_list = psi.tolist(), w.tolist()
    kk = 0
    n_total = n_traj + n_settle
    while kk < n_total:
        if kk < n_traj:
            pl, pr = psi_list[kk]
            wl, wr = w_list[kk]
            left.transform = (origin, pl)
            left.angularVelocity = wl
            right.transform = (origin, pr)
            right.angularVelocity = wr
        elif kk == n_traj:
            left.transform = (origin, psi_list[-1][0])
            right.transform = (origin, psi_list[-1][1])
            left.angularVelocity = 0.0
            right.angularVelocity = 0.0
        step(dt, vel_it, pos_it)
        kk += 1
        t = t0 + kk * dt
        if kk <= n_traj:
            psi_l, psi_r = psi_list[kk]
        if record and t >= next_rec - 0.5 * dt:
            rows.append(row(t))
            next_rec += record_every
        if kk % CHECK_EVERY and kk != n_total:
            continue
        p = body.position
        x, y = p[0] * inv, p[1] * inv
        if fell_off(geom, rig, x, y, psi_l, psi_r):
            kind = "fell_off"
            break
        if kk < n_traj:
            continue
        v = body.linearVelocity
        if clock.held(kk, meter.still((v[0] * inv, v[1] * inv), body.angularVelocity)):
            s = rest_state(geom, rig, w2.normals, x, y, body.angle, psi_l, psi_r, w2.palm_loads(dt))
            kind, state = ("rest", s) if s is not None else ("jammed", None)
            break
    t_end = t0 + kk * dt
    trace = closed_trace(rows, row, t_end, dt) if record else None
    return Outcome(kind, state, t_end, trace)


# what the calibration cache would key a table by (plancc.calibration.cache.engine_of), never
# pymunk's key; but the calibration refuses this engine (plancc.sim.engine.calibration_engine)
simulate.engine_id = "box2d"
