"""Certify a compiled plan (`plancc compile`, docs/planning.md,
"Certification"): simulate it end to end from its real start distribution
over the declared uncertainty until the Wilson 95 % lower bound of its
success rate reaches 99 % or can no longer reach it (plancc.verify.certify).

The start distribution: for a homing plan every other trial a drop into the
loading V (random rotation, position across the V and height), the others a
rest state on either palm at a random position along the whole palm; for a
known-start plan its start state at a random position. The uncertainty is
the calibration's (its μ, e and servo-error ranges; for a geometric model
make_uncertainty's defaults for the plan's μ_max), the engine the
calibration's.

A plan that is not certified teaches the calibration table what its failed
trials saw (plancc.certification.marks), and the goal is planned again on
the marked table, up to MAX_ROUNDS times (`certify_goal`).

A certificate (with its marks) is cached beside the calibration tables
(plancc.calibration.cache) under a key of everything it depends on, so a
warm compile does not run it again.
"""

from __future__ import annotations

import hashlib
import json
import os
from typing import Callable

from typing import NamedTuple

from plancc.calibration.cache import cache_dir
from plancc.certification.marks import failure_marks, loading_avoid, marked_table, marks_from_json, marks_json
from plancc.formats.planfile import encode_plan
from plancc.verify.certify import MAX_TRIALS, TARGET, Certificate, certify

FORMAT = "plancc-certificate"
VERSION = 3          # 2: the marks of a failed certification are kept with it; 3: loading V marks
MAX_ROUNDS = 3       # plans again on a marked table at most this often


def start_mode_of(plan) -> str:
    """'both' (drops and rest states) for a homing plan, 'rests' for a known start."""
    return "both" if plan.start is None else "rests"


def engine_identity(backend) -> str:
    """What the cache key records of the engine: the native engine's id, or pymunk's version."""
    sim = getattr(backend, "simulate", None)
    ident = getattr(sim, "engine_id", None)
    if ident:
        return str(ident)
    if getattr(backend, "name", "") == "pymunk":
        import pymunk

        return f"pymunk {pymunk.version}"
    return str(getattr(backend, "name", type(backend).__name__))


def certificate_key(data: bytes, unc_json: dict, engine: str, seed: int, mode: str, max_trials: int,
                    target: float) -> str:
    from plancc.sim.model import MODEL_VERSION

    text = json.dumps({"format": FORMAT, "version": VERSION, "plan": hashlib.sha256(data).hexdigest(),
                       "uncertainty": unc_json, "engine": engine, "sim": MODEL_VERSION, "seed": int(seed),
                       "starts": mode, "max_trials": int(max_trials), "target": float(target)},
                      sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def _cache_file(key: str) -> str:
    return os.path.join(cache_dir(), f"cert-{key}.json")


def _load(path: str) -> tuple[Certificate, list] | None:
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
        d = dict(doc["certificate"])
        d["mu"], d["restitution"] = tuple(d["mu"]), tuple(d["restitution"])
        return Certificate(**d), marks_from_json(doc.get("marks", []))
    except (OSError, ValueError, TypeError, KeyError):
        return None   # missing or unreadable: certified again, never trusted


def _store(path: str, cert: Certificate, marks) -> None:
    try:
        os.makedirs(os.path.dirname(path), exist_ok=True)
        tmp = f"{path}.{os.getpid()}.tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump({"format": FORMAT, "version": VERSION, "certificate": cert.as_json(),
                       "marks": marks_json(marks)}, f, indent=1)
        os.replace(tmp, path)
    except OSError:
        pass   # a cache that cannot be written costs time, not correctness


def certify_result(part, rig, planner, res, backend, *, seed: int = 0, jobs: int | None = None,
                   progress: Callable | None = None, scheduler=None, max_trials: int = MAX_TRIALS,
                   target: float = TARGET, use_cache: bool = True) -> tuple[Certificate, list, bool]:
    """(certificate, marks, from_cache) of the plan of `res` (a reachable
    plancc.planning.planner.GoalResult of `planner`), on `backend` (an
    engine of plancc.sim.engine). `marks`: what its failed trials teach the
    calibration table (plancc.certification.marks; none without a table)."""
    from plancc.api import make_uncertainty
    from plancc.calibration.motions import CalibratedAnalysis
    from plancc.mechanics.transitions import rest_states
    from plancc.plan.replay import plan_analysis, start_set
    from plancc.verify.trials import make_setup

    plan = res.plan
    geom = part.geometry
    table = planner.calibration
    unc = table.uncertainty if table is not None else make_uncertainty(planner.mu_max)
    mode = start_mode_of(plan)
    data = encode_plan(plan)
    key = certificate_key(data, unc.as_json(), engine_identity(backend), seed, mode, max_trials, target)
    path = _cache_file(key)
    if use_cache:
        got = _load(path)
        if got is not None:
            return got[0], got[1], True
    analysis = (CalibratedAnalysis(table, rest_states(geom)) if table is not None
                else plan_analysis(plan, geom, rig))
    setup = make_setup(plan, geom, rig, goal_set=res.goal_set, analysis=analysis)
    cert, params, results = certify(setup, start_set(plan, geom), unc.mu, unc.restitution,
                                    unc.calib_error_deg, backend, seed=seed, jobs=jobs, progress=progress,
                                    scheduler=scheduler, max_trials=max_trials, target=target,
                                    start_mode=mode)
    marks = failure_marks(plan, setup, params, results, table) if table is not None and not cert.certified else []
    if use_cache:
        _store(path, cert, marks)
    return cert, marks, False


class Round(NamedTuple):
    """One plan of a certification loop and what its certification found."""

    result: object          # plancc.planning.planner.GoalResult
    certificate: Certificate
    marks: list


def certify_goal(part, rig, planner, res, backend, *, start=None, max_rounds: int = MAX_ROUNDS,
                 progress_of: Callable[[int], Callable] | None = None,
                 on_round: Callable[[Round], None] | None = None, **kw) -> tuple[object, list]:
    """Certify the plan of `res`; while it is not certified and the failed
    trials marked cells of the calibration table, plan again on the marked
    table (at most `max_rounds` times). Returns (the planner of the last
    plan, its Rounds); the last Round's certificate is the verdict, and a
    last Round with result None (no plan left) says why in `marks`.
    `progress_of(i)`: the progress callback of round i; `on_round(r)` is
    called with each Round once certified. `kw`: certify_result's."""
    from plancc.planning.planner import Planner

    rounds: list[Round] = []
    cur_planner, cur = planner, res
    table = planner.calibration
    for i in range(max_rounds + 1):
        cert, marks, _ = certify_result(part, rig, cur_planner, cur, backend,
                                        progress=progress_of(i) if progress_of else None, **kw)
        rounds.append(Round(cur, cert, marks))
        if on_round:
            on_round(rounds[-1])
        new = [m for m in marks if table is not None]
        if cert.certified or i == max_rounds or not new:
            break
        table = marked_table(table, new)
        avoid = cur_planner.avoid_first | loading_avoid(new, table)
        cur_planner = Planner(part.geometry, rig, planner.mu_max, planner.e, planner.opts, calibration=table)
        cur_planner.calibration_file = planner.calibration_file
        cur_planner.avoid_first = avoid
        cur = cur_planner.plan(res.goal, start)
        if not cur.reachable:
            rounds.append(Round(None, cert, []))
            break
    return cur_planner, rounds
