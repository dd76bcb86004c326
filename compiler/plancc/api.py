"""The public API: loading a part and a rig, the planning defaults, and a
planner built the way `plancc compile` builds it. The CLI, the tools and the
tests go through here; the CLI only parses arguments and prints.

    >>> from plancc.api import load_inputs, make_planner, parse_state
    >>> part, rig, mu_max = load_inputs("parts/house.json")
    >>> planner = make_planner(part, rig, mu_max, model="thesis")
    >>> planner.plan(parse_state(part, "a:left")).reachable
    True
"""

from __future__ import annotations

import math
from dataclasses import replace

import sys

from plancc.calibration.speeds import (DEFAULT_CALIB_ACCEL, DEFAULT_CALIB_DWELL,  # noqa: F401 (the API)
                                       DEFAULT_CALIB_SPEED, calibration_speeds, time_scale)
from plancc.errors import ArgumentError, PartError, PlanError, UnreachableGoal

DEFAULT_MU_MAX = 0.2         # the thesis' air table (§5.2.1)
DEFAULT_RESTITUTION = 0.1    # for the speed limits, when the part gives none
DEFAULT_SETTLE = 2.0         # s at the loading pose before a calibrated homing plan's first motion
DEFAULT_MODEL = "calibrated"
# a part's largest extent must lie between these (in the rig's palm length and hinge gap)
MAX_EXTENT_PALMS = 0.5       # at most half a palm: room to roll and slide on it
MIN_EXTENT_GAPS = 5.0        # at least five hinge gaps: it must not fall through the hinge


def load_part_and_rig(part_path, rig_path=None):
    """(part, rig): the part file, and the rig file (default: the thesis rig)
    in the part's units."""
    from plancc.formats.partfile import load_part
    from plancc.formats.rigfile import load_rig
    from plancc.model.rig import THESIS_RIG

    part = load_part(part_path)
    rig = THESIS_RIG if rig_path is None else load_rig(rig_path)
    return part, rig.in_units(part.units)


def load_inputs(part_path, rig_path=None, mu_max=None):
    """(part, rig, mu_max): as load_part_and_rig, and the friction bound
    (given, else the part's, else DEFAULT_MU_MAX)."""
    part, rig = load_part_and_rig(part_path, rig_path)
    if mu_max is None:
        mu_max = part.mu_max if part.mu_max is not None else DEFAULT_MU_MAX
    return part, rig, mu_max


def measured_of(rig_path) -> dict:
    """The measured keys of a rig file (plancc rig calibrate,
    docs/rig-format.md): mu_range and restitution_range as (lo, hi),
    calib_error_deg; only those the file has. RigError as load_rig."""
    from plancc.formats.rigfile import read_rig_dict

    data = read_rig_dict(rig_path)
    out = {k: (float(data[k][0]), float(data[k][1])) for k in ("mu_range", "restitution_range") if k in data}
    if "calib_error_deg" in data:
        out["calib_error_deg"] = float(data["calib_error_deg"])
    return out


def part_extent(part) -> float:
    """The part's largest extent: the longest distance between two hull vertices."""
    import numpy as np

    h = np.asarray(part.geometry.hull, dtype=float)
    return float(max(np.hypot(*(a - b)) for a in h for b in h))


def check_size(part, rig, force: bool = False, warn=None) -> None:
    """PartError (exit 2) when the part does not fit the rig: larger than
    half a palm or smaller than five hinge gaps, both in the part's units
    (usually a part file given in the wrong `units`); `force` skips it. A
    hull edge shorter than the hinge gap is a warning (`warn(text)`,
    default: one line on stderr)."""
    import numpy as np

    u = part.units
    extent = part_extent(part)
    if not force:
        if extent > MAX_EXTENT_PALMS * rig.palm_length:
            raise PartError(part.source, "size", f"the part is {extent:.4g} {u} across, larger than half "
                            f"the palm ({rig.palm_length:.4g} {u}): are its units right? "
                            f"(--force-size plans for it anyway)")
        if extent < MIN_EXTENT_GAPS * rig.hinge_gap:
            raise PartError(part.source, "size", f"the part is {extent:.4g} {u} across, less than five "
                            f"hinge gaps ({rig.hinge_gap:.4g} {u} each): are its units right? "
                            f"(--force-size plans for it anyway)")
    h = np.asarray(part.geometry.hull, dtype=float)
    names = part.geometry.edge_names
    for i in range(len(h)):
        length = float(np.hypot(*(h[(i + 1) % len(h)] - h[i])))
        if length < rig.hinge_gap:
            text = (f"plancc: warning: {part.source}: hull edge {names[i]} is {length:.4g} {u} long, shorter "
                    f"than the hinge gap ({rig.hinge_gap:.4g} {u}): the part may catch in the gap on it")
            if warn is None:
                print(text, file=sys.stderr)
            else:
                warn(text)


