"""The rig: the machine the plan runs on (palms, hinge, servo ranges).

Separate from the part (docs/rig-format.md). Lengths are in the rig's own
`units` and converted to the part's units before use; angles are radians
inside the program.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

# Length units a part or a rig may be given in, as metres.
UNIT_METRES = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254}


@dataclass(frozen=True)
class Rig:
    """A two-palm rig. Defaults are the thesis rig (§3.4, §3.4.1).

    left_range / right_range: palm angle limits from +x (rad), the thesis'
    servo travel (left 30°-180°, right 0°-150°). phi_min: smallest cone
    opening plans may use (the thesis disallowed phi < 0.5 rad). A gap at the
    hinge stops sliding transfers unless `sliding_transfer` is set. gravity:
    effective g (the thesis' tilted air table: about 98 cm/s^2; a vertical
    rig has 981 cm/s^2). omega_max: top palm speed (rad/s).
    """

    units: str = "cm"
    palm_length: float = 30.0
    hinge_gap: float = 0.3
    sliding_transfer: bool = False
    phi_min: float = 0.5
    left_range: tuple[float, float] = (math.radians(30.0), math.radians(180.0))
    right_range: tuple[float, float] = (math.radians(0.0), math.radians(150.0))
    omega_max: float = 0.5
    gravity: float = 98.0

    def in_units(self, units: str) -> "Rig":
        """The same rig with its lengths (and g) expressed in `units`."""
        k = UNIT_METRES[self.units] / UNIT_METRES[units]
        return replace(self, units=units, palm_length=self.palm_length * k,
                       hinge_gap=self.hinge_gap * k, gravity=self.gravity * k)

    def tilt_phi_range(self) -> tuple[float, float]:
        """Cone openings at which a full tilt (one palm horizontal to the other
        horizontal) stays inside the palm ranges and above phi_min.

        A clockwise tilt at opening phi takes psi_L from pi down to phi and
        psi_R from pi - phi down to 0 (Lemma 4); the counterclockwise one the
        reverse. So phi >= left_range[0] and pi - phi <= right_range[1].
        """
        lo = max(self.phi_min, self.left_range[0], math.pi - self.right_range[1])
        return lo, math.pi

    def limits_problem(self) -> str | None:
        """Why these limits cannot work, or None."""
        checks = [
            (self.palm_length > 0, "palm_length must be > 0"),
            (self.hinge_gap >= 0, "hinge_gap must be >= 0"),
            (self.hinge_gap < self.palm_length, "hinge_gap must be smaller than palm_length"),
            (0 < self.phi_min < math.pi, "phi_min_rad must lie in (0, pi)"),
            (self.left_range[0] < self.left_range[1], "left_palm_deg: low end must be below high end"),
            (self.right_range[0] < self.right_range[1], "right_palm_deg: low end must be below high end"),
            (self.left_range[1] >= math.pi - 1e-9,
             "left_palm_deg: the left palm must reach 180 deg (horizontal) to hold a part"),
            (self.right_range[0] <= 1e-9,
             "right_palm_deg: the right palm must reach 0 deg (horizontal) to hold a part"),
            (self.omega_max > 0, "omega_max_rad_s must be > 0"),
            (self.gravity > 0, "gravity must be > 0"),
        ]
        for ok, why in checks:
            if not ok:
                return why
        lo, hi = self.tilt_phi_range()
        if lo >= hi:
            return (f"no cone opening allows a full tilt (needs phi >= {lo:.4g} rad "
                    f"from phi_min and the palm ranges)")
        return None


THESIS_RIG = Rig()
