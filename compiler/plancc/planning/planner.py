"""From an analysis to a plan: goals and starts, the plan search, openings,
speed limits and the (phi, beta) trajectory (thesis chapters 3, 5, 6;
docs/planning.md).

Two planning models:
- "thesis": the thesis' purely geometric model (Lemma 9 once, the thesis'
  friction rule, the complete Theorem-16 motion set, phi in the middle of
  each run of equivalent openings). It reproduces the thesis' counts.
- "robust" (default): the quasistatic transition model, openings chosen
  away from friction-shifted breakpoints and below the hinge-notch limit,
  and tilts whose impact-energy bound has no solution avoided
  (docs/planning.md says why each choice).
- "calibrated": the transitions measured in the simulated rig over the
  declared uncertainty (plancc.calibration.core, docs/calibration.md); phi in the
  middle of each run of openings that act the same, certain or not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from plancc.mechanics.analysis import Analysis, analyze
from plancc.calibration.core import release_phi
from plancc.mechanics.friction import FrictionRule, thesis_friction_rule
from plancc.model.geometry import PartGeometry, mirror_edge, resting_frame
from plancc.planning.search import NARROW_DEG, SetSearch, Step, Window, middle_opening, start_palm
from plancc.formats.planfile import Plan, Step as PlanStep, fingerprint
from plancc.mechanics.regions import ShadowCache, beta_max
from plancc.mechanics.tilting import Tilter
from plancc.model.rig import Rig
from plancc.mechanics.speed import impact_cos_alpha, impact_speed_limit, point_mass_tilt
from plancc.mechanics.stability import edge_support
from plancc.model.states import CW, LEFT, RIGHT, State
from plancc.model.symmetry import rotational_symmetries
from plancc.plan.trajectory import duration
from plancc.mechanics.transitions import Motion, theorem16_motions

MODEL_TRANSITIONS = {"robust": "quasistatic", "thesis": "lemma9", "calibrated": "quasistatic"}
MAX_PLAN_MOTIONS = 25  # a plan of 25 motions needs at most 51 steps of 52
# a calibrated plan has a release, a squeeze and a tilt per motion (3n steps)
MAX_PLAN_MOTIONS_CALIBRATED = 17


@dataclass(frozen=True)
class PlanOptions:
    """Planning choices (docs/planning.md). Angles in radians."""

    model: str = "robust"
    friction_shift_deg: float = 6.0   # friction holds the part past a breakpoint
    friction_shift_narrow_deg: float = 9.0  # ... more in narrow cones
    narrow_cone: float = math.radians(60.0)
    phi_max: float = math.radians(130.0)   # above, the part slides into the hinge notch
    accel: float = 1.0                # palm acceleration of the motion profile (rad/s^2)
    dwell_tilt: float = 0.5           # settling time after a tilt (s)
    dwell_squeeze: float = 0.1
    min_speed: float = 0.05           # slowest palm speed a plan may ask for (rad/s)
    modulo_symmetry: bool = False
    settle: float = 0.0               # homing plans: hold the loading pose this long first (s)

    @staticmethod
    def thesis() -> "PlanOptions":
        return PlanOptions(model="thesis", friction_shift_deg=0.0, friction_shift_narrow_deg=0.0,
                           phi_max=math.pi)


@dataclass
class StepInfo:
    """What the planner knows about one motion of a plan."""

    window: Window
    before: frozenset
    after: frozenset
    omega: float
    omega_impact: float
    omega_centrifugal: float


@dataclass
class GoalResult:
    goal: State
    goal_set: frozenset
    start: frozenset
    reachable: bool
    reason: str = ""
    steps: list = field(default_factory=list)
    plan: Plan | None = None
    modulo_symmetry: bool = False

    @property
    def margin_min_deg(self) -> float:
        return min((s.window.margin_deg for s in self.steps), default=0.0)

    @property
    def cycle_time(self) -> float:
        return duration(self.plan) if self.plan is not None else 0.0


# --- openings ----------------------------------------------------------------

def robust_chooser(opts: PlanOptions, rig_phi_lo: float):
    """Pick phi in the middle of (lo + shift, min(hi, phi_max)); the margin is
    half that window, in degrees. The shift applies to a lower end that is a
    breakpoint: friction holds the part on its edge up to 6 deg (9 deg in
    narrow cones) past it (docs/mechanics.md of the shared notes)."""

    def choose(lo: float, hi: float, lo_is_breakpoint: bool):
        shift = 0.0
        if lo_is_breakpoint:
            shift = opts.friction_shift_narrow_deg if lo < opts.narrow_cone else opts.friction_shift_deg
        a = lo + math.radians(shift)
        b = min(hi, opts.phi_max)
        if b - a <= 1e-9:
            return None
        return 0.5 * (a + b), math.degrees(0.5 * (b - a))

    return choose


# --- speed limits (chapter 6) ---------------------------------------------------

def impact_cos_alpha_of(geom: PartGeometry, state: State) -> float:
    """cos alpha of the impact that lands the part on the edge of `state`: it
    pivots on one end of the edge while the other strikes the palm; the
    smaller of the two choices (the one that keeps more energy)."""
    n = geom.n
    rr = resting_frame(geom.hull, geom.cg, state.edge)
    pa, pb = rr[state.edge], rr[(state.edge + 1) % n]
    up = np.array([0.0, 1.0])
    return min(impact_cos_alpha(np.zeros(2), pa, pb, up, geom.rho),
               impact_cos_alpha(np.zeros(2), pb, pa, up, geom.rho))


def tilt_impact_limit(tilter: Tilter, state: State, phi: float, e: float, g: float) -> float:
    """Impact-energy bound (generalised eq. 6.11) of the tilt from `state` at
    phi; 0.0 when no palm speed is safe.

    For each fall on the way, the energy when stability is lost is the
    potential there plus what the palm gave the part, (r^2 + rho^2) w^2 / 2;
    after the first impact at the rest pose it keeps pK of its kinetic
    energy, and it must stay below the potential barrier out of the rest pose
    in the direction it was turning (all at the cone pose where it fell).
    A fall whose overshoot would not change where the tilt ends (the part
    rolls on to a pose the rest of the tilt brings it to anyway) does not
    limit the speed; one whose overshoot changes the outcome and has no
    positive bound makes the tilt unsafe.
    """
    geom = tilter.geom
    result = tilter.outcome(state, phi)
    limit = math.inf
    for i, fall in enumerate(result.falls):
        e_from, e_to, barrier, r2 = tilter.well(fall, phi)
        ca = impact_cos_alpha_of(geom, fall.to)
        w = impact_speed_limit(ca, e, e_from, e_to, barrier, r2, geom.rho ** 2, g)
        if w >= limit:
            continue
        try:
            alt = tilter.outcome(state, phi, overshoot=i)
        except ArithmeticError:
            alt = None
        if alt is not None and alt.state == result.state and alt.sliding == result.sliding:
            continue  # overshooting this fall is harmless
        limit = w
    return limit


@dataclass(frozen=True)
class TiltGeometry:
    q0: float  # CG distance from the hinge along the resting palm before the tilt


def tilt_geometry(geom: PartGeometry, shadows: ShadowCache, state: State, phi: float) -> TiltGeometry:
    """Where the part sits on its palm before a tilt: touching the other palm."""
    if state.palm == LEFT:
        g, edge = geom, state.edge
    else:
        g, edge = shadows.mirror, mirror_edge(geom.n, state.edge)
    r = resting_frame(g.hull, g.cg, edge)
    h = edge_support(g).h[edge]
    nrm = np.array([math.sin(phi), math.cos(phi)])
    k = int(np.argmax(r @ nrm))
    # the hinge: where the resting palm (y = -h) meets the far palm (p . n = r_k . n)
    return TiltGeometry(q0=(float(r[k] @ nrm) + h * math.cos(phi)) / math.sin(phi))


def centrifugal_limit(tg: TiltGeometry, geom: PartGeometry, phi: float, rig: Rig,
                      mu: float, e: float, min_speed: float, _cache: dict | None = None) -> float:
    """Largest palm speed (from rig.omega_max down in 15 % steps) at which the
    part, as a point mass carried through the tilt (eq. 6.23), stays on palms
    of the rig's length with its whole size; min_speed if none does."""
    key = (round(phi, 6), round(tg.q0, 6), round(mu, 6), round(e, 6))
    if _cache is not None and key in _cache:
        return _cache[key]
    room = rig.palm_length - geom.size
    w = rig.omega_max
    out = min_speed
    while w >= min_speed:
        res = point_mass_tilt(phi, -w, max(tg.q0, 0.0), mu, e, rig.gravity, wait=1.0, dt=1e-3)
        if res.max_out_first <= room and res.max_out_second <= room:
            out = w
            break
        w *= 0.85
    if _cache is not None:
        _cache[key] = out
    return out