def load_plan(path):
    """(plan, plan id) of a plan file; PlanError naming the file when it is bad."""
    from plancc.formats.planfile import decode_plan, plan_id, read_plan_bytes

    data = read_plan_bytes(path)
    return decode_plan(data, path), plan_id(data)


def parse_state(part, text: str, what: str = "state", error=ArgumentError):
    """The rest state 'EDGE:PALM' names (edge by name or index)."""
    from plancc.formats.partfile import parse_state as parse

    return parse(part.geometry, text, "plancc", what, error=error)


def check_states(part, goal: str | None, start: str | None) -> None:
    """ArgumentError when goal or start (text, 'unknown' for start) names no
    rest state of the part: checked before a calibration of minutes."""
    from plancc.mechanics.transitions import rest_states

    rests = rest_states(part.geometry)
    names = part.geometry.edge_names
    if goal is not None and parse_state(part, goal, "--goal") not in rests:
        raise ArgumentError("plancc", "--goal", f"{goal} is not a rest state of the part (the part cannot stay "
                            f"on that edge); its rest states: {', '.join(s.label(names) for s in sorted(rests))}")
    if start not in (None, "unknown") and parse_state(part, start, "--start") not in rests:
        raise ArgumentError("plancc", "--start", f"{start} is not a rest state of the part")


def default_mu_floor(calib_error_deg: float, mu_max: float) -> float:
    """The default lowest friction of the calibration: tan of the servo error
    rounded up to 0.05 (below it a part slides off a palm that should be level,
    whatever the plan does; docs/calibration.md "Limits"), at least 0.02 (a
    frictionless part never comes to rest), at most mu_max."""
    t = math.tan(math.radians(calib_error_deg))
    return min(mu_max, max(0.02, math.ceil(t / 0.05 - 1e-9) * 0.05))


def make_uncertainty(mu_max: float, *, mu_range=None, restitution_range=(0.0, 0.3),
                     calib_error_deg: float = 5.0, trials: int | None = None,
                     fine_deg: float | None = None, coarse_deg: float | None = None,
                     slow_omega: float = 0.0, seed: int = 0, omega: float | None = None,
                     accel: float | None = None, squeeze_omega: float = 0.0, dwell: float | None = None):
    """The calibration's Uncertainty (docs/calibration.md); None options keep
    the defaults of plancc.calibration.uncertainty.Uncertainty (`omega` and
    `accel`: the calibration's palm speed and acceleration, which the plan
    then uses; calibration_speeds gives the product's defaults for a rig).
    ArgumentError when it cannot be used."""
    from plancc.calibration.uncertainty import Uncertainty

    u = Uncertainty(mu=mu_range or (default_mu_floor(calib_error_deg, mu_max), mu_max),
                    restitution=restitution_range, calib_error_deg=calib_error_deg,
                    seed=seed, slow_omega=slow_omega, squeeze_omega=squeeze_omega)
    given = {"omega": omega, "accel": accel, "dwell": dwell, "trials": trials, "fine_deg": fine_deg,
             "coarse_deg": coarse_deg}
    u = replace(u, **{k: v for k, v in given.items() if v is not None})
    if coarse_deg is None and u.coarse_deg < u.fine_deg:
        u = replace(u, coarse_deg=u.fine_deg)
    why = u.problem()
    if why:
        raise ArgumentError("plancc", "calibration options", why)
    return u


def restitution_of(part, restitution: float | None = None) -> float:
    """The restitution for the speed limits: given, else the part's, else
    DEFAULT_RESTITUTION; ArgumentError above 1."""
    e = restitution
    if e is None:
        e = part.restitution if part.restitution is not None else DEFAULT_RESTITUTION
    if e > 1:
        raise ArgumentError("plancc", "--restitution", f"must lie in [0, 1]: {e}")
    return e


