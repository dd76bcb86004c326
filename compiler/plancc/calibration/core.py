"""Physics-calibrated tilt transitions (issue 7; docs/calibration.md).

The geometric model says which transitions are possible; which cone opening
inside an interval survives real dynamics is measured here, in the simulated
rig (plancc.sim). For every rest state and the tilt that starts on its palm,
the opening phi is sampled on a grid; at each sampled opening a batch of
trials runs the squeeze that brings the cone to phi, the tilt and the
release that opens the cone again (what a calibrated plan does around each
tilt), over the declared uncertainty (friction, restitution, servo error, start
position along the palm). The outcomes are counted per opening.

Sampling is adaptive: a coarse grid first, then the opening half-way between
two sampled neighbours whose results differ (or are uncertain), until such
neighbours are one fine step apart. An opening between two sampled ones with
the same result takes that result.

A cell is *certain* when one state has at least CERTAIN of its trials; else
*uncertain*, with the set of everything seen. A failure (fell off, jammed,
still moving) among the outcomes makes the cell unusable for that state.
`calibrated_motions` turns the table into the Theorem-16-style motions the
plan search (plancc.planning.search.SetSearch) runs on.

A slower speed (`Uncertainty.slow_omega`, off by default): after the
adaptive pass, every grid point whose result is not certain is sampled again
with the tilt at the slower palm speed (its own trials). The table's result
at the slower speed is that cell where one was sampled, else the one at the
calibration speed (a tilt that is certain at the calibration speed is taken
to be certain slower too, as for any plan step the speed limits slow below
it); the plan search may then use each opening at either speed
(docs/calibration.md "A slower speed").

The trial parameters of a cell depend only on the seed, the state, the tilt
direction and the cell's opening (a Latin hypercube over the uncertainty),
so a table does not depend on the order of the work or on the number of
processes.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from typing import Callable, Iterable, NamedTuple

import numpy as np

from plancc.formats.planfile import Plan, Step as PlanStep, canonical_description
from plancc.mechanics.regions import beta_max
from plancc.model.rig import Rig
from plancc.model.states import CCW, CW, LEFT, RIGHT, State, tilt_direction_from
from plancc.mechanics.transitions import Motion

CERTAIN = 0.995          # share of one outcome that makes a cell certain
FORMAT = 2               # of the cache files; bump when the table's meaning changes
#                          (2: trials end with the release, classified after it)
FAILURES = ("fell_off", "jammed", "moving", "no_fit")  # no_fit: the part cannot sit there
SAMPLE_RATE_HZ = 100.0   # the commanded trajectory handed to the simulator
MIN_SLOW_OMEGA = 0.05    # rad/s: the slowest a plan step may go (plancc.planning.planner.PlanOptions.min_speed)


@dataclass(frozen=True)
class Uncertainty:
    """What the user declares the real machine may do, and how finely to sample.

    mu, restitution: ranges (lo, hi) sampled uniformly; calib_error_deg: each
    servo's constant error, uniform in +-this; start_pos: where the part sits
    on its palm before the squeeze (0 = at the hinge, 1 = at the free end; in
    a plan the part arrives near the hinge, rolling over its corner, and a
    part dropped into the loading V slides there); trials: per sampled opening;
    coarse_deg / fine_deg: the first grid and the finest spacing; omega: the
    palm speed of the calibration tilts (rad/s); squeeze_deg: how much wider
    the cone is before the squeeze that brings it to phi, and after the
    release that follows the tilt; dwell: after the tilt and after the release (s);
    slow_omega: a second, slower palm speed sampled where the first one is
    not certain (0: none).
    """

    mu: tuple[float, float] = (0.02, 0.2)
    restitution: tuple[float, float] = (0.0, 0.3)
    calib_error_deg: float = 5.0
    start_pos: tuple[float, float] = (0.0, 0.25)
    trials: int = 12
    coarse_deg: float = 4.0
    fine_deg: float = 1.0
    omega: float = 0.5
    accel: float = 1.0
    squeeze_deg: float = 20.0
    dwell: float = 0.5
    seed: int = 0
    slow_omega: float = 0.0

    def problem(self) -> str | None:
        """Why this uncertainty cannot be used, or None."""
        for name, (lo, hi) in (("mu", self.mu), ("restitution", self.restitution)):
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo <= hi):
                return f"{name} range must be finite with 0 <= lo <= hi, not {lo}..{hi}"
        if self.restitution[1] > 1:
            return f"restitution must lie in [0, 1], not up to {self.restitution[1]}"
        if not 0 <= self.start_pos[0] <= self.start_pos[1] <= 1:
            return f"start position range must lie in 0..1, not {self.start_pos[0]}..{self.start_pos[1]}"
        if not 0 <= self.calib_error_deg < 45:
            return f"servo error must lie in [0, 45) deg, not {self.calib_error_deg}"
        if self.trials < 1:
            return f"trials per opening must be >= 1, not {self.trials}"
        if not (0 < self.fine_deg <= self.coarse_deg):
            return f"need 0 < fine step <= coarse step, not {self.fine_deg} and {self.coarse_deg}"
        if not (self.omega > 0 and self.accel > 0):
            return "calibration speed and acceleration must be > 0"
        if not (self.slow_omega == 0 or MIN_SLOW_OMEGA <= self.slow_omega < self.omega):
            return (f"the slower calibration speed must be 0 (none) or lie in [{MIN_SLOW_OMEGA:g}, "
                    f"{self.omega:g}) rad/s, not {self.slow_omega:g}")
        return None

    def as_json(self) -> dict:
        d = asdict(self)
        d["mu"], d["restitution"] = list(self.mu), list(self.restitution)
        d["start_pos"] = list(self.start_pos)
        if not self.slow_omega:
            del d["slow_omega"]   # so a table without it keeps its cache key
        return d


# ------------------------------------------------------------------ trials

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
    does around each tilt (plancc.planning.planner): the start palm level at a cone
    squeeze_deg wider, the squeeze to phi holding that palm, the tilt, and the
    release: the cone opens squeeze_deg again, holding the palm the part
    landed on level, which lets a part that ended wedged against the upper
    palm fall onto the lower one. The trial is classified after the release.
    `slow`: the tilt runs at unc.slow_omega."""
    on_left = state.palm == LEFT
    tilt_omega = unc.slow_omega if slow else unc.omega
    phi0 = release_phi(phi, unc.squeeze_deg)

    def level(p, left):
        return beta_max(p) if left else -beta_max(p)

    steps = []
    if phi0 - phi > 1e-6:
        steps.append(PlanStep("SQUEEZE_HOLD_LEFT" if on_left else "SQUEEZE_HOLD_RIGHT", phi,
                              level(phi, on_left), unc.omega, 0.1))
    steps.append(PlanStep("TILT_CW" if on_left else "TILT_CCW", phi, level(phi, not on_left),
                          tilt_omega, unc.dwell))
    if phi0 - phi > 1e-6:
        steps.append(PlanStep("SQUEEZE_HOLD_RIGHT" if on_left else "SQUEEZE_HOLD_LEFT", phi0,
                              level(phi0, not on_left), unc.omega, unc.dwell))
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


