"""The native trial engine (docs/simulation.md, "The native trial engine"):
the trial of `plancc.sim.runner.simulate`, the whole loop in C++ over
Chipmunk2D's C API (compiler/native/, the extension module
`plancc.sim._engine`), with the same interface.

    from plancc.sim import native
    if native.available():
        out = native.simulate(geom, rig, samples, State(0, "left"), Physics(mu=0.2, restitution=0.1))
        outs = native.simulate_batch(geom, rig, samples, [(start, physics), ...])

The batch handed to the engine is JSON (format "plancc-native-batch" 1):
the part (hull, CG, rho), the rig, the sample rows, the trials (start state
and Physics) and the model's constants, taken from the Python modules that
define them (`model_constants`), so that both engines run the same world
and the same classifier. Anything the engine cannot run (NaN, an empty
trajectory, a degenerate part, ...) is a ValueError with one line naming the
field; a start pose that does not fit is a ValueError too, as in pymunk's
runner.

pymunk (`plancc.sim.runner`) stays the reference the engine is tested
against (tests/compiler/test_native_engine.py, test_native_agreement.py).
"""

from __future__ import annotations

import json
import math
from typing import Sequence

import numpy as np

from plancc.model.geometry import PartGeometry
from plancc.model.rig import Rig
from plancc.model.states import State
from plancc.sim import classify, placement, runner, world
from plancc.sim.model import Drop, Outcome, Physics
from plancc.sim.placement import drop_pose

try:
    from plancc.sim import _engine
    MISSING = None
except ImportError as exc:   # not built (tools/setup.sh builds it)
    _engine = None
    MISSING = f"{type(exc).__name__}: {exc}"

BATCH_FORMAT, BATCH_VERSION = "plancc-native-batch", 1


def available() -> bool:
    return _engine is not None


def engine_id() -> str | None:
    """What the calibration cache key records as the engine of a table
    (plancc.calibration.cache.cache_key); None when not built."""
    if _engine is None:
        return None
    return f"chipmunk-native {_engine.ENGINE_VERSION} (Chipmunk {_engine.CHIPMUNK_VERSION})"


def build_info() -> str | None:
    """Where the engine's Chipmunk came from and how it was compiled."""
    return None if _engine is None else str(_engine.CHIPMUNK_BUILD)


def catches_chipmunk_checks() -> bool:
    """Whether a check that fails inside Chipmunk (Debian's build keeps its
    debug checks, which abort) is a failed trial, a RuntimeError, instead."""
    return _engine is not None and bool(_engine.CATCHES_CHIPMUNK_CHECKS)


def failed_check_message() -> str:
    """A self-test: the message of a check made to fail inside Chipmunk, caught."""
    return "" if _engine is None else str(_engine.failed_check_message())


def model_constants() -> dict:
    """The constants of the simulated rig, from the modules that define them."""
    s = classify.AT_REST
    return {"palm_thickness": world.PALM_THICKNESS, "slop_rel": world.SLOP_REL,
            "clearance_rel": placement.CLEARANCE_REL, "check_every": runner.CHECK_EVERY,
            "rest_v": s.rest_v, "rest_w": s.rest_w, "rest_hold": classify.REST_HOLD,
            "flat_angle": s.flat_angle, "flat_dist": s.flat_dist,
            "support_margin": s.support_margin, "load_share": classify.LOAD_SHARE}


def _num(x):
    """A number for the batch; NaN and infinities as the strings the engine refuses by name."""
    x = float(x)
    if math.isfinite(x):
        return x
    return "NaN" if math.isnan(x) else ("Infinity" if x > 0 else "-Infinity")


def _rows(a: np.ndarray) -> list:
    if np.isfinite(a).all():
        return a.tolist()
    return [[_num(v) for v in row] for row in a.tolist()]


class _Encoded:
    """The JSON text of the last part, rig and samples: a calibration cell and
    a verify run hand the same ones to every trial."""

    def __init__(self):
        self.key = None
        self.text = ""

    def get(self, geom: PartGeometry, rig: Rig, samples: np.ndarray) -> str:
        key = (geom.hull.tobytes(), geom.cg.tobytes(), geom.rho, rig, samples.shape,
               samples.tobytes())
        if key != self.key:
            part = {"hull": _rows(np.asarray(geom.hull, dtype=float)),
                    "cg": [_num(v) for v in geom.cg], "rho": _num(geom.rho)}
            rig_d = {"palm_length": _num(rig.palm_length), "hinge_gap": _num(rig.hinge_gap),
                     "gravity": _num(rig.gravity)}
            self.text = (f'"part": {json.dumps(part)}, "rig": {json.dumps(rig_d)}, '
                         f'"samples": {json.dumps(_rows(samples))}')
            self.key = key
        return self.text


_ENCODED = _Encoded()