def plan_options(model: str = DEFAULT_MODEL, *, modulo_symmetry: bool = False, settle: float | None = None,
                 rig=None):
    """The PlanOptions of a model: the thesis' own for "thesis"; the settle
    at the loading pose defaults to DEFAULT_SETTLE with the calibrated model
    (scaled to `rig` by time_scale: the dropped part slides down faster)."""
    from plancc.planning.planner import PlanOptions

    opts = PlanOptions.thesis() if model == "thesis" else PlanOptions(model=model)
    if settle is None:
        k = time_scale(rig) if rig is not None else 1.0
        settle = round(DEFAULT_SETTLE * k, 3) if opts.model == "calibrated" else 0.0
    return replace(opts, modulo_symmetry=modulo_symmetry, settle=settle)


def make_planner(part, rig, mu_max: float, model: str = DEFAULT_MODEL, *, restitution: float | None = None,
                 settle: float | None = None, modulo_symmetry: bool = True, uncertainty=None,
                 jobs: int | None = None, progress=None, use_cache: bool = True, scheduler=None,
                 engine: str | None = None):
    """The planner `plancc compile` uses. With the calibrated model, the
    calibration table comes from the cache or is built (minutes; `progress`
    is called with (openings done, phase total, phase)); `modulo_symmetry`
    (the default) accepts any state that looks the same as the goal, as a
    symmetric part allows nothing else; `uncertainty` defaults to
    make_uncertainty(mu_max); `scheduler` (a Dask scheduler's address) runs
    the calibration's trials on that cluster instead of `jobs` local
    processes. `planner.calibration_file` names the cached table (None with
    use_cache=False). `engine`: the trial engine of the calibration,
    "native" or "pymunk" (plancc.sim.engine; None: the native one if built,
    else pymunk); each has its own cache key. Any other engine ("box2d",
    for plancc verify only) is an ArgumentError, whatever the model."""
    from plancc.planning.models import model_named
    from plancc.planning.planner import Planner

    from plancc.sim.engine import CALIBRATION_ENGINES, calibration_engine

    if engine is not None and engine not in CALIBRATION_ENGINES:
        try:
            calibration_engine(engine)
        except ValueError as ex:
            raise ArgumentError("plancc compile", f"--engine {engine}", str(ex)) from None
    e = restitution_of(part, restitution)
    opts = plan_options(model, modulo_symmetry=modulo_symmetry, settle=settle, rig=rig)
    if not model_named(opts.model).uses_calibration:
        return Planner(part.geometry, rig, mu_max, e, opts)
    from plancc.calibration.cache import cache_path, cached_table, engine_of
    from plancc.mechanics.transitions import rest_states
    unc = uncertainty if uncertainty is not None else make_uncertainty(mu_max, **calibration_speeds(rig))
    rests = rest_states(part.geometry)
    simulate = calibration_engine(engine).simulate
    table, _ = cached_table(part.geometry, rig, rests, unc, jobs=jobs, progress=progress,
                            use_cache=use_cache, simulate=simulate, scheduler=scheduler)
    planner = Planner(part.geometry, rig, mu_max, e, opts, calibration=table)
    planner.calibration_file = (cache_path(part.geometry, rig, rests, unc, engine_of(simulate))
                                if use_cache else None)
    return planner


def reachable_goals(planner, start=None, skip=()) -> list:
    """The GoalResult of every rest state (but `skip`) that has a plan."""
    out = []
    for g in planner.rests:
        if g in skip:
            continue
        r = planner.plan(g, start)
        if r.reachable:
            out.append(r)
    return out


def goals_text(part, results) -> str:
    """'a:left (12 motions, cycle 110.7 s, margin 8.0 deg), ...'"""
    names = part.geometry.edge_names
    return ", ".join(f"{r.goal.label(names)} ({len(r.steps)} motions, cycle {r.cycle_time:.1f} s, "
                     f"margin {r.margin_min_deg:.1f} deg)" for r in results)