# worker globals (set by the pool initializer, or directly in-process)
_W: dict = {}


def _init_worker(geom, rig, unc, simulate):
    _W.update(geom=geom, rig=rig, unc=unc, simulate=simulate)


def _run_cell(task) -> tuple:
    state, direction, j, phi, slow = task
    from plancc.plan.trajectory import sample

    geom, rig, unc, simulate = _W["geom"], _W["rig"], _W["unc"], _W["simulate"]
    rows = sample(trial_plan(phi, state, unc, rig, slow), SAMPLE_RATE_HZ)
    counts: dict[str, int] = {}
    for phys in trial_physics(unc, state, direction, j, slow):
        try:
            k = outcome_key(simulate(geom, rig, rows, state, phys))
        except ValueError:  # the start pose does not fit on the palm (plancc.sim.placement)
            k = "no_fit"
        counts[k] = counts.get(k, 0) + 1
    return state, direction, j, slow, counts


# ------------------------------------------------------------------ the table

@dataclass
class Cell:
    phi: float
    counts: dict

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    def action(self) -> frozenset | None:
        """The outcome set this cell allows the state: one state when certain,
        every state seen when uncertain, None when a failure was seen."""
        top, n = max(self.counts.items(), key=lambda kv: (kv[1], kv[0]))
        if top not in FAILURES and n >= CERTAIN * self.total:
            return frozenset([key_state(top)])
        if any(k in FAILURES for k in self.counts):
            return None
        return frozenset(key_state(k) for k in self.counts)

    def certain(self) -> bool:
        a = self.action()
        return a is not None and len(a) == 1 and max(self.counts.values()) >= CERTAIN * self.total


