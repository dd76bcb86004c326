"""The calibration's palm speeds, acceleration and dwells on a given rig:
the thesis rig's, scaled by dynamic similarity (docs/calibration.md,
"Speeds")."""

from __future__ import annotations

import math

from plancc.errors import ArgumentError

# The calibration's palm speed (rad/s), acceleration (rad/s^2) and dwell (s)
# on the thesis rig (g = 98 cm/s^2, 30 cm palms), which its plans use. On
# another rig they scale by dynamic similarity (`time_scale`): a vertical rig
# (981 cm/s^2) runs the same motions about 3.2 times as fast, and shorter
# dwells (docs/calibration.md, "Speeds").
DEFAULT_CALIB_SPEED = 0.5
DEFAULT_CALIB_ACCEL = 1.0
DEFAULT_CALIB_DWELL = 0.5


def time_scale(rig) -> float:
    """How much longer the rig takes than the thesis rig for the same motion
    of the part: sqrt((L / g) / (L_thesis / g_thesis)) with L the palm length
    and g the gravity along the palms (1 for the thesis rig; a part's motion
    under gravity, with friction and restitution, is the same at speeds
    divided by it and accelerations by its square)."""
    from plancc.model.rig import THESIS_RIG

    t = THESIS_RIG.in_units(rig.units)
    return math.sqrt((rig.palm_length / rig.gravity) / (t.palm_length / t.gravity))


def calibration_speeds(rig, omega: float | None = None, slow_omega: float | None = None,
                       accel: float | None = None, squeeze_omega: float | None = None) -> dict:
    """The speeds of the calibration on `rig`, as make_uncertainty's
    keywords (omega, slow_omega, accel, squeeze_omega, dwell): the given
    ones, else the thesis rig's (DEFAULT_CALIB_*) scaled to this rig
    (time_scale), the speed at most the rig's omega_max; no slower tilt
    speed and squeezes at the tilt's speed unless given. ArgumentError for a
    given speed above omega_max."""
    k = time_scale(rig)
    for name, x in (("--calib-speed", omega), ("--calib-squeeze", squeeze_omega)):
        if x is not None and x > rig.omega_max + 1e-12:
            raise ArgumentError("plancc", name,
                                f"{x:g} rad/s is faster than the rig's omega_max_rad_s {rig.omega_max:g}")
    if omega is None:
        omega = min(round(DEFAULT_CALIB_SPEED / k, 3), rig.omega_max)
    return {"omega": omega, "slow_omega": slow_omega or 0.0, "squeeze_omega": squeeze_omega or 0.0,
            "accel": round(DEFAULT_CALIB_ACCEL / k ** 2, 3) if accel is None else accel,
            "dwell": round(DEFAULT_CALIB_DWELL * k, 3)}