def plan_goal(planner, part, goal: str | None = None, start=None, note=None):
    """The plan `plancc compile` makes without --all-goals: to `goal` (text),
    else to the part's goal, else to the reachable rest state with the
    deepest potential well (plancc.planning.planner.deepest_well), from
    `start` (a State; None: unknown). A goal chosen that way is said
    (`note(text)`, default one line on stderr), with the goals there are.
    UnreachableGoal (exit 3) when there is none; its message lists the
    goals that do have a plan."""
    from plancc.planning.planner import deepest_well

    names = part.geometry.edge_names
    if goal is not None:
        res = planner.plan(parse_state(part, goal, "--goal"), start)
    elif part.goal is not None:
        res = planner.plan(parse_state(part, part.goal, "goal"), start)
    else:
        ranked = sorted(planner.rests, key=lambda s: s != deepest_well(part.geometry, planner.rests))
        res = None
        for g in ranked:
            res = planner.plan(g, start)
            if res.reachable:
                break
        if res is None or not res.reachable:
            raise UnreachableGoal(f"{part.source}: no goal of the part can be reached "
                                  f"(e.g. {ranked[0].label(names)}: {res.reason if res else 'no rest state'})")
        others = reachable_goals(planner, start, skip=(res.goal,))
        text = (f"plancc: {part.source}: no goal given (--goal, or \"goal\" in the part): planned for "
                f"{res.goal.label(names)}, the reachable state with the deepest well"
                + (f"; the other goals with a plan: {goals_text(part, others)}" if others else
                   "; no other goal has a plan"))
        if note is None:
            print(text, file=sys.stderr)
        else:
            note(text)
    if not res.reachable:
        others = reachable_goals(planner, start, skip=(res.goal,))
        where = (f"; goals with a plan: {goals_text(part, others)}" if others
                 else "; no other goal has a plan either")
        raise UnreachableGoal(f"{part.source}: goal {res.goal.label(names)}: {res.reason}{where}")
    return res


def _calibrated_analysis(table, geom):
    from plancc.calibration.motions import CalibratedAnalysis
    from plancc.mechanics.transitions import rest_states

    return CalibratedAnalysis(table, rest_states(geom))


def load_calibration(path, geom):
    """The CalibratedAnalysis of the table file at `path`; ArgumentError when it cannot be read."""
    from plancc.calibration.table import load_table

    try:
        table = load_table(path)
    except ValueError as ex:
        raise ArgumentError(str(path), "", str(ex)) from None
    return _calibrated_analysis(table, geom)


def plan_model(plan, geom, rig, source: str = "plan", calibration=None):
    """(analysis, model, where): how `plancc show --part`, `draw plan` and
    `verify` replay a plan, in the model its header records. A calibrated
    plan (or any plan with `calibration`, a table file) uses its calibration
    table: `calibration`, else the one in the calibration cache made for
    this part, rig and the header's uncertainty (plancc.calibration.cache.
    find_tables; of several, the newest whose replay ends in the goal's
    orbit). `where` says in words where the model came from. PlanError when
    the plan was made for another part or rig, or a calibrated plan's table
    is not in the cache (the line says what to do)."""
    from plancc.plan.replay import check_fingerprint, plan_analysis, propagate, start_set

    check_fingerprint(plan, geom, rig, source)
    if calibration is not None:
        return load_calibration(calibration, geom), "calibrated", f"the calibration table {calibration}"
    if plan.model != "calibrated":
        model = plan.model or "robust"
        where = (f"the plan's {model} model" if plan.model else
                 "the robust model (a version 1 plan does not record its model)")
        return plan_analysis(plan, geom, rig), model, where
    from plancc.calibration.cache import cache_dir, find_tables
    from plancc.mechanics.transitions import rest_states
    from plancc.model.symmetry import rotational_symmetries
    from plancc.model.states import State

    u = plan.uncertainty
    found = find_tables(geom, rig, rest_states(geom), u.mu, u.restitution, u.servo_error_deg)
    if not found:
        raise PlanError(source, "header", f"a calibrated plan, and the calibration cache ({cache_dir()}) has no "
                        f"table for this part and rig at mu {u.mu[0]:g}..{u.mu[1]:g}, e {u.restitution[0]:g}.."
                        f"{u.restitution[1]:g}, servo error {u.servo_error_deg[0]:g} deg: give the table "
                        f"with --calibration TABLE.json (`plancc compile --json` names it) or compile "
                        f"the plan again on this machine")
    orbit = {State((plan.goal.edge + k) % geom.n, plan.goal.palm) for k in rotational_symmetries(geom)}
    starts = start_set(plan, geom)
    for path, table in found:
        analysis = _calibrated_analysis(table, geom)
        if set(propagate(plan, analysis, starts)[-1]["states"]) <= orbit:
            return analysis, "calibrated", f"the calibration table {path} (found in the cache)"
    path, table = found[0]
    return _calibrated_analysis(table, geom), "calibrated", f"the calibration table {path} (found in the cache)"