def _start(start, ph: Physics, geom: PartGeometry, rig: Rig, samples) -> dict:
    """A rest state as (edge, palm); a Drop as its pose, placed here by
    plancc.sim.placement at the first row's actual palm angles (the engine
    takes a pose as it is)."""
    if isinstance(start, Drop):
        psi_l = float(samples[0, 3]) + float(ph.calib_error[0])
        psi_r = float(samples[0, 4]) + float(ph.calib_error[1])
        return {"pose": [_num(v) for v in drop_pose(geom, rig, start, psi_l, psi_r)]}
    return {"edge": int(start.edge), "palm": str(start.palm)}


def _trial(start, ph: Physics, geom: PartGeometry, rig: Rig, samples) -> dict:
    return {"start": _start(start, ph, geom, rig, samples),
            "mu": _num(ph.mu), "restitution": _num(ph.restitution),
            "calib_error": [_num(ph.calib_error[0]), _num(ph.calib_error[1])],
            "start_pos": _num(ph.start_pos), "dt": _num(ph.dt), "iterations": int(ph.iterations),
            "settle_time": _num(ph.settle_time)}


def batch_text(geom: PartGeometry, rig: Rig, samples, trials: Sequence[tuple[State, Physics]],
               record: bool = False, record_every: float = 0.02) -> str:
    """The JSON batch of these trials (all on the same part, rig and samples)."""
    samples = np.asarray(samples, dtype=float)
    if samples.ndim != 2 or (samples.size and samples.shape[1] < 5):
        raise ValueError("samples must be rows (t, phi, beta, psi_left, psi_right)")
    head = json.dumps({"format": BATCH_FORMAT, "version": BATCH_VERSION, "model": model_constants(),
                       "record": bool(record), "record_every": _num(record_every),
                       "trials": [_trial(s, p, geom, rig, samples) for s, p in trials]})
    return head[:-1] + ", " + _ENCODED.get(geom, rig, samples) + "}"


def _outcome(r: dict) -> Outcome | ValueError | RuntimeError:
    if r["kind"] == "error":
        return ValueError(r["error"])
    if r["kind"] == "failed":   # a check inside Chipmunk failed: the trial is lost, not the process
        return RuntimeError(f"plancc native engine: {r['error']}")
    st = r["state"]
    trace = np.asarray(r["trace"], dtype=float) if "trace" in r else None
    return Outcome(r["kind"], State(int(st["edge"]), st["palm"]) if st else None, float(r["t_end"]), trace)


def run_batch(text: str) -> list[dict]:
    """The engine's raw results of a JSON batch (ValueError on bad input)."""
    if _engine is None:
        raise RuntimeError(f"plancc: the native trial engine is not built ({MISSING})")
    return json.loads(_engine.run_batch(text))["results"]


def simulate_batch(geom: PartGeometry, rig: Rig, samples, trials: Sequence[tuple[State, Physics]], *,
                   record: bool = False, record_every: float = 0.02) -> list[Outcome | Exception]:
    """Trials (start, physics) on the same part, rig and samples, in one call:
    an Outcome for each, or (not raised) a ValueError where the start pose
    does not fit. A trial in which a check inside Chipmunk failed runs again
    on pymunk (plancc.sim.runner; counted in FALLBACKS). A bad batch raises
    ValueError before any trial runs."""
    samples = np.asarray(samples, dtype=float)
    errors: dict[int, ValueError] = {}
    kept = []
    for i, (s, p) in enumerate(trials):
        if isinstance(s, Drop) and samples.ndim == 2 and len(samples) and samples.shape[1] >= 5:
            try:
                _start(s, p, geom, rig, samples)
            except ValueError as e:   # a drop that does not fit is that trial's error, as in pymunk
                errors[i] = e
                continue
        kept.append((s, p))
    got = iter([_outcome(r) for r in run_batch(batch_text(geom, rig, samples, kept, record, record_every))]
               if kept or not trials else [])
    out = [errors[i] if i in errors else next(got) for i in range(len(trials))]
    for i, o in enumerate(out):
        if isinstance(o, RuntimeError):
            # a check inside Debian's debug build of Chipmunk failed (seen: "EPA vertexes
            # are the same", about once in 10^4 trials): the trial runs again on pymunk,
            # the reference (whose NDEBUG build has no such check), not lost
            s, p = trials[i]
            FALLBACKS.append(str(o))
            try:
                out[i] = runner.simulate(geom, rig, samples, s, p, record=record, record_every=record_every)
            except ValueError as e:
                out[i] = e
    return out


# the failed checks whose trials ran again on pymunk, in this process (simulate_batch)
FALLBACKS: list[str] = []


def simulate(geom: PartGeometry, rig: Rig, samples, start: State, physics: Physics, *,
             record: bool = False, record_every: float = 0.02) -> Outcome:
    """plancc.sim.runner.simulate on the native engine (same arguments, same Outcome)."""
    out = simulate_batch(geom, rig, samples, [(start, physics)], record=record, record_every=record_every)[0]
    if isinstance(out, Exception):
        raise out
    return out


# the calibration cache tells tables of this engine from pymunk's by it
simulate.engine_id = engine_id()
# the calibration runs a cell's trials in one call with it (plancc.calibration.trials.run_cell)
simulate.batch = simulate_batch