@dataclass
class CalibrationTable:
    """Sampled cells per (state, direction), on a grid phi_j = phi_lo + j * step."""

    phi_lo: float
    step: float
    count: int                      # grid points j = 0 .. count-1
    uncertainty: Uncertainty
    cells: dict = field(default_factory=dict)   # (State, direction) -> {j: Cell}
    simulations: int = 0
    slow: dict = field(default_factory=dict)    # the same at uncertainty.slow_omega (no interpolation)

    def phi(self, j: int) -> float:
        return self.phi_lo + j * self.step

    def cell_at(self, state: State, direction: str, j: int) -> Cell | None:
        """The sampled cell that grid point j takes its result from (itself, or
        the nearer of two sampled neighbours with the same action)."""
        got = self.cells.get((state, direction), {})
        if j in got:
            return got[j]
        below = [i for i in got if i < j]
        above = [i for i in got if i > j]
        if not below or not above:
            return None
        a, b = got[max(below)], got[min(above)]
        return a if j - max(below) <= min(above) - j else b

    def action(self, state: State, direction: str, j: int) -> frozenset | None:
        c = self.cell_at(state, direction, j)
        return None if c is None else c.action()

    def cells_along(self, state: State, direction: str) -> list:
        """cell_at for every grid point j = 0 .. count-1, in one sweep."""
        got = self.cells.get((state, direction), {})
        js = sorted(got)
        out = [None] * self.count
        for a, b in zip(js, js[1:]):
            for j in range(a, b):
                out[j] = got[a] if j - a <= b - j else got[b]
        if js:
            out[js[-1]] = got[js[-1]]
        return out

    def slow_cells_along(self, state: State, direction: str) -> list:
        """What each grid point does at the slower speed: its slow cell where
        one was sampled, else `cells_along` (docs/calibration.md)."""
        out = self.cells_along(state, direction)
        for j, c in self.slow.get((state, direction), {}).items():
            out[j] = c
        return out

    def slow_summary(self) -> dict:
        """The slower speed's effect: grid points sampled at it (`points`), of
        which the calibration speed left `uncertain` and `unusable` ones, and
        how many of each the slower speed made certain."""
        out = {"points": 0, "uncertain": 0, "unusable": 0, "uncertain_to_certain": 0,
               "unusable_to_certain": 0}
        for (s, d), got in self.slow.items():
            base = self.cells_along(s, d)
            for j, c in got.items():
                kind = "unusable" if base[j].action() is None else "uncertain"
                out["points"] += 1
                out[kind] += 1
                out[f"{kind}_to_certain"] += c.certain()
        return out

    def index(self, phi: float) -> int:
        """The grid point nearest phi (within the grid)."""
        return min(max(int(round((phi - self.phi_lo) / self.step)), 0), self.count - 1)

    def outcome_frequencies(self, state: State, direction: str, phi: float, slow: bool = False) -> dict:
        """Outcome -> share of trials at the grid point nearest phi (`slow`:
        what the table says of the slower speed there)."""
        j = self.index(phi)
        c = self.slow.get((state, direction), {}).get(j) if slow else None
        c = c or self.cell_at(state, direction, j)
        if c is None:
            return {}
        return {k: v / c.total for k, v in sorted(c.counts.items())}

    def summary(self) -> dict:
        """Grid points over all states and directions: `points`, of which
        `unsampled` (no result), `certain`, `uncertain` (several outcomes, no
        failure) and `unusable` (a failure seen); `failures`: failure kind ->
        how many unusable points saw it."""
        out = {"points": 0, "unsampled": 0, "certain": 0, "uncertain": 0, "unusable": 0, "failures": {}}
        for (s, d) in self.cells:
            for c in self.cells_along(s, d):
                out["points"] += 1
                if c is None:
                    out["unsampled"] += 1
                elif c.action() is None:
                    out["unusable"] += 1
                    for k in c.counts:
                        if k in FAILURES:
                            out["failures"][k] = out["failures"].get(k, 0) + 1
                else:
                    out["certain" if c.certain() else "uncertain"] += 1
        return out

    def certain_share(self) -> float:
        """Share of grid points (all states) whose result is certain."""
        sm = self.summary()
        return sm["certain"] / sm["points"] if sm["points"] else 0.0

    # --- serialisation
    def as_json(self) -> dict:
        return {
            "format": FORMAT, "phi_lo": self.phi_lo, "step": self.step, "count": self.count,
            "uncertainty": self.uncertainty.as_json(), "simulations": self.simulations,
            "cells": [{"edge": s.edge, "palm": s.palm, "direction": d,
                       "samples": {str(j): c.counts for j, c in sorted(cs.items())},
                       **({"slow": {str(j): c.counts for j, c in sorted(self.slow[(s, d)].items())}}
                          if self.slow.get((s, d)) else {})}
                      for (s, d), cs in sorted(self.cells.items())],
        }

    @staticmethod
    def from_json(doc: dict) -> "CalibrationTable":
        if doc.get("format") != FORMAT:
            raise ValueError(f"calibration format {doc.get('format')!r}, expected {FORMAT}")
        u = dict(doc["uncertainty"])
        u["mu"], u["restitution"] = tuple(u["mu"]), tuple(u["restitution"])
        u["start_pos"] = tuple(u["start_pos"])
        t = CalibrationTable(float(doc["phi_lo"]), float(doc["step"]), int(doc["count"]),
                             Uncertainty(**u), simulations=int(doc.get("simulations", 0)))
        for row in doc["cells"]:
            s = State(int(row["edge"]), row["palm"])
            if s.palm not in (LEFT, RIGHT) or row["direction"] not in (CW, CCW):
                raise ValueError(f"bad cell row {row!r}")
            def cells(samples):
                return {int(j): Cell(t.phi(int(j)), {str(k): int(v) for k, v in counts.items()})
                        for j, counts in samples.items()}

            t.cells[(s, row["direction"])] = cells(row["samples"])
            if row.get("slow"):
                t.slow[(s, row["direction"])] = cells(row["slow"])
        return t


