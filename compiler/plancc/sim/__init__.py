"""The simulated two-palm rig: a pymunk (Chipmunk 2D) model of the palms and
the part that runs a sampled trajectory and says where the part ended
(`simulate`), the one classifier of its states (`classify`) and the one
process pool for batches of trials (`pool`). Interface, model, thresholds
and validation: docs/simulation.md.

    from plancc.sim import Physics, Outcome, simulate, tilt_samples, OUTCOME_KINDS
"""

from plancc.sim.model import OUTCOME_KINDS, Drop, Outcome, Physics
from plancc.sim.runner import simulate
from plancc.sim.samples import hold_samples, tilt_samples

__all__ = ["OUTCOME_KINDS", "Drop", "Outcome", "Physics", "simulate", "tilt_samples", "hold_samples"]
