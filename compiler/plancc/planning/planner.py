"""From an analysis to a plan: goals and starts, the plan search, openings,
speed limits and the (phi, beta) trajectory (thesis chapters 3, 5, 6;
docs/planning.md). What differs between the planning models (thesis,
robust, calibrated) is asked of the model object (plancc.planning.models).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from plancc.formats.planfile import MAX_STEPS, Plan
from plancc.mechanics.analysis import Analysis, analyze
from plancc.mechanics.friction import FrictionRule, thesis_friction_rule
from plancc.mechanics.speed import centrifugal_limit, tilt_geometry, tilt_impact_limit
from plancc.mechanics.stability import edge_support
from plancc.mechanics.tilting import Tilter
from plancc.mechanics.transitions import theorem16_motions
from plancc.model.geometry import PartGeometry
from plancc.model.rig import Rig
from plancc.model.states import State
from plancc.model.symmetry import rotational_symmetries
from plancc.plan.trajectory import duration
from plancc.planning import diagnosis
from plancc.planning.build import build_plan
from plancc.planning.models import model_named
from plancc.planning.search import SetSearch, Step, Window, start_palm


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
        self.model = model_named(self.opts.model)
        if self.model.uses_calibration != (calibration is not None):
            raise ValueError("the calibrated model needs a calibration table, and only it uses one")
        self.calibration = calibration
        self.calibration_file: str | None = None   # where the table is cached (plancc.api.make_planner)
        # (direction, phi) of loading V openings a homing plan is not to start at
        # (plancc.certification.marks.loading_avoid)
        self.avoid_first: frozenset = frozenset()
        self.rule = rule or thesis_friction_rule(geom, mu_max)
        # a planner for the same part and rig shares its tilt caches (they do not
        # depend on friction or on the planning options)
        self.tilter = Tilter(geom) if _share is None else _share.tilter
        self.shadows = self.tilter.shadows
        self._cf_cache: dict = {} if _share is None else _share._cf_cache
        self._tg_cache: dict = {} if _share is None or _share.e != restitution else _share._tg_cache
        self._variants: dict = {}
        self.analysis: Analysis = analyze(geom, rig, mu_max, self.rule,
                                          model=self.model.transitions, tilter=self.tilter)
        self.rests = self.analysis.rest_states
        self.motions = self.model.motions(self)
        lo, _ = rig.tilt_phi_range()
        self.search = SetSearch(self.rests, self.motions, self.model.chooser(self.opts, lo), lo,
                                self.model.narrow_deg, self.model.window_cost(self))

    # the frictionless destination of each state in each Theorem-16 interval
    def _destinations(self, direction: str, phi: float) -> dict:
        out = {}
        for t in self.analysis.transitions:
            if t.direction == direction and t.phi_lo < phi < t.phi_hi:
                out[t.start] = t.to_frictionless
        return out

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
        return self.model.max_motions

    def plan(self, goal: State, start: State | None = None) -> GoalResult:
        """A plan from `start` (None: any rest state, as after a drop) to `goal`."""
        starts = frozenset(self.rests) if start is None else frozenset([start])
        goal_set = self.orbit(goal) if self.opts.modulo_symmetry else frozenset([goal])
        res = GoalResult(goal, goal_set, starts, False, modulo_symmetry=self.opts.modulo_symmetry)
        if goal not in self.rests:
            res.reason = "not a rest state: the part cannot stay on that edge"
            return res
        steps = self.search.search(starts, goal_set, max_motions=self.max_motions,
                                   avoid_first=self.avoid_first if start is None else ())
        if steps is None or len(steps) > self.max_motions:
            res.reason = self.explain(goal, start, steps)
            return res
        res.steps = [self._step_info(s) for s in steps]
        res.plan = build_plan(self, res, start)
        if len(res.plan.steps) > MAX_STEPS:   # never with the caps of plancc.planning.models
            res.reason = (f"the plan needs {len(res.plan.steps)} steps, more than a plan file holds "
                          f"({MAX_STEPS})")
            res.steps, res.plan = [], None
            return res
        res.reachable = True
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
        top, omega_i = self.model.speed_cap(self, w, omega_i)
        omega = max(self.opts.min_speed, min(top, omega_i, omega_c))
        return StepInfo(w, st.before, st.after, omega, omega_i, omega_c)

    # --- why not --------------------------------------------------------------
    def variant(self, key) -> "Planner":
        """The same planner with one thing relaxed (built once): "frictionless"
        (mu_max 0), "thesis" (the thesis' model), or a state whose friction
        branching is switched off."""
        cache = self._variants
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
        """Why no plan reaches `goal` (plancc.planning.diagnosis)."""
        return diagnosis.explain(self, goal, start, steps)


def deepest_well(geom: PartGeometry, states) -> State:
    """The state whose edge is hardest to tip off: the largest min over its two
    ends of (CG-to-vertex distance - h) (the default goal)."""
    sup = edge_support(geom)
    n = geom.n

    def depth(s: State) -> float:
        a, b = geom.hull[s.edge], geom.hull[(s.edge + 1) % n]
        return min(np.hypot(*(a - geom.cg)), np.hypot(*(b - geom.cg))) - sup.h[s.edge]

    return max(sorted(states), key=depth)