# --- the planner ---------------------------------------------------------------

class Planner:
    """Plans for one part in one rig under one friction bound."""

    def __init__(self, geom: PartGeometry, rig: Rig, mu_max: float, restitution: float,
                 opts: PlanOptions | None = None, rule: FrictionRule | None = None,
                 _share: "Planner | None" = None, calibration=None):
        self.geom = geom
        self.rig = rig
        self.mu_max = mu_max
        self.e = restitution
        self.opts = opts or PlanOptions()
        if (self.opts.model == "calibrated") != (calibration is not None):
            raise ValueError("the calibrated model needs a calibration table, and only it uses one")
        self.calibration = calibration
        self.rule = rule or thesis_friction_rule(geom, mu_max)
        # a planner for the same part and rig shares its tilt caches (they do not
        # depend on friction or on the planning options)
        self.tilter = Tilter(geom) if _share is None else _share.tilter
        self.shadows = self.tilter.shadows
        self._cf_cache: dict = {} if _share is None else _share._cf_cache
        self._tg_cache: dict = {} if _share is None or _share.e != restitution else _share._tg_cache
        self.analysis: Analysis = analyze(geom, rig, mu_max, self.rule,
                                          model=MODEL_TRANSITIONS[self.opts.model], tilter=self.tilter)
        self.rests = self.analysis.rest_states
        self.motions = self._motions()
        lo, _ = rig.tilt_phi_range()
        choose = middle_opening if self.opts.model in ("thesis", "calibrated") else robust_chooser(self.opts, lo)
        # the calibrated margins are counted in grid steps of the calibration:
        # fewer narrow windows first (docs/calibration.md)
        narrow = NARROW_DEG if self.opts.model == "calibrated" else ()
        self.search = SetSearch(self.rests, self.motions, choose, lo, narrow)

    # the frictionless destination of each state in each Theorem-16 interval
    def _destinations(self, direction: str, phi: float) -> dict:
        out = {}
        for t in self.analysis.transitions:
            if t.direction == direction and t.phi_lo < phi < t.phi_hi:
                out[t.start] = t.to_frictionless
        return out

    def _motions(self) -> list[Motion]:
        if self.opts.model == "calibrated":
            from plancc.calibration.core import calibrated_motions

            return calibrated_motions(self.calibration, self.rests)
        motions = theorem16_motions(self.analysis.transitions, self.rig)
        if self.opts.model == "thesis":
            return motions
        # robust: a tilt that may tumble the part past its target whatever the
        # speed is not a motion this state can make
        kept = []
        for m in motions:
            action = {s: to for s, to in m.action.items() if self.impact(s, m.phi_mid) > 0.0}
            if action:
                kept.append(Motion(m.direction, m.phi_lo, m.phi_hi, action))
        return kept

    def impact(self, s: State, phi: float) -> float:
        """Impact-energy speed limit of the tilt from s at phi (0: unsafe)."""
        key = (s, round(phi, 9))
        if key not in self._tg_cache:
            self._tg_cache[key] = tilt_impact_limit(self.tilter, s, phi, self.e, self.rig.gravity)
        return self._tg_cache[key]

    def unsafe_transitions(self) -> list[tuple[State, str, float, float, State]]:
        """Tilts (state, direction, phi_lo, phi_hi, destination) whose impact
        bound has no positive solution at the middle of their interval."""
        out = []
        for m in theorem16_motions(self.analysis.transitions, self.rig):
            dests = self._destinations(m.direction, m.phi_mid)
            for s in m.action:
                if self.impact(s, m.phi_mid) <= 0.0:
                    out.append((s, m.direction, m.phi_lo, m.phi_hi, dests[s]))
        return out

    def orbit(self, goal: State) -> frozenset:
        n = self.geom.n
        return frozenset(State((goal.edge + k) % n, goal.palm)
                         for k in rotational_symmetries(self.geom))

    @property
    def max_motions(self) -> int:
        """The most motions a plan of this model fits in a plan file."""
        return MAX_PLAN_MOTIONS_CALIBRATED if self.opts.model == "calibrated" else MAX_PLAN_MOTIONS

    def plan(self, goal: State, start: State | None = None) -> GoalResult:
        """A plan from `start` (None: any rest state, as after a drop) to `goal`."""
        starts = frozenset(self.rests) if start is None else frozenset([start])
        goal_set = self.orbit(goal) if self.opts.modulo_symmetry else frozenset([goal])
        res = GoalResult(goal, goal_set, starts, False, modulo_symmetry=self.opts.modulo_symmetry)
        if goal not in self.rests:
            res.reason = "not a rest state: the part cannot stay on that edge"
            return res
        steps = self.search.search(starts, goal_set, max_motions=self.max_motions)
        if steps is None or len(steps) > self.max_motions:
            res.reason = self.explain(goal, start, steps)
            return res
        res.reachable = True
        res.steps = [self._step_info(s) for s in steps]
        res.plan = self._build_plan(res, start)
        return res

    def _step_info(self, st: Step) -> StepInfo:
        w = st.window
        sp = start_palm(w.direction)
        omega_i, omega_c = self.rig.omega_max, self.rig.omega_max
        for s in st.before:
            if s.palm != sp:
                continue
            omega_i = min(omega_i, self.impact(s, w.phi))
            tg = tilt_geometry(self.geom, self.shadows, s, w.phi)
            omega_c = min(omega_c, centrifugal_limit(tg, self.geom, w.phi, self.rig, self.mu_max,
                                                     self.e, self.opts.min_speed, self._cf_cache))
        top = self.rig.omega_max
        if self.calibration is not None:
            # the calibration saw what this tilt does at its own speed: not faster,
            # and an impact bound of 0 ("unsafe") is overruled by what it saw
            top = min(top, self.calibration.uncertainty.omega)
            if w.omega is not None:   # a window of the slower calibrated speed
                top = min(top, w.omega)
            if omega_i <= 0.0:
                omega_i = top
        omega = max(self.opts.min_speed, min(top, omega_i, omega_c))
        return StepInfo(w, st.before, st.after, omega, omega_i, omega_c)

    def _build_plan(self, res: GoalResult, start: State | None) -> Plan:
        """The (phi, beta) waypoints: loading pose, then per motion a fixed-theta
        squeeze to its opening (the resting palm held horizontal) and the tilt."""
        if not res.steps:  # already there: hold the start palm level
            phi = 0.5 * math.pi
            bm = beta_max(phi) if res.goal.palm == LEFT else -beta_max(phi)
            return Plan(steps=(PlanStep("MOVE", phi, bm, self.rig.omega_max, 0.0),), load_phi=phi,
                        load_beta=bm, accel=self.opts.accel, start=start, goal=res.goal,
                        edge_count=self.geom.n, mu_max=self.mu_max, restitution=self.e,
                        fingerprint=fingerprint(self.geom, self.rig), margin_min_deg=0.0,
                        thesis_model=self.opts.model == "thesis",
                        sliding_transfer=self.rig.sliding_transfer)
        first = res.steps[0].window
        if start is None:
            load = (first.phi, 0.0)  # a symmetric V at the first opening: drop the part in
        else:
            bm = beta_max(first.phi)
            load = (first.phi, bm if start.palm == LEFT else -bm)
        out: list[PlanStep] = []
        if start is None and self.opts.settle > 0:
            # let a part dropped into the loading V slide down to the hinge first
            out.append(PlanStep("MOVE", load[0], load[1], self.rig.omega_max, self.opts.settle))
        # the calibrated model's trials end with a release and start from a
        # cone squeeze_deg wider (plancc.calibration.core.trial_plan): so does the plan
        release = self.opts.model == "calibrated"
        sq = self.calibration.uncertainty.squeeze_deg if release else 0.0

        def squeeze(palm, phi, dwell):
            bm = beta_max(phi)
            out.append(PlanStep("SQUEEZE_HOLD_LEFT" if palm == LEFT else "SQUEEZE_HOLD_RIGHT", phi,
                                bm if palm == LEFT else -bm, self.rig.omega_max, dwell))

        phi_prev = first.phi
        for i, info in enumerate(res.steps):
            w = info.window
            on = start_palm(w.direction)
            if i > 0 and release:
                # open (the release of the last tilt) to squeeze_deg above both
                # openings, then squeeze to this one
                top = release_phi(max(phi_prev, w.phi), sq)
                squeeze(on, top, self.opts.dwell_tilt)
                if top - w.phi > 1e-9:
                    squeeze(on, w.phi, self.opts.dwell_squeeze)
            elif i > 0 and abs(w.phi - phi_prev) > 1e-9:
                squeeze(on, w.phi, self.opts.dwell_squeeze)
            bm = beta_max(w.phi)
            kind = "TILT_CW" if w.direction == CW else "TILT_CCW"
            out.append(PlanStep(kind, w.phi, -bm if w.direction == CW else bm, info.omega,
                                self.opts.dwell_tilt))
            phi_prev = w.phi
        if release:
            last = res.steps[-1].window.direction
            squeeze(RIGHT if last == CW else LEFT, release_phi(phi_prev, sq), self.opts.dwell_tilt)
        return Plan(steps=tuple(out), load_phi=load[0], load_beta=load[1], accel=self.opts.accel,
                    start=start, goal=res.goal, edge_count=self.geom.n, mu_max=self.mu_max,
                    restitution=self.e, fingerprint=fingerprint(self.geom, self.rig),
                    margin_min_deg=res.margin_min_deg, thesis_model=self.opts.model == "thesis",
                    sliding_transfer=self.rig.sliding_transfer)

    # --- why not --------------------------------------------------------------
    def _variant(self, key) -> "Planner":
        """The same planner with one thing relaxed (built once): "frictionless"
        (mu_max 0), "thesis" (the thesis' model), or a state whose friction
        branching is switched off."""
        cache = self.__dict__.setdefault("_variants", {})
        if key not in cache:
            if key == "frictionless":
                cache[key] = Planner(self.geom, self.rig, 0.0, self.e, self.opts, _share=self,
                                     calibration=self.calibration)
            elif key == "thesis":
                cache[key] = Planner(self.geom, self.rig, self.mu_max, self.e,
                                     replace(PlanOptions.thesis(), modulo_symmetry=self.opts.modulo_symmetry),
                                     _share=self)
            else:
                base = self.rule

                def rule(x, s=key, base=base):
                    return frozenset([x]) if x == s else base(x)

                cache[key] = Planner(self.geom, self.rig, self.mu_max, self.e, self.opts, rule, _share=self,
                                     calibration=self.calibration)
        return cache[key]

    def explain(self, goal: State, start: State | None, steps) -> str:
        names = self.geom.edge_names
        starts = frozenset(self.rests) if start is None else frozenset([start])
        if steps is not None:
            return (f"the shortest plan at the best margin needs {len(steps)} motions, more than "
                    f"a plan file holds ({self.max_motions} in this model)")
        orbit = self.orbit(goal)
        # what counts as reaching the goal: with --modulo-symmetry, its orbit
        target = orbit if self.opts.modulo_symmetry else frozenset([goal])
        if len(orbit) > 1 and not self.opts.modulo_symmetry:
            if self.search.search(starts, orbit) is not None:
                others = ", ".join(s.label(names) for s in sorted(orbit) if s != goal)
                return (f"symmetry: the part looks the same turned by {360 // len(orbit)} deg, so "
                        f"{goal.label(names)} cannot be told from {others}; it can be oriented only "
                        f"modulo its rotation group (--modulo-symmetry gives that plan)")
            return (f"symmetry: the part looks the same turned by {360 // len(orbit)} deg, and even "
                    f"modulo its rotation group no plan reaches the goal")
        if self.opts.model == "calibrated":
            thesis = self._variant("thesis").search.search(starts, target) is not None
            flag = " --modulo-symmetry" if self.opts.modulo_symmetry else ""
            return ("no plan on the calibrated transitions: in the simulated rig no sequence of "
                    "tilts brings every start state there over the declared uncertainty "
                    f"({100 * self.calibration.certain_share():.0f} % of the calibrated openings are "
                    "certain); the thesis' model " + (f"has a plan (--model thesis{flag})" if thesis else
                                                       "has none either"))
        if len(self.rule(goal)) > 1:
            rolls = ", ".join(s.label(names) for s in sorted(self.rule(goal)) if s != goal)
            return (f"friction: the goal itself is frictionally unstable at mu_max {self.mu_max:g} "
                    f"(an arrival may roll on to {rolls})")
        unstable = [s for s in self.rests if len(self.rule(s)) > 1]
        if unstable:
            if self._variant("frictionless").search.search(starts, target) is not None:
                blockers = [s for s in unstable
                            if self._variant(s).search.search(starts, target) is not None]
                who = blockers or unstable
                return ("friction bound too high: at mu_max {:g} the frictionally unstable states {} "
                        "may roll on arrival; with frictionless contacts a plan exists".format(
                            self.mu_max, ", ".join(s.label(names) for s in who)))
        if self.opts.model != "thesis":
            if self._variant("thesis").search.search(starts, target) is not None:
                return ("only in the thesis' geometric model (--model thesis): here the openings it "
                        "needs are too close to a breakpoint after the friction shift, above the "
                        "phi limit, or make tilts the impact bound calls unsafe")
        if start is not None:
            return f"not reachable from {start.label(names)}: no sequence of tilts leads there"
        return ("not orientable from an unknown start: no sequence of tilts brings every start "
                "state to the goal")


def deepest_well(geom: PartGeometry, states) -> State:
    """The state whose edge is hardest to tip off: the largest min over its two
    ends of (CG-to-vertex distance - h) (the default goal)."""
    sup = edge_support(geom)
    n = geom.n

    def depth(s: State) -> float:
        a, b = geom.hull[s.edge], geom.hull[(s.edge + 1) % n]
        return min(np.hypot(*(a - geom.cg)), np.hypot(*(b - geom.cg))) - sup.h[s.edge]

    return max(sorted(states), key=depth)
