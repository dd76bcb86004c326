"""The planning models, one class each behind one interface (docs/planning.md).

The planner asks its model, never tests its name:
- `ThesisModel` ("thesis"): the thesis' purely geometric model (Lemma 9
  once, the thesis' friction rule, the complete Theorem-16 motion set, phi
  in the middle of each run of equivalent openings). It reproduces the
  thesis' counts.
- `RobustModel` ("robust"): the quasistatic transition model, openings
  chosen away from friction-shifted breakpoints and below the hinge-notch
  limit, and tilts whose impact-energy bound has no solution left out.
- `CalibratedModel` ("calibrated", the CLI's default): the transitions
  measured in the simulated rig over the declared uncertainty
  (plancc.calibration, docs/calibration.md); phi in the middle of each run
  of openings that act the same, certain or not; each tilt followed by a
  release, as in the calibration's trials.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from plancc.calibration.motions import calibrated_motions
from plancc.calibration.trials import SQUEEZE_DWELL
from plancc.formats.planfile import MAX_STEPS
from plancc.formats.planmeta import PlanUncertainty
from plancc.mechanics.transitions import Motion, theorem16_motions
from plancc.planning import diagnosis
from plancc.plan.trajectory import profile_time
from plancc.planning.search import NARROW_DEG, Window, WindowCost, middle_opening

# a plan of n motions has a tilt and a squeeze per motion but the first, and
# a settle at the loading pose: at most 2n steps of the file's 48 (v2)
MAX_PLAN_MOTIONS = MAX_STEPS // 2                 # 24
# a calibrated plan has a release, a squeeze and a tilt per motion (3n steps)
MAX_PLAN_MOTIONS_CALIBRATED = MAX_STEPS // 3      # 16


class Profile(NamedTuple):
    """How a model's plan moves (plancc.planning.build): the palm
    acceleration (rad/s^2), the squeezes' top speed (rad/s), the dwell after
    a tilt and a release, and after a squeeze (s)."""

    accel: float
    squeeze_omega: float
    dwell_tilt: float
    dwell_squeeze: float


def robust_chooser(opts, rig_phi_lo: float):
    """Pick phi in the middle of (lo + shift, min(hi, phi_max)); the margin is
    half that window, in degrees. The shift applies to a lower end that is a
    breakpoint: friction holds the part on its edge up to 6 deg (9 deg in
    narrow cones) past it (docs/mechanics.md)."""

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


class PlanningModel:
    """What a planning model decides; the defaults are the geometric models'."""

    name = ""
    transitions = "quasistatic"   # the analysis' transition model (plancc.mechanics.transitions)
    thesis_model = False          # the plan file's THESIS_MODEL flag
    uses_calibration = False      # needs a calibration table, and only such a model takes one
    narrow_deg: tuple = ()        # margins under which a window counts as narrow (SetSearch)
    max_motions = MAX_PLAN_MOTIONS  # the most motions a plan of this model fits in a plan file
    releases = False              # each tilt is followed by a release (plancc.planning.build)

    def chooser(self, opts, rig_phi_lo: float):
        """The opening chooser of the set search (plancc.planning.search.OpeningChooser)."""
        return middle_opening

    def motions(self, planner) -> list[Motion]:
        return theorem16_motions(planner.analysis.transitions, planner.rig)

    def speed_cap(self, planner, window: Window, omega_impact: float) -> tuple[float, float]:
        """(top speed of the step, its impact bound as the plan takes it)."""
        return planner.rig.omega_max, omega_impact

    def motion_profile(self, planner) -> "Profile":
        """The acceleration, squeeze speed and dwells of the model's plans."""
        o = planner.opts
        return Profile(o.accel, planner.rig.omega_max, o.dwell_tilt, o.dwell_squeeze)

    def window_cost(self, planner) -> WindowCost | None:
        """What the search sums to rank plans of equal robustness, or None:
        the geometric models count motions (the thesis' criterion)."""
        return None

    def plan_uncertainty(self, planner) -> PlanUncertainty:
        """What the plan file records the plan was made for: a geometric
        model holds for any friction up to mu_max, the restitution of its
        speed limits, and servos without error."""
        return PlanUncertainty((0.0, planner.mu_max), (planner.e, planner.e), (0.0, 0.0))

    def no_plan_reason(self, planner, goal, start, starts, target) -> str:
        """Why no plan reaches `target` (after the file-length and symmetry checks)."""
        return diagnosis.geometric_reason(planner, goal, start, starts, target)


