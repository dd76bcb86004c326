"""The statistics of a verify run: each trial's class, where it first left
the expected states, the success rate with its Wilson interval, and the
run's report (docs/cli.md, "plancc verify")."""

from __future__ import annotations

import math
from typing import Sequence

from plancc.model.states import State
from plancc.verify.trials import DROP, Setup, TrialParams, TrialResult, expected_for, start_key

WILSON_Z = 1.959963984540054   # the 97.5 % normal quantile: a two-sided 95 % interval

# Outcome classes of a trial, in report order.
SUCCESS, WRONG_STATE = "success", "wrong_state"
CLASSES = (SUCCESS, WRONG_STATE, "fell_off", "jammed", "moving")


def wilson_interval(successes: int, n: int, z: float = WILSON_Z) -> tuple[float, float]:
    """The Wilson score interval for a binomial proportion (95 % by default):
    the p with |p_hat - p| <= z sqrt(p (1 - p) / n)."""
    if n <= 0:
        raise ValueError("no trials")
    if not 0 <= successes <= n:
        raise ValueError(f"successes {successes} not in 0 … {n}")
    p = successes / n
    z2 = z * z
    den = 1.0 + z2 / n
    centre = (p + z2 / (2.0 * n)) / den
    half = z / den * math.sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n))
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return lo, hi


def trial_class(r: TrialResult, goal_set) -> str:
    if r.kind == "rest":
        return SUCCESS if r.state in goal_set else WRONG_STATE
    return r.kind


def first_divergence(observed: Sequence, expected: Sequence[frozenset]) -> int | None:
    """Index (from 0) of the first step whose observation is not an expected
    state (plancc.plan.replay.UNMODELLED in the expected set matches anything), or None."""
    from plancc.plan.replay import UNMODELLED

    for i, (o, e) in enumerate(zip(observed, expected)):
        if UNMODELLED in e:
            continue
        if o not in e:
            return i
    return None


def _label(x, names) -> str:
    if isinstance(x, State):
        return x.label(names)
    return str(x)


def _labels(states, names) -> list[str]:
    return [s.label(names) if s.edge >= 0 else "?" for s in sorted(states)]


def summarize(setup: Setup, params: Sequence[TrialParams], results: Sequence[TrialResult],
              trial_list: bool = True) -> dict:
    """The report of one Monte-Carlo run (docs/cli.md, "plancc verify"): the
    counts, the success rate and its Wilson interval, the per-start success,
    the per-step first divergences and, with `trial_list`, every trial."""
    names = setup.geom.edge_names
    n = len(results)
    counts = {c: 0 for c in CLASSES}
    wrong: dict[str, int] = {}
    by_start: dict[str, dict] = {}
    nsteps = len(setup.step_ends)
    div_count = [0] * nsteps
    div_trans: list[dict] = [{} for _ in range(nsteps)]
    recovered = 0
    trials = []
    for p, r in zip(params, results):
        assert p.index == r.index, "results out of order"
        c = trial_class(r, setup.goal_set)
        counts[c] += 1
        if c == WRONG_STATE:
            lab = r.state.label(names)
            wrong[lab] = wrong.get(lab, 0) + 1
        key0 = start_key(p.start)
        b = by_start.setdefault(_label(key0, names), {"trials": 0, "success": 0})
        b["trials"] += 1
        b["success"] += c == SUCCESS
        exp = expected_for(setup, key0)
        k = first_divergence(r.observed, exp)
        if k is not None:
            div_count[k] += 1
            before = key0 if k == 0 else r.observed[k - 1]
            key = (_label(before, names), _label(r.observed[k], names))
            ent = div_trans[k].setdefault(key, [0, set()])
            ent[0] += 1
            ent[1] |= exp[k]
            if c == SUCCESS:
                recovered += 1
        if trial_list:
            trials.append({
                "index": p.index, "start": _label(key0, names), "start_pos": p.start_pos,
                "mu": p.mu, "restitution": p.restitution,
                "calib_error_deg": [math.degrees(p.calib_error[0]), math.degrees(p.calib_error[1])],
                "outcome": c, "state": None if r.state is None else r.state.label(names),
                "t_end": r.t_end,
                "first_divergence_step": None if k is None else k + 1,
                "observed": [_label(o, names) for o in r.observed],
            })
    # the expected sets over the starts that were tried
    tried = sorted({start_key(p.start) for p in params}, key=lambda s: (s == DROP, str(s)))
    steps = []
    for i in range(nsteps):
        exp_i = sorted(set().union(*(expected_for(setup, s)[i] for s in tried))) if tried else []
        steps.append({
            "step": i + 1, "kind": setup.step_kinds[i], "t_end": setup.step_ends[i],
            "expected": _labels(exp_i, names),
            "first_divergences": div_count[i],
            "transitions": [{"from": a, "to": b, "count": m, "expected": _labels(ex, names)}
                            for (a, b), (m, ex) in sorted(div_trans[i].items(),
                                                          key=lambda kv: (-kv[1][0], kv[0]))],
        })
    ok = counts[SUCCESS]
    lo, hi = wilson_interval(ok, n) if n else (0.0, 1.0)
    first = next((s["step"] for s in steps if s["first_divergences"]), None)
    doc = {
        "trials": n,
        "success": ok,
        "success_rate": ok / n if n else 0.0,
        "wilson95": [lo, hi],
        "outcomes": counts,
        "wrong_states": dict(sorted(wrong.items(), key=lambda kv: (-kv[1], kv[0]))),
        "by_start": by_start,
        "diverged": sum(div_count),
        "diverged_but_succeeded": recovered,
        "first_divergence_step": first,
        "steps": steps,
    }
    if trial_list:
        doc["trial_list"] = trials
    return doc
