"""The motion profile of a plan: the Python reference of what the firmware
executes (docs/plan-format.md, "Motion profile").

Each step is a straight segment in (phi, beta) from the previous point (the
loading pose for the first step) to its end point. Its length D is the
travel of the faster palm; the faster palm follows a trapezoidal speed
profile with the step's speed limit omega and the plan's acceleration,
starting and ending at rest; then the step holds its end point for its
dwell. Steps follow each other with no gap, starting at t = 0.

The plan is used as given: pass a decoded plan (plancc.formats.planfile.read_plan,
or quantise_plan) to get exactly what the firmware runs. Pure functions.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from plancc.formats.planfile import Plan

COLUMNS = ("t", "phi", "beta", "psi_left", "psi_right")

# A cycle time within this fraction of a sample of a sample time ends on it
# (floating-point noise must not add a row); docs/plan-format.md.
SAMPLE_TOL = 1e-6


def palm_angles(phi, beta):
    """(psi_left, psi_right) of the cone (phi, beta): psi_L = (pi + phi)/2 + beta,
    psi_R = (pi - phi)/2 + beta (docs/mechanics.md). Works on arrays."""
    phi = np.asarray(phi, dtype=float) if not np.isscalar(phi) else float(phi)
    beta = np.asarray(beta, dtype=float) if not np.isscalar(beta) else float(beta)
    return (math.pi + phi) / 2.0 + beta, (math.pi - phi) / 2.0 + beta


class Segment(NamedTuple):
    """One step of the profile. p0, p1: (phi, beta) at its start and end;
    length: D (rad of the faster palm); duration: T of the motion (s), not
    counting the dwell; peak: the faster palm's top speed (rad/s); t_start:
    when the motion starts (s)."""

    kind: str
    p0: tuple[float, float]
    p1: tuple[float, float]
    length: float
    duration: float
    dwell: float
    omega: float
    peak: float
    t_start: float

    @property
    def t_end(self) -> float:
        """End of the step's dwell."""
        return self.t_start + self.duration + self.dwell


def step_length(p0, p1) -> float:
    """D = max(|d psi_L|, |d psi_R|) with d psi_L = d phi/2 + d beta, d psi_R = -d phi/2 + d beta."""
    dphi, dbeta = p1[0] - p0[0], p1[1] - p0[1]
    return max(abs(dphi / 2.0 + dbeta), abs(-dphi / 2.0 + dbeta))


def profile_time(length: float, omega: float, accel: float) -> tuple[float, float]:
    """(duration T, peak speed) of a rest-to-rest move of `length` with speed
    limit `omega` and acceleration `accel`: T = D/v + v/a if D >= v^2/a (a
    trapezoid), else T = 2 sqrt(D/a) with peak sqrt(a D) (a triangle)."""
    if length <= 0.0:
        return 0.0, 0.0
    v, a = float(omega), float(accel)
    if length >= v * v / a:
        return length / v + v / a, v
    return 2.0 * math.sqrt(length / a), math.sqrt(a * length)


def segments(plan: Plan) -> list[Segment]:
    """The profile's segments, one per step, in order."""
    out = []
    p0 = (float(plan.load_phi), float(plan.load_beta))
    t = 0.0
    for s in plan.steps:
        p1 = (float(s.phi), float(s.beta))
        d = step_length(p0, p1)
        dur, peak = profile_time(d, s.omega, plan.accel)
        out.append(Segment(s.kind, p0, p1, d, dur, float(s.dwell), float(s.omega), peak, t))
        t += dur + float(s.dwell)
        p0 = p1
    return out


def duration(plan: Plan) -> float:
    """The cycle time: from t = 0 to the end of the last dwell (s)."""
    return sum(seg.duration + seg.dwell for seg in segments(plan))


def _check_rate(rate_hz: float) -> float:
    f = float(rate_hz)
    if not math.isfinite(f) or f <= 0.0:
        raise ValueError(f"sampling rate must be a positive finite number, not {rate_hz!r}")
    return f


def sample_count(plan: Plan, rate_hz: float) -> int:
    """Number of rows `sample` returns: K + 1 with K = ceil(T f - 1e-6), T the
    cycle time (the last row is the end of the last dwell, rounded up to a sample)."""
    f = _check_rate(rate_hz)
    return int(math.ceil(duration(plan) * f - SAMPLE_TOL)) + 1


def path_at(plan: Plan, t, segs: list[Segment] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(phi, beta) at the times `t` (array, seconds). Before 0 the loading
    pose, after the cycle time the last point."""
    segs = segments(plan) if segs is None else segs
    t = np.asarray(t, dtype=float)
    starts = np.array([s.t_start for s in segs])
    i = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(segs) - 1)
    p0 = np.array([s.p0 for s in segs])[i]
    p1 = np.array([s.p1 for s in segs])[i]
    big_d = np.array([s.length for s in segs])[i]
    big_t = np.array([s.duration for s in segs])[i]
    vp = np.array([s.peak for s in segs])[i]
    a = float(plan.accel)
    tau = np.clip(t - starts[i], 0.0, None)
    ta = vp / a  # time to reach the peak speed
    rise = 0.5 * a * tau * tau
    cruise = 0.5 * vp * ta + vp * (tau - ta)
    fall = big_d - 0.5 * a * (big_t - tau) ** 2
    s = np.where(tau < ta, rise, np.where(tau < big_t - ta, cruise, np.where(tau < big_t, fall, big_d)))
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(big_d > 0.0, np.clip(s / np.where(big_d > 0.0, big_d, 1.0), 0.0, 1.0), 0.0)
    frac = frac[..., None]
    p = p0 + frac * (p1 - p0)
    return p[..., 0] + 0.0, p[..., 1] + 0.0


def sample_rows(plan: Plan, rate_hz: float, k0: int = 0, k1: int | None = None,
                segs: list[Segment] | None = None) -> np.ndarray:
    """Rows k0 … k1-1 of `sample` (for writing long trajectories in pieces)."""
    f = _check_rate(rate_hz)
    if k1 is None:
        k1 = sample_count(plan, f)
    t = np.arange(k0, k1, dtype=float) / f
    phi, beta = path_at(plan, t, segs)
    psi_l, psi_r = palm_angles(phi, beta)
    return np.column_stack([t, phi, beta, psi_l + 0.0, psi_r + 0.0])


def sample(plan: Plan, rate_hz: float) -> np.ndarray:
    """The trajectory sampled at `rate_hz`: rows at t = k/f, k = 0 … K, the
    last one the end of the last dwell rounded up to a sample; columns t (s),
    phi, beta, psi_left, psi_right (rad), as COLUMNS."""
    return sample_rows(plan, rate_hz)


def waypoints(plan: Plan) -> np.ndarray:
    """(phi, beta) of the loading pose and of every step's end, one row each."""
    return np.array([(plan.load_phi, plan.load_beta)] + [(s.phi, s.beta) for s in plan.steps], dtype=float)


def palm_extremes(plan: Plan) -> dict[str, tuple[float, float]]:
    """(min, max) of each palm angle over the whole path. The path is straight
    in (phi, beta) between waypoints and the palm angles are linear in
    (phi, beta), so the extremes are at waypoints."""
    w = waypoints(plan)
    psi_l, psi_r = palm_angles(w[:, 0], w[:, 1])
    return {"psi_left": (float(psi_l.min()), float(psi_l.max())),
            "psi_right": (float(psi_r.min()), float(psi_r.max()))}