class ThesisModel(PlanningModel):
    name = "thesis"
    transitions = "lemma9"
    thesis_model = True


class RobustModel(PlanningModel):
    name = "robust"

    def chooser(self, opts, rig_phi_lo: float):
        return robust_chooser(opts, rig_phi_lo)

    def motions(self, planner) -> list[Motion]:
        # a tilt that may tumble the part past its target whatever the speed
        # is not a motion this state can make
        kept = []
        for m in super().motions(planner):
            action = {s: to for s, to in m.action.items() if planner.impact(s, m.phi_mid) > 0.0}
            if action:
                kept.append(Motion(m.direction, m.phi_lo, m.phi_hi, action))
        return kept

    def no_plan_reason(self, planner, goal, start, starts, target) -> str:
        return (diagnosis.friction_reason(planner, goal, starts, target)
                or diagnosis.thesis_only_reason(planner, starts, target)
                or diagnosis.reach_reason(planner, start))


class CalibratedModel(PlanningModel):
    name = "calibrated"
    uses_calibration = True
    # the calibrated margins are counted in grid steps of the calibration:
    # fewer narrow windows first (docs/calibration.md)
    narrow_deg = NARROW_DEG
    max_motions = MAX_PLAN_MOTIONS_CALIBRATED
    # the trials end with a release and start from a cone squeeze_deg wider
    # (plancc.calibration.trials.trial_plan): so does the plan
    releases = True

    def motions(self, planner) -> list[Motion]:
        return calibrated_motions(planner.calibration, planner.rests)

    def speed_cap(self, planner, window: Window, omega_impact: float) -> tuple[float, float]:
        # the calibration saw what this tilt does at its own speed: not faster,
        # and an impact bound of 0 ("unsafe") is overruled by what it saw
        top = min(planner.rig.omega_max, planner.calibration.uncertainty.omega)
        if window.omega is not None:   # a window of the slower calibrated speed
            top = min(top, window.omega)
        if omega_impact <= 0.0:
            omega_impact = top
        return top, omega_impact

    def motion_profile(self, planner) -> "Profile":
        # what the calibration's trials did (plancc.calibration.trials.trial_plan)
        u = planner.calibration.uncertainty
        return Profile(u.accel, min(planner.rig.omega_max, u.squeeze_speed), u.dwell, SQUEEZE_DWELL)

    def window_cost(self, planner) -> WindowCost:
        """The estimated time of a window's motion: the tilt at its speed
        (the palms travel pi - phi), the release and the squeeze back
        (squeeze_deg each, at the calibration's squeeze speed) and the dwells
        (plancc.planning.build). The squeeze between two openings that differ
        by more than squeeze_deg takes longer; the search does not know the
        previous opening, the plan's cycle time (GoalResult.cycle_time) does."""
        u = planner.calibration.uncertainty
        prof = self.motion_profile(planner)
        top = min(planner.rig.omega_max, u.omega)
        squeeze = 2.0 * profile_time(math.radians(u.squeeze_deg), prof.squeeze_omega, prof.accel)[0]
        fixed = squeeze + 2.0 * prof.dwell_tilt + prof.dwell_squeeze

        def cost(w: Window) -> float:
            omega = top if w.omega is None else min(top, w.omega)
            return profile_time(math.pi - w.phi, omega, prof.accel)[0] + fixed

        return cost

    def plan_uncertainty(self, planner) -> PlanUncertainty:
        """The calibration's uncertainty: what its trials sampled."""
        u = planner.calibration.uncertainty
        return PlanUncertainty(u.mu, u.restitution, (u.calib_error_deg, u.calib_error_deg))

    def no_plan_reason(self, planner, goal, start, starts, target) -> str:
        return diagnosis.calibrated_reason(planner, starts, target)


MODELS = {m.name: m for m in (ThesisModel(), RobustModel(), CalibratedModel())}


def model_named(name: str) -> PlanningModel:
    try:
        return MODELS[name]
    except KeyError:
        raise ValueError(f"unknown planning model {name!r} (one of {', '.join(MODELS)})") from None