def grid(rig: Rig, unc: Uncertainty) -> tuple[float, float, int]:
    """(phi_lo, step, count): fine-step grid over the rig's tilt openings,
    ending a fine step short of pi (a tilt at pi does not move)."""
    lo, hi = rig.tilt_phi_range()
    step = math.radians(unc.fine_deg)
    count = int(math.floor((hi - step - lo) / step + 1e-9)) + 1
    return lo, step, max(count, 1)


def _signature(cell: Cell):
    a = cell.action()
    return ("x",) if a is None else (tuple(sorted(a)), cell.certain())


def _to_refine(cells: dict) -> list[int]:
    """Grid points half-way between sampled neighbours whose results differ
    or are uncertain."""
    js = sorted(cells)
    out = []
    for a, b in zip(js, js[1:]):
        if b - a > 1 and (_signature(cells[a]) != _signature(cells[b]) or not cells[a].certain()):
            out.append((a + b) // 2)
    return out


def _slow_tasks(table: CalibrationTable) -> list:
    """The slower speed's work: every grid point the first speed left uncertain or unusable."""
    return [(s, d, j, table.phi(j), True) for (s, d) in sorted(table.cells)
            for j, c in enumerate(table.cells_along(s, d)) if c is not None and not c.certain()]


Progress = Callable[[int, int], None]


def stderr_progress(label: str = "calibrating") -> Progress:
    """A one-line progress report on stderr (only when it is a terminal)."""
    tty = sys.stderr.isatty()

    def report(done: int, total: int) -> None:
        if tty:
            end = "\n" if done >= total else ""
            sys.stderr.write(f"\r{label}: {done}/{total} openings simulated{end}")
            sys.stderr.flush()

    return report


def build_table(geom, rig: Rig, rests: Iterable[State], unc: Uncertainty, *,
                simulate: Callable | None = None, jobs: int | None = None,
                progress: Progress | None = None, base: CalibrationTable | None = None) -> CalibrationTable:
    """Calibrate every rest state's tilt (adaptive sampling, see the module text).

    `base`: a table of the same inputs without the slower speed; its cells
    are taken as they are (they are what this build would sample) and only
    the slower speed is sampled."""
    if simulate is None:
        from plancc.sim import simulate
    why = unc.problem()
    if why:
        raise ValueError(why)
    lo, step, count = grid(rig, unc)
    table = CalibrationTable(lo, step, count, unc)
    rests = sorted(rests)
    if base is not None:
        if (replace(base.uncertainty, slow_omega=unc.slow_omega) != unc or base.slow
                or (base.phi_lo, base.step, base.count) != (lo, step, count)
                or sorted(base.cells) != [(s, tilt_direction_from(s.palm)) for s in rests]):
            raise ValueError("the base table was built for other inputs")
        table.cells = {k: dict(v) for k, v in base.cells.items()}
        table.simulations = base.simulations
    ratio = max(1, int(round(unc.coarse_deg / unc.fine_deg)))
    first = sorted(set(range(0, count, ratio)) | {count - 1})
    todo = []
    for s in rests if base is None else []:
        d = tilt_direction_from(s.palm)
        table.cells[(s, d)] = {}
        todo += [(s, d, j, table.phi(j), False) for j in first]
    jobs = max(1, jobs or os.cpu_count() or 1)
    pool = ProcessPoolExecutor(jobs, initializer=_init_worker,
                               initargs=(geom, rig, unc, simulate)) if jobs > 1 else None
    if pool is None:
        _init_worker(geom, rig, unc, simulate)
    done = 0
    slow_done = not unc.slow_omega
    if not todo and not slow_done:
        todo, slow_done = _slow_tasks(table), True
    try:
        while todo:
            total = done + len(todo)
            results = pool.map(_run_cell, todo, chunksize=1) if pool else map(_run_cell, todo)
            for s, d, j, slow, counts in results:
                (table.slow.setdefault((s, d), {}) if slow else table.cells[(s, d)])[j] = \
                    Cell(table.phi(j), counts)
                done += 1
                table.simulations += sum(counts.values())
                if progress:
                    progress(done, total)
            todo = [(s, d, j, table.phi(j), False) for (s, d), cells in sorted(table.cells.items())
                    for j in _to_refine(cells)]
            if not todo and not slow_done:
                todo, slow_done = _slow_tasks(table), True
    finally:
        if pool is not None:
            pool.shutdown()
    return table


# ------------------------------------------------------------------ cache

def cache_dir() -> str:
    base = os.environ.get("PLANCC_CACHE_DIR")
    if base:
        return base
    xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(xdg, "plancc")


def cache_key(geom, rig: Rig, rests: Iterable[State], unc: Uncertainty) -> str:
    """Fingerprint of everything the table depends on."""
    try:
        import pymunk
        engine = f"pymunk {pymunk.version}"
    except ImportError:  # pragma: no cover - the simulator needs it anyway
        engine = "none"
    from plancc import sim

    text = json.dumps({
        "format": FORMAT, "part_rig": canonical_description(geom, rig),
        "rests": [[s.edge, s.palm] for s in sorted(rests)], "uncertainty": unc.as_json(),
        "engine": engine, "sim": getattr(sim, "MODEL_VERSION", 0),
    }, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def cache_path(geom, rig: Rig, rests, unc: Uncertainty) -> str:
    return os.path.join(cache_dir(), f"calib-{cache_key(geom, rig, sorted(rests), unc)}.json")


def cached_table(geom, rig: Rig, rests, unc: Uncertainty, *, jobs: int | None = None,
                 progress: Progress | None = None, use_cache: bool = True,
                 simulate: Callable | None = None) -> tuple[CalibrationTable, bool]:
    """(table, from_cache): the cached table for these inputs, else build and
    store it (`cache_path` names the file). A table with a slower speed
    starts from the cached one without it, when there is one.

    A cache file that cannot be read is rebuilt (and overwritten), never trusted.
    """
    rests = sorted(rests)
    path = cache_path(geom, rig, rests, unc)
    if use_cache and os.path.exists(path):
        try:
            with open(path, encoding="utf-8") as f:
                return CalibrationTable.from_json(json.load(f)), True
        except (OSError, ValueError, KeyError, TypeError) as exc:
            sys.stderr.write(f"plancc: {path}: unreadable calibration cache ({exc}); rebuilding\n")
    base = None
    if use_cache and unc.slow_omega:
        # the same calibration without the slower speed, if cached, is the first pass of this one
        base_path = cache_path(geom, rig, rests, replace(unc, slow_omega=0.0))
        try:
            with open(base_path, encoding="utf-8") as f:
                base = CalibrationTable.from_json(json.load(f))
        except (OSError, ValueError, KeyError, TypeError):
            base = None
    table = build_table(geom, rig, rests, unc, simulate=simulate, jobs=jobs, progress=progress, base=base)
    if use_cache:
        try:
            os.makedirs(os.path.dirname(path), exist_ok=True)
            tmp = f"{path}.{os.getpid()}.tmp"
            with open(tmp, "w", encoding="utf-8") as f:
                json.dump(table.as_json(), f)
            os.replace(tmp, path)
        except OSError as exc:
            sys.stderr.write(f"plancc: {path}: cannot store the calibration ({exc}); continuing\n")
    return table, False


# ------------------------------------------------------------------ motions

class CalibratedTransition(NamedTuple):
    """A run of openings with one calibrated outcome set for one state (the
    fields plancc.plan.replay.propagate reads of a plancc.mechanics.transitions.Transition)."""

    start: State
    direction: str
    phi_lo: float
    phi_hi: float
    to: frozenset


class CalibratedAnalysis:
    """The expected outcomes of a calibration table in the shape plancc.plan.replay
    propagates (`.transitions`, and `transitions_at(omega)` for a tilt at a
    given palm speed): what `plancc verify --calibration` compares a
    calibrated plan's trials with."""

    def __init__(self, table: "CalibrationTable", rests: Iterable[State]):
        self.slow_omega = table.uncertainty.slow_omega if table.slow else 0.0
        self.transitions, self.slow_transitions = [], []
        for m in calibrated_motions(table, rests):
            runs = self.transitions if m.omega is None else self.slow_transitions
            for s, outs in m.action.items():
                t = runs[-1] if runs else None
                if t is not None and t.start == s and t.direction == m.direction \
                        and t.to == outs and abs(t.phi_hi - m.phi_lo) < 1e-12:
                    runs[-1] = t._replace(phi_hi=m.phi_hi)
                else:
                    runs.append(CalibratedTransition(s, m.direction, m.phi_lo, m.phi_hi, outs))

    def transitions_at(self, omega: float) -> list:
        """The runs that hold for a tilt at palm speed omega: the slower
        speed's at or below it (to the plan file's 1e-3 rad/s), else the
        calibration speed's."""
        if self.slow_omega and omega <= self.slow_omega + 0.5e-3 + 1e-9:
            return self.slow_transitions
        return self.transitions


def load_table(path) -> "CalibrationTable":
    """A calibration table from a cache file; ValueError naming the problem."""
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except OSError as exc:
        raise ValueError(f"cannot read: {exc.strerror or exc}") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"not JSON: {exc.msg} at line {exc.lineno}") from None
    try:
        return CalibrationTable.from_json(doc)
    except (KeyError, TypeError, AttributeError) as exc:
        raise ValueError(f"not a calibration table ({exc!r})") from None

def calibrated_motions(table: CalibrationTable, rests: Iterable[State]) -> list[Motion]:
    """Motions for plancc.planning.search.SetSearch: per direction, the grid point j
    stands for openings (phi_j - step/2, phi_j + step/2); consecutive points
    with the same action on every state are one motion. A state missing from a
    motion's action cannot make it (a failure was seen there). With a slower
    speed in the table, its motions follow (Motion.omega = that speed), from
    `CalibrationTable.slow_cells_along`."""
    rests = sorted(rests)
    motions = []
    speeds = [(None, table.cells_along)]
    if table.slow:
        speeds.append((table.uncertainty.slow_omega, table.slow_cells_along))
    for omega, along_of in speeds:
        for d in (CW, CCW):
            states = [s for s in rests if tilt_direction_from(s.palm) == d and (s, d) in table.cells]
            if not states:
                continue
            along = {s: [None if c is None else c.action() for c in along_of(s, d)] for s in states}
            prev = None
            start_j = 0
            for j in range(table.count + 1):
                act = None
                if j < table.count:
                    act = {s: along[s][j] for s in states if along[s][j] is not None}
                if j == table.count or act != prev:
                    if prev:
                        lo = max(table.phi(start_j) - table.step / 2, table.phi_lo)
                        hi = min(table.phi(j - 1) + table.step / 2, math.pi)
                        motions.append(Motion(d, lo, hi, prev, omega))
                    prev, start_j = act, j
    return motions
