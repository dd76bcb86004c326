"""Whole-plan certification (docs/cli.md, "plancc verify --certify"): run a
plan's trials in rounds until the Wilson 95 % lower bound of its success
rate reaches the target, or can no longer reach it within the trial budget.

The rule is checked only at the end of each round (ROUND trials), never
after single trials: every look at the bound is a chance to stop on a lucky
streak, and a few looks cost little. With the defaults (target 0.99, at
most 1 000 trials) a plan with no failure is certified after 400 trials
(the bound of n successes in n trials is n / (n + z²), at least 0.99 from
n = 381 on); one that has failed so often that even a perfect rest of the
budget would leave the bound under the target stops at once.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from plancc.verify.statistics import WILSON_Z, wilson_interval

TARGET = 0.99           # the Wilson 95 % lower bound a certified plan reaches
MAX_TRIALS = 1000       # the budget of one certification
ROUND = 100             # trials between two looks at the bound

CERTIFIED, FAILED, GO_ON = "certified", "failed", "continue"


def decision(successes: int, trials: int, max_trials: int = MAX_TRIALS, target: float = TARGET,
             z: float = WILSON_Z) -> str:
    """CERTIFIED when the lower bound of successes/trials reaches `target`;
    FAILED when the budget is spent, or when even `max_trials - trials` more
    successes would leave the bound under `target`; GO_ON otherwise."""
    if not 0 <= successes <= trials:
        raise ValueError(f"successes {successes} not in 0 … {trials}")
    if trials > 0 and wilson_interval(successes, trials, z)[0] >= target:
        return CERTIFIED
    if trials >= max_trials:
        return FAILED
    best = wilson_interval(successes + (max_trials - trials), max_trials, z)[0]
    return FAILED if best < target else GO_ON


def round_sizes(max_trials: int = MAX_TRIALS, size: int = ROUND) -> list[int]:
    """The trial counts at which the bound is looked at: size, 2·size, …, max_trials."""
    if max_trials < 1 or size < 1:
        raise ValueError("need at least one trial per round and in all")
    out = list(range(size, max_trials, size))
    return out + [max_trials]


@dataclass(frozen=True)
class Certificate:
    """What a certification measured: `trials` run, `successes`, the Wilson
    95 % interval (`lower`, `upper`), the `target` and whether it was met,
    the declared uncertainty it ran over, the start distribution, the
    engine and the seed (so the run can be repeated)."""

    trials: int
    successes: int
    lower: float
    upper: float
    target: float
    certified: bool
    mu: tuple
    restitution: tuple
    calib_error_deg: float
    starts: str
    engine: str
    seed: int

    def as_json(self) -> dict:
        d = asdict(self)
        d["mu"], d["restitution"] = list(self.mu), list(self.restitution)
        return d


def certificate(successes: int, trials: int, *, target: float = TARGET, mu, restitution,
                calib_error_deg: float, starts: str, engine: str, seed: int) -> Certificate:
    lo, hi = wilson_interval(successes, trials)
    return Certificate(trials, successes, lo, hi, target, lo >= target, tuple(mu), tuple(restitution),
                       float(calib_error_deg), starts, engine, int(seed))


def certify(setup, starts, mu, restitution, calib_error_deg: float, backend, *, seed: int = 0,
            jobs: int | None = None, progress=None, scheduler=None, max_trials: int = MAX_TRIALS,
            target: float = TARGET, round_size: int = ROUND, start_mode: str = "rests"):
    """Run the plan of `setup` in rounds (plancc.verify.trials.run_trials) until
    `decision` says certified or failed. Trial k has row k of
    `draw_uniforms(seed, max_trials)`, so a certification stopped after n
    trials ran exactly the first n trials of the full budget. Returns
    (Certificate, the params and results of the trials run)."""
    from plancc.verify.statistics import SUCCESS, trial_class
    from plancc.verify.trials import draw_drop_uniforms, draw_uniforms, run_trials, trial_params

    u = draw_uniforms(seed, max_trials)
    drops = draw_drop_uniforms(seed, max_trials) if start_mode != "rests" else None
    params = trial_params(u, starts, mu, restitution, calib_error_deg, "uniform", drops=drops,
                          start_mode=start_mode)
    results = []
    done = 0
    successes = 0
    for end in round_sizes(max_trials, round_size):
        chunk = params[done:end]

        def tick(k, base=done):
            if progress:
                progress(base + k)

        got = run_trials(setup, chunk, backend, jobs, tick, scheduler=scheduler)
        results.extend(got)
        successes += sum(trial_class(r, setup.goal_set) == SUCCESS for r in got)
        done = end
        if decision(successes, done, max_trials, target) != GO_ON:
            break
    engine = getattr(backend, "name", type(backend).__name__)
    cert = certificate(successes, done, target=target, mu=mu, restitution=restitution,
                       calib_error_deg=calib_error_deg, starts=start_mode, engine=str(engine), seed=seed)
    return cert, params[:done], results
