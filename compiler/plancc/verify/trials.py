"""Monte-Carlo verification of a plan on the simulated rig (`plancc verify`,
docs/cli.md): the trials. plancc.verify.statistics aggregates them,
plancc.verify.report prints the report.

The plan's exact trajectory (the decoded plan.bin sampled by
plancc.plan.trajectory.sample, what the firmware executes) is run through the
simulator (plancc.sim, docs/simulation.md) many times, each trial with its own

- start state: uniform over the plan's start set (its start state, or for a
  homing plan every rest state on either palm: plancc.plan.replay.start_set);
- start position along the start palm: uniform in [0, 1];
- friction coefficient mu and restitution e: uniform in their ranges;
- servo calibration error: a constant angle added to each commanded palm
  angle, each servo independently, uniform in [-D, +D] (mode "uniform"), or
  exactly +-D with a random sign (mode "sign", the calibration sweep).

Reproducibility: every random number a run uses comes from one matrix
`draw_uniforms(seed, n)` of shape (n, UNIFORMS), drawn up front; trial k uses
row k only (a trial's parameters do not depend on the trial count, the job
count or the order the trials run in), and results are aggregated in trial
order. The calibration sweep uses the same matrix for every magnitude
(common random numbers: rows differ only by the calibration error).

The simulator is passed in as a `backend`: any object with the attributes
`Physics` and `simulate` of plancc.sim's interface (the module itself by
default). The tests pass fakes.

Per-step diagnosis: every trial is simulated with record=True; at the end of
each step's dwell the trace row at or just before that time is classified
(plancc.sim.classify.pose_state: which hull edge lies flat on which palm) and compared with
the states the plan's own model expects after that step from the plan's
start set (plancc.plan.replay.propagate; `expected_after_steps`). The first step whose observed state
is not an expected one is the trial's first divergence; the report counts,
per step, the transitions (state before -> state after) that went wrong
there. Intermediate poses and the final outcome are classified by the same
classifier (plancc.sim.classify), at its IN_MOTION and AT_REST strictness.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Callable, NamedTuple, Sequence

import numpy as np

from plancc.errors import PlanccError
from plancc.model.states import State
from plancc.plan import trajectory as tr
from plancc.sim.classify import moved_little, pose_state
from plancc.sim.model import Drop
from plancc.sim.pool import trial_pool

DEFAULT_RATE_HZ = 200.0        # trajectory samples per second handed to the simulator
DEFAULT_TRIALS = 100
DEFAULT_MU_LO = 0.02           # mu = 0 never comes to rest in a rigid-body engine
DEFAULT_RESTITUTION = (0.0, 0.3)
DEFAULT_CALIB_DEG = 5.0        # the declared servo error (docs/calibration.md)
SWEEP_DEG = (0.0, 2.0, 5.0, 8.0, 11.0)  # thesis Tables 3.1/5.2: RMS errors 0 ... ~11 deg
RECORD_EVERY = 0.02            # s between trace rows (the step classification's resolution)
MAX_TRIALS = 1_000_000

# Columns of the per-trial uniform matrix.
U_START, U_POS, U_MU, U_E, U_CAL_L, U_CAL_R, U_SEED = range(7)
UNIFORMS = 7

# Intermediate observations that are no state (not lying flat on one edge of one palm):
# still moving, or still (wedged, on a vertex, caught in the gap). The same words as
# plancc.sim's outcome kinds, meaning "at that moment".
MOVING, JAMMED = "moving", "jammed"

CALIB_MODES = ("uniform", "sign")


def parse_range(text: str, hi_max: float | None = None) -> tuple[float, float]:
    """'LO..HI' (or one number X, meaning X..X): finite, 0 <= LO <= HI
    (<= hi_max if given). ValueError with the reason otherwise."""
    s = str(text).strip()
    lo_t, sep, hi_t = s.partition("..")
    if not sep:
        lo_t = hi_t = s
    try:
        lo, hi = float(lo_t), float(hi_t)
    except ValueError:
        raise ValueError(f"expected LO..HI (e.g. 0.05..0.2) or one number, got {text!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"not finite: {text!r}")
    if lo < 0:
        raise ValueError(f"must be >= 0: {text!r}")
    if lo > hi:
        raise ValueError(f"low end above high end: {text!r}")
    if hi_max is not None and hi > hi_max:
        raise ValueError(f"must be <= {hi_max:g}: {text!r}")
    return lo, hi


# ---------------------------------------------------------------- trials

@dataclass(frozen=True)
class TrialParams:
    index: int
    start: State | Drop   # a Drop: dropped into the loading V (start_pos is then its `across`)
    start_pos: float
    mu: float
    restitution: float
    calib_error: tuple[float, float]   # rad, (left, right), added to the commanded angles
    seed: int


def draw_uniforms(seed: int, n: int) -> np.ndarray:
    """(n, UNIFORMS) uniforms in [0, 1) from numpy's Generator(PCG64(seed)),
    row-major: row k is the same whatever n is."""
    return np.random.Generator(np.random.PCG64(seed)).random((n, UNIFORMS))


# Drops (verify --starts drops): the part let go above the loading V at any
# rotation, across the whole V, its CG up to DROP_LIFT_MAX part sizes above
# the lowest place it fits (plancc.sim.model.Drop).
DROP_LIFT_MAX = 1.0
DROP = "drop"          # a Drop's label in the report and its key in Setup.expected
START_MODES = ("rests", "drops", "both")


def draw_drop_uniforms(seed: int, n: int) -> np.ndarray:
    """(n, 3) uniforms for the drops (across, rotation, lift), a stream of
    their own (so the rows of draw_uniforms stay what they were): row k is
    the same whatever n is."""
    ss = np.random.SeedSequence([int(seed), 0xD809])
    return np.random.Generator(np.random.PCG64(ss)).random((n, 3))


def start_key(start) -> State | str:
    """A start as the report names it: the state, or DROP."""
    return DROP if isinstance(start, Drop) else start


def expected_for(setup, start) -> tuple:
    """The per-step expected sets of a trial from `start`; a drop expects what
    every start does (a plan's promise is over its whole start set:
    expected_after_steps)."""
    if isinstance(start, Drop) or start == DROP:
        return next(iter(setup.expected.values()))
    return setup.expected[start]


def trial_params(u: np.ndarray, starts: Sequence[State], mu: tuple[float, float],
                 restitution: tuple[float, float], calib_deg: float,
                 calib_mode: str = "uniform", drops: np.ndarray | None = None,
                 start_mode: str = "rests") -> list[TrialParams]:
    """The trials' parameters from the uniform matrix (see the module doc).
    `start_mode` "drops": every trial a Drop from row k of `drops`
    (draw_drop_uniforms); "both": the even trials drops, the odd ones rest
    states; "rests": rest states only."""
    if start_mode not in START_MODES:
        raise ValueError(f"start_mode must be one of {START_MODES}, not {start_mode!r}")
    if start_mode != "rests" and (drops is None or len(drops) < len(u)):
        raise ValueError("drops need a row of draw_drop_uniforms per trial")
    if calib_mode not in CALIB_MODES:
        raise ValueError(f"calib_mode must be one of {CALIB_MODES}, not {calib_mode!r}")
    starts = list(starts)
    if not starts:
        raise ValueError("empty start set")
    d = math.radians(calib_deg)
    out = []
    for k, row in enumerate(np.asarray(u, dtype=float)):
        i = min(int(row[U_START] * len(starts)), len(starts) - 1)
        if calib_mode == "uniform":
            cal = (d * (2.0 * row[U_CAL_L] - 1.0), d * (2.0 * row[U_CAL_R] - 1.0))
        else:
            cal = (d if row[U_CAL_L] >= 0.5 else -d, d if row[U_CAL_R] >= 0.5 else -d)
        start, pos = starts[i], float(row[U_POS])
        if start_mode == "drops" or (start_mode == "both" and k % 2 == 0):
            across, rot, lift = (float(v) for v in drops[k])
            start, pos = Drop(across, math.pi * (2.0 * rot - 1.0), DROP_LIFT_MAX * lift), across
        out.append(TrialParams(
            index=k, start=start, start_pos=pos,
            mu=float(mu[0] + (mu[1] - mu[0]) * row[U_MU]),
            restitution=float(restitution[0] + (restitution[1] - restitution[0]) * row[U_E]),
            calib_error=(float(cal[0]) + 0.0, float(cal[1]) + 0.0),
            seed=int(row[U_SEED] * 2**31)))
    return out


@dataclass(frozen=True)
class PhysicsSettings:
    """The Physics fields verify does not draw (plancc.sim defaults)."""

    dt: float = 1e-3
    iterations: int = 10
    settle_time: float = 3.0


@dataclass
class Setup:
    """Everything a trial needs besides its parameters.

    `expected[s]`: for start state s, per step the frozenset of states the
    plan's model expects after that step (may contain plancc.plan.replay.UNMODELLED,
    which matches anything). `step_ends`: when each step's dwell ends (s).
    """

    geom: object
    rig: object
    samples: np.ndarray
    goal_set: frozenset
    step_kinds: tuple[str, ...]
    step_ends: tuple[float, ...]
    expected: dict
    physics: PhysicsSettings = field(default_factory=PhysicsSettings)
    record_every: float = RECORD_EVERY


class TrialResult(NamedTuple):
    index: int
    kind: str                 # the simulator's outcome kind (plancc.sim OUTCOME_KINDS)
    state: State | None       # for "rest"
    t_end: float
    observed: tuple           # per step: a State, MOVING or JAMMED, or an outcome kind
    trace: np.ndarray | None = None


def make_setup(plan, geom, rig, rate_hz: float = DEFAULT_RATE_HZ, goal_set=None,
               physics: PhysicsSettings | None = None, analysis=None) -> Setup:
    """The Setup of a plan (decoded plan.bin) for its part and rig (in the
    part's units). The fingerprint is checked by the caller
    (plancc.plan.replay.check_fingerprint)."""
    from plancc.plan.replay import plan_analysis, propagate, start_set

    a = plan_analysis(plan, geom, rig) if analysis is None else analysis
    starts = start_set(plan, geom)
    from plancc.calibration.motions import CalibratedAnalysis

    released = isinstance(a, CalibratedAnalysis)   # its outcomes are after the release
    expected = {s: expected_after_steps(plan, propagate(plan, a, starts), released) for s in starts}
    segs = tr.segments(plan)
    return Setup(geom=geom, rig=rig, samples=tr.sample(plan, rate_hz),
                 goal_set=frozenset([plan.goal]) if goal_set is None else frozenset(goal_set),
                 step_kinds=tuple(s.kind for s in plan.steps),
                 step_ends=tuple(s.t_end for s in segs), expected=expected,
                 physics=physics or PhysicsSettings())


RELEASE_AFTER = {"TILT_CW": "SQUEEZE_HOLD_RIGHT", "TILT_CCW": "SQUEEZE_HOLD_LEFT"}


def expected_after_steps(plan, propagated, released: bool = False) -> tuple:
    """The per-step expected sets of a trial, from `propagate` over the
    plan's whole start set: a plan promises where the set goes, so a trial
    that moves to another state of the set has not left the plan. Of a
    homing plan (unknown start) the steps before its first tilt or squeeze
    (the settle at the loading V) expect nothing in particular: the part
    lies in the V, possibly touching both palms, which is no rest state.

    `released` (a calibrated plan, whose table classifies each tilt after
    the release that follows it, docs/calibration.md): a tilt followed by a
    release (a squeeze that opens the cone holding the palm the tilt
    levelled) expects nothing in particular either; its outcome is expected
    after the release."""
    from plancc.plan.replay import UNMODELLED

    out = [frozenset(e["states"]) for e in propagated]
    if plan.start is None:
        for i, step in enumerate(plan.steps):
            if step.kind != "MOVE":
                break
            out[i] = frozenset([UNMODELLED])
    if released:
        for i, (step, nxt) in enumerate(zip(plan.steps, plan.steps[1:])):
            if RELEASE_AFTER.get(step.kind) == nxt.kind and nxt.phi > step.phi:
                out[i] = frozenset([UNMODELLED])
    return tuple(out)


def goal_set_of(plan, geom, final_expected, modulo_symmetry: bool = False) -> tuple[frozenset, str]:
    """The states that count as success, and why: with `modulo_symmetry` the
    goal's orbit under the part's rotations ("option"); otherwise, if the
    plan's own model ends in several states that all look the same as the
    goal (a plan compiled with --modulo-symmetry; the file does not say so),
    that orbit ("plan"), else just the goal ("goal")."""
    from plancc.model.symmetry import rotational_symmetries

    orbit = frozenset(State((plan.goal.edge + k) % geom.n, plan.goal.palm)
                      for k in rotational_symmetries(geom))
    if modulo_symmetry:
        return orbit, "option"
    fin = frozenset(final_expected)
    if len(fin) > 1 and fin <= orbit:
        return orbit, "plan"
    return frozenset([plan.goal]), "goal"


def observe_steps(setup: Setup, outcome) -> tuple:
    """Per step what the part was doing at the end of the step's dwell (the
    last trace row at or before it): the State whose edge lies flat on its
    palm (plancc.sim.classify.pose_state, IN_MOTION: geometric, so the part
    may also lean on the other palm, as in the thesis' equivalence regions);
    if none, MOVING or JAMMED (plancc.sim.classify.moved_little); once the simulation has ended (the part fell off), the
    outcome's kind. The last step is the simulator's final outcome."""
    trace = outcome.trace
    out = []
    last = len(setup.step_ends) - 1
    for i, t in enumerate(setup.step_ends):
        if i == last or trace is None or len(trace) == 0 or t > float(trace[-1, 0]) + 1e-9:
            out.append(outcome.state if outcome.kind == "rest" else outcome.kind)
            continue
        k = int(np.searchsorted(trace[:, 0], t + 1e-9, side="right")) - 1
        k = max(k, 0)
        st = pose_state(setup.geom, setup.rig, trace[k])
        if st is None:
            st = JAMMED if k > 0 and moved_little(setup.geom, setup.rig, trace[k - 1], trace[k]) else MOVING
        out.append(st)
    return tuple(out)


class TrialFailed(PlanccError):
    """The simulator raised an exception in a trial (a bug there or here). The
    message names the trial and its parameters, so it can be run again alone."""


def run_trial(setup: Setup, p: TrialParams, backend, keep_trace: bool = False) -> TrialResult:
    phys = backend.Physics(mu=p.mu, restitution=p.restitution, calib_error=p.calib_error,
                           start_pos=p.start_pos, dt=setup.physics.dt,
                           iterations=setup.physics.iterations,
                           settle_time=setup.physics.settle_time, seed=p.seed)
    try:
        o = backend.simulate(setup.geom, setup.rig, setup.samples, p.start, phys, record=True,
                             record_every=setup.record_every)
    except Exception as e:  # noqa: BLE001 - reported with the trial's parameters
        where = (f"drop {p.start.across:.6g}, {p.start.theta:.6g} rad, {p.start.lift:.6g}"
                 if isinstance(p.start, Drop) else f"start {p.start.edge}:{p.start.palm}")
        raise TrialFailed(f"plancc verify: trial {p.index} ({where}, "
                          f"start_pos {p.start_pos:.6g}, mu {p.mu:.6g}, e {p.restitution:.6g}, "
                          f"calib_error {p.calib_error[0]:.6g}, {p.calib_error[1]:.6g} rad, seed {p.seed}): "
                          f"the simulator failed: {type(e).__name__}: {e}") from None
    observed = observe_steps(setup, o)
    return TrialResult(p.index, o.kind, o.state, float(o.t_end), observed,
                       o.trace if keep_trace else None)


def _run_chunk(context, task):
    setup, backend = context
    chunk, keep_first = task
    return [run_trial(setup, p, backend, keep_trace=keep_first and p.index == 0) for p in chunk]


def run_trials(setup: Setup, params: Sequence[TrialParams], backend, jobs: int | None = None,
               progress: Callable[[int], None] | None = None, keep_first_trace: bool = False,
               scheduler=None) -> list[TrialResult]:
    """Run the trials on `jobs` processes (default os.cpu_count(); 1: in this
    process), or on the Dask cluster at `scheduler`; results in trial order
    whatever order they finish in. `progress(k)` is called with the number
    of trials finished so far. On an exception (a failing trial, Ctrl-C) the
    workers are terminated."""
    params = list(params)
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(params) or 1))
    if scheduler:
        jobs = max(jobs, 2)   # chunks for the cluster's workers
    results: list[TrialResult | None] = [None] * len(params)
    pos = {p.index: i for i, p in enumerate(params)}
    done = 0
    if jobs == 1:
        for i, p in enumerate(params):
            results[i] = run_trial(setup, p, backend, keep_trace=keep_first_trace and p.index == 0)
            done += 1
            if progress:
                progress(done)
        return results
    size = max(1, math.ceil(len(params) / (jobs * 20)))
    tasks = [(params[i:i + size], keep_first_trace) for i in range(0, len(params), size)]
    with trial_pool(_run_chunk, (setup, backend), jobs, scheduler) as pool:
        # leaving the block terminates the workers, also on an exception
        for chunk in pool.map(tasks, ordered=False):
            for r in chunk:
                results[pos[r.index]] = r
                done += 1
            if progress:
                progress(done)
    return results
