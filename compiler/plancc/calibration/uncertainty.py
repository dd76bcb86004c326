"""What the user declares the real machine may do (docs/calibration.md, "Uncertainty")."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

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
    not certain (0: none); squeeze_omega: the palm speed of the squeeze
    before the tilt and of the release after it (0: omega).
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
    squeeze_omega: float = 0.0

    @property
    def squeeze_speed(self) -> float:
        """The palm speed of the squeezes and releases (rad/s)."""
        return self.squeeze_omega or self.omega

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
        if not (self.squeeze_omega == 0 or self.squeeze_omega >= MIN_SLOW_OMEGA):
            return f"the squeeze speed must be 0 (the tilt's) or at least {MIN_SLOW_OMEGA:g} rad/s"
        return None

    def as_json(self) -> dict:
        d = asdict(self)
        d["mu"], d["restitution"] = list(self.mu), list(self.restitution)
        d["start_pos"] = list(self.start_pos)
        if not self.slow_omega:
            del d["slow_omega"]   # so a table without it keeps its cache key
        if not self.squeeze_omega:
            del d["squeeze_omega"]
        return d
